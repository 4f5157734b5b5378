"""The baseline study driver: its plan and seeds, its metrics, figures by their content, a small
end-to-end run on the engine, the report's comparison table and the CLI."""
import csv
import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from fatcosim.cli import main
from fatcosim.control.control_law import jacobian, joint_torques
from fatcosim.studies import baselines as bl

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "scenarios/baselines"


def test_every_base_scenario_loads_with_its_law():
    from fatcosim.scenario.schema import load_scenario

    files = sorted(BASE.glob("*.toml"))
    # exactly the base files the study uses: 4 cases x 4 laws
    used = {f"{p.case}__{p.law}" for p in bl.plan(bl.STUDY, seeds=1)}
    assert {f.stem for f in files} == used and len(files) == 16
    for f in files:
        s = load_scenario(f)
        case, law = s.name.split("__")
        assert s.controller.law == law and f.stem == s.name and s.sensor.perfect
        if law != "fat":
            assert s.expected_max_abs_ef is None  # FAT's figures are not this law's


def test_plan_sizes_and_common_random_numbers():
    noise = next(b for b in bl.STUDY if b.name == "noise")
    pts = bl.plan([noise])
    # 2 cases x 4 laws x (sigma = 0 once + 4 noise levels x 10 seeds)
    assert len(pts) == 2 * 4 * (1 + 4 * 10)
    by = {}
    for p in pts:
        sigma = dict(p.setting)["sensor.noise"]
        if sigma == 0:
            assert p.seed is None and not any(x.startswith("sensor.seed") for x in p.sets)
            continue
        assert f"sensor.seed={p.seed}" in p.sets
        by.setdefault((p.case, sigma, p.replicate), set()).add((p.law, p.seed))
    for key, laws in by.items():
        assert {law for law, _ in laws} == set(bl.LAWS)
        assert len({seed for _, seed in laws}) == 1  # the same seed for every law
    seeds = {next(iter(v))[1] for v in by.values()}
    assert len(seeds) == len(by)  # and a different one per (case, sigma, replicate)
    # the quantised repeat reuses the same noise
    q = next(b for b in bl.STUDY if b.name == "noise_quantised")
    assert {p.seed for p in bl.plan([q])} == {p.seed for p in pts}
    assert all("sensor.quantum=0.0125" in p.sets for p in bl.plan([q]))
    assert len(bl.plan([noise], seeds=2)) == 2 * 4 * (1 + 4 * 2)


def test_fx_from_torques_inverts_tau_equals_JT_F():
    q1 = np.array([0.3, 0.8, 1.1])
    q2 = np.array([-1.2, -0.9, -0.5])
    fx, fy = np.array([3.0, -2.0, 25.0]), np.array([0.5, 1.0, -4.0])
    tau = [joint_torques(jacobian(a, b, 0.045, 0.035), x, y) for a, b, x, y in zip(q1, q2, fx, fy)]
    cols = {"q1": q1, "q2": q2, "tau1": np.array([t[0] for t in tau]), "tau2": np.array([t[1] for t in tau])}
    np.testing.assert_allclose(bl.fx_from_torques(cols, 0.045, 0.035), fx, rtol=1e-12)


def _row(block, law, sigma, status, mx, rms, rep=0):
    return {"block": block, "case": "4.1_ke40k", "variant": bl.LAW_LABELS[law], "law": law,
            "setting": f"sensor.noise={sigma}", "replicate": rep, "seed": 1, "status": status,
            "max_abs_ef": mx, "rms_ef": rms, "rms_ef_measured": rms, "lost_contact": 0.0, "chatter_fx": 0.1,
            "noise_gain_fx": 0.7, "kv_final": None}


def test_aggregate_over_seeds():
    rows = [_row("noise", "fat", 0.1, "complete", 0.5, 0.2, 0), _row("noise", "fat", 0.1, "complete", 0.7, 0.3, 1),
            _row("noise", "fat", 0.1, "diverged", 90.0, 40.0, 2)]
    (a,) = bl.aggregate(rows)
    assert a["n"] == 3 and a["n_diverged"] == 1
    assert a["max_abs_ef"] == pytest.approx({"mean": 0.6, "min": 0.5, "max": 0.7})
    assert a["rms_ef"]["mean"] == pytest.approx(0.25)


def test_noise_figure_content():
    rows = []
    for sigma, mx in ((0.0, 0.09), (0.01, 0.12), (0.05, 0.3), (0.1, 0.55), (0.5, 2.4)):
        rows += [_row("noise", "fat", sigma, "complete", mx, mx / 3, r) for r in range(2)]
        rows.append(_row("noise", "adaptive_pid", sigma, "complete" if sigma < 0.5 else "diverged", mx / 2, mx / 6))
    fig = bl.noise_fig(bl.aggregate(rows), "noise")
    ax_max, ax_rms = fig.axes[0], fig.axes[1]
    fat = next(line for line in ax_max.lines if line.get_label() == "FAT")
    np.testing.assert_allclose(fat.get_xdata(), [bl.SIGMA0_X, 0.01, 0.05, 0.1, 0.5])
    np.testing.assert_allclose(fat.get_ydata(), [0.09, 0.12, 0.3, 0.55, 2.4])
    b1 = next(line for line in ax_max.lines if line.get_label() == bl.LAW_LABELS["adaptive_pid"])
    assert len(b1.get_xdata()) == 4  # sigma = 0.5 diverged: no point, an x at the top instead
    crosses = [line for line in ax_max.lines if line.get_marker() == "x"]
    assert len(crosses) == 1 and crosses[0].get_xdata()[0] == 0.5
    assert [t.get_text() for t in ax_max.get_xticklabels()][0] == "0"
    assert ax_max.get_xscale() == "log" and ax_max.get_yscale() == "log"
    ref = next(line for line in ax_rms.lines if line.get_linestyle() == "--")
    np.testing.assert_allclose(ref.get_xdata(), ref.get_ydata())  # RMS = sigma


def test_baseline_section_only_for_baselines():
    from fatcosim.scenario.schema import load_scenario

    fat = load_scenario(BASE / "4.1_ke40k__fat.toml")
    b2 = load_scenario(BASE / "4.1_ke40k__switched_stiffness.toml")
    res = {fat.name: {"metrics": {"stable": True, "max_abs_ef": 0.0920, "rms_ef": 0.0591}},
           b2.name: {"metrics": {"stable": False, "t_fail": 0.3, "max_abs_ef": None}}}
    assert bl.baseline_section([fat], res) == []
    text = "\n".join(bl.baseline_section([b2, fat], res))
    assert "| case | fat | switched_stiffness |" in text
    assert "| `4.1_ke40k` | 0.092 / 0.059 | diverged |" in text
    assert "SECONDHAND" in text


def test_small_study_end_to_end(tmp_path, plant_fmu, monkeypatch):
    import fatcosim.engine.master as master

    monkeypatch.setattr(master, "resolve_fmu", lambda s: plant_fmu)
    out = tmp_path / "study"
    status = bl.run_study(BASE, out, blocks=["delay", "bias"])
    assert status.ok and status.finished == status.planned == 3 * 4 * 3 + 2 * 4
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is True and summary["runs"] == summary["planned"] == 3 * 4 * 3 + 2 * 4
    with open(out / "runs.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 44
    # delay 0 is the ideal sensor: FAT's own 4.1 figure (docs/equations.md §7: 0.092 N)
    r0 = next(r for r in rows if r["block"] == "delay" and r["law"] == "fat" and r["case"] == "4.1_ke40k"
              and r["setting"] == "sensor.delay_samples=0")
    assert float(r0["max_abs_ef"]) == pytest.approx(0.092, abs=5e-4)
    # one sample of delay costs FAT accuracy on 4.1 (the note's prediction: about 0.94 N)
    r1 = next(r for r in rows if r["block"] == "delay" and r["law"] == "fat" and r["case"] == "4.1_ke40k"
              and r["setting"] == "sensor.delay_samples=1")
    assert float(r1["max_abs_ef"]) > 5 * float(r0["max_abs_ef"])
    # a bias of 0.05 N: integrating laws regulate the measured force, so the true error moves by ~ -0.05 N
    rb = next(r for r in rows if r["block"] == "bias" and r["law"] == "switched_stiffness" and r["case"] == "4.1_ke40k")
    assert float(rb["rms_ef"]) > 0.057  # the ideal B2 figure, plus the bias
    assert (out / "delay_filter.png").stat().st_size > 10_000
    md = (out / "baselines.md").read_text()
    assert "### delay" in md and "### bias" in md


def test_cli_rejects_unknown_block(tmp_path, capsys):
    assert main(["baselines", "--only", "bogus", "--out", str(tmp_path / "x")]) == 2
    assert "unknown block(s) bogus" in capsys.readouterr().err


def test_report_renders_the_baseline_comparison(tmp_path, plant_fmu):
    from fatcosim.studies.report import generate_report

    files = [BASE / "4.1_ke40k__fat.toml", BASE / "4.1_ke40k__adaptive_pid.toml"]
    out = tmp_path / "rep"
    assert generate_report(files, out, jobs=1, fmu=plant_fmu).ok
    md = (out / "report.md").read_text()
    assert "## Baseline comparison" in md
    summary = json.loads((out / "summary.json").read_text())["scenarios"]
    fat = summary["4.1_ke40k__fat"]["metrics"]
    b1 = summary["4.1_ke40k__adaptive_pid"]["metrics"]
    row = f"| `4.1_ke40k` | {fat['max_abs_ef']:.3f} / {fat['rms_ef']:.3f} | {b1['max_abs_ef']:.3f} / {b1['rms_ef']:.3f} |"
    assert row in md
    assert b1["controller_law"] == "adaptive_pid" and "RECONSTRUCTION" in b1["controller_law_source"]
    # the plain paper report has no such section
    from fatcosim.scenario.schema import load_scenario
    assert bl.baseline_section([load_scenario(ROOT / "scenarios/paper/4.1_ke40k.toml")], {}) == []


def test_interrupted_study_keeps_what_finished_and_says_incomplete(tmp_path, plant_fmu, monkeypatch):
    import fatcosim.engine.master as master
    from fatcosim.engine import tasks

    monkeypatch.setattr(master, "resolve_fmu", lambda s: plant_fmu)
    real = tasks.Engine.run_many

    def three_then_ctrl_c(self, specs, progress=None, batch=None, stop=None):
        for i, outcome in enumerate(real(self, specs, progress, batch, stop)):
            if i == 3:
                os.kill(os.getpid(), signal.SIGINT)
            yield outcome

    monkeypatch.setattr(tasks.Engine, "run_many", three_then_ctrl_c)
    from fatcosim.engine.outdir import OwnedFolder
    out = tmp_path / "study"
    # an old, complete summary of an earlier study (a folder fatcosim wrote: it may be replaced)
    OwnedFolder(out, "baselines").path("summary.json").write_text('{"complete": true}')
    stopped = bl.run_study(BASE, out, blocks=["bias"])
    assert stopped.signum == signal.SIGINT and not stopped.complete and 4 <= stopped.finished < 8
    summary = json.loads((out / "summary.json").read_text())
    # the four outcomes before the Ctrl-C, and those the engine had finished by then: never all eight
    assert summary["complete"] is False and 4 <= summary["runs"] < 8 and summary["planned"] == 8
    assert summary["interrupted_by"] == "SIGINT"
    with open(out / "runs.csv") as fh:
        assert len(list(csv.DictReader(fh))) == summary["runs"]


@pytest.mark.parametrize("law, tuned", [("fat", 0.0126956), ("switched_stiffness", 0.0110295),
                                        ("adaptive_pid", 0.0169479), ("impedance", 0.207672)])
def test_delay_tuned_overlays_reproduce_the_tune(law, tuned, plant_fmu):
    """scenarios/baselines/params/delay1_<law>.toml, applied with one sample of delay, gives the figure
    `fatcosim tune` reported for it (the same code and inputs: equal up to the 6 digits it printed)."""
    import tomllib

    from fatcosim.engine.master import run_scenario
    from fatcosim.scenario.schema import load_scenario

    overlay = tomllib.loads((BASE / "params" / f"delay1_{law}.toml").read_text())
    sets = [f"{k}={v!r}" for k, v in overlay.items()] + ["sensor.delay_samples=1"]
    r = run_scenario(load_scenario(BASE / f"4.1_ke40k__{law}.toml", sets), fmu=plant_fmu)
    assert r.metrics["max_abs_ef"] == pytest.approx(tuned, rel=1e-5)
