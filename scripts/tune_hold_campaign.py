"""The re-run of the tuning campaign with the objective of issue 21 (docs/tuning.md, "Tuned to hold").

    nice python scripts/tune_hold_campaign.py [--work /tmp/hold-work] [--budget 220] [--only NAME ...]

Each tune uses the search space of scripts/tune_paper_cases.py, holds to 3 s (``--hold 3``) and is
scored also at k_e x0.8 and x1.2 (``--perturb environment.k_e=x0.8,x1.2``), on the inline engine
(one core). Per case it starts from the case with the robust set (scenarios/tuned/robust/, which
holds to 3 s where the per-case sets do not), step 0.2; the robust tune over the four files of
issue 21 starts from the same set. The results are folders of ``fatcosim tune`` under --work,
each ending with its verification table (tune.json, ``verify``).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "scripts"))

from fatcosim.scenario.schema import load_scenario  # noqa: E402
from fatcosim.studies.tune import run_tune  # noqa: E402
from tune_paper_cases import space  # noqa: E402

CASES = ["4.1_ke40k", "4.2.1_case1", "4.2.4_case4", "4.1_ke10k"]
HOLD, PERTURB = 3.0, ["environment.k_e=x0.8,x1.2"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", type=Path, default=Path("/tmp/hold-work"))
    ap.add_argument("--budget", type=int, default=220)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sigma0", type=float, default=0.2)
    ap.add_argument("--only", nargs="*", default=None, help="case names, or 'robust4'")
    a = ap.parse_args(argv)
    todo = a.only or (CASES + ["robust4"])
    for name in todo:
        files = ([ROOT / "scenarios" / "tuned" / "robust" / f"{n}.toml" for n in CASES] if name == "robust4"
                 else [ROOT / "scenarios" / "tuned" / "robust" / f"{name}.toml"])
        variants = {load_scenario(f).controller.variant for f in files}
        out = a.work / name
        rc = run_tune(files, out, params=space(variants), budget=a.budget, seed=a.seed, sigma0=a.sigma0,
                      hold=HOLD, perturb=PERTURB, scheduler="inline",
                      command=f"scripts/tune_hold_campaign.py --only {name} --budget {a.budget} --seed {a.seed}")
        print(f"{name}: exit {rc} -> {out}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
