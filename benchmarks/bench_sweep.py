"""Runs per second of a sweep on the engine, against a naive loop of `fatcosim run` processes.

Run: python benchmarks/bench_sweep.py [--runs N] [--naive M] [--jobs J] [--scheduler ADDR]

Measured side by side in this one run, on the same scenario (scenarios/paper/4.1_ke40k.toml,
0.6 s at 1 ms = 600 steps), so the ratios mean something on a shared machine:

- sweep: ``fatcosim.studies.sweep.run_sweep`` over N values of controller.k_f (one
  process, the engine of fatcosim.engine.tasks; writes sweep.csv, sweep.json, sweep.png);
- engine only: ``Engine.run_many`` over the same N specs, metrics only (what a tune
  batch costs);
- naive: M ``fatcosim run FILE --set controller.k_f=V --no-plots --quiet`` processes one
  after the other (a shell loop; each pays interpreter start-up, imports, FMU load and
  the full result.csv / metrics.json);
- the closed loop itself: each run's ``us_per_step x steps`` (master loop: plant step,
  controller, recording), summed over the engine-only runs.

"Overhead per run" is (engine-only wall time - closed-loop time) / N: FMU instantiation,
scenario objects, metrics, the engine. The issue's goal is <= 10 ms; 400 evaluations within
2x the pure loop time on 2 cores needs the parallel engine (issue 9), so the ratio printed
below is for the engine as it is today (``Engine.info`` says which).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from fatcosim.engine.tasks import Engine, RunSpec  # noqa: E402
from fatcosim.plant.build import ensure_fmu  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402
from fatcosim.studies.sweep import run_sweep  # noqa: E402

SCEN = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=60, help="runs of the sweep and the engine-only batch (default 60)")
    ap.add_argument("--naive", type=int, default=8, help="`fatcosim run` processes of the naive loop (default 8)")
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--scheduler", default=None)
    a = ap.parse_args(argv)
    ensure_fmu()
    values = [float(v) for v in np.geomspace(25.0, 120.0, a.runs)]
    kw = {"jobs": a.jobs, "scheduler": a.scheduler}

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        # warm-up: imports, the FMU unpacked once, matplotlib's font cache
        run_sweep([SCEN], tmp / "warm", grids=["controller.k_f=30,40"], stream=open(os.devnull, "w"), **kw)

        t0 = time.perf_counter()
        rc = run_sweep([SCEN], tmp / "sweep", grids=["controller.k_f=" + ",".join(f"{v:.6g}" for v in values)],
                       stream=open(os.devnull, "w"), **kw)
        t_sweep = time.perf_counter() - t0
        assert rc.complete and rc.signum is None, rc

        specs = [RunSpec(load_scenario(SCEN, [f"controller.k_f={v!r}"]), f"{i}", keep_samples=False)
                 for i, v in enumerate(values)]
        t0 = time.perf_counter()
        with Engine(**kw) as engine:
            info = engine.info
            outs = list(engine.run_many(specs))
            t_engine = time.perf_counter() - t0
            # the same batch again on the started engine (workers and their plants' processes up):
            # what each further generation of a tune costs
            t1 = time.perf_counter()
            warm_outs = list(engine.run_many(specs))
            t_warm = time.perf_counter() - t1
        warm_loop = sum(o.metrics["us_per_step"] * 1e-6 * (o.metrics["steps"] + 1) for o in warm_outs)
        loop = sum(o.metrics["us_per_step"] * 1e-6 * (o.metrics["steps"] + 1) for o in outs)
        run_wall = sum(o.metrics["wall_s"] for o in outs)

        t0 = time.perf_counter()
        for i, v in enumerate(values[: a.naive]):
            subprocess.run([sys.executable, "-m", "fatcosim.cli", "run", str(SCEN), "--set", f"controller.k_f={v!r}",
                            "--no-plots", "--quiet", "--out", str(tmp / "naive" / str(i))],
                           check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t_naive = time.perf_counter() - t0

    n, m = a.runs, a.naive
    print(f"engine: {info}; scenario {SCEN.name}, 600 steps per run")
    print(f"{'':34s} {'runs':>5s} {'wall [s]':>9s} {'runs/s':>8s} {'ms/run':>8s}")
    for label, k, t in (("sweep (run_sweep, files, figure)", n, t_sweep), ("engine only (metrics)", n, t_engine),
                        ("naive `fatcosim run` processes", m, t_naive)):
        print(f"{label:34s} {k:5d} {t:9.2f} {k / t:8.1f} {1e3 * t / k:8.1f}")
    print(f"{'closed loop itself (sum)':34s} {n:5d} {loop:9.2f} {n / loop:8.1f} {1e3 * loop / n:8.1f}")
    print(f"speed-up of the sweep over the naive loop: {(n / t_sweep) / (m / t_naive):.1f}x "
          f"(engine only: {(n / t_engine) / (m / t_naive):.1f}x)")
    print(f"overhead per run beyond the closed loop: engine {1e3 * (t_engine - loop) / n:.1f} ms "
          f"(of which inside run_scenario, FMU load/free and metrics: {1e3 * (run_wall - loop) / n:.1f} ms); "
          f"sweep {1e3 * (t_sweep - loop) / n:.1f} ms")
    workers = info.get("workers") or 1
    print(f"engine time / (closed-loop time / {workers} worker(s)): {t_engine / (loop / workers):.2f} "
          "(goal for 400 evaluations on 2 cores: <= 2; the engine's start included)")
    print(f"the same {n} runs again on the started engine: {t_warm:.2f} s, {n / t_warm:.1f} runs/s, "
          f"{t_warm / (warm_loop / workers):.2f} x (closed-loop time / {workers} worker(s))")
    return 0


if __name__ == "__main__":
    sys.exit(main())
