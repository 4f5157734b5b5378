"""SIGINT, SIGTERM and kill -9 of `fatcosim run` and `fatcosim report`, as separate processes.

The runs use the ``slow`` fault plant (20 ms of wall time per step from t = 0.3 s), so a
run is still going when the signal comes and the plant gives control back between steps.
"""
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from fatcosim.engine.results import read_csv

ROOT = Path(__file__).resolve().parents[1]
S40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"


def _fatcosim(*args, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "fatcosim.cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def _tree(pid: int) -> list[int]:
    try:
        return [p.pid for p in psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def _wait_for(cond, timeout=60.0, what=""):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _alive(pids) -> list[int]:
    out = []
    for pid in pids:
        try:
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                out.append(pid)
        except psutil.NoSuchProcess:
            pass
    return out


def _slow_rows(folder_glob_root: Path) -> int:
    """Rows written so far in a run's temporary folder (0 if none yet)."""
    for p in folder_glob_root.glob(".*.part-*/result.csv"):
        return sum(1 for _ in open(p)) - 1
    return 0


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_run_stops_cleanly_on_a_signal(tmp_path, fault_fmus, sig, code):
    out = tmp_path / "out"
    p = _fatcosim("run", S40K, S40K.with_name("4.1_ke10k.toml"), "--out", out, "--quiet", "--no-plots",
                  "--set", f"plant.fmu='{fault_fmus['slow']}'")
    # the 301 samples t = 0 .. 0.3 s are written before the plant slows down
    _wait_for(lambda: _slow_rows(out) >= 301, what="the samples before the plant slows down")
    time.sleep(0.5)
    kids = _tree(p.pid)
    assert kids, "the run has a child process"
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == code, stderr
    assert "Traceback" not in stderr and f"{signal.Signals(sig).name}: the samples up to the interruption" in stderr
    m = json.loads((out / "4.1_ke40k" / "metrics.json").read_text())
    assert m["status"] == "interrupted" and m["interrupted"] is True
    assert m["reason"] == f"interrupted by {signal.Signals(sig).name}"
    cols = read_csv(out / "4.1_ke40k" / "result.csv")
    # every sample up to the interruption: past the first chunk, not the whole run
    assert 301 < len(cols["time"]) == m["steps"] + 1 < 601
    assert m["t_reached"] == pytest.approx(cols["time"][-1])
    assert not (out / "4.1_ke10k").exists()  # no further scenario started
    assert not [x for x in out.iterdir() if ".part-" in x.name]
    _wait_for(lambda: not _alive(kids), 5, "the child to be gone")


def test_kill_9_leaves_no_folder_that_looks_complete(tmp_path, fault_fmus, plant_fmu):
    out = tmp_path / "out"
    p = _fatcosim("run", S40K, "--out", out, "--quiet", "--set", f"plant.fmu='{fault_fmus['slow']}'")
    _wait_for(lambda: _slow_rows(out) >= 301, what="the samples before the plant slows down")
    kids = _tree(p.pid)
    p.kill()
    p.wait(timeout=10)
    # the run's folder is not there under its name; its temporary one has samples but no metrics.json
    assert not (out / "4.1_ke40k").exists()
    parts = list(out.glob(".4.1_ke40k.part-*"))
    assert len(parts) == 1 and not (parts[0] / "metrics.json").exists()
    rows = read_csv(parts[0] / "result.csv")
    assert len(rows["time"]) >= 301  # every row the child published, each one whole
    # the plant's process notices its parent is gone and exits (no orphan)
    _wait_for(lambda: not _alive(kids), 5, "the orphaned child to exit")
    # the next run into the same folder clears what the killed one left
    r = subprocess.run([sys.executable, "-m", "fatcosim.cli", "run", str(S40K), "--out", str(out), "--quiet",
                        "--no-plots", "--set", f"plant.fmu='{plant_fmu}'"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert not list(out.glob(".*.part-*")) and (out / "4.1_ke40k" / "metrics.json").is_file()


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_report_stops_cleanly_on_a_signal(tmp_path, fault_fmus, plant_fmu, sig, code):
    slow = tmp_path / "slow.toml"
    slow.write_text(re.sub(r'(?m)^name = .*$', 'name = "slow"', S40K.read_text())
                    + f"\n[plant]\nfmu = '{fault_fmus['slow']}'\n")
    out = tmp_path / "rep"
    p = _fatcosim("report", slow, S40K, "--out", out, "--jobs", "2")
    # the healthy run is reported, the slow one is under way
    lines = []

    def healthy_done():
        line = p.stderr.readline()
        lines.append(line)
        return "4.1_ke40k: max |e_f|" in line
    _wait_for(healthy_done, 120, "the healthy run")
    time.sleep(1.0)
    kids = _tree(p.pid)
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=120)
    stderr = "".join(lines) + stderr
    assert p.returncode == code, stderr
    assert "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["interrupted_by"] == signal.Signals(sig).name
    assert summary["scenarios"]["4.1_ke40k"]["status"] == "complete"
    s = summary["scenarios"]["slow"]
    assert s["status"] == "interrupted", s
    n = len(read_csv(out / "runs" / "slow" / "result.csv")["time"])
    assert 301 < n < 601 and n == s["metrics"]["steps"] + 1
    assert f"**Interrupted** by {signal.Signals(sig).name}" in (out / "report.md").read_text()
    assert not [x for x in tmp_path.iterdir() if ".part-" in x.name]
    _wait_for(lambda: not _alive(kids), 15, "the workers and children to be gone")
