"""``fatcosim tune --resume``: the checkpoint is JSON data that is replayed and verified, never code.

The interrupted tune is made once (baseline + generation 1 of 4 candidates, Ctrl-C during
generation 2, through a monkeypatched ``Engine.run_many`` as in test_sweep_tune.py), on a copy
of a paper scenario so that the copy can be edited. Every tampering is applied to a copy of that
folder and must be refused with exit 2 and one line naming the checkpoint, leaving the folder's
files as they were.
"""
from __future__ import annotations

import json
import math
import os
import pickle
import shutil
import signal
from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.engine.tasks import Engine
from fatcosim.studies import tune as tune_mod
from fatcosim.studies.driver import StudyInputError
from fatcosim.studies.tune import run_tune

ROOT = Path(__file__).resolve().parents[1]
KE10 = ROOT / "scenarios" / "paper" / "4.1_ke10k.toml"
ARGS = dict(params=["controller.k_f=10:300:log", "controller.adaptation.Q1=1:300:log"], budget=12, popsize=4,
            seed=3, sets=["run.stop_time=0.25"], jobs=1, hold=0)  # the window only: every member completes
# (the resume of a tune with --hold and --perturb: tests/test_tune_hold.py)


def _snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory, plant_fmu):
    """(folder of a tune interrupted after generation 1, its scenario file)."""
    base = tmp_path_factory.mktemp("interrupted")
    scen = base / "ke10.toml"
    shutil.copy(KE10, scen)
    out = base / "t"
    real = Engine.run_many
    calls = {"n": 0}

    def flaky(self, specs, progress=None, batch=None, stop=None):
        calls["n"] += 1
        if calls["n"] == 3:  # the baseline, generation 1, then Ctrl-C as generation 2 starts
            os.kill(os.getpid(), signal.SIGINT)
        return real(self, specs, progress, batch, stop)

    mp = pytest.MonkeyPatch()
    mp.setattr(Engine, "run_many", flaky)
    try:
        stopped = run_tune([scen], out, fmu=plant_fmu, **ARGS)
        assert stopped.signum == signal.SIGINT and not stopped.complete
    finally:
        mp.undo()
    return out, scen


def _copy(interrupted, tmp_path) -> Path:
    out = tmp_path / "t"
    shutil.copytree(interrupted[0], out)
    return out


def _edit(out: Path, change, rehash=True) -> None:
    """Change the checkpoint's data with ``change(data)``; with ``rehash`` its sha256 is made to match
    again, so that only the replay can notice."""
    path = out / "checkpoint.json"
    data = json.loads(path.read_text())
    data.pop("sha256")
    change(data)
    if rehash:
        data["sha256"] = tune_mod._sha256_data(data)
    else:
        data["sha256"] = json.loads(path.read_text())["sha256"]
    path.write_text(json.dumps(data, indent=1))


def _refused(out: Path, capsys, expect: str) -> None:
    before = _snapshot(out)
    assert main(["tune", "--resume", str(out), "--jobs", "1"]) == 2  # the user's one line: the CLI's
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert str(out / "checkpoint.json") in err and expect in err, err
    assert "Traceback" not in err
    assert _snapshot(out) == before  # nothing deleted or rewritten


def test_the_checkpoint_is_json_with_the_points_and_no_pickle(interrupted):
    out, scen = interrupted
    assert not (out / "checkpoint.pkl").exists()
    data = json.loads((out / "checkpoint.json").read_text())
    assert data["version"] == 3 and data["generation"] == 1 and data["popsize"] == 4
    assert len(data["history"]) == 5 and data["history"][0]["point"] is None
    assert all(len(h["point"]) == 2 and all(0.0 <= u <= 1.0 for u in h["point"]) for h in data["history"][1:])
    assert list(data["inputs"]) == [str(scen)]


def test_a_crafted_pickle_is_never_loaded(tmp_path, capsys):
    sentinel = tmp_path / "sentinel"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {sentinel}",))

    out = tmp_path / "downloaded"
    out.mkdir()
    (out / "checkpoint.pkl").write_bytes(pickle.dumps({"version": 1, "x": Evil()}))
    (out / "history.csv").write_text("evaluation\n")
    before = _snapshot(out)
    with pytest.raises(StudyInputError) as exc:
        run_tune(resume=out)
    err = f"error: {exc.value}"
    assert capsys.readouterr().err == "" and not sentinel.exists()
    assert len(err.splitlines()) == 1 and "checkpoint.pkl" in err and "not loaded" in err, err
    assert _snapshot(out) == before
    assert main(["tune", "--resume", str(out)]) == 2
    assert not sentinel.exists()


def test_a_crafted_pickle_beside_a_good_checkpoint_is_ignored(interrupted, tmp_path, capsys):
    out = _copy(interrupted, tmp_path)
    sentinel = tmp_path / "sentinel"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {sentinel}",))
    (out / "checkpoint.pkl").write_bytes(pickle.dumps(Evil()))
    assert run_tune(resume=out, jobs=1).ok
    assert not sentinel.exists() and (out / "checkpoint.pkl").exists()
    assert json.loads((out / "tune.json").read_text())["complete"]


def test_an_edit_without_its_sha256_is_refused(interrupted, tmp_path, capsys):
    out = _copy(interrupted, tmp_path)
    _edit(out, lambda d: d["history"][2]["members"]["4.1_ke10k"].update(max_abs_ef=0.001), rehash=False)
    _refused(out, capsys, "sha256")


def test_a_truncated_file_is_refused(interrupted, tmp_path, capsys):
    out = _copy(interrupted, tmp_path)
    p = out / "checkpoint.json"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    _refused(out, capsys, "unreadable checkpoint")


def test_a_moved_point_is_refused_by_the_replay(interrupted, tmp_path, capsys):
    out = _copy(interrupted, tmp_path)

    def move(d):  # the last bit of one coordinate: the replay compares to the bit
        d["history"][3]["point"][0] = math.nextafter(d["history"][3]["point"][0], 2.0)
    _edit(out, move)
    _refused(out, capsys, "evaluation 3: not the point CMA-ES proposes")


@pytest.mark.parametrize("what,change,expect", [
    ("seed", lambda d: d["config"].update(seed=4), "evaluation 1: not the point CMA-ES proposes with seed 4"),
    ("sigma0", lambda d: d["config"].update(sigma0=0.3), "evaluation 1: not the point"),
    ("objective", lambda d: d["history"][2].update(objective=0.001), "evaluation 2: the objective or status"),
    ("metrics", lambda d: d["history"][4]["members"]["4.1_ke10k"].update(max_abs_ef=0.001),
     "evaluation 4: the objective or status"),
    ("truncated", lambda d: d["history"].pop(), "4 evaluation(s) recorded, but generation 1 of population 4 "
                                                 "needs 5"),
    ("budget", lambda d: d["config"].update(budget=40), "planned generation(s), but the budget gives 10"),
    ("settings", lambda d: d["config"].update(params="controller.k_f=1:2"), "malformed checkpoint: setting params"),
    ("version", lambda d: d.update(version=1), "checkpoint version 1, expected 3"),
])
def test_a_checkpoint_that_does_not_verify_is_refused(interrupted, tmp_path, capsys, what, change, expect):
    out = _copy(interrupted, tmp_path)
    _edit(out, change)
    _refused(out, capsys, expect)


def test_a_changed_scenario_file_is_refused(interrupted, tmp_path, capsys):
    out = _copy(interrupted, tmp_path)
    scen = tmp_path / "ke10.toml"
    shutil.copy(interrupted[1], scen)
    scen.write_text(scen.read_text() + "\n# edited\n")
    _edit(out, lambda d: (d["config"].update(files=[str(scen)]), d.update(inputs={str(scen): "0" * 64})))
    _refused(out, capsys, f"scenario file {scen} changed since the tune started")


@pytest.mark.parametrize("change", [
    lambda d: d["history"].__setitem__(1, [1, 2, 3]),
    lambda d: d["history"][1].__setitem__("members", [1]),
    lambda d: d["history"][1]["members"].__setitem__("4.1_ke10k", "x"),
    lambda d: d["history"][1].__setitem__("point", "x"),
    lambda d: d["history"][1].pop("values"),
    lambda d: d.update(generation="1"),
    lambda d: d.update(inputs=[]),
    lambda d: d["config"].update(popsize=1.5),
    lambda d: d["config"].update(params=["controller.k_f=oops"]),
    lambda d: d["config"].update(files=["/nonexistent.toml"]),
    lambda d: d.update(history=[]),
])
def test_a_crafted_structure_is_one_line_never_a_traceback(interrupted, tmp_path, capsys, change):
    out = _copy(interrupted, tmp_path)
    _edit(out, change)
    before = _snapshot(out)
    assert main(["tune", "--resume", str(out), "--jobs", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: ") and "Traceback" not in err, err
    assert _snapshot(out) == before


def test_deeply_nested_json_is_refused(tmp_path, capsys):
    out = tmp_path / "deep"
    out.mkdir()
    (out / "checkpoint.json").write_text("[" * 100000 + "]" * 100000)
    assert main(["tune", "--resume", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unreadable checkpoint" in err, err
