"""Per-step cost of the closed loop, split into its parts, against fmpy's own empty loop.

Run: nice python benchmarks/bench_loop.py [--steps N] [--repeat R] [--quick]

Everything is measured in this one run, side by side, so the ratios mean something on a
shared, noisy machine; the absolute microseconds do not travel. Each figure is the best of
R repetitions (the least disturbed one); the spread (worst / best) is printed beside it.

In-process, scenario paper/4.1_ke40k at h = 1 ms, N steps:
- parts: plant stepping (fmi2DoStep alone), FMU I/O (fmi2SetReal of the torques + fmi2GetReal
  of the outputs), the controller alone on a recorded closed-loop trace (reference and fast);
- whole closed loop: fatcosim.engine.master.run_scenario (recording every sample in memory,
  the derived columns, metrics and checks included): the reference controller, and the fast
  controller on the Python loop and on the C loop (the default), timed for N and 2N steps
  and differenced, so that set-up (extracting the FMU, building the controller) and
  tear-down cancel and what is left is the cost of a step;
- fmpy's bare loop: fmpy.simulate_fmu with output=[] and no callback, nothing recorded,
  differenced the same way;
- the C floor: tests/fmi_harness.c, a C loop over the same three FMI calls per step.

Whole process: `fatcosim run` processes (no plots) of two lengths against a bare fmpy
process of the same two lengths, median of R each, differenced (start-up cancels, writing
result.csv counts), on both clocks from the same runs: the CPU time of the process and its
children (`fatcosim run` is two processes: the plant's child runs the loop, the parent
records, derives and writes result.csv at the same time) and the wall time.

Paper gains (h = 1 us): the cost of a contact step (0.10 -> 0.15 s, differenced), and the
seconds of one whole case (600,000 steps) against fmpy's bare loop over the same steps.
"""

from __future__ import annotations

import argparse
import functools
import ctypes
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from fatcosim.control.controller import FATController  # noqa: E402
from fatcosim.control.fast import FastFATController  # noqa: E402
from fatcosim.engine.master import make_controller, run_scenario  # noqa: E402
from fatcosim.plant.build import ensure_fmu  # noqa: E402
from fatcosim.plant.fmu import CONTRACT_OUTPUTS  # noqa: E402
from fatcosim.plant.environment import env_parameters  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402

H = 1e-3
SCENARIO = ROOT / "scenarios/paper/4.1_ke40k.toml"
PAPER_GAINS = ROOT / "scenarios/paper-gains/4.1_ke40k.toml"


#: The clock: process CPU time (default) or wall time; set by --clock.
CLOCK = time.process_time


def timed(fn, repeat: int) -> tuple[float, float]:
    """(best, worst) time of ``repeat`` calls of fn on CLOCK."""
    times = []
    for _ in range(repeat):
        t0 = CLOCK()
        fn()
        times.append(CLOCK() - t0)
    return min(times), max(times)


def scenario(path: Path, stop: float, implementation: str = "fast"):
    return load_scenario(path, [f"run.stop_time={stop!r}",
                                f'controller.implementation="{implementation}"'])


def start_values(s) -> dict:
    return {**env_parameters(s), **s.plant.parameters}


def bare_fmpy(fmu_path: Path, s, stop: float, h: float, output: list | None = ()) -> None:
    """fmpy's own loop: simulate_fmu with no callback, nothing recorded (``output=[]``), or
    with ``output=None`` fmpy's default: every output recorded."""
    fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=stop, step_size=h, output_interval=h,
                      start_values=start_values(s), output=None if output is None else list(output))


def in_process(fmu_path: Path, N: int, R: int) -> dict[str, tuple[float, float]]:
    """Seconds per step (best, worst) of each part and each loop."""
    s = scenario(SCENARIO, N * H)
    params = start_values(s)
    md = fmpy.read_model_description(str(fmu_path))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    unzip = fmpy.extract(str(fmu_path))
    out: dict[str, tuple[float, float]] = {}
    per = lambda bw, n=N: (bw[0] / n, bw[1] / n)  # noqa: E731
    try:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        fmu.instantiate()

        def fresh():
            fmu.reset()
            for k, v in params.items():
                (fmu.setInteger if isinstance(v, int) else fmu.setReal)([vrs[k]], [v])
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()

        dll = fmu.dll
        vr_in = (ctypes.c_uint * 2)(vrs["tau1"], vrs["tau2"])
        u = (ctypes.c_double * 2)(0.0, 0.0)
        vr_out = (ctypes.c_uint * len(CONTRACT_OUTPUTS))(*(vrs[n] for n in CONTRACT_OUTPUTS))
        y = (ctypes.c_double * len(CONTRACT_OUTPUTS))()

        def plant_only():
            fresh()
            do, comp = dll.fmi2DoStep, fmu.component
            for n in range(N):
                do(comp, n * H, H, 1)

        def io_only():
            fresh()
            sr, gr, comp, k = dll.fmi2SetReal, dll.fmi2GetReal, fmu.component, len(CONTRACT_OUTPUTS)
            for _ in range(N):
                sr(comp, vr_in, 2, u)
                gr(comp, vr_out, k, y)

        out["plant stepping"] = per(timed(plant_only, R))
        out["FMU I/O"] = per(timed(io_only, R))
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzip, ignore_errors=True)

    trace = run_scenario(s, fmu=fmu_path).columns
    ref = run_scenario(s, fmu=fmu_path, loop="python").columns
    same = all(np.array_equal(trace[k], ref[k], equal_nan=True) for k in trace)
    print(f"  (the C loop's {len(trace['time'])} samples are "
          f"{'bit-identical to' if same else 'DIFFERENT from'} the Python loop's, every column)")
    meas = list(zip(*(trace[n].tolist() for n in CONTRACT_OUTPUTS)))  # Python floats, as the master passes
    times = trace["time"].tolist()
    r = s.references
    from fatcosim.native import fat_kernel
    fast = functools.partial(FastFATController, kernel=fat_kernel)
    for name, cls in (("controller, reference", FATController), ("controller, fast", fast)):
        def controller_only(cls=cls):
            step = cls(s.controller, r.x_d, r.y_d, r.f_d, H).step  # the law alone, no sensor layer
            for n in range(N):
                step(times[n], meas[n])
        out[name] = per(timed(controller_only, R))

    def differenced(fn_n, fn_2n) -> tuple[float, float]:
        """Per-step cost from runs of N and 2N steps, interleaved: (best of the 2N runs - best
        of the N runs) / N, and the same from the worst runs (the spread)."""
        a, b = [], []
        for _ in range(R):
            a.append(timed(fn_n, 1)[0])
            b.append(timed(fn_2n, 1)[0])
        return (min(b) - min(a)) / N, (max(b) - max(a)) / N

    for impl, loop in (("reference", "python"), ("fast", "python"), ("fast", "auto")):
        a, b = scenario(SCENARIO, N * H, impl), scenario(SCENARIO, 2 * N * H, impl)
        name = f"closed loop, {impl}" + (", C loop" if loop == "auto" else ", Python loop")
        out[name] = differenced(lambda a=a, loop=loop: run_scenario(a, fmu=fmu_path, loop=loop),
                                lambda b=b, loop=loop: run_scenario(b, fmu=fmu_path, loop=loop))
    out["fmpy, all outputs recorded"] = differenced(lambda: bare_fmpy(fmu_path, s, N * H, H, None),
                                                    lambda: bare_fmpy(fmu_path, s, 2 * N * H, H, None))
    out["fmpy bare loop"] = differenced(lambda: bare_fmpy(fmu_path, s, N * H, H),
                                        lambda: bare_fmpy(fmu_path, s, 2 * N * H, H))
    return out


def c_floor(fmu_path: Path, N: int, R: int) -> tuple[float, float]:
    """Seconds per step of the C loop over the same three calls (bench_plant's harness,
    tests/fmi_harness.c), runs of N and 2N steps differenced on the children's clock."""
    import bench_plant
    from fatcosim.plant import build
    with tempfile.TemporaryDirectory(prefix="bench-loop-") as tmp:
        unzip = Path(fmpy.extract(str(fmu_path), str(Path(tmp) / "u")))
        so = unzip / "binaries" / "linux64" / "FingerPlant.so"
        exe = Path(tmp) / "fmi_harness"
        subprocess.run([*build._compiler(None), "-std=c99", "-O2", "-I", str(build.fmi_headers_dir()),
                        "-I", str(build.MODEL_DIR), str(bench_plant.HARNESS_SRC), "-o", str(exe),
                        "-ldl", "-lm"], check=True)
        t = {N: [], 2 * N: []}
        for _ in range(R):
            for n in t:
                t0 = child_clock()
                subprocess.run([str(exe), str(so), "bench", str(n)], check=True, capture_output=True)
                t[n].append(child_clock() - t0)
        return (min(t[2 * N]) - min(t[N])) / N, (max(t[2 * N]) - max(t[N])) / N


def child_clock() -> float:
    """CPU time of the finished child processes (with --clock cpu), else wall time."""
    if CLOCK is time.process_time:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime
    return time.perf_counter()


def whole_process(fmu_path: Path, T1: float, T2: float, R: int) -> dict[str, tuple[float, float]]:
    """Seconds per step of whole processes: (median, spread = max - min of the differences)."""
    s = scenario(SCENARIO, T1)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    fatcosim = [sys.executable, "-c", "import sys; from fatcosim.cli import main; sys.exit(main())"]
    bare = [sys.executable, "-c",
            "import sys, fmpy, json; a = json.loads(sys.argv[1]); "
            "fmpy.simulate_fmu(a['fmu'], start_time=0.0, stop_time=a['stop'], step_size=a['h'], "
            "output_interval=a['h'], start_values=a['sv'], output=[])"]
    import json

    def cmd(kind: str, T: float, out: Path) -> list[str]:
        if kind == "fmpy":
            return bare + [json.dumps({"fmu": str(fmu_path), "stop": T, "h": H, "sv": start_values(s)})]
        return fatcosim + ["run", str(SCENARIO), "--quiet", "--no-plots", "--out", str(out),
                           "--set", f"run.stop_time={T!r}", "--set", f'controller.implementation="{kind}"',
                           "--set", f'plant.fmu="{fmu_path}"']

    res = {}
    with tempfile.TemporaryDirectory(prefix="bench-loop-proc-") as tmp:
        t = {(kind, T): [] for kind in ("reference", "fast", "fmpy") for T in (T1, T2)}
        w = {key: [] for key in t}
        for i in range(R):
            for (kind, T), times in t.items():  # interleaved, so that a busy spell hits all alike
                c = cmd(kind, T, Path(tmp) / f"{kind}{i}{T}")
                t0, w0 = child_clock(), time.perf_counter()
                p = subprocess.run(c, env=env, capture_output=True, text=True)
                times.append(child_clock() - t0)
                w[kind, T].append(time.perf_counter() - w0)
                if p.returncode not in (0, 1):
                    raise RuntimeError(f"{' '.join(c)} failed:\n{p.stderr}")
        n = round((T2 - T1) / H)
        for kind in ("reference", "fast", "fmpy"):
            for clock, data in (("", t), (", wall", w)):
                long_, short = data[kind, T2], data[kind, T1]
                res[kind + clock] = ((statistics.median(long_) - statistics.median(short)) / n,
                                     (max(long_) - min(long_) + max(short) - min(short)) / n)
                res[f"{kind}, whole {T1:g} s process{clock}"] = (statistics.median(short),
                                                               max(short) - min(short))
    return res


_LABEL = {"reference": "reference, Python loop", "fast": "fast, C loop"}


def paper_gains(fmu_path: Path, R: int, full: bool) -> dict[str, tuple[float, float]]:
    """Paper gains at h = 1 us: seconds per contact step; seconds per whole case."""
    h = 1e-6
    n = round(0.05 / h)
    res = {}
    def differenced(short, long_) -> tuple[float, float]:
        a, b = [], []
        for _ in range(max(1, R // 2)):
            a.append(timed(short, 1)[0])
            b.append(timed(long_, 1)[0])
        return (min(b) - min(a)) / n, (max(b) - max(a)) / n

    for impl in ("reference", "fast"):
        a, b = scenario(PAPER_GAINS, 0.10, impl), scenario(PAPER_GAINS, 0.15, impl)
        res[f"contact step, {_LABEL[impl]}"] = differenced(lambda: run_scenario(a, fmu=fmu_path),
                                                   lambda: run_scenario(b, fmu=fmu_path))
    s = scenario(PAPER_GAINS, 0.10)
    res["step, fmpy bare loop"] = differenced(lambda: bare_fmpy(fmu_path, s, 0.10, h),
                                              lambda: bare_fmpy(fmu_path, s, 0.15, h))
    if full:
        for impl in ("reference", "fast"):
            s = scenario(PAPER_GAINS, 0.6, impl)
            res[f"case, {_LABEL[impl]}"] = timed(lambda: run_scenario(s, fmu=fmu_path), 1)
        s = scenario(PAPER_GAINS, 0.6)
        res["case, fmpy bare loop"] = timed(lambda: bare_fmpy(fmu_path, s, 0.6, h), 1)
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=10_000, help="steps per in-process measurement (default 10000)")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions (default 5)")
    ap.add_argument("--process-lengths", type=float, nargs=2, default=(1.0, 301.0), metavar=("T1", "T2"),
                    help="simulated seconds of the two whole-process runs (default 1 301: with 30 s between them, start-up noise of 0.4 s was 13 us a step on the shared machine)")
    ap.add_argument("--quick", action="store_true",
                    help="skip the whole-process runs and the whole paper-gain cases")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="process CPU time (default: what other users of a shared machine disturb "
                         "least) or wall time")
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    N, R = args.steps, args.repeat
    fmu_path = ensure_fmu()
    make_controller(scenario(SCENARIO, H))  # the kernel is built (once per machine) before timing

    us = lambda x: 1e6 * x  # noqa: E731
    ip = in_process(fmu_path, N, R)
    floor = c_floor(fmu_path, 10 * N, R)[0]
    bare = ip["fmpy bare loop"][0]
    print(f"In-process, paper/4.1_ke40k, h = 1 ms, {N} steps; {args.clock} time, best of {R} "
          "(spread worst/best)")
    for name, (best, worst) in ip.items():
        print(f"  {name:34s} {us(best):7.2f} us  ({worst / best if best > 0 else math.nan:4.2f})  "
              f"= {best / bare:5.2f} x fmpy bare, {best / floor:5.1f} x C floor")
    print(f"  {'C loop floor (fmi_harness.c)':34s} {us(floor):7.2f} us")
    fast, ref = ip["closed loop, fast, C loop"][0], ip["closed loop, reference, Python loop"][0]
    fast_py = ip["closed loop, fast, Python loop"][0]
    print(f"  ratio closed loop / fmpy bare loop: fast with the C loop {fast / bare:.3f}, fast with "
          f"the Python loop {fast_py / bare:.3f}, reference {ref / bare:.3f} "
          f"(target <= 1.0: {'met' if fast <= bare else 'not met'})")

    if not args.quick:
        T1, T2 = args.process_lengths
        wp = whole_process(fmu_path, T1, T2, R)
        for clock, label in (("", f"{args.clock} time of the process and its children"),
                             (", wall", "wall time")):
            print(f"\nWhole process, `fatcosim run --no-plots` of {T2:g} s minus {T1:g} s (result.csv "
                  f"counts), {label}, median of {R} (spread)")
            for name in ("reference", "fast", "fmpy"):
                med, spread = wp[name + clock]
                print(f"  {name:34s} {us(med):7.2f} us  (spread {us(spread):.2f})  = "
                      f"{med / wp['fmpy' + clock][0]:5.2f} x fmpy")
            for name in ("reference", "fast", "fmpy"):
                med, spread = wp[f"{name}, whole {T1:g} s process{clock}"]
                print(f"  {name + f', a whole {T1:g} s run':34s} {med:7.3f} s   (spread {spread:.3f} s): "
                      "start-up included")
            print(f"  ratio fatcosim run / bare fmpy process ({label}): fast "
                  f"{wp['fast' + clock][0] / wp['fmpy' + clock][0]:.3f}, reference "
                  f"{wp['reference' + clock][0] / wp['fmpy' + clock][0]:.3f}")

    pg = paper_gains(fmu_path, R, full=not args.quick)
    pbare = pg["step, fmpy bare loop"][0]
    print("\nPaper gains, paper-gains/4.1_ke40k at h = 1 us")
    for name, (best, worst) in pg.items():
        if name.startswith("case"):
            print(f"  {name:34s} {best:7.2f} s   = {best / pg['case, fmpy bare loop'][0]:5.2f} x fmpy "
                  "(600,000 steps)")
        else:
            print(f"  {name:34s} {us(best):7.2f} us  ({worst / best:4.2f})  = {best / pbare:5.2f} x fmpy")
    return 0


if __name__ == "__main__":
    sys.exit(main())
