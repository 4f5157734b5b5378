"""fatcosim sweep and tune end to end on small budgets, overlays (--params) and KEY[i] sets.

The engine is chosen by the ``engine_kwargs`` fixture (``jobs``/``scheduler`` for
``Engine``). Today it is the serial in-process engine; when the Dask engine of the
execution layer lands, a fixture with a real scheduler and two worker processes can
parametrize it (``{"scheduler": address}``) and the end-to-end tests here run on it
unchanged. The resume test interrupts through ``Engine.run_many`` (monkeypatched), which
works the same on any engine.
"""
from __future__ import annotations

import csv
import json
import os
import signal
import tomllib
from pathlib import Path

import numpy as np
import pytest

from fatcosim.cli import main
from fatcosim.engine.results import read_csv
from fatcosim.engine.tasks import Engine, RunSpec
from fatcosim.scenario.overlay import get_value, overlay_sets, read_overlay, write_overlay
from fatcosim.scenario.schema import ScenarioError, load_scenario
from fatcosim.studies.driver import StudyInputError
from fatcosim.studies.space import SpaceError, parse_grid, parse_range, unit_samples
from fatcosim.studies.sweep import SweepError, plan_points, run_sweep, sweep_figure
from fatcosim.studies.tune import PENALTY, run_tune, score

ROOT = Path(__file__).resolve().parents[1]
KE10 = ROOT / "scenarios" / "paper" / "4.1_ke10k.toml"
KE40 = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
SHORT = "run.stop_time=0.25"  # 250 samples at 1 ms: contact from 0.08 s, 0.1 s of evaluation window


@pytest.fixture
def engine_kwargs():
    """How the engine runs the members: serial today. FATCOSIM_TEST_SCHEDULER=ADDRESS runs these
    tests on an existing Dask scheduler once the execution layer (issue 9) has one; its own test
    fixture with a scheduler and two worker processes can replace this one."""
    address = os.environ.get("FATCOSIM_TEST_SCHEDULER")
    return {"scheduler": address} if address else {"jobs": 1}


def _metrics_alone(path, sets):
    with Engine(jobs=1) as e:
        return next(e.run_many([RunSpec(load_scenario(path, sets), "x", keep_samples=False)])).metrics


# --------------------------------------------------------------------------- overlays and KEY[i]


def test_element_set_changes_one_element_only():
    s = load_scenario(KE10, ["controller.K[0]=5.5", "controller.B_d[1]=120"])
    assert s.controller.K == (5.5, 0.5) and s.controller.B_d == (1270.0, 120.0)


def test_element_set_errors_name_the_key():
    with pytest.raises(ScenarioError, match=r"controller\.K\[2\]: index 2 out of range"):
        load_scenario(KE10, ["controller.K[2]=1"])
    # k_f is a number, not an array (and a pair the file leaves out would have to be set whole)
    with pytest.raises(ScenarioError, match=r"controller\.k_f\[0\]: cannot set one element"):
        load_scenario(KE10, ["controller.k_f[0]=2"])
    with pytest.raises(ScenarioError, match=r"controller\.K.*must be >= 0.*from --set"):
        load_scenario(KE10, ["controller.K[1]=-1"])


def test_overlay_both_spellings_read_as_sets(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('"controller.k_f" = 100.0\n"controller.K[0]" = 5\n[controller.adaptation]\nQ1 = 3.5\n')
    assert read_overlay(f) == {"controller.k_f": 100.0, "controller.K[0]": 5, "controller.adaptation.Q1": 3.5}
    assert overlay_sets(f) == ["controller.k_f=100.0", "controller.K[0]=5", "controller.adaptation.Q1=3.5"]
    # writing and reading back is exact (repr floats)
    vals = {"controller.k_f": 1 / 3, "controller.K3[0]": 2.0 ** -40}
    write_overlay(tmp_path / "b.toml", vals, ["header"])
    assert read_overlay(tmp_path / "b.toml") == vals
    assert get_value(load_scenario(KE10, overlay_sets(tmp_path / "b.toml")), "controller.k_f") == 1 / 3


def test_overlay_errors(tmp_path):
    with pytest.raises(ScenarioError, match="no such parameter file"):
        read_overlay(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text('"controller k_f" = 1\n')
    with pytest.raises(ScenarioError, match="not a dotted scenario key"):
        read_overlay(tmp_path / "bad.toml")


def test_run_params_equals_the_same_sets(tmp_path, plant_fmu):
    ov = tmp_path / "best.toml"
    ov.write_text('"controller.k_f" = 100.0\n"controller.K[0]" = 5.0\n')
    common = [str(KE10), "--set", SHORT, "--set", f"plant.fmu={plant_fmu}", "--quiet", "--no-plots"]
    assert main(["run", *common, "--params", str(ov), "--out", str(tmp_path / "a")]) == 0
    assert main(["run", *common, "--set", "controller.k_f=100.0", "--set", "controller.K=[5.0, 0.5]",
                 "--out", str(tmp_path / "b")]) == 0
    a, b = (tmp_path / d / "4.1_ke10k" for d in "ab")
    assert (a / "result.csv").read_bytes() == (b / "result.csv").read_bytes()
    assert (a / "scenario.toml").read_text() == (b / "scenario.toml").read_text()
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    assert ma["max_abs_ef"] == mb["max_abs_ef"]
    # and the overlay did change the run: k_f = 100 differs from the file's 30
    c = tmp_path / "c"
    assert main(["run", *common, "--out", str(c)]) == 0
    assert json.loads((c / "4.1_ke10k" / "metrics.json").read_text())["max_abs_ef"] != ma["max_abs_ef"]


@pytest.mark.parametrize("command", [["run"], ["report"], ["sweep", "--grid", "controller.k_f=10,30"],
                                     ["tune", "--param", "controller.k_f=5:300",
                                      "--param", "controller.adaptation.Q1=0.5:500"]])
def test_params_bad_file_is_exit_2(tmp_path, capsys, command):
    """Every command that takes --params reads the overlays first and refuses a missing one
    with exit status 2 and one error line, before any output folder is made."""
    out = tmp_path / "out"
    assert main([command[0], str(KE10), *command[1:], "--params", str(tmp_path / "nope.toml"),
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "no such parameter file" in err and err.count("\n") == 1, err
    assert not out.exists()


@pytest.mark.parametrize("command", [["run"], ["report"], ["sweep", "--grid", "controller.k_f=10,30"],
                                     ["tune", "--param", "controller.k_f=5:300",
                                      "--param", "controller.adaptation.Q1=0.5:500"]])
def test_a_failed_build_of_the_default_fmu_is_exit_3(tmp_path, capsys, monkeypatch, command):
    """The commands build the default FMU through one helper (plant.build.ensure_fmu_or_report):
    a compiler failure is one error line and exit status 3, nothing run."""
    from fatcosim.plant import build

    def fail(*args, **kwargs):
        raise build.BuildError("the compiler is on strike")
    monkeypatch.setattr(build, "build_fmu", fail)
    monkeypatch.setattr(build, "fmu_is_stale", lambda *a, **k: True)
    out = tmp_path / "out"
    assert main([command[0], str(KE10), *command[1:], "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert "error: building the plant FMU failed: the compiler is on strike\n" in err, err
    assert err.count("error: ") == 1, err
    assert not (out / "sweep.csv").exists() and not (out / "history.csv").exists()


# --------------------------------------------------------------------------- spaces


def test_ranges_and_grids():
    r = parse_range("controller.k_f=10:1000:log")
    assert r.value(0.5) == pytest.approx(100.0, rel=1e-12) and r.unit(100.0) == pytest.approx(0.5)
    assert parse_range("controller.K[0]=1:3").value(0.25) == 1.5
    assert parse_grid("controller.K=[1, 2],[3, 4]") == ("controller.K", [[1, 2], [3, 4]])
    for bad in ("controller.k_f=3:1", "controller.k_f=0:1:log", "k f=1:2", "controller.k_f"):
        with pytest.raises(SpaceError):
            parse_range(bad)


def test_lhs_is_stratified_and_seeded():
    u = unit_samples(10, 3, seed=4, method="lhs")
    # a Latin hypercube: exactly one sample in each tenth of every axis
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 10).astype(int)) == list(range(10))
    assert np.array_equal(u, unit_samples(10, 3, seed=4, method="lhs"))
    assert not np.array_equal(u, unit_samples(10, 3, seed=5, method="lhs"))


def test_plan_points_factorial_with_and_samples():
    pts, axes = plan_points(["a.b=1,2,3", "a.c=10,20"], [(0, "a.d=7,8,9")])
    assert len(pts) == 6 and axes == [["a.b", "a.d"], ["a.c"]]
    assert {(p["a.b"], p["a.d"]) for p in pts} == {(1, 7), (2, 8), (3, 9)}
    with pytest.raises(SweepError, match="2 values, but"):
        plan_points(["a.b=1,2,3"], [(0, "a.d=7,8")])
    pts, axes = plan_points(randoms=["a.b=1:100:log"], samples=8, seed=2)
    assert len(pts) == 8 and all(1 <= p["a.b"] <= 100 for p in pts)
    with pytest.raises(SweepError, match="needs --samples"):
        plan_points(randoms=["a.b=1:2"])


# --------------------------------------------------------------------------- sweep


def test_sweep_end_to_end(tmp_path, plant_fmu, engine_kwargs):
    out = tmp_path / "sw"
    sets = [SHORT]
    rc = run_sweep([KE10, KE40], out, grids=["controller.k_f=20,30,100"], sets=sets, fmu=plant_fmu,
                   keep_traces=True, **engine_kwargs)
    assert rc.ok and (rc.folder, rc.planned, rc.finished, rc.failed) == (out, 6, 6, 0)
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert len(rows) == 6 and {r["scenario"] for r in rows} == {"4.1_ke10k", "4.1_ke40k"}
    assert all(r["status"] == "complete" for r in rows)
    # every row is the run of that point alone (the same numbers, to the last bit)
    r = next(r for r in rows if r["scenario"] == "4.1_ke10k" and r["controller.k_f"] == "100")
    alone = _metrics_alone(KE10, sets + [f"plant.fmu={plant_fmu}", "controller.k_f=100"])
    assert float(r["max_abs_ef"]) == alone["max_abs_ef"] and float(r["rms_ef"]) == alone["rms_ef"]
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["complete"] and meta["runs"] == 6 and meta["failed"] == 0
    assert (out / "sweep.png").stat().st_size > 0 and (out / "traces_4.1_ke10k.png").is_file()
    assert len(read_csv(out / "runs" / "2" / "4.1_ke40k" / "result.csv")["time"]) == 251
    assert not list(out.glob("runs/*/*/*.png"))  # no member plots unless asked


def test_sweep_two_axes_heat_map_and_failures(tmp_path, plant_fmu, engine_kwargs):
    out = tmp_path / "sw2"
    # K[0] = 4200 is the paper's gain at 1 ms: those members diverge, the sweep goes on
    rc = run_sweep([KE40], out, grids=["controller.k_f=30,100", "controller.K[0]=4.2,4200"], sets=[SHORT],
                   fmu=plant_fmu, **engine_kwargs)
    assert (rc.complete, rc.finished, rc.failed, rc.lost, rc.signum) == (True, 4, 2, 0, None)
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    st = {(r["controller.k_f"], r["controller.K[0]"]): r["status"] for r in rows}
    assert st[("30", "4.2")] == "complete" and st[("30", "4200")] == "diverged"
    assert json.loads((out / "sweep.json").read_text())["failed"] == 2
    # the heat map: one image axis whose cells are the grid, failed cells blank (NaN)
    conv = [dict(r, point={"controller.k_f": float(r["controller.k_f"]), "controller.K[0]": float(r["controller.K[0]"])},
                 max_abs_ef=float(r["max_abs_ef"]) if r["max_abs_ef"] else None) for r in rows]
    fig = sweep_figure(conv, [["controller.k_f"], ["controller.K[0]"]], ["4.1_ke40k"])
    img = np.ma.filled(np.ma.asarray(fig.axes[0].images[0].get_array(), dtype=float), np.nan)
    assert img.shape == (2, 2) and np.isnan(img[1]).all() and np.isfinite(img[0]).all()
    # the same two keys as random samples: a panel per key with the points, no heat map
    fig = sweep_figure(conv, [["controller.k_f"], ["controller.K[0]"]], ["4.1_ke40k"], sampled=True)
    assert not any(ax.images for ax in fig.axes)
    assert sorted(len(ax.lines[0].get_xdata()) for ax in fig.axes if ax.get_visible() and ax.lines) == [2, 2]


def test_sweep_bad_point_is_refused_before_running(tmp_path, plant_fmu):
    with pytest.raises(StudyInputError, match="point 1"):
        run_sweep([KE10], tmp_path / "x", grids=["controller.k_f=30,-1"], fmu=plant_fmu)
    assert not (tmp_path / "x").exists()


def test_sweep_cli(tmp_path, plant_fmu):
    out = tmp_path / "c"
    rc = main(["sweep", str(KE10), "--random", "controller.k_f=20:200:log", "--samples", "3", "--seed", "7",
               "--set", SHORT, "--set", f"plant.fmu={plant_fmu}", "--out", str(out)])
    assert rc == 0
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert len(rows) == 3 and all(20 <= float(r["controller.k_f"]) <= 200 for r in rows)


# --------------------------------------------------------------------------- tune


def test_score_penalises_failures_and_ranks_them():
    ok = {"status": "complete", "max_abs_ef": 0.3, "rms_ef": 0.1, "max_abs_ey": 1e-4}
    late = {"status": "diverged", "steps": 500, "planned_steps": 600, "max_abs_ef": 1.0}
    early = {"status": "crashed", "steps": 10, "planned_steps": 600}
    assert score([ok]) == 0.3 and score([ok], "mean_rms_ef") == 0.1
    assert score([ok], ey_weight=2.0) == pytest.approx(0.3 + 2.0 * 0.1)
    assert PENALTY < score([ok, late]) < score([ok, early]) <= 2 * PENALTY
    assert score([ok, {"status": "timeout", "steps": 0, "planned_steps": 600}]) == pytest.approx(1.5 * PENALTY)


TUNE_PARAMS = ["controller.k_f=10:300:log", "controller.adaptation.Q1=1:300:log"]


def _tune(out, plant_fmu, engine_kwargs, **kw):
    # hold=0: the scored window only (the objective before the hold; tests/test_tune_hold.py tests the hold)
    args = dict(params=TUNE_PARAMS, budget=12, popsize=4, seed=3, sets=[SHORT], fmu=plant_fmu, hold=0)
    args.update(kw)
    return run_tune([KE10], out, **args, **engine_kwargs)


def test_tune_end_to_end(tmp_path, plant_fmu, engine_kwargs):
    out = tmp_path / "t"
    assert _tune(out, plant_fmu, engine_kwargs).ok
    t = json.loads((out / "tune.json").read_text())
    hist = list(csv.DictReader(open(out / "history.csv")))
    assert len(hist) == 13 == t["evaluations"]  # the baseline + 3 generations of 4
    assert t["best"]["value"] == min(float(h["objective"]) for h in hist) <= t["before"]["value"]
    before = t["scenarios"]["4.1_ke10k"]["before"]
    assert before["max_abs_ef"] == _metrics_alone(KE10, [SHORT, f"plant.fmu={plant_fmu}"])["max_abs_ef"]
    # best.toml, applied with --params, gives the best value again
    after = _metrics_alone(KE10, [SHORT, f"plant.fmu={plant_fmu}"] + overlay_sets(out / "best.toml"))
    assert after["max_abs_ef"] == t["best"]["value"] == t["scenarios"]["4.1_ke10k"]["after"]["max_abs_ef"]
    assert set(read_overlay(out / "best.toml")) == {"controller.k_f", "controller.adaptation.Q1"}
    for f in ("convergence.png", "4.1_ke10k_force.png"):
        assert (out / f).stat().st_size > 0


def test_tune_same_seed_same_result_other_seed_differs(tmp_path, plant_fmu, engine_kwargs):
    _tune(tmp_path / "a", plant_fmu, engine_kwargs)
    _tune(tmp_path / "b", plant_fmu, engine_kwargs)
    _tune(tmp_path / "c", plant_fmu, engine_kwargs, seed=4)
    ha, hb, hc = ((tmp_path / d / "history.csv").read_text() for d in "abc")
    assert ha == hb and ha != hc
    assert (tmp_path / "a" / "best.toml").read_text() == (tmp_path / "b" / "best.toml").read_text()


def test_tune_failing_member_is_a_penalty(tmp_path, plant_fmu, engine_kwargs):
    out = tmp_path / "f"
    # K[0] up to 4200 (the paper's gain, which diverges at 1 ms): some candidates fail
    rc = _tune(out, plant_fmu, engine_kwargs, params=["controller.K[0]=1:4200:log", "controller.k_f=10:300:log"],
               sigma0=0.5, budget=16)
    assert rc.ok and rc.folder == out
    hist = list(csv.DictReader(open(out / "history.csv")))
    bad = [h for h in hist if h["status"] != "complete"]
    assert bad, "the range was meant to make some members diverge"
    assert all(PENALTY <= float(h["objective"]) <= 2 * PENALTY for h in bad)
    assert all(float(h["objective"]) < PENALTY for h in hist if h["status"] == "complete")
    t = json.loads((out / "tune.json").read_text())
    assert t["penalised"] == len(bad) and t["best"]["value"] < PENALTY


def test_tune_resume_after_interrupt_ends_where_an_uninterrupted_tune_does(tmp_path, plant_fmu, engine_kwargs,
                                                                          monkeypatch):
    ref = tmp_path / "ref"
    _tune(ref, plant_fmu, engine_kwargs)
    out = tmp_path / "int"
    real = Engine.run_many
    calls = {"n": 0}

    def flaky(self, specs, progress=None, batch=None, stop=None):
        calls["n"] += 1
        if calls["n"] == 3:  # the baseline, generation 1, then Ctrl-C as generation 2 starts
            os.kill(os.getpid(), signal.SIGINT)
        return real(self, specs, progress, batch, stop)

    monkeypatch.setattr(Engine, "run_many", flaky)
    stopped = _tune(out, plant_fmu, engine_kwargs)
    assert stopped.signum == signal.SIGINT and not stopped.complete
    assert not (out / "tune.json").exists() and not (out / "best.toml").exists()
    assert len(list(csv.DictReader(open(out / "history.csv")))) == 5  # baseline + generation 1
    monkeypatch.setattr(Engine, "run_many", real)
    assert run_tune(resume=out, **engine_kwargs).ok
    assert (out / "history.csv").read_text() == (ref / "history.csv").read_text()
    assert (out / "best.toml").read_text() == (ref / "best.toml").read_text()
    t_out, t_ref = (json.loads((d / "tune.json").read_text()) for d in (out, ref))
    assert t_out["complete"]
    for t in (t_out, t_ref):  # the clock (when each started, the last session's wall time), the port
        del t["started"], t["wall_s_last_session"], t["engine"]["scheduler"]
    assert t_out == t_ref
    c_out, c_ref = (json.loads((d / "checkpoint.json").read_text()) for d in (out, ref))
    assert c_out["history"] == c_ref["history"] and c_out["done"] and c_ref["done"]
    assert not (out / "checkpoint.pkl").exists()
    nothing = run_tune(resume=out)  # a complete tune: nothing to do
    assert nothing.ok and nothing.folder is None


def test_tune_input_errors(tmp_path, plant_fmu, capsys):
    two = ["controller.k_f=10:30"]
    with pytest.raises(StudyInputError, match=r"controller\.nope"):
        run_tune([KE10], tmp_path / "e", params=two + ["controller.nope=1:2"], fmu=plant_fmu)
    with pytest.raises(StudyInputError, match=r"KEY\[0\]"):
        run_tune([KE10], tmp_path / "e", params=two + ["controller.K=1:2"], fmu=plant_fmu)
    with pytest.raises(StudyInputError):
        run_tune(resume=tmp_path / "nothing")
    assert capsys.readouterr().err == ""  # the line is the CLI's to write


def test_tune_cli_and_report_params(tmp_path, plant_fmu):
    out = tmp_path / "cli"
    assert main(["tune", str(KE10), "--param", "controller.k_f=10:300:log", "--out", str(out)]) == 2
    rc = main(["tune", str(KE10), "--param", "controller.k_f=10:300:log", "--param", "controller.K3[0]=1:20",
               "--budget", "6", "--popsize", "3",
               "--set", SHORT, "--set", f"plant.fmu={plant_fmu}", "--out", str(out)])
    assert rc == 0
    best = tomllib.loads((out / "best.toml").read_text())
    rep = tmp_path / "rep"
    assert main(["report", str(KE10), "--params", str(out / "best.toml"), "--out", str(rep), "--jobs", "1"]) in (0, 1)
    ran = tomllib.loads((rep / "runs" / "4.1_ke10k" / "scenario.toml").read_text())
    assert ran["controller"]["k_f"] == best["controller.k_f"]


def test_fig4_as_one_sweep_equals_the_six_files(tmp_path, plant_fmu, engine_kwargs):
    """The k'_e sweep of the paper's Fig. 4 (docs/tuning.md): one sweep of the first file, the Q's
    scaled with k'_e by --with, gives each of the six files' own figures, to the last bit."""
    guesses = [20000, 50000, 60000, 80000, 100000, 120000]
    withs = [(0, f"controller.adaptation.{q}=" + ",".join(f"{g * base / 20000:.6g}" for g in guesses))
             for q, base in (("Q1", 12.0), ("Q2", 0.12), ("Q3", 1.2), ("Q4", 0.12), ("Q6", 0.12))]
    out = tmp_path / "fig4"
    first = ROOT / "scenarios" / "paper" / "4.1.1_kg20k.toml"
    assert run_sweep([first], out, grids=["controller.k_e_guess=" + ",".join(map(str, guesses))], withs=withs,
                     fmu=plant_fmu, **engine_kwargs).ok
    rows = {int(float(r["controller.k_e_guess"])): r for r in csv.DictReader(open(out / "sweep.csv"))}
    for g in guesses:
        alone = _metrics_alone(ROOT / "scenarios" / "paper" / f"4.1.1_kg{g // 1000}k.toml", [f"plant.fmu={plant_fmu}"])
        assert float(rows[g]["max_abs_ef"]) == alone["max_abs_ef"]
        assert float(rows[g]["rms_ef"]) == alone["rms_ef"]


def test_sweep_interrupted_leaves_no_complete_looking_folder(tmp_path, plant_fmu, monkeypatch):
    out = tmp_path / "int"
    real = Engine.run_many

    def interrupted(self, specs, progress=None, batch=None, stop=None):
        it = real(self, specs, progress, batch, stop)
        yield next(it)
        os.kill(os.getpid(), signal.SIGINT)  # a Ctrl-C after the first run: the rest are not waited for
        yield from it

    monkeypatch.setattr(Engine, "run_many", interrupted)
    stopped = run_sweep([KE10], out, grids=["controller.k_f=30,40,50"], sets=[SHORT], fmu=plant_fmu)
    assert stopped.signum == signal.SIGINT and not stopped.complete and 1 <= stopped.finished <= 3
    assert not (out / "sweep.csv").exists() and not (out / "sweep.json").exists()
    # the first row, and those the engine had finished or interrupted by then (never a run started later)
    rows = list(csv.DictReader(open(out / "sweep.partial.csv")))
    statuses = sorted(r["status"] for r in rows)  # (the engine's two children finish in either order)
    assert 1 <= len(rows) <= 3 and "complete" in statuses, rows
    # a run the signal cut short, in its loop or while it was set up, is interrupted, never failed
    assert set(statuses) <= {"complete", "interrupted"}, rows
    # a new sweep into the same folder replaces the old one's files whole
    monkeypatch.setattr(Engine, "run_many", real)
    assert run_sweep([KE10], out, grids=["controller.k_f=30"], sets=[SHORT], fmu=plant_fmu).ok
    assert not (out / "sweep.partial.csv").exists() and (out / "sweep.json").exists()
