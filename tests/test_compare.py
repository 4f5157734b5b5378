"""`fatcosim compare`: re-runs of paper scenarios against tests/reference, and what it catches.

The runs are made in-process (master.run_scenario + results.save_run) on the
session's freshly built plant FMU, into tmp folders; reference folders are
copies of a few scenarios of tests/reference (so the others are not missing).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from fatcosim.studies import compare as cmp
from fatcosim.cli import main
from fatcosim.engine.results import read_csv, write_csv
from fatcosim.studies.plots import run_figures

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "tests" / "reference"
SCENARIOS = ROOT / "scenarios" / "paper"
NAMES = ("4.1_ke40k", "4.2.3_case3")
PERTURBED = "4.1_ke40k"


def _run(names, out: Path, fmu: Path, overrides=()) -> Path:
    from fatcosim.engine.master import run_scenario
    from fatcosim.engine.results import save_run
    from fatcosim.scenario.schema import load_scenario

    for name in names:
        scenario = load_scenario(SCENARIOS / f"{name}.toml", overrides)
        save_run(run_scenario(scenario, fmu=fmu), scenario, out, plots=run_figures)
    return out


@pytest.fixture(scope="module")
def rerun(plant_fmu, tmp_path_factory) -> Path:
    """Unchanged re-runs of NAMES (read-only: copy before editing)."""
    return _run(NAMES, tmp_path_factory.mktemp("rerun"), plant_fmu)


@pytest.fixture(scope="module")
def perturbed(plant_fmu, tmp_path_factory) -> Path:
    """PERTURBED with k_f 1 % higher (30.3 instead of 30)."""
    return _run([PERTURBED], tmp_path_factory.mktemp("kf"), plant_fmu, ["controller.k_f=30.3"])


def _refs(tmp_path: Path, names=NAMES) -> Path:
    ref = tmp_path / "reference"
    ref.mkdir()
    for name in names:
        shutil.copytree(REFERENCE / name, ref / name)
    shutil.copy(REFERENCE / cmp.VERSIONS_NAME, ref / cmp.VERSIONS_NAME)
    return ref


def _copy(src: Path, tmp_path: Path, name="results") -> Path:
    dst = tmp_path / name
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(cmp.DIFF_DIR_NAME))
    return dst


def _compare(res, ref, **kw):
    lines: list[str] = []
    report = cmp.compare(res, ref, out=lines.append, **kw)
    return report, "\n".join(lines)


# --------------------------------------------------------------------------
# the committed references
# --------------------------------------------------------------------------


def test_every_paper_scenario_has_a_compact_reference():
    names = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
    assert sorted(p.name for p in REFERENCE.iterdir() if p.is_dir()) == names
    total = 0
    for name in names:
        if (REFERENCE / name / cmp.METRICS_ONLY_NAME).exists():  # a last-bit-sensitive run
            only = json.loads((REFERENCE / name / cmp.METRICS_ONLY_NAME).read_text())
            assert only["why"] and set(only["tolerance"]) <= set(only["metrics"])
            continue
        trace = REFERENCE / name / cmp.TRACE_NAME
        with open(trace) as f:
            header = f.readline().strip()
        assert header == ",".join(f'"{s}"' for s in cmp.TRACE_SIGNALS)
        cols = read_csv(trace)
        assert np.all(np.diff(cols["time"]) > 0)
        for fig in cmp.FIGURES:
            assert (REFERENCE / name / fig).stat().st_size > 0
        total += sum(p.stat().st_size for p in (REFERENCE / name).iterdir())
    assert total < 4e6
    rec = json.loads((REFERENCE / cmp.VERSIONS_NAME).read_text())
    for key in ("python", "numpy", "matplotlib", "freetype", "fmpy", "fatcosim", "cc", "platform", "command"):
        assert rec.get(key), key


def test_trace_keeps_every_fifth_sample_and_the_contact_changes():
    n = 23
    contact = np.zeros(n)
    contact[7:15] = 1.0
    cols = {s: np.arange(n, dtype=float) for s in cmp.TRACE_SIGNALS}
    cols["contact"] = contact
    rows = cmp.trace_rows(cols)
    assert set(range(0, n, 5)) <= set(rows)
    assert {6, 7, 14, 15, n - 1} <= set(rows)
    assert np.all(np.diff(rows) > 0)


# --------------------------------------------------------------------------
# the rules
# --------------------------------------------------------------------------


def test_signal_rules_admit_rounding_and_catch_a_small_change():
    t = np.linspace(0.0, 0.6, 121)
    f = 25.0 * (1.0 - np.exp(-t / 0.05))
    assert cmp.compare_signal("f_e", t, f, f * (1 + 1e-12)).ok
    chk = cmp.compare_signal("f_e", t, f, f * 1.001)           # 0.1 %: inside fmpy's band ...
    assert chk.band_fraction == 0.0
    assert not chk.ok and chk.n_out > 0                         # ... caught by the tolerance
    assert chk.t_worst == pytest.approx(0.6)
    assert chk.worst_rel == pytest.approx(1e-3)
    step = np.where(t >= 0.3, 1.0, 0.0)
    late = np.where(t >= 0.35, 1.0, 0.0)
    chk = cmp.compare_signal("contact", t, step, late)          # 50 ms late: outside the band too
    assert not chk.ok and chk.band_fraction > 0 and chk.t_first == pytest.approx(0.3)
    nan = f.copy()
    nan[50] = np.nan
    chk = cmp.compare_signal("f_e", t, f, nan)
    assert not chk.ok and chk.n_out == 1 and "NaN" in chk.message(cmp.tolerance_for("f_e"))


def test_result_on_another_grid_is_interpolated():
    t_ref = np.linspace(0.0, 1.0, 11)
    t_res = np.linspace(0.0, 1.0, 7)
    on_grid, note = cmp._align(t_ref, {"time": t_res, "x": 2 * t_res, "contact": (t_res > 0.5) * 1.0})
    assert "interpolated" in note
    np.testing.assert_allclose(on_grid["x"], 2 * t_ref)
    assert set(np.unique(on_grid["contact"])) <= {0.0, 1.0}


# --------------------------------------------------------------------------
# re-runs
# --------------------------------------------------------------------------


def test_unchanged_rerun_matches(rerun, tmp_path):
    report, text = _compare(rerun, _refs(tmp_path))
    assert report.ok, text
    assert not report.mismatches
    assert "2 scenarios match" in text
    assert not (rerun / cmp.DIFF_DIR_NAME).exists()  # no evidence folder left when all match


def test_one_percent_gain_change_is_caught(perturbed, tmp_path, capsys):
    ref = _refs(tmp_path, [PERTURBED])
    report, text = _compare(perturbed, ref)
    assert not report.ok
    force = [m for m in report.failures if m.kind == "signal" and m.item in ("f_e", "e_f")]
    assert force, text
    for m in force:
        assert "worst deviation" in m.message and "at t = " in m.message
        assert (cmp.DIFF_DIR_NAME in str(m.evidence[0])) and m.evidence[0].exists()
    assert f"MISMATCH {PERTURBED} e_f: worst deviation" in text
    # through the command line: exit 1 and the same lines on stdout
    assert main(["compare", str(perturbed), str(ref), "--diff-dir", str(tmp_path / "ev")]) == 1
    out = capsys.readouterr().out
    assert f"MISMATCH {PERTURBED} f_e" in out and str(tmp_path / "ev") in out
    assert (tmp_path / "ev" / PERTURBED / "f_e-overlay.png").exists()


def _redraw_force_without_fd(folder: Path) -> None:
    from fatcosim.studies.plots import force_figure

    cols = read_csv(folder / "result.csv")
    cols["f_d"] = np.full_like(cols["f_d"], np.nan)   # the f_d curve left out
    metrics = json.loads((folder / "metrics.json").read_text())
    force_figure(cols, title=folder.name, t_eval=metrics["t_eval"], metrics=metrics,
                 path=folder / "force.png")


def test_changed_figure_is_caught(rerun, tmp_path):
    res = _copy(rerun, tmp_path)
    _redraw_force_without_fd(res / NAMES[0])
    report, text = _compare(res, _refs(tmp_path))
    assert not report.ok
    (m,) = report.failures
    assert (m.scenario, m.kind, m.item) == (NAMES[0], "image", "force.png")
    assert "RMS pixel difference" in m.message
    names = sorted(p.name for p in m.evidence)
    assert names == ["force-actual.png", "force-diff.png", "force-expected.png"]
    assert "rendering depends on fonts" in text


def test_figure_mismatch_is_a_warning_under_another_matplotlib(rerun, tmp_path):
    res = _copy(rerun, tmp_path)
    _redraw_force_without_fd(res / NAMES[0])
    ref = _refs(tmp_path)
    rec = json.loads((ref / cmp.VERSIONS_NAME).read_text())
    rec["matplotlib"] = "0.0.1"
    (ref / cmp.VERSIONS_NAME).write_text(json.dumps(rec))
    report, text = _compare(res, ref)
    assert report.ok, text
    assert [m.item for m in report.warnings] == ["force.png"]
    assert "WARNING" in text and "warnings only" in text and "0.0.1" in text


def test_update_rewrites_and_reports_the_change(perturbed, tmp_path, capsys):
    ref = _refs(tmp_path, [PERTURBED, NAMES[1]])
    before = (ref / PERTURBED / cmp.TRACE_NAME).read_text()
    assert main(["compare", str(perturbed), str(ref), "--update"]) == 0
    out = capsys.readouterr().out
    line = next(s for s in out.splitlines() if s.startswith(f"changed {PERTURBED}:"))
    assert "f_e max |dev|" in line and "e_f max |dev|" in line and "force.png RMS" in line
    dev = float(line.split("f_e max |dev| ")[1].split()[0])
    assert 1e-3 < dev < 1.0
    assert f"kept as they were (no result in {perturbed}): {NAMES[1]}" in out
    assert (ref / PERTURBED / cmp.TRACE_NAME).read_text() != before
    rec = json.loads((ref / cmp.VERSIONS_NAME).read_text())
    assert rec["command"][1] == f"fatcosim compare {perturbed} {ref} --update"
    # the perturbed run is now the reference; a second update reports no change
    report, text = _compare(perturbed, ref)
    assert not [m for m in report.failures if m.scenario == PERTURBED], text
    assert main(["compare", str(perturbed), str(ref), "--update"]) == 0
    assert f"same    {PERTURBED}" in capsys.readouterr().out


# --------------------------------------------------------------------------
# missing pieces
# --------------------------------------------------------------------------


def test_reference_not_run_is_listed_not_failed_unless_all(rerun, tmp_path):
    ref = _refs(tmp_path, [*NAMES, "4.3_robust3"])
    report, text = _compare(rerun, ref, diff_dir=tmp_path / "ev")
    assert report.ok, text
    assert report.scenarios == sorted(NAMES) and report.not_run == ["4.3_robust3"]
    assert "note: not run (no result folder in" in text and text.rstrip().endswith("; 1 not run")
    # --all asks for every reference: the one not run is a mismatch, as before issue 23
    report, text = _compare(rerun, ref, diff_dir=tmp_path / "ev", require_all=True)
    assert not report.ok and not report.not_run
    (m,) = report.failures
    assert (m.scenario, m.kind) == ("4.3_robust3", "missing")
    assert "no result" in m.message and "4.3_robust3/result.csv" in m.message


def test_two_scenarios_run_against_all_references(rerun, tmp_path, capsys):
    # issue 23, item 4: after running 2 scenarios, `compare RESULTS tests/reference` reported
    # one mismatch per reference not run (18); now it judges the 2 and lists the rest
    refs = [p.name for p in cmp._scenario_dirs(REFERENCE)]
    assert len(refs) == 20 and set(NAMES) <= set(refs)
    ev = tmp_path / "ev"
    assert main(["compare", str(rerun), str(REFERENCE), "--diff-dir", str(ev)]) == 0
    out = capsys.readouterr().out
    assert "MISMATCH" not in out
    assert f"compare: 2 scenarios match the references in {REFERENCE}; 18 not run" in out
    assert main(["compare", str(rerun), str(REFERENCE), "--diff-dir", str(ev), "--all"]) == 1
    out = capsys.readouterr().out
    assert out.count("MISMATCH") == 18 and "18 mismatch(es) in 18 of 20 scenarios" in out


def test_result_folder_without_result_is_a_mismatch_even_without_all(rerun, tmp_path):
    res = _copy(rerun, tmp_path)
    (res / NAMES[0] / "result.csv").unlink()  # the run was made, its result is not there
    report, text = _compare(res, _refs(tmp_path), diff_dir=tmp_path / "ev")
    (m,) = report.failures
    assert (m.scenario, m.item) == (NAMES[0], "result") and "no result" in m.message
    assert not report.not_run


def test_nothing_compared_fails(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    ref = _refs(tmp_path, NAMES[:1])
    report, text = _compare(tmp_path / "empty", ref)
    assert not report.ok and report.not_run == [NAMES[0]]
    assert "nothing was compared" in text
    assert main(["compare", str(tmp_path / "empty"), str(ref)]) == 1


def test_ci_compares_every_reference():
    # .ci/compare.sh runs all 20 scenarios: one that did not run must still fail CI
    script = (ROOT / ".ci" / "compare.sh").read_text()
    (line,) = [s for s in script.splitlines() if s.startswith("fatcosim compare ")]
    assert line.split()[-1] == "--all"


def test_missing_signal_and_short_run_are_mismatches(rerun, tmp_path):
    res = _copy(rerun, tmp_path)
    cols = read_csv(res / NAMES[0] / "result.csv")
    del cols["w_norm"]
    write_csv(res / NAMES[0] / "result.csv", cols)
    cols = read_csv(res / NAMES[1] / "result.csv")
    write_csv(res / NAMES[1] / "result.csv", {k: v[:300] for k, v in cols.items()})
    report, text = _compare(res, _refs(tmp_path))
    items = {(m.scenario, m.item) for m in report.failures}
    assert (NAMES[0], "w_norm") in items
    assert (NAMES[1], "time") in items
    assert "signal 'w_norm' is not in" in text and "stopped early" in text


def test_cli_missing_reference_folder_is_bad_input(tmp_path, capsys):
    assert main(["compare", str(tmp_path), str(tmp_path / "nope")]) == 2
    assert "does not exist" in capsys.readouterr().err


def _metrics_only_pair(tmp_path, got):
    ref = tmp_path / "ref" / "chatter"
    res = tmp_path / "res" / "chatter"
    ref.mkdir(parents=True)
    res.mkdir(parents=True)
    (ref / cmp.METRICS_ONLY_NAME).write_text(json.dumps(
        {"why": "last-bit chaos", "tolerance": {"max_abs_ef": 0.02, "stable": 0},
         "metrics": {"max_abs_ef": 9.0141, "stable": True}}))
    (res / "metrics.json").write_text(json.dumps(got))
    return tmp_path / "ref", tmp_path / "res"


def test_metrics_only_reference_within_tolerance(tmp_path):
    ref, res = _metrics_only_pair(tmp_path, {"max_abs_ef": 9.0141 + 0.019, "stable": True})
    assert cmp.compare(res, ref, out=None).ok


def test_metrics_only_reference_names_the_metric_out_of_tolerance(tmp_path):
    ref, res = _metrics_only_pair(tmp_path, {"max_abs_ef": 9.0141 + 0.021, "stable": True})
    report = cmp.compare(res, ref, out=None)
    assert not report.ok
    (m,) = report.failures
    assert m.item == "max_abs_ef" and "0.021" in m.message and "last-bit chaos" in m.message
    ref, res = _metrics_only_pair(tmp_path / "b", {"max_abs_ef": 9.0141, "stable": False})
    (m,) = cmp.compare(res, ref, out=None).failures
    assert m.item == "stable"


def test_metrics_only_update_keeps_tolerances_and_writes_no_trace(tmp_path):
    ref, res = _metrics_only_pair(tmp_path, {"max_abs_ef": 8.5, "stable": True})
    (res / "chatter" / "result.csv").write_text("time,f_e\n0,0\n")
    assert cmp.update(res, ref, out=None) == 0
    stored = json.loads((ref / "chatter" / cmp.METRICS_ONLY_NAME).read_text())
    assert stored["metrics"] == {"max_abs_ef": 8.5, "stable": True}
    assert stored["tolerance"] == {"max_abs_ef": 0.02, "stable": 0}
    assert not (ref / "chatter" / cmp.TRACE_NAME).exists()
