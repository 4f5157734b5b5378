"""The plant child forked from its parent (issue 24): the same runs as a fresh interpreter's
child, bit for bit, with the same isolation (its own session and name, none of the parent's
descriptors, a crash costs only its run), and never forked where that is not safe.

Each case runs a small script in a fresh interpreter, so that whether the child is forked
depends on that script alone (this pytest process may have loaded FMUs or started threads).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from fatcosim.engine.child import can_fork

ROOT = Path(__file__).resolve().parents[1]
S40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"

SCRIPT = r"""
import hashlib, json, os, sys
from fatcosim.engine.child import ChildRunner, CHILD_NAME
from fatcosim.engine.stream import Recorder
from fatcosim.scenario.schema import load_scenario

a = json.loads(sys.argv[1])
held = open(a["held"], "w")  # a descriptor of the parent's (an output lock, say)
out = []
with ChildRunner() as runner:
    for fmu in a["fmus"]:
        s = load_scenario(a["scenario"], [f"plant.fmu='{fmu}'", "run.stop_time=0.4"])
        rec = Recorder(s, keep=True)
        r = runner.run(s, fmu, rec.add)
        rec.finish()
        cols = rec.columns()
        digest = hashlib.sha256(b"".join(cols[k].tobytes() for k in sorted(cols))).hexdigest()
        pid = runner.proc.pid if runner.proc is not None else None
        info = {"kind": r["kind"], "reason": r.get("reason"), "rows": len(cols["time"]), "digest": digest,
                "how": type(runner.proc).__name__ if runner.proc is not None else None}
        if pid is not None:
            fds = os.listdir(f"/proc/{pid}/fd")
            info["fd_targets"] = [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in fds]
            info["name"] = open(f"/proc/{pid}/comm").read().strip()
            info["own_session"] = os.getsid(pid) == pid
        out.append(info)
print(json.dumps(out))
"""


def _script(tmp_path, fmus, start: str | None) -> list[dict]:
    env = {k: v for k, v in os.environ.items() if k != "FATCOSIM_CHILD_START"}
    if start is not None:
        env["FATCOSIM_CHILD_START"] = start
    held = tmp_path / f"held-{start}.lock"
    arg = json.dumps({"scenario": str(S40K), "fmus": [str(f) for f in fmus], "held": str(held)})
    p = subprocess.run([sys.executable, "-c", SCRIPT, arg], env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1]), str(held)


def test_forked_child_gives_the_exec_childs_rows_bit_for_bit(tmp_path, plant_fmu):
    forked, held = _script(tmp_path, [plant_fmu, plant_fmu], None)
    execd, _ = _script(tmp_path, [plant_fmu, plant_fmu], "exec")
    assert [r["how"] for r in forked] == ["_ForkedChild"] * 2
    assert [r["how"] for r in execd] == ["Popen"] * 2
    for f, e in zip(forked + forked[:1], execd + execd[1:]):  # the reset plant's second run too
        assert f["kind"] == e["kind"] == "done" and f["rows"] == e["rows"] == 401
        assert f["digest"] == e["digest"]
    for r in forked:  # isolated as the exec child is: its own session and name, no parent's file
        assert r["own_session"] and r["name"] == "fatcosim-plant"
        assert held not in r["fd_targets"]


def test_forked_child_crash_costs_only_its_run(tmp_path, plant_fmu, fault_fmus):
    runs, _ = _script(tmp_path, [plant_fmu, fault_fmus["segv"], plant_fmu, fault_fmus["exit"], plant_fmu], None)
    assert [r["kind"] for r in runs] == ["done", "crashed", "done", "crashed", "done"]
    assert "killed by SIGSEGV" in runs[1]["reason"] and "exited with status" in runs[3]["reason"]
    # a crashed child is replaced by a fresh fork; the healthy runs agree bit for bit
    assert runs[0]["digest"] == runs[2]["digest"] == runs[4]["digest"]
    assert runs[0]["how"] == runs[2]["how"] == runs[4]["how"] == "_ForkedChild"
    # every sample up to the fault is kept: the fault plants fail in the step from t = 0.3 s
    # (tests/fault_plants.py), so the 301 samples t = 0 .. 0.3 s, at most the step in progress lost
    assert 300 <= runs[1]["rows"] <= 301 and 300 <= runs[3]["rows"] <= 301


def test_no_fork_with_a_second_thread():
    """In a fresh interpreter (this pytest process may keep threads of earlier tests, Dask's)."""
    code = ("import threading; from fatcosim.engine.child import can_fork; a = can_fork(); "
            "e = threading.Event(); t = threading.Thread(target=e.wait); t.start(); b = can_fork(); "
            "e.set(); t.join(); print(a, b, can_fork())")
    env = {k: v for k, v in os.environ.items() if k != "FATCOSIM_CHILD_START"}
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["True", "False", "True"]


def test_no_fork_once_an_fmu_ran_in_the_process(plant_fmu):
    from fatcosim.engine.master import run_scenario
    from fatcosim.scenario.schema import load_scenario

    run_scenario(load_scenario(S40K, [f"plant.fmu='{plant_fmu}'", "run.stop_time=0.01"]))
    assert not can_fork()
