"""Per-step cost of the closed loop, split into its parts, against fmpy's own empty loop.

Run: nice python benchmarks/bench_loop.py [--steps N] [--repeat R] [--quick]

Everything is measured in this one run, side by side, so the ratios mean something on a
shared, noisy machine; the absolute microseconds do not travel. Each figure is the best of
R repetitions (the least disturbed one); the spread (worst / best) is printed beside it.

In-process, scenario paper/4.1_ke40k at h = 1 ms, N steps:
- parts: plant stepping (fmi2DoStep alone), FMU I/O (fmi2SetReal of the torques + fmi2GetReal
  of the outputs), the controller alone on a recorded closed-loop trace (reference and fast);
- whole closed loop: fatcosim.engine.master.run_scenario, reference and fast controller,
  timed for N and 2N steps and differenced, so that set-up (extracting the FMU, building the
  controller) and tear-down cancel and what is left is the cost of a step;
- trimmed master (a prototype, not the master): the same loop with the overheads that
  docs/performance.md lists removed, to show what the master integration can still gain;
- fmpy's bare loop: fmpy.simulate_fmu with output=[] and no callback, nothing recorded,
  differenced the same way;
- the C floor: tests/fmi_harness.c, a C loop over the same three FMI calls per step.

Whole process: `fatcosim run` processes (no plots) of two lengths against a bare fmpy
process of the same two lengths, median of R each, differenced (start-up cancels, writing
result.csv counts).

Paper gains (h = 1 us): the cost of a contact step (0.10 -> 0.15 s, differenced), and the
seconds of one whole case (600,000 steps) against fmpy's bare loop over the same steps.
"""

from __future__ import annotations

import argparse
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
from array import array
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from fatcosim.control.controller import FATController  # noqa: E402
from fatcosim.control.fast import FastFATController  # noqa: E402
from fatcosim.engine.master import make_controller, run_scenario  # noqa: E402
from fatcosim.plant.build import ensure_fmu  # noqa: E402
from fatcosim.plant.fmu import CONTRACT_OUTPUTS, FMUPlant  # noqa: E402
from fatcosim.scenario.schema import env_parameters, load_scenario  # noqa: E402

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


def trimmed_loop(s, fmu_path: Path) -> int:
    """Prototype of the master loop with the overheads of docs/performance.md removed.

    Not the master (engine/master.py, owned by the execution layer): the same plant wrapper,
    controller and limits, but it (1) checks the limits with one chained comparison per
    quantity (NaN fails every comparison, so finiteness comes free for the checked values;
    the rest is one sum per step), (2) reads the weight norms the fast kernel computed
    (``ctl.w_norm``, ``ctl.w6_norm``) instead of calling ``weights.norm()``, and (3) records
    only what cannot be recomputed: the
    plant outputs, the torques and the controller state xr_dot, yr_dot, omega_sum and the
    weight norms (e_f, e_y, x_d, y_d, f_d follow from t and the profiles, vectorised after
    the run). Returns the number of samples.
    """
    run = s.run
    h, t0, N = run.step, run.start_time, run.n_steps
    ctl = make_controller(s)
    plant = FMUPlant(fmu_path, s.plant.parameters, environment=env_parameters(s))
    rec = array("d")
    put = rec.extend
    max_f, max_tau, max_pos = run.max_force, run.max_torque, run.max_position_error
    try:
        y = plant.initialize(t0, t0 + N * h)
        step, pstep = ctl.step, plant.step
        ctl = ctl.law  # the attributes straight from the law, not through SensedController's properties
        for n in range(N + 1):
            t = t0 + n * h
            m = y[:]  # one C-level copy to a list: every later read of a list item is cheaper
            if not (-max_f <= m[8] <= max_f) or not math.isfinite(sum(m)):
                break
            tau1, tau2 = step(t, m)
            if not (-max_tau <= tau1 <= max_tau and -max_tau <= tau2 <= max_tau
                    and -max_pos <= m[5] - ctl.y_d <= max_pos
                    and (ctl.contact or -max_pos <= m[4] - ctl.x_d <= max_pos)):
                break
            put(m)
            put((tau1, tau2, ctl.xr_dot, ctl.yr_dot, ctl.omega_sum, ctl.w_norm, ctl.w6_norm,
                 ctl.contact))
            if n == N:
                break
            y = pstep(t, (t0 + (n + 1) * h) - t, tau1, tau2)  # ends on the grid, as the master
    finally:
        plant.close()
    return len(rec)


_CHUNK_LIB = None


def chunk_library():
    """benchmarks/chunk_loop.c compiled (once per run) against fmpy's FMI headers and fat_kernel.h."""
    global _CHUNK_LIB
    if _CHUNK_LIB is None:
        from fatcosim import native
        from fatcosim.plant import build
        tmp = tempfile.mkdtemp(prefix="bench-chunk-")
        so = Path(tmp) / "chunk_loop.so"
        subprocess.run([*build._compiler(None), *native.CFLAGS, "-I", str(build.fmi_headers_dir()),
                        "-I", str(native.library("fat_kernel").folder), str(ROOT / "benchmarks/chunk_loop.c"),
                        "-o", str(so), "-lm"], check=True)
        f = ctypes.CDLL(str(so)).chunk_run
        vp, lg, db = ctypes.c_void_p, ctypes.c_long, ctypes.c_double
        f.argtypes = [vp] * 8 + [lg, vp, db, db, lg, lg, lg, db, db, db, vp, vp]
        f.restype = lg
        _CHUNK_LIB = f
    return _CHUNK_LIB


def chunk_loop(s, fmu_path: Path, chunk: int = 1000):
    """Prototype: the closed loop a chunk of samples per foreign call (benchmarks/chunk_loop.c),
    recording what trimmed_loop records. Returns the recorded rows (numpy, one per sample)."""
    import numpy as np
    from fatcosim.control import fast
    run_chunk = chunk_library()
    run = s.run
    h, t0, N = run.step, run.start_time, run.n_steps
    ctl = make_controller(s).law  # the kernel's state (a perfect sensor: f_m = f_e)
    plant = FMUPlant(fmu_path, s.plant.parameters, environment=env_parameters(s))
    ptr = lambda f: ctypes.cast(f, ctypes.c_void_p).value  # noqa: E731
    try:
        y = plant.initialize(t0, t0 + N * h)
        dll = plant._fmu.dll
        fns = (ptr(fast.load_kernel()), ptr(dll.fmi2SetReal), ptr(dll.fmi2DoStep), ptr(dll.fmi2GetReal))
        n_out = len(y)
        buf = np.empty((chunk, n_out + 8))
        status = ctypes.c_int()
        chunks, n = [], 0
        while n <= N:
            k = run_chunk(ctypes.addressof(ctl), *fns, plant._c, plant._vr_in, plant._vr_out, n_out, y, t0, h,
                          n, chunk, N, run.max_force, run.max_torque, run.max_position_error,
                          buf.ctypes.data, ctypes.byref(status))
            chunks.append(buf[:k].copy())
            n += k
            if status.value or k < chunk:
                break
    finally:
        plant.close()
    return np.concatenate(chunks)


def in_process(fmu_path: Path, N: int, R: int) -> dict[str, tuple[float, float]]:
    """Seconds per step (best, worst) of each part and each loop."""
    s = scenario(SCENARIO, N * H)
    s2 = scenario(SCENARIO, 2 * N * H)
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
    rows = chunk_loop(s, fmu_path)
    same = all((rows[:, i] == trace[name]).all() for i, name in enumerate(CONTRACT_OUTPUTS)) and \
        (rows[:, 11] == trace["tau1"]).all() and (rows[:, 15] == trace["omega_sum"]).all()
    print(f"  (chunked C loop prototype: {len(rows)} samples, outputs, torques and omega_sum "
          f"{'bit-identical to' if same else 'DIFFERENT from'} run_scenario's)")
    meas = list(zip(*(trace[n].tolist() for n in CONTRACT_OUTPUTS)))  # Python floats, as the master passes
    times = trace["time"].tolist()
    r = s.references
    for name, cls in (("controller, reference", FATController), ("controller, fast", FastFATController)):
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
    out["trimmed master, fast (prototype)"] = differenced(lambda: trimmed_loop(s, fmu_path),
                                                          lambda: trimmed_loop(s2, fmu_path))
    out["chunked C loop, fast (prototype)"] = differenced(lambda: chunk_loop(s, fmu_path),
                                                          lambda: chunk_loop(s2, fmu_path))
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
        for i in range(R):
            for (kind, T), times in t.items():  # interleaved, so that a busy spell hits all alike
                c = cmd(kind, T, Path(tmp) / f"{kind}{i}{T}")
                t0 = child_clock()
                p = subprocess.run(c, env=env, capture_output=True, text=True)
                times.append(child_clock() - t0)
                if p.returncode not in (0, 1):
                    raise RuntimeError(f"{' '.join(c)} failed:\n{p.stderr}")
        n = round((T2 - T1) / H)
        for kind in ("reference", "fast", "fmpy"):
            long_, short = t[kind, T2], t[kind, T1]
            res[kind] = ((statistics.median(long_) - statistics.median(short)) / n,
                         (max(long_) - min(long_) + max(short) - min(short)) / n)
            res[f"{kind}, whole {T1:g} s process"] = (statistics.median(short), max(short) - min(short))
    return res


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
        res[f"contact step, {impl}"] = differenced(lambda: run_scenario(a, fmu=fmu_path),
                                                   lambda: run_scenario(b, fmu=fmu_path))
    s = scenario(PAPER_GAINS, 0.10)
    res["step, fmpy bare loop"] = differenced(lambda: bare_fmpy(fmu_path, s, 0.10, h),
                                              lambda: bare_fmpy(fmu_path, s, 0.15, h))
    if full:
        for impl in ("reference", "fast"):
            s = scenario(PAPER_GAINS, 0.6, impl)
            res[f"case, {impl}"] = timed(lambda: run_scenario(s, fmu=fmu_path), 1)
        s = scenario(PAPER_GAINS, 0.6)
        res["case, fmpy bare loop"] = timed(lambda: bare_fmpy(fmu_path, s, 0.6, h), 1)
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=10_000, help="steps per in-process measurement (default 10000)")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions (default 5)")
    ap.add_argument("--process-lengths", type=float, nargs=2, default=(1.0, 31.0), metavar=("T1", "T2"),
                    help="simulated seconds of the two whole-process runs (default 1 31)")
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
        print(f"\nWhole process, `fatcosim run --no-plots` of {T2:g} s minus {T1:g} s (result.csv "
              f"counts), median of {R} (spread)")
        for name in ("reference", "fast", "fmpy"):
            med, spread = wp[name]
            print(f"  {name:34s} {us(med):7.2f} us  (spread {us(spread):.2f})  = {med / wp['fmpy'][0]:5.2f} x fmpy")
        for name in ("reference", "fast", "fmpy"):
            med, spread = wp[f"{name}, whole {T1:g} s process"]
            print(f"  {name + f', a whole {T1:g} s run':34s} {med:7.3f} s   (spread {spread:.3f} s): start-up included")
        print(f"  ratio fatcosim run / bare fmpy process: fast {wp['fast'][0] / wp['fmpy'][0]:.3f}, "
              f"reference {wp['reference'][0] / wp['fmpy'][0]:.3f}")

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
