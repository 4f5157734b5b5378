"""Per-step cost on each plant: FMI 2.0 C, FMI 3.0 C, FMI 2.0 C through a factor mapping, FMI 2.0 C
as Model Exchange (fmpy's CVode, rtol 1e-8), PythonFMU.

Run: python benchmarks/bench_plants.py [--steps N] [--repeat R]

For each plant, best of R repetitions, all in this one run on this machine:
- plant.step: FMUPlant.step alone (set torques, do one 1 ms step, get the outputs,
  apply the mapping's factors), fixed torques, N steps;
- closed loop: fatcosim.engine.master.run_scenario of 4.1_ke40k cut to N steps, its
  us_per_step (controller, limit checks and recording included).
The PythonFMU plant (tests/pythonfmu_plant/finger_plant_py.py) is built into a temp
folder; it runs the same RK4 in Python, so it is slow by nature.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests"))

from fatcosim.plant.build import build_fmu3, ensure_fmu  # noqa: E402
from fatcosim.engine.master import run_scenario  # noqa: E402
from fatcosim.plant.opening import open_plant  # noqa: E402
from fatcosim.plant.environment import env_parameters  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402

H = 1e-3
KE40K = ROOT / "scenarios/paper/4.1_ke40k.toml"
PY_SCENARIO = ROOT / "scenarios/examples/4.1_ke40k_pythonfmu.toml"


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        times.append(fn())
    return min(times)


def time_steps(scenario, fmu, n):
    pc = scenario.plant
    with open_plant(fmu, pc.parameters, variables=pc.variables, parameter_names=pc.parameter_names,
                    environment=env_parameters(scenario)) as p:
        p.initialize(0.0, n * H)
        step = p.step
        t0 = time.perf_counter()
        for k in range(n):
            step(k * H, H, 0.01, 0.0)
        return (time.perf_counter() - t0) / n


def time_loop(scenario, fmu):
    r = run_scenario(scenario, fmu=fmu)
    assert r.metrics["stable"], r.metrics["reason"]
    return r.metrics["us_per_step"] * 1e-6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=600, help="steps per measurement (default 600 = 0.6 s)")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions, best taken (default 5)")
    args = ap.parse_args(argv)
    N, R = args.steps, args.repeat
    stop = [f"run.stop_time={N * H!r}"]
    with tempfile.TemporaryDirectory(prefix="bench-plants-") as tmp:
        import pythonfmu_plant
        py_fmu = pythonfmu_plant.build(pythonfmu_plant.FINGER_SCRIPT, Path(tmp))
        fmu2, fmu3 = ensure_fmu(), build_fmu3(Path(tmp) / "FingerPlant3.fmu", force=True)
        plain = load_scenario(KE40K, stop)
        mapped = load_scenario(KE40K, stop + ['plant.variables.f_e={name="f_e", factor=1.0000001}',
                                              'plant.variables.q1={name="q1", offset=1e-12}'])
        py = load_scenario(PY_SCENARIO, stop + [f"plant.fmu={py_fmu}"])
        import re
        from fmu_edit import rewrite_model_description
        fmu_me = rewrite_model_description(
            fmu2, Path(tmp) / "FingerPlantME.fmu",
            lambda x: re.sub(r"\s*<CoSimulation.*?</CoSimulation>", "", x, flags=re.S))
        plants = [("FMI 2.0, C (FingerPlant.fmu)", plain, fmu2),
                  ("FMI 2.0, C, Model Exchange (CVode)", plain, fmu_me),
                  ("FMI 3.0, C (FingerPlant3.fmu)", plain, fmu3),
                  ("FMI 2.0, C, 2 outputs scaled", mapped, fmu2),
                  ("FMI 2.0, PythonFMU (FingerPlantPy)", py, py_fmu)]
        rows = []
        for label, scen, fmu in plants:
            r = R if "PythonFMU" not in label else max(1, R // 2)
            rows.append((label, best(lambda: time_steps(scen, fmu, N), r),
                         best(lambda: time_loop(scen, fmu), r)))
    w = max(len(r[0]) for r in rows)
    print(f"per-step cost, h = 1 ms, {N} steps, best of {R} (PythonFMU: of {max(1, R // 2)})")
    print(f"{'plant':<{w}}  {'plant.step':>12}  {'closed loop':>12}")
    for label, s, loop in rows:
        print(f"{label:<{w}}  {s * 1e6:9.1f} us  {loop * 1e6:9.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
