"""Signals to the process group, and a lost scheduler, for every command (issue 19, items 5 and 6).

`timeout`, systemd, `docker stop`, batch systems and a terminal's Ctrl-C signal the whole
process group. Each command under test is started in its own session with the default
signal dispositions (a background job of a non-interactive shell would start with SIGINT
ignored), as a terminal starts it, and the signal goes to its PID or to its whole group
(``os.killpg``): the command itself, its local Dask workers and everything else in the group.

The runs use the ``slow`` fault plant (20 ms of wall time per step from t = 0.3 s: 300
samples in well under a second, then 50 a second), so a run is in progress when the signal
comes and its samples say where it stopped; the healthy plant gives the short complete runs.
"""
import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from fatcosim.engine.results import read_csv

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
S40K = PAPER / "4.1_ke40k.toml"
#: Seconds from the signal to the command's exit, at most (issue 19: 15 s even after long runs).
EXIT_S = 15.0


def _default_signals():
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def _start(*args, cwd=None) -> subprocess.Popen:
    """``fatcosim ARGS`` in its own session (its own process group) with default dispositions."""
    env = dict(os.environ)
    env.pop("FATCOSIM_SCHEDULER", None)
    return subprocess.Popen([sys.executable, "-m", "fatcosim.cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_default_signals, cwd=cwd, env=env)


def _wait_for(cond, timeout=120.0, what=""):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _plant_children(pid: int) -> list:
    """The plant child processes below ``pid`` (engine.child), busy or not."""
    try:
        procs = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    out = []
    for p in procs:
        try:
            if p.name() == "fatcosim-plant" or "fatcosim.engine.child" in " ".join(p.cmdline()):
                out.append(p)
        except psutil.Error:
            pass
    return out


def _busy_children(pid: int, n: int, age: float = 3.0) -> bool:
    """At least ``n`` plant children below ``pid``, each started ``age`` s ago or more (a child
    is started with its worker's first run)."""
    now = time.time()
    busy = 0
    for k in _plant_children(pid):
        try:
            busy += now - k.create_time() >= age
        except psutil.Error:
            pass
    return busy >= n


def _signal(p: subprocess.Popen, sig: int, target: str) -> float:
    if target == "group":
        os.killpg(p.pid, sig)
    else:
        p.send_signal(sig)
    return time.monotonic()


def _finish(p: subprocess.Popen, t_signal: float) -> tuple[str, float]:
    _, err = p.communicate(timeout=120)
    return err, time.monotonic() - t_signal


def _slow_scenario(tmp: Path, fmu: Path, name: str, base: Path = S40K, stop_time: float | None = None) -> Path:
    """``base`` renamed ``name`` on the plant ``fmu`` (and, optionally, another stop time)."""
    text = re.sub(r'(?m)^name = .*$', f'name = "{name}"', base.read_text())
    if stop_time is not None:
        text = re.sub(r'(?m)^stop_time = .*$', f"stop_time = {stop_time}", text)
    path = tmp / f"{name}.toml"
    path.write_text(text + f"\n[plant]\nfmu = '{fmu}'\n")
    return path


def _no_leftovers(p: subprocess.Popen, kids) -> None:
    gone = [k for k in kids if not _alive(k)]
    assert len(gone) == len(kids), "plant children outlived the command"


def _alive(proc) -> bool:
    try:
        return proc.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


SIGNALS = [(signal.SIGINT, 130, "group"), (signal.SIGTERM, 143, "group"),
           (signal.SIGINT, 130, "pid"), (signal.SIGTERM, 143, "pid")]
IDS = ["SIGINT-group", "SIGTERM-group", "SIGINT-pid", "SIGTERM-pid"]


# --------------------------------------------------------------------------- run


@pytest.mark.parametrize("sig, code, target", SIGNALS[:2], ids=IDS[:2])
def test_run_group_signal(tmp_path, fault_fmus, sig, code, target):
    out = tmp_path / "out"
    p = _start("run", S40K, S40K.with_name("4.1_ke10k.toml"), "--out", out, "--quiet", "--no-plots",
               "--set", f"plant.fmu='{fault_fmus['slow']}'")

    def rows():
        for f in out.glob(".*.part-*/result.csv"):
            return sum(1 for _ in open(f)) - 1
        return 0
    _wait_for(lambda: rows() >= 256, what="the first chunk")
    time.sleep(0.5)
    t = _signal(p, sig, target)
    err, took = _finish(p, t)
    assert p.returncode == code, err
    assert "Traceback" not in err
    assert took < 2.0 + 3.0, took  # the run stops within 2 s (a healthy plant) plus the exit
    m = json.loads((out / "4.1_ke40k" / "metrics.json").read_text())
    assert m["status"] == "interrupted" and m["reason"] == f"interrupted by {signal.Signals(sig).name}"
    n = len(read_csv(out / "4.1_ke40k" / "result.csv")["time"])
    assert 256 < n == m["steps"] + 1 < 601
    assert not (out / "4.1_ke10k").exists()


# --------------------------------------------------------------------------- report


@pytest.mark.parametrize("sig, code, target", SIGNALS, ids=IDS)
def test_report_group_signal(tmp_path, fault_fmus, sig, code, target):
    """Two slow runs in progress on two local workers, a complete one, one not started: the
    group signal kills no worker (the runs come back interrupted with their samples)."""
    a = _slow_scenario(tmp_path, fault_fmus["slow"], "slow_a")
    b = _slow_scenario(tmp_path, fault_fmus["slow"], "slow_b")
    c = _slow_scenario(tmp_path, fault_fmus["slow"], "slow_c")
    out = tmp_path / "rep"
    p = _start("report", a, b, c, "--out", out, "--jobs", "2")
    _wait_for(lambda: _busy_children(p.pid, 2), what="two runs in progress")
    time.sleep(1.0)
    kids = _plant_children(p.pid)
    t = _signal(p, sig, target)
    err, took = _finish(p, t)
    assert p.returncode == code, err
    assert "Traceback" not in err
    assert took < EXIT_S, took
    summary = json.loads((out / "summary.json").read_text())
    name = signal.Signals(sig).name
    assert summary["interrupted_by"] == name and summary["complete"] is False
    sc = summary["scenarios"]
    # the two in progress (Dask picks which) are interrupted with their samples; the third never started
    assert len(sc) == 2 and set(sc) < {"slow_a", "slow_b", "slow_c"}, sc.keys()
    (not_started,) = {"slow_a", "slow_b", "slow_c"} - set(sc)
    for n in sc:
        assert sc[n]["status"] == "interrupted" and sc[n]["reason"] == f"interrupted by {name}", sc[n]
        rows = len(read_csv(out / "runs" / n / "result.csv")["time"])
        assert 1 < rows == sc[n]["metrics"]["steps"] + 1 < 601
    assert not (out / "runs" / not_started).exists()
    assert f"**Interrupted** by {name}" in (out / "report.md").read_text()
    _wait_for(lambda: not [k for k in kids if _alive(k)], 15, "the plant children to be gone")


def test_report_exits_quickly_after_long_runs(tmp_path, plant_fmu):
    """SIGINT to the group after two long runs (hundreds of thousands of samples each, run to
    3000 s): the command exits within EXIT_S s (it took 34 s for two runs of ~1.4 million
    samples, and grows with the run). The runs come back interrupted with every k-th recorded
    sample (at most ``STOPPED_ROWS``, and the last), and metrics.json says k."""
    from fatcosim.engine.tasks import STOPPED_ROWS
    a = _slow_scenario(tmp_path, plant_fmu, "long_a", stop_time=3000)
    b = _slow_scenario(tmp_path, plant_fmu, "long_b", base=S40K.with_name("4.1_ke10k.toml"), stop_time=3000)
    out = tmp_path / "rep"
    p = _start("report", a, b, "--out", out, "--jobs", "2")
    _wait_for(lambda: _busy_children(p.pid, 2, age=8.0), what="two long runs in progress")
    t = _signal(p, signal.SIGINT, "group")
    err, took = _finish(p, t)
    assert p.returncode == 130, err
    assert "Traceback" not in err
    assert took < EXIT_S, (took, err)
    sc = json.loads((out / "summary.json").read_text())["scenarios"]
    assert set(sc) == {"long_a", "long_b"}
    for name, entry in sc.items():
        m = entry["metrics"]
        assert m["status"] == "interrupted", m
        thinned = m["thinned"]
        cols = read_csv(out / "runs" / name / "result.csv")
        n = len(cols["time"])
        # more recorded than an interrupted run brings back (8 s of loop: > 10x that on this machine)
        assert thinned["rows_recorded"] == m["steps"] + 1 > STOPPED_ROWS
        assert thinned["every"] == -(-thinned["rows_recorded"] // STOPPED_ROWS)
        assert n == thinned["rows_kept"] <= STOPPED_ROWS + 1
        step = thinned["every"] * m["step"]
        np.testing.assert_allclose(np.diff(cols["time"][:-1]), step, rtol=1e-9)
        assert cols["time"][-1] == pytest.approx(m["t_reached"], abs=1e-9)
        assert json.loads((out / "runs" / name / "metrics.json").read_text())["thinned"] == thinned


def test_report_signal_while_the_figures_are_written(tmp_path, plant_fmu):
    """A Ctrl-C that comes after the last run, while the figures are drawn, costs nothing: the
    report is whole (today: no report at all, only the lock file), the exit status 130."""
    out = tmp_path / "rep"
    files = [S40K, S40K.with_name("4.1_ke10k.toml")]
    p = _start("report", *files, "--out", out, "--jobs", "2")
    lines = []

    def last_run():
        line = p.stderr.readline()
        lines.append(line)
        return line.startswith("[2/2]") or not line
    _wait_for(last_run, 120, "the last run")
    t = _signal(p, signal.SIGINT, "group")
    err, took = _finish(p, t)
    err = "".join(lines) + err
    assert p.returncode == 130, err
    assert "Traceback" not in err, err
    assert "came while the report was written" in err, err
    assert len([line for line in err.splitlines() if line.startswith("SIGINT")]) <= 2
    assert took < EXIT_S
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is False and summary["complete"] is True
    assert {v["status"] for v in summary["scenarios"].values()} == {"complete"}
    assert (out / "report.md").is_file() and (out / "report.html").is_file()
    # Figs. 2 and 3, or those drawn within report.STOPPED_FIGURE_S of the signal, the rest counted
    assert len(json.loads((out / "figures" / "figures.json").read_text())) + summary["figures_left_out"] == 4
    assert not list(tmp_path.glob(".rep.part-*"))


def test_report_ctrl_c_while_the_cluster_starts(tmp_path, plant_fmu):
    """A Ctrl-C while the local workers start is not lost: exit 130, one line, no report. (A worker
    still importing Python may die of it and print the interpreter's own KeyboardInterrupt: the
    command's output has no traceback of its own.)"""
    out = tmp_path / "rep"
    p = _start("report", S40K, "--out", out, "--jobs", "2")

    def workers():
        try:
            return any("multiprocessing" in " ".join(c.cmdline()) and "resource_tracker" not in " ".join(c.cmdline())
                       for c in psutil.Process(p.pid).children(recursive=True))
        except psutil.Error:
            return False
    _wait_for(workers, 120, "the first worker process")
    t = _signal(p, signal.SIGINT, "group")
    err, took = _finish(p, t)
    assert p.returncode == 130, err
    assert "SIGINT: stopped while the engine started; no run started, no report written" in err, err
    assert "fatcosim/" not in err, err  # no traceback through fatcosim's code
    assert took < EXIT_S
    assert not out.exists()


# --------------------------------------------------------------------------- sweep, tune, baselines


@pytest.mark.parametrize("sig, code, target", SIGNALS, ids=IDS)
def test_sweep_group_signal(tmp_path, fault_fmus, sig, code, target):
    base = _slow_scenario(tmp_path, fault_fmus["slow"], "slow")
    out = tmp_path / "sw"
    p = _start("sweep", base, "--grid", "controller.k_f=20,25,30", "--out", out, "--jobs", "2")
    _wait_for(lambda: _busy_children(p.pid, 2), what="two runs in progress")
    t = _signal(p, sig, target)
    err, took = _finish(p, t)
    assert p.returncode == code, err
    assert "Traceback" not in err
    assert took < EXIT_S, took
    with open(out / "sweep.partial.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and {r["status"] for r in rows} == {"interrupted"}  # the third not started
    assert all(0 < int(r["steps"]) < 600 for r in rows), [r["steps"] for r in rows]
    assert not (out / "sweep.json").exists() and not (out / "sweep.csv").exists()


@pytest.mark.parametrize("sig, code, target", SIGNALS[:2] + SIGNALS[3:], ids=IDS[:2] + IDS[3:])
def test_tune_group_signal(tmp_path, fault_fmus, plant_fmu, sig, code, target):
    """The first generation is under way (the "before" is done and checkpointed): the signal
    drops the generation, keeps the checkpoint and exits 130 / 143."""
    base = _slow_scenario(tmp_path, fault_fmus["slow"], "slow")
    out = tmp_path / "tu"
    p = _start("tune", base, "--param", "controller.k_f=10:50", "--param", "controller.adaptation.Q1=1:50",
               "--popsize", "4", "--budget", "8", "--out", out, "--jobs", "2")
    _wait_for(lambda: _busy_children(p.pid, 2), what="two runs in progress")
    t = _signal(p, sig, target)
    err, took = _finish(p, t)
    assert p.returncode == code, err
    assert "Traceback" not in err and f"{signal.Signals(sig).name}: stopped" in err, err
    assert took < EXIT_S, took
    assert not (out / "tune.json").exists()
    with open(out / "history.csv") as f:  # the "before" only: the interrupted generation is not counted
        assert [r["evaluation"] for r in csv.DictReader(f)] == ["0"]


@pytest.mark.parametrize("sig, code, target", SIGNALS[:2] + SIGNALS[2:3], ids=IDS[:2] + IDS[2:3])
def test_baselines_group_signal(tmp_path, fault_fmus, sig, code, target):
    """The bias block's eight runs on the slow plant: two in progress, interrupted; runs.csv has them."""
    d = tmp_path / "base"
    d.mkdir()
    for f in sorted((ROOT / "scenarios" / "baselines").glob("*.toml")):
        if f.name.startswith(("4.1_ke40k__", "4.2.1_case1__")):
            (d / f.name).write_text(f.read_text() + f"\n[plant]\nfmu = '{fault_fmus['slow']}'\n")
    out = tmp_path / "bl"
    p = _start("baselines", d, "--only", "bias", "--out", out, "--jobs", "2")
    _wait_for(lambda: _busy_children(p.pid, 2), what="two runs in progress")
    t = _signal(p, sig, target)
    err, took = _finish(p, t)
    assert p.returncode == code, err
    assert "Traceback" not in err
    assert took < EXIT_S, took
    with open(out / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and {r["status"] for r in rows} == {"interrupted"}, rows
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["runs"] == 2 and summary["planned"] == 8
    assert summary["interrupted_by"] == signal.Signals(sig).name


# --------------------------------------------------------------------------- a PythonFMU step


def test_ctrl_c_in_a_pythonfmu_step_is_interrupted(tmp_path, py_plants):
    """The KeyboardInterrupt lands in the plant's own Python code, which returns fmi2Fatal: the run
    is ``interrupted`` (it was ``failed``, "fmi2DoStep returned Fatal"), the exit status 130."""
    out = tmp_path / "out"
    p = _start("run", ROOT / "scenarios" / "examples" / "4.1_ke40k_pythonfmu.toml", "--out", out, "--quiet",
               "--no-plots", "--set", f"plant.fmu='{py_plants['finger']}'", "--set", "run.stop_time=600")

    def rows():
        for f in out.glob(".*.part-*/result.csv"):
            return sum(1 for _ in open(f)) - 1
        return 0
    _wait_for(lambda: rows() >= 512, what="two chunks")
    t = _signal(p, signal.SIGINT, "group")
    err, took = _finish(p, t)
    assert p.returncode == 130, err
    assert took < 5.0
    (folder,) = [x for x in out.iterdir() if not x.name.startswith(".")]
    m = json.loads((folder / "metrics.json").read_text())
    assert m["status"] == "interrupted", m["reason"]
    assert m["reason"] == "interrupted by SIGINT"
    assert len(read_csv(folder / "result.csv")["time"]) == m["steps"] + 1 >= 512


# --------------------------------------------------------------------------- a lost scheduler


def _dask(tmp: Path, workers: int = 1):
    """A ``dask scheduler`` and ``workers`` single-threaded ``dask worker`` processes on 127.0.0.1."""
    sched_file = tmp / "scheduler.json"
    env = dict(os.environ)
    env.pop("FATCOSIM_SCHEDULER", None)
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                              "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)],
                             cwd=tmp, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for(lambda: sched_file.is_file() and sched_file.stat().st_size > 0, 60, "the scheduler")
    address = json.loads(sched_file.read_text())["address"]
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                               "--nthreads", "1", "--no-dashboard", "--local-directory", str(tmp / f"w{i}")],
                              cwd=tmp, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for i in range(workers)]
    from distributed import Client
    with Client(address, timeout="30s") as c:
        c.wait_for_workers(workers, timeout=60)
    return address, sched, procs


def _stop_all(procs) -> None:
    for q in procs:
        if q.poll() is None:
            q.kill()
        q.wait(timeout=20)


def test_report_with_a_lost_scheduler(tmp_path, fault_fmus, plant_fmu):
    """The external scheduler dies mid-report: 1 of 6 finished. Today: the report of that one,
    exit 0, interrupted false, two tracebacks. Now: the five others are ``lost``, summary.json says
    incomplete, exit 1, one line on stderr, no traceback."""
    address, sched, workers = _dask(tmp_path)
    try:
        # 20,001 steps: a Dask task of its own (engine.tasks.BATCH_STEPS), first in the queue
        files = [_slow_scenario(tmp_path, plant_fmu, "healthy", stop_time=20)]
        files += [_slow_scenario(tmp_path, fault_fmus["slow"], f"slow_{i}") for i in range(5)]
        out = tmp_path / "rep"
        p = _start("report", *files, "--out", out, "--scheduler", address)
        lines = []

        def first_done():
            line = p.stderr.readline()
            lines.append(line)
            return line.startswith("[1/6]") or not line
        _wait_for(first_done, 120, "the first run")
        time.sleep(0.5)
        sched.kill()
        t = time.monotonic()
        err, took = _finish(p, t)
        err = "".join(lines) + err
        assert p.returncode == 1, err
        assert "Traceback" not in err, err
        assert took < 30, took
        summary = json.loads((out / "summary.json").read_text())
        sc = summary["scenarios"]
        # every run is in the report: finished before the scheduler died, or lost
        assert len(sc) == 6 and {v["status"] for v in sc.values()} == {"complete", "lost"}, sc
        lost = sorted(n for n, v in sc.items() if v["status"] == "lost")
        assert summary["complete"] is False and summary["lost"] == len(lost) and summary["interrupted"] is False
        errors = [line for line in err.splitlines() if line.startswith("error:")]
        assert len(errors) == 1 and f"{len(lost)} of 6 run(s) not finished (status lost)" in errors[0], err
        assert sc["healthy"]["status"] == "complete"
        assert len(read_csv(out / "runs" / "healthy" / "result.csv")["time"]) == 20001
        assert all(sc[n]["metrics"]["steps"] == 0 and "not finished" in sc[n]["reason"] for n in lost)
    finally:
        _stop_all([sched, *workers])


def test_sweep_with_a_lost_scheduler(tmp_path, fault_fmus):
    """The same for a sweep: the lost runs are rows of status ``lost`` in sweep.partial.csv, exit 1."""
    address, sched, workers = _dask(tmp_path)
    try:
        base = _slow_scenario(tmp_path, fault_fmus["slow"], "slow")
        out = tmp_path / "sw"
        p = _start("sweep", base, "--grid", "controller.k_f=20,25,30", "--out", out, "--scheduler", address)
        _wait_for(lambda: _busy_children(workers[0].pid, 1), what="a run in progress")
        sched.kill()
        t = time.monotonic()
        err, took = _finish(p, t)
        assert p.returncode == 1, err
        assert "Traceback" not in err, err
        errors = [line for line in err.splitlines() if line.startswith("error:")]
        assert len(errors) == 1 and "3 of 3 run(s) not finished (status lost)" in errors[0], err
        with open(out / "sweep.partial.csv") as f:
            assert [r["status"] for r in csv.DictReader(f)] == ["lost"] * 3
        assert not (out / "sweep.json").exists()
    finally:
        _stop_all([sched, *workers])
