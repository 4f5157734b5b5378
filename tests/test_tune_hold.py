"""``fatcosim tune --hold/--perturb/--verify`` (issue 21): an objective that sees past the window.

The tunes here run on the inline engine (no Dask start) with a population of 4 and 2 generations,
so that each takes seconds. The central test is built from the figures of issue 21: Case 1's set
tuned on the 0.6 s window alone (the first campaign's, kept in scenarios/tuned/campaign.json as
``tuned_window_only``; the shipped file has the set that holds since) scores 0.0097 N in its window
and diverges at 0.741 s. Its window error falls with Q2 and Q4 (both near the top of their ranges in that set),
and so does its stability margin; tuned over Q2 and Q4 near that corner, the objective of the
window alone picks a point that diverges after the window, and the objective with a hold does not.
"""
from __future__ import annotations

import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine.tasks import Engine, RunSpec
from fatcosim.studies.driver import StudyInputError
from fatcosim.scenario.overlay import format_set, overlay_sets
from fatcosim.scenario.schema import load_scenario
from fatcosim.studies.tune import (PENALTY, TuneError, hold_horizon, hold_metrics, parse_perturb, run_tune,
                                   run_verify, score)

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "scenarios" / "paper" / "4.2.1_case1.toml"
#: Case 1's window-only set (the first campaign's): 0.0097 N in the window, diverges at 0.741 s
WINDOW_ONLY = [format_set(k, v) for k, v in json.loads((ROOT / "scenarios" / "tuned" / "campaign.json").read_text())
               ["cases"]["4.2.1_case1"]["tuned_window_only"]["tuned_values"].items()]
KE10 = ROOT / "scenarios" / "paper" / "4.1_ke10k.toml"
CORNER = ["controller.adaptation.Q2=10:29.7:log", "controller.adaptation.Q4=10:28.77:log"]
INLINE = {"scheduler": "inline"}


def _direct(path, sets):
    """The metrics and samples of one run, outside the tune."""
    with Engine(**INLINE) as e:
        o = next(e.run_many([RunSpec(load_scenario(path, sets), "x", keep_samples=True)]))
    return o.metrics, o.columns


# --------------------------------------------------------------------------- pieces


def test_default_hold_is_five_windows_on_the_grid():
    run = load_scenario(CASE1, WINDOW_ONLY).run  # 0.6 s, t_eval 0.15 s, h = 1 ms
    assert hold_horizon(run, None) == pytest.approx(3.0, abs=1e-12)  # max(5 x 0.6, 0.6 + 5 x 0.45)
    assert hold_horizon(run, 0) is None
    end = hold_horizon(run, 1.2345)  # rounded up onto t = n h
    assert end == pytest.approx(1.235, abs=1e-12) and round(end / run.step) * run.step == pytest.approx(end)
    with pytest.raises(TuneError, match="--hold"):
        hold_horizon(run, 0.5)


def test_hold_metrics_of_an_exponential_growth():
    # e_f = 1e-3 exp(t / tau) in contact from 0.1 s: the max over each half of the hold is at its end,
    # so the ratio is exp((T - mid) / tau) exactly (to rounding); ||W|| constant: growth 1
    tau, t = 0.4, np.arange(0, 3001) * 1e-3
    cols = {"time": t, "e_f": 1e-3 * np.exp(t / tau), "w_norm": np.full_like(t, 2.0),
            "contact": (t >= 0.1).astype(float)}
    m = hold_metrics(cols, 0.15, 0.6, 3.0)
    assert m["growth_ef"] == pytest.approx(math.exp((3.0 - 1.8) / tau), rel=1e-9)
    assert m["growth_w"] == 1.0
    assert m["max_abs_ef_window"] == pytest.approx(1e-3 * math.exp(0.6 / tau), rel=1e-12)
    # a run that stopped before the second half: no growth figure (its status penalises it)
    cut = {k: v[:1500] for k, v in cols.items()}
    assert hold_metrics(cut, 0.15, 0.6, 3.0)["growth_ef"] is None


def test_score_multiplies_the_growth_and_keeps_failures_worse():
    flat = {"status": "complete", "max_abs_ef": 0.02, "rms_ef": 0.01, "growth_ef": 0.8, "growth_w": 1.0}
    grows = dict(flat, growth_ef=3.0, growth_w=2.0)
    assert score([flat]) == 0.02  # no growth: the max over the whole horizon
    assert score([grows]) == pytest.approx(0.02 * 3.0 * 2.0)
    assert score([dict(flat, growth_ef=math.inf)]) == PENALTY  # capped: never above a failure
    assert score([{"status": "diverged", "steps": 740, "planned_steps": 3000}]) > PENALTY


def test_perturbations_scale_the_whole_profile_and_name_bad_values():
    ps = parse_perturb("environment.k_e=x0.8,x1.2")
    assert [p.label for p in ps] == ["environment.k_e=x0.8", "environment.k_e=x1.2"]
    base = load_scenario(CASE1, WINDOW_ONLY)
    s = load_scenario(CASE1, WINDOW_ONLY + [ps[0].set_for(base)])
    assert (s.environment.k_e.offset, s.environment.k_e.amplitude) == pytest.approx((20000.0, 8000.0), rel=1e-15)
    (d,) = parse_perturb("sensor.delay_samples=1")
    assert load_scenario(CASE1, WINDOW_ONLY + [d.set_for(base)]).sensor.delay_samples == 1
    with pytest.raises(TuneError, match="neither a TOML value nor a factor"):
        parse_perturb("environment.k_e=y0.8")


# --------------------------------------------------------------------------- the objective


def test_a_set_that_diverges_after_the_window_is_rejected_by_the_hold(tmp_path):
    common = dict(params=CORNER, budget=8, popsize=4, seed=1, sets=WINDOW_ONLY, **INLINE)
    assert run_tune([CASE1], tmp_path / "old", hold=0, **common).ok
    assert run_tune([CASE1], tmp_path / "new", hold=3.0, **common).ok
    old, new = (json.loads((tmp_path / d / "tune.json").read_text()) for d in ("old", "new"))
    # the window-only best: better in the window than the held best, and it diverges by 3 s
    m_old, _ = _direct(CASE1, WINDOW_ONLY + ["run.stop_time=3.0"] + overlay_sets(tmp_path / "old" / "best.toml"))
    assert m_old["status"] == "diverged" and 0.6 < m_old["t_fail"] < 3.0
    assert old["verify"]["rows"][0]["status"] == "diverged" and not old["verify"]["holds"]
    # the held best completes the 3 s with less than 0.1 N over t in [0.15, 3] s
    m_new, _ = _direct(CASE1, WINDOW_ONLY + ["run.stop_time=3.0"] + overlay_sets(tmp_path / "new" / "best.toml"))
    assert m_new["status"] == "complete" and m_new["max_abs_ef"] < 0.1
    assert new["best"]["values"] != old["best"]["values"]
    assert old["best"]["value"] < new["scenarios"]["4.2.1_case1"]["after"]["max_abs_ef_window"]
    # the file as given (the "before") is penalised by the hold: it diverges at 0.741 s (issue 21)
    before = new["scenarios"]["4.2.1_case1"]["before"]
    assert before["status"] == "diverged" and before["t_fail"] == pytest.approx(0.741, abs=5e-4)
    assert new["before"]["value"] > PENALTY
    assert new["verify"]["holds"] and new["horizons"] == {"4.2.1_case1": 3.0}


def test_verify_reports_the_figures_of_direct_runs(tmp_path, capsys):
    out = tmp_path / "t"
    assert run_tune([CASE1], out, params=CORNER, budget=4, popsize=4, seed=2, hold=1.5, sets=WINDOW_ONLY,
                    **INLINE).ok
    capsys.readouterr()
    verified = run_verify(out, hold=3.0, perturb=["environment.k_e=x0.8,x1.2"], **INLINE)
    lines = capsys.readouterr().err.strip().splitlines()
    v = json.loads((out / "tune.json").read_text())["verify"]
    assert (verified.folder, verified.finished, verified.signum) == (out, 3, None) and verified.complete
    assert verified.failed == sum(r["status"] != "complete" for r in v["rows"])
    best = overlay_sets(out / "best.toml")
    assert [r["condition"] for r in v["rows"]] == ["as given", "environment.k_e=x0.8", "environment.k_e=x1.2"]
    for r, extra in zip(v["rows"], ([], ["environment.k_e.offset=20000.0", "environment.k_e.amplitude=8000.0"],
                                    ["environment.k_e.offset=30000.0", "environment.k_e.amplitude=12000.0"])):
        m, cols = _direct(CASE1, WINDOW_ONLY + best + extra + ["run.stop_time=3.0"])
        assert r["status"] == m["status"] and r["horizon_end"] == 3.0
        assert r["max_abs_ef"] == m["max_abs_ef"]  # the same run, the same bits
        if m["status"] == "complete":
            assert r["growth_ef"] == hold_metrics(cols, 0.15, 0.6, 3.0)["growth_ef"]
        assert r["member"] in "\n".join(lines[-4:])
    # the closing line is the verdict
    assert lines[-1].startswith("verify: best.toml") and ("does NOT hold" in lines[-1]) == (not v["holds"])
    # the same through the command line: its closing line is the verdict, exit 0 or 1 as the members
    from fatcosim.cli import main
    rc = main(["tune", "--verify", str(out), "--hold", "3", "--scheduler", "inline"])
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert rc in (0, 1) and last.startswith("verify: best.toml")
    assert json.loads((out / "tune.json").read_text())["verify"]["perturb"] == []  # the tune's own: none


def test_resume_with_hold_and_perturb_ends_where_an_uninterrupted_tune_does(tmp_path, monkeypatch, capsys):
    args = dict(params=["controller.k_f=10:300:log", "controller.adaptation.Q1=1:300:log"], budget=8, popsize=4,
                seed=3, sets=["run.stop_time=0.25"], hold=0.6, perturb=["environment.k_e=x1.2"], **INLINE)
    ref, out = tmp_path / "ref", tmp_path / "int"
    assert run_tune([KE10], ref, **args).ok
    real, calls = Engine.run_many, {"n": 0}

    def flaky(self, specs, progress=None, batch=None, stop=None):
        calls["n"] += 1
        if calls["n"] == 3:  # the baseline, generation 1, then Ctrl-C as generation 2 starts
            os.kill(os.getpid(), signal.SIGINT)
        return real(self, specs, progress, batch, stop)
    monkeypatch.setattr(Engine, "run_many", flaky)
    assert run_tune([KE10], out, **args).signum == signal.SIGINT
    monkeypatch.setattr(Engine, "run_many", real)
    capsys.readouterr()
    # a resume with another hold or perturbation is refused, one line, nothing changed
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    err = []
    for change in (dict(hold=1.0), dict(perturb=["environment.k_e=x0.8"])):
        with pytest.raises(StudyInputError) as exc:
            run_tune(resume=out, **change, **INLINE)
        err.append(str(exc.value))
    assert capsys.readouterr().err == ""
    assert len(err) == 2 and all("checkpoint.json" in e and "--hold" in e or "--perturb" in e for e in err)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert run_tune(resume=out, **INLINE).ok
    assert (out / "history.csv").read_text() == (ref / "history.csv").read_text()
    assert (out / "best.toml").read_text() == (ref / "best.toml").read_text()
    c = json.loads((out / "checkpoint.json").read_text())
    assert c["config"]["hold"] == 0.6 and c["config"]["perturb"] == ["environment.k_e=x1.2"]
    assert "4.1_ke10k@environment.k_e=x1.2:max_abs_ef" in (out / "history.csv").read_text().splitlines()[0]
