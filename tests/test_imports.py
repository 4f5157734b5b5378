"""fatcosim.imports.import_cma: cma without scipy and pyplot, the same CMA-ES numbers (issue 24)."""

from __future__ import annotations

import json
import subprocess
import sys

SCRIPT = r"""
import json, sys
if sys.argv[1] == "held":
    from fatcosim.imports import import_cma
    cma = import_cma()
else:
    import cma
es = cma.CMAEvolutionStrategy([0.3, 0.6, 0.5], 0.25, {"seed": 7, "bounds": [0, 1], "verbose": -9, "popsize": 7})
seen = []
for g in range(12):  # a rotated ellipsoid: adaptation of step size and covariance both at work
    X = es.ask()
    f = [sum((10 ** i) * (x[i] - 0.2 + 0.1 * x[(i + 1) % 3]) ** 2 for i in range(3)) for x in X]
    es.tell(X, f)
    seen.append([float(v).hex() for x in X for v in x])
print(json.dumps({"seen": seen, "sigma": float(es.sigma).hex(),
                  "scipy": "scipy" in sys.modules, "pyplot": "matplotlib.pyplot" in sys.modules}))
"""


def _run(mode: str) -> dict:
    p = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_import_cma_holds_back_scipy_and_pyplot_and_keeps_the_numbers():
    held, plain = _run("held"), _run("plain")
    assert not held["scipy"] and not held["pyplot"]
    # every sampled point of 12 generations and the final step size, bit for bit
    assert held["seen"] == plain["seen"] and held["sigma"] == plain["sigma"]
    assert len({tuple(g) for g in held["seen"]}) == 12


def test_the_held_back_packages_import_normally_afterwards():
    code = ("from fatcosim.imports import import_cma; import_cma(); import sys; import scipy.stats, matplotlib; "
            "print(int('scipy.stats' in sys.modules and 'matplotlib' in sys.modules))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and p.stdout.strip() == "1", p.stderr[-2000:]
