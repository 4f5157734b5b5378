"""scenarios/tuned/: the committed tuned sets are what their overlays say, render like the paper
cases in a report, and still give the figures the tune measured (docs/tuning.md)."""
from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from fatcosim.engine.tasks import Engine, RunSpec
from fatcosim.scenario.overlay import overlay_sets
from fatcosim.scenario.schema import load_scenario
from fatcosim.studies.report import collect_files, plan_figures

ROOT = Path(__file__).resolve().parents[1]
TUNED = ROOT / "scenarios" / "tuned"
PAPER = ROOT / "scenarios" / "paper"
TUNED_FILES = collect_files([TUNED])


def _same_but_text(a, b):
    keep = dict(description="", expected_max_abs_ef=None, expected_rms_ef=None, expected={})
    return replace(a, **keep) == replace(b, **keep)


def test_every_paper_case_has_a_tuned_file_equal_to_paper_plus_its_overlay():
    assert {p.name for p in TUNED_FILES} == {p.name for p in collect_files([PAPER])}
    for f in TUNED_FILES:
        tuned = load_scenario(f)
        rebuilt = load_scenario(PAPER / f.name, overlay_sets(TUNED / "params" / f.name))
        assert tuned.name == rebuilt.name
        assert _same_but_text(tuned, rebuilt), f.name


@pytest.mark.parametrize("label", ["robust", "robust_all"])
def test_robust_files_are_paper_plus_the_robust_overlay(label):
    files = collect_files([TUNED / label])
    assert files
    sets = overlay_sets(TUNED / "params" / f"{label}.toml")
    for f in files:
        assert _same_but_text(load_scenario(f), load_scenario(PAPER / f.name, sets)), f.name


def test_tuned_set_renders_the_paper_figures():
    ids = lambda files: {s.id for s in plan_figures([load_scenario(f) for f in files])}  # noqa: E731
    assert ids(TUNED_FILES) == ids(collect_files([PAPER]))


@pytest.mark.parametrize("name", ["4.1_ke10k", "4.2.1_case1", "4.2.3_case3"])
def test_tuned_case_gives_the_figure_the_tune_measured(name, plant_fmu):
    """A rerun of the committed file gives its expected_max_abs_ef (the tune's measurement, rounded
    to 1e-4 N when written); 2e-4 N allows that rounding and last-bit differences of the plant."""
    s = load_scenario(TUNED / f"{name}.toml", [f"plant.fmu={plant_fmu}"])
    with Engine(jobs=1) as e:
        m = next(e.run_many([RunSpec(s, name, keep_samples=False)])).metrics
    assert m["status"] == "complete"
    assert m["max_abs_ef"] == pytest.approx(s.expected_max_abs_ef, abs=2e-4)
    assert m["rms_ef"] == pytest.approx(s.expected_rms_ef, abs=2e-4)
    camp = json.loads((TUNED / "campaign.json").read_text())["cases"][name]
    assert m["max_abs_ef"] == pytest.approx(camp["tuned"]["max_abs_ef"], abs=2e-4)


def test_unseen_profiles_load_and_say_what_they_stand_for():
    files = sorted((TUNED / "unseen").glob("*.toml"))
    assert [f.stem for f in files] == ["unseen_chirp_fd", "unseen_inclined_wall", "unseen_ke_step"]
    step = load_scenario(TUNED / "unseen" / "unseen_ke_step.toml")
    assert step.environment.k_e.value(0.2999) == 40000.0 and step.environment.k_e.value(0.302) == 15000.0
    chirp = load_scenario(TUNED / "unseen" / "unseen_chirp_fd.toml").references.f_d
    assert max(abs(chirp.value(0.15 + i * 1e-3) - 25.0) for i in range(450)) == pytest.approx(3.0, abs=0.01)


def test_4_4_chatter_goes_with_the_control_period(plant_fmu):
    """docs/tuning.md: the tuned 4.4 with the robust term (46) chatters at h = 1 ms (5.2 N) and tracks
    within 0.013 N at h = 0.1 ms, the gains unchanged. A chattering limit cycle is sensitive to the
    last bits (its RMS moved by 3 mN when the profile code changed), so the test asserts the two
    regimes, an order of magnitude either side of the paper's 0.1 N, not the digits."""
    f = TUNED / "4.4_robust4_nb3.toml"
    specs = [RunSpec(load_scenario(f, [f"plant.fmu={plant_fmu}", f"run.step={h!r}"]), str(h), False)
             for h in (1e-3, 1e-4)]
    with Engine(jobs=1) as e:
        m = {o.label: o.metrics for o in e.run_many(specs)}
    assert m["0.001"]["status"] == "complete" and m["0.001"]["max_abs_ef"] > 1.0
    assert m["0.0001"]["status"] == "complete" and m["0.0001"]["max_abs_ef"] < 0.05


@pytest.mark.parametrize("name", ["4.2.1_case1", "4.2.4_case4"])
def test_retuned_sets_hold_to_3_s_and_at_the_perturbed_walls(name, plant_fmu):
    """Issue 21: the per-case sets that diverged after the 0.6 s window were retuned with --hold 3
    --perturb environment.k_e=x0.8,x1.2. Rerun to 3 s, as given and with every term of k_e(t) scaled
    by 0.8 and 1.2, each stays below 0.1 N and gives the figure hold.json (scripts/check_hold.py)
    recorded; 1e-6 N allows last-bit differences of another build of the plant in a run that does
    not chatter (the figures are 0.01-0.03 N)."""
    from fatcosim.studies.tune import parse_perturb
    f = TUNED / f"{name}.toml"
    base = load_scenario(f, [f"plant.fmu={plant_fmu}"])
    conds = {"as given": []}
    for p in parse_perturb("environment.k_e=x0.8,x1.2"):
        conds[p.label] = [p.set_for(base)]
    specs = [RunSpec(load_scenario(f, [f"plant.fmu={plant_fmu}", "run.stop_time=3.0"] + extra), label, False)
             for label, extra in conds.items()]
    with Engine(scheduler="inline") as e:
        got = {o.label: o.metrics for o in e.run_many(specs)}
    recorded = {r["condition"]: r for r in
                json.loads((TUNED / "hold.json").read_text())["files"][f"scenarios/tuned/{name}.toml"]["rows"]}
    for label, m in got.items():
        assert m["status"] == "complete" and m["max_abs_ef"] < 0.1, (label, m["status"], m["max_abs_ef"])
        assert m["max_abs_ef"] == pytest.approx(recorded[label]["max_abs_ef"], abs=1e-6)
    assert "# verdict: holds 0.1 N" in f.read_text()


def test_sets_that_do_not_hold_say_so():
    """Every tuned file records its hold check; the verdict and the description agree with hold.json."""
    files = json.loads((TUNED / "hold.json").read_text())["files"]
    assert len(files) == 59  # 20 per case, 19 robust, 20 robust_all
    for rel, v in files.items():
        text = (ROOT / rel).read_text()
        rows = {r["condition"]: r for r in v["rows"]}
        holds = all(rows[c]["status"] == "complete" and rows[c]["max_abs_ef"] < 0.1
                    for c in ("as given", "environment.k_e=x0.8", "environment.k_e=x1.2"))
        assert "# hold check" in text, rel
        assert ("# verdict: holds 0.1 N" in text) == holds, rel
        marked = "[does not hold past 0.6 s or at k_e x0.8 / x1.2" in load_scenario(ROOT / rel).description
        never = Path(rel).stem in ("4.2.2_case2_f65", "4.2.3_case3", "4.4_robust4_nb3")
        assert marked == (not holds and not never), rel
