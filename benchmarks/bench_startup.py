"""Start-up and many-run cost of whole fatcosim commands against their peers (issue 24).

Run: nice python benchmarks/bench_startup.py [--repeat R] [--only NAME ...] [--tune-budget N]
     [--before SRC]

``--before SRC`` (a ``src`` folder of another checkout, e.g. main's) adds every fatcosim command
run on that tree as well, interleaved with this tree's in each round, and prints the ratios
of both: a before/after table from one run, on the same load.

Every figure is a whole process started from here, measured side by side in this one run
with the repetitions interleaved (one of each kind, then the next round), so that a busy
spell of the shared machine hits every kind alike. CPU time is that of the process and of
every descendant it waited for (``resource.getrusage(RUSAGE_CHILDREN)`` before and after:
the plant's child process, the Dask workers), wall time ``time.perf_counter``. The median of
the repetitions is printed, with the range. Bytecode caching is on (``PYTHONDONTWRITEBYTECODE``
is removed from the processes' environment; the source tree is compiled first).

The five ratios of the issue and their goals:

1. ``run``: ``fatcosim run 4.1_ke40k --set run.stop_time=1 --no-plots``, CPU, against an fmpy
   script that drives the same FMU for 1 s at 1 ms with a bare ``step_finished`` callback
   (``fmpy.simulate_fmu(..., output=[], step_finished=...)``), goal <= 1.2; **1'** the same
   against that script run with ``OPENBLAS_NUM_THREADS=1`` (and OMP, MKL), which ``fatcosim``
   sets for itself before numpy's import (what that saving is worth to either side);
2. ``plots``: the same run with its two figures (the default), CPU, against ``run`` without
   plots, goal <= 1.5;
3. ``sweep2``: ``fatcosim sweep 4.1_ke40k --grid controller.k_f=30,40 --jobs 2``, wall, against
   ``run`` without plots (wall), goal <= 1.5;
4. ``tune``: ``fatcosim tune 4.1_ke10k --param controller.k_f=5:300:log --param
   controller.adaptation.Q1=0.5:500:log --budget 400 --jobs 2``, wall, against 400 x the loop
   time of one run (``us_per_step x (steps + 1)`` of its metrics.json, a ``fatcosim run
   --no-plots`` in the same round) / 2 cores, goal <= 2. Since issue 21 a tune continues every
   member to a hold horizon (3 s for the paper's 0.6 s runs) and reruns the best over the hold
   and its perturbations at the end (the verify step), so two ratios are printed: **4a** the
   issue's original definition, ``tune --hold 0`` against 400 x the loop of a 0.6 s run
   (no hold: a member is the 0.6 s run the reference counts), and **4b** the default tune
   (hold to 3 s, verify) against 400 x the loop of the same scenario run to 3 s (what each
   member now simulates; the verify's few runs are left in the numerator, they are the tune's
   own cost);
5. ``sweep200``: a 200-point ``fatcosim sweep --jobs 2`` of 4.1_ke40k (0.6 s at 1 ms each), runs
   per second, against an fmpy + ``dask.bag`` script (``dask.bag.from_sequence(...).map(one)
   .compute(scheduler="processes", num_workers=2)``, each run ``simulate_fmu`` on the same FMU
   for 0.6 s at 1 ms with a trivial controller in ``step_finished``: tau = -0.01 dq), printed
   as fatcosim's runs/s over the peer's, goal >= 1.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
S40 = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
S10 = ROOT / "scenarios" / "paper" / "4.1_ke10k.toml"
#: What `fatcosim.cli.main` sets to 1 before numpy's import (kept out of every process's
#: environment here, so that each command sets them, or not, itself).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
BASE_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE" and k not in BLAS_THREADS}


def tree_env(src: Path) -> dict:
    """The environment of a fatcosim command run on the source tree ``src``."""
    return {**BASE_ENV, "PYTHONPATH": str(src) + os.pathsep + BASE_ENV.get("PYTHONPATH", "")}


ENV = tree_env(ROOT / "src")
FATCOSIM = [sys.executable, "-c", "import sys; from fatcosim.cli import main; sys.exit(main())"]

FMPY_SCRIPT = """\
import json, sys
import fmpy
a = json.loads(sys.argv[1])
fmpy.simulate_fmu(a["fmu"], start_time=0.0, stop_time=a["stop"], step_size=a["h"], output_interval=a["h"],
                  start_values=a["sv"], output=[], step_finished=lambda t, recorder: True)
"""

BAG_SCRIPT = """\
import json, sys
import dask.bag as db
import fmpy

a = json.loads(sys.argv[1])


def one(i):
    md = fmpy.read_model_description(a["fmu"])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    taus, dqs = [vr["tau1"], vr["tau2"]], [vr["dq1"], vr["dq2"]]

    def control(t, recorder):  # a trivial controller: joint damping
        dq1, dq2 = recorder.fmu.getReal(dqs)
        recorder.fmu.setReal(taus, [-0.01 * dq1, -0.01 * dq2])
        return True

    r = fmpy.simulate_fmu(a["fmu"], start_time=0.0, stop_time=a["stop"], step_size=a["h"],
                          output_interval=a["h"], start_values=a["sv"], output=["f_e"],
                          step_finished=control, model_description=md)
    return float(abs(r["f_e"]).max())


if __name__ == "__main__":
    out = db.from_sequence(range(a["n"])).map(one).compute(scheduler="processes", num_workers=a["jobs"])
    assert len(out) == a["n"]
"""


def measure(cmd: list[str], env: dict | None = None) -> tuple[float, float, subprocess.CompletedProcess]:
    """(CPU of the process and its waited-for descendants, wall) of one command."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    p = subprocess.run(cmd, env=env or ENV, capture_output=True, text=True, cwd=tempfile.gettempdir())
    wall = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd[:6])} ... exited {p.returncode}:\n{p.stderr[-2000:]}")
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), wall, p


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="interleaved rounds (default 3)")
    ap.add_argument("--only", nargs="+", default=None,
                    choices=("run", "plots", "sweep2", "tune", "sweep200"), help="only these ratios")
    ap.add_argument("--tune-budget", type=int, default=400)
    ap.add_argument("--before", type=Path, default=None, metavar="SRC",
                    help="also run every fatcosim command on this src folder (e.g. main's), interleaved")
    ap.add_argument("--sweep-runs", type=int, default=200)
    a = ap.parse_args(argv)
    want = set(a.only or ("run", "plots", "sweep2", "tune", "sweep200"))

    trees = {"": ROOT / "src"}
    if a.before is not None:
        trees = {"before: ": a.before.resolve(), "after: ": ROOT / "src"}
    sys.path.insert(0, str(ROOT / "src"))
    from fatcosim.plant.build import ensure_fmu
    from fatcosim.plant.environment import env_parameters
    from fatcosim.scenario.schema import load_scenario

    fmu = str(ensure_fmu())
    for src in trees.values():
        subprocess.run([sys.executable, "-m", "compileall", "-q", str(src)], env=tree_env(src),
                       stdout=subprocess.DEVNULL, check=False)
    s = load_scenario(S40)
    sv = {**env_parameters(s), **s.plant.parameters}
    fmpy_arg = json.dumps({"fmu": fmu, "stop": 1.0, "h": 1e-3, "sv": sv})
    bag_arg = json.dumps({"fmu": fmu, "stop": 0.6, "h": 1e-3, "sv": sv, "n": a.sweep_runs, "jobs": 2})
    ks = ",".join(f"{20 + 0.5 * i:g}" for i in range(a.sweep_runs))

    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        tmp = Path(tmp)
        (tmp / "peer_fmpy.py").write_text(FMPY_SCRIPT)
        (tmp / "peer_bag.py").write_text(BAG_SCRIPT)

        def fat(*args: str, out: str) -> list[str]:
            return FATCOSIM + [*args, "--out", str(tmp / out)]

        kinds = {}  # label -> (command maker, environment)
        if "run" in want:
            kinds["fmpy script"] = (lambda i: [sys.executable, str(tmp / "peer_fmpy.py"), fmpy_arg], ENV)
            # the same script with the BLAS thread counts at 1, as `fatcosim` sets them for itself
            kinds["fmpy script, 1 BLAS thread"] = (lambda i: [sys.executable, str(tmp / "peer_fmpy.py"), fmpy_arg],
                                                   {**ENV, **{v: "1" for v in BLAS_THREADS}})
        if "sweep200" in want:
            kinds[f"fmpy + dask.bag, {a.sweep_runs} runs"] = (
                lambda i: [sys.executable, str(tmp / "peer_bag.py"), bag_arg], ENV)
        for tag, src in trees.items():
            env, t = tree_env(src), tag.split(":")[0]
            if want & {"run", "plots", "sweep2"}:
                kinds[tag + "run --no-plots"] = (lambda i, t=t: fat("run", str(S40), "--set", "run.stop_time=1",
                                                                    "--no-plots", "--quiet", out=f"np{t}{i}"), env)
            if "plots" in want:
                kinds[tag + "run with plots"] = (lambda i, t=t: fat("run", str(S40), "--set", "run.stop_time=1",
                                                                    "--quiet", out=f"p{t}{i}"), env)
            if "sweep2" in want:
                kinds[tag + "sweep 2 points --jobs 2"] = (lambda i, t=t: fat(
                    "sweep", str(S40), "--grid", "controller.k_f=30,40", "--jobs", "2", out=f"sw{t}{i}"), env)
            if "tune" in want:
                kinds[tag + "run 4.1_ke10k --no-plots"] = (lambda i, t=t: fat(
                    "run", str(S10), "--no-plots", "--quiet", out=f"k10{t}_{i}"), env)
                kinds[tag + "run 4.1_ke10k to 3 s --no-plots"] = (lambda i, t=t: fat(
                    "run", str(S10), "--set", "run.stop_time=3", "--no-plots", "--quiet", out=f"k10h{t}_{i}"), env)
                for hold in ("0", None):
                    kinds[tag + f"tune --budget {a.tune_budget} --jobs 2" + (" --hold 0" if hold else "")] = (
                        lambda i, t=t, hold=hold: fat(
                            "tune", str(S10), "--param", "controller.k_f=5:300:log", "--param",
                            "controller.adaptation.Q1=0.5:500:log", "--budget", str(a.tune_budget), "--jobs", "2",
                            "--seed", "1", *(("--hold", hold) if hold else ()), out=f"tu{t}{hold}{i}"), env)
            if "sweep200" in want:
                kinds[tag + f"sweep {a.sweep_runs} points --jobs 2"] = (lambda i, t=t: fat(
                    "sweep", str(S40), "--grid", f"controller.k_f={ks}", "--jobs", "2", out=f"s200{t}_{i}"), env)
        cpu = {k: [] for k in kinds}
        wall = {k: [] for k in kinds}
        loop = {k: [] for k in kinds}  # loop time of a run [s]
        for i in range(a.repeat):
            for k, (make, env) in kinds.items():
                cmd = make(i)
                c, w, _ = measure(cmd, env)
                cpu[k].append(c)
                wall[k].append(w)
                if "4.1_ke10k" in k:
                    m = json.loads((Path(cmd[-1]) / "4.1_ke10k" / "metrics.json").read_text())
                    loop[k].append(m["us_per_step"] * 1e-6 * (m["steps"] + 1))
                print(f"  round {i + 1}: {k}: cpu {c:.2f} s, wall {w:.2f} s", file=sys.stderr, flush=True)

    med = statistics.median
    print(f"{a.repeat} interleaved round(s); median (min-max) [s]")
    print(f"{'command':<36} {'CPU':>18} {'wall':>18}")
    for k in kinds:
        print(f"{k:<36} {med(cpu[k]):7.2f} ({min(cpu[k]):.2f}-{max(cpu[k]):.2f}) "
              f"{med(wall[k]):7.2f} ({min(wall[k]):.2f}-{max(wall[k]):.2f})")
    print()
    print(f"{'ratio':<62} {'median':>7} {'range':>12} {'goal':>7}")

    def ratio(label, num, den, goal, note=""):
        rs = [x / y for x, y in zip(num, den)]  # per round, side by side
        print(f"{label:<62} {med(rs):7.2f} {min(rs):5.2f}-{max(rs):<5.2f} {goal:>7} {note}")

    for tag in trees:
        if tag:
            print(f"-- {tag[:-2]} ({trees[tag]})")
        if "run" in want:
            ratio("1. run --no-plots CPU / fmpy script CPU", cpu[tag + "run --no-plots"], cpu["fmpy script"],
                  "<= 1.2")
            ratio("1'. the same / fmpy script with 1 BLAS thread", cpu[tag + "run --no-plots"],
                  cpu["fmpy script, 1 BLAS thread"], "")
        if "plots" in want:
            ratio("2. run with plots CPU / run --no-plots CPU", cpu[tag + "run with plots"],
                  cpu[tag + "run --no-plots"], "<= 1.5")
        if "sweep2" in want:
            ratio("3. sweep 2 points --jobs 2 wall / run --no-plots wall", wall[tag + "sweep 2 points --jobs 2"],
                  wall[tag + "run --no-plots"], "<= 1.5")
        if "tune" in want:
            tu = tag + f"tune --budget {a.tune_budget} --jobs 2"
            l06, l3 = loop[tag + "run 4.1_ke10k --no-plots"], loop[tag + "run 4.1_ke10k to 3 s --no-plots"]
            ratio(f"4a. tune --hold 0 wall / ({a.tune_budget} x 0.6 s run's loop / 2)", wall[tu + " --hold 0"],
                  [a.tune_budget * x / 2 for x in l06], "<= 2", f"(loop: {1e3 * med(l06):.1f} ms)")
            ratio(f"4b. tune (hold 3 s, verify) wall / ({a.tune_budget} x 3 s run's loop / 2)", wall[tu],
                  [a.tune_budget * x / 2 for x in l3], "<= 2", f"(loop: {1e3 * med(l3):.1f} ms)")
        if "sweep200" in want:
            ours, peer = wall[tag + f"sweep {a.sweep_runs} points --jobs 2"], wall[f"fmpy + dask.bag, {a.sweep_runs} runs"]
            ratio("5. sweep runs/s / fmpy + dask.bag runs/s", peer, ours, ">= 1",
                  f"({a.sweep_runs / med(ours):.1f} against {a.sweep_runs / med(peer):.1f} runs/s)")
    print(f"load average at the end: {' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
