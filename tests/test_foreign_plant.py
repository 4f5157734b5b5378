"""Issue 11: every misuse of a plant from another tool gets a message that says what to do.

The plant is the PythonFMU finger of tests/pythonfmu_plant (other names, angles in degrees,
the reaction force -f_e, its own wall) with the mapping of
scenarios/examples/4.1_ke40k_pythonfmu.toml, broken one piece at a time.
"""
from __future__ import annotations

import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from fatcosim.cli import main, summary_lines
from fatcosim.engine.master import run_scenario
from fatcosim.engine.results import save_run
from fatcosim.plant.fmu import FMUPlant, PlantError
from fatcosim.plant.environment import env_parameters
from fatcosim.scenario.schema import (ScenarioError, dumps_toml, load_scenario, scenario_from_dict,
                                      scenario_to_dict)
from fatcosim.studies import plots
from fatcosim.studies.report import verdict

ROOT = Path(__file__).resolve().parents[1]
KE40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
PY_SCENARIO = ROOT / "scenarios" / "examples" / "4.1_ke40k_pythonfmu.toml"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmu_edit import rewrite_model_description  # noqa: E402

pytest.importorskip("pythonfmu")

DEG = math.pi / 180
ANGLES_AS_IS = ['plant.variables.q1="angle_1"', 'plant.variables.q2="angle_2"',
                'plant.variables.dq1="rate_1"', 'plant.variables.dq2="rate_2"']


def py(py_plants, *overrides, stop=None):
    sets = [f"plant.fmu={py_plants['finger']}", *overrides]
    if stop is not None:
        sets.append(f"run.stop_time={stop}")
    return load_scenario(PY_SCENARIO, sets)


@pytest.fixture(scope="module")
def wrong_sign(py_plants):
    """f_e mapped without factor = -1: the run the issue calls the worst."""
    return run_scenario(py(py_plants, 'plant.variables.f_e="tip_force"'))


# --------------------------------------------------------------------------- sanity warnings


def test_wrong_sign_is_never_silent(wrong_sign, tmp_path):
    r = wrong_sign
    m = r.metrics
    # what the issue found: "stable yes", no contact, every metric "-"; since issue 23 a run
    # that asks for force and never touches the wall is not stable (bounded, not plausible)
    assert m["t_contact"] is None and m["max_abs_ef"] is None
    assert m["status"] == "complete" and not m["stable"]
    assert m["reason"].startswith("implausible: no contact in the whole run")
    # now: the reaction force shows as f_e < 0 (the plant's f_e peaks near 0.92 N at this
    # wall; the tip never leaves it once it is there: 135 of 601 samples)
    f = r.columns["f_e"]
    assert f.min() == pytest.approx(-0.921, abs=1e-3) and np.all(f <= 0)
    w = m["warnings"]
    assert w[0] == (f"f_e was negative in {np.count_nonzero(f < -1e-6)} of 601 samples (down to "
                    f"{f.min():.4g} N at t = {r.columns['time'][np.argmin(f)]:.6g} s) and positive "
                    "in 0: the contract's f_e is the force the finger exerts on the wall (>= 0 in "
                    "contact). If the plant reports the wall's force on the finger, negate it: "
                    '[plant.variables] f_e = {name = "tip_force", factor = -1}')
    assert w[1].startswith("no contact in the whole run (f_e never rose above 0), although "
                           "references.f_d reaches 25 N (at t = 0.13 s)")
    assert len(w) == 2
    # in the summary, in metrics.json, in the report's verdict
    assert [line.split(None, 1)[1] for line in summary_lines(m) if line.split()[0] == "WARNING"] == w
    from fatcosim.cli import quiet_line
    assert "[2 WARNINGS: see metrics.json]" in quiet_line(m)
    folder = save_run(r, load_scenario(PY_SCENARIO), tmp_path, plots=False)
    assert json.loads((folder / "metrics.json").read_text())["warnings"] == w
    assert verdict(m).endswith("".join(f"; WARNING: {x}" for x in w))


def test_the_suggested_fix_removes_the_warning(py_plants):
    # factor = -1 as the warning says: the example scenario, no warning, the paper's figure
    m = run_scenario(py(py_plants)).metrics
    assert m["stable"] and m["warnings"] == []
    assert m["max_abs_ef"] == pytest.approx(0.0920, abs=1e-4)


def test_degrees_without_conversion_are_named(py_plants):
    m = run_scenario(py(py_plants, *ANGLES_AS_IS)).metrics
    # what the issue found: a position-limit stop with no word about units
    assert not m["stable"] and m["reason"].startswith("position error exceeds")
    (w,) = m["warnings"]
    assert w.startswith("the joint angles look like degrees (|q| reaches ")
    assert "the tip (x, y) matches the controller's kinematics only when the angles are read " \
           "as degrees" in w
    assert w.endswith("map angle_1, angle_2 (and the rates) with factor = 0.017453292519943295 "
                      "in [plant.variables]")


def test_kinematics_mismatch_is_a_warning_with_its_size(py_plants):
    m = run_scenario(py(py_plants, "controller.kinematics.l1=0.046")).metrics
    (w,) = m["warnings"]
    assert w.startswith("controller.kinematics.l1 = 0.046 m, but the plant's link_1 is 0.045 "
                        "(on the samples: the plant's tip (x, y) is up to ")
    # |dX| from a 1 mm longer link 1: exactly 1 mm along link 1's direction
    mm = float(w.split("is up to ")[1].split(" mm")[0])
    assert mm == pytest.approx(1.0, abs=1e-3)


def test_no_contact_with_positive_f_d(py_plants):
    # the wall moved out of reach (the plant's own profile, through [plant.parameters])
    s = py(py_plants, "plant.parameters.wall_x_offset=0.07", stop=0.3)
    data = scenario_to_dict(s)
    data["plant"]["parameter_names"] = {k: v for k, v in data["plant"]["parameter_names"].items()
                                        if not k.startswith(("xe_", "ke_"))}
    del data["environment"]
    m = run_scenario(scenario_from_dict(data, source=PY_SCENARIO)).metrics
    assert m["t_contact"] is None
    assert m["warnings"] == ["no contact in the whole run (f_e never rose above 0), although "
                             "references.f_d reaches 25 N (at t = 0.13 s): the finger never "
                             "pressed on the wall. Check the wall ([environment], or the plant's "
                             "own), x_d, and the sign of f_e"]


# --------------------------------------------------------------------------- the environment


def test_environment_may_be_left_out_for_a_plant_with_its_own_wall(py_plants):
    data = scenario_to_dict(py(py_plants, stop=0.2))
    data["plant"]["parameter_names"] = {"l1": "link_1", "l2": "link_2"}
    del data["environment"]
    s = scenario_from_dict(data)
    assert s.environment is None and env_parameters(s) == {}
    m = run_scenario(s).metrics
    assert m["stable"] and m["plant_environment"] == "plant's own" and m["warnings"] == []
    assert m["plant_notes"] == ["the scenario has no [environment] and the FMU none of the "
                                "environment parameters (xe_*, ke_*): the wall is the plant's own"]
    assert "environment" not in scenario_to_dict(s)  # and it stays out of scenario.toml


def test_environment_still_required_for_a_plant_that_takes_it(plant_fmu):
    data = scenario_to_dict(load_scenario(KE40K))
    del data["environment"]
    s = scenario_from_dict(data)
    with pytest.raises(PlantError) as info:
        run_scenario(s, fmu=plant_fmu)
    (p,) = info.value.problems
    from fmpy import read_model_description
    env = [v.name for v in read_model_description(str(plant_fmu)).modelVariables
           if v.causality == "parameter" and v.name.startswith(("xe_", "ke_"))]
    assert p == (f"the FMU has environment parameters ({len(env)}: {', '.join(env[:3])}, ...) but "
                 "the scenario has no [environment]: add [environment] with x_e and k_e "
                 "(docs/scenarios.md)")


def test_half_a_wall_names_both_fixes(py_plants):
    s = py(py_plants)
    names = {k: v for k, v in s.plant.parameter_names.items() if k != "xe_offset" and k != "ke_t"}
    with pytest.raises(PlantError) as info:
        FMUPlant(s.plant.fmu, variables=s.plant.variables, parameter_names=names,
                 environment=env_parameters(s))
    (p,) = info.value.problems
    assert p == ("the FMU has some of the environment parameters but not xe_offset (all or none "
                 "are needed: a long or pchip table needs xe_table_file/ke_table_file, sines and "
                 "chirps their own parameters, docs/plant.md). Map the missing ones in "
                 "[plant.parameter_names], or map none of them (and leave out [environment]) to "
                 "let the plant use its own wall")


def test_plant_parameters_reach_the_foreign_plant(py_plants):
    # the plant's own parameters by its own names, through [plant.parameters]
    s = py(py_plants, "plant.parameters.wall_damping=0.5", stop=0.01)
    with FMUPlant(s.plant.fmu, s.plant.parameters, variables=s.plant.variables,
                  parameter_names=s.plant.parameter_names, environment=env_parameters(s)) as p:
        assert p.parameters["wall_damping"] == 0.5


# --------------------------------------------------------------------------- plant.fmu paths


def test_plant_fmu_is_relative_to_the_scenario_file(py_plants, tmp_path, monkeypatch):
    folder = tmp_path / "study"
    (folder / "plants").mkdir(parents=True)
    shutil.copy(py_plants["finger"], folder / "plants" / "finger.fmu")
    text = PY_SCENARIO.read_text().replace('fmu = "../../fmus/FingerPlantPy.fmu"',
                                           'fmu = "plants/finger.fmu"')
    (folder / "s.toml").write_text(text)
    monkeypatch.chdir(tmp_path)  # somewhere else
    s = load_scenario("study/s.toml", ["run.stop_time=0.01"])
    assert s.plant.fmu == folder / "plants" / "finger.fmu"
    assert run_scenario(s).metrics["stable"]
    # from --set, a relative path is the current directory's
    s = load_scenario("study/s.toml", ["plant.fmu=study/plants/finger.fmu"])
    assert s.plant.fmu == folder / "plants" / "finger.fmu"
    # the scenario as run (results/<name>/scenario.toml) names the same file from anywhere
    again = tmp_path / "elsewhere.toml"
    again.write_text(dumps_toml(scenario_to_dict(s)))
    assert load_scenario(again).plant.fmu == s.plant.fmu


def test_the_example_scenario_names_the_fmu_beside_the_repository():
    assert load_scenario(PY_SCENARIO).plant.fmu == ROOT / "fmus" / "FingerPlantPy.fmu"


def test_missing_foreign_fmu_gets_no_build_hint(tmp_path, capsys):
    assert main(["run", str(PY_SCENARIO), "--set", f"plant.fmu={tmp_path}/nope.fmu", "--quiet",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no such FMU file (plant.fmu of " in err
    assert "a relative path in a scenario file is taken from the scenario file's folder, one " \
           "given with --set from the current directory)" in err
    assert "fatcosim build" not in err


def test_missing_default_fmu_gets_the_build_hint(monkeypatch, tmp_path):
    from fatcosim.plant import build
    monkeypatch.setattr(build, "DEFAULT_FMU", tmp_path / "FingerPlant.fmu")
    with pytest.raises(PlantError, match=r"no such FMU file \(run `fatcosim build` to make it\)"):
        FMUPlant(tmp_path / "FingerPlant.fmu")


# --------------------------------------------------------------------------- FMI versions


@pytest.mark.parametrize("version, message", [
    ("1.0", "FMI 1.0 is not supported: fatcosim runs FMI 2.0 and 3.0 FMUs (co-simulation, or FMI "
            "2.0 Model Exchange); export the plant from its tool as FMI 2.0 (or 3.0)"),
    ("4.0", "fmiVersion '4.0' is not an FMI version fatcosim knows (it runs FMI 2.0 and 3.0)"),
])
def test_other_fmi_versions_are_refused_clearly(py_plants, tmp_path, version, message):
    fmu = rewrite_model_description(py_plants["finger"], tmp_path / f"v{version}.fmu",
                                    lambda x: x.replace('fmiVersion="2.0"', f'fmiVersion="{version}"'))
    with pytest.raises(PlantError) as info:
        FMUPlant(fmu)
    assert str(info.value) == f"{fmu}: {message}"


def test_not_an_fmu(tmp_path):
    bad = tmp_path / "x.fmu"
    bad.write_text("hello")
    with pytest.raises(PlantError, match=r"not a readable FMU: File is not a zip file"):
        FMUPlant(bad)


# --------------------------------------------------------------------------- the plot


def test_position_plot_says_when_x_e_is_missing(py_plants, tmp_path):
    data = scenario_to_dict(py(py_plants, stop=0.05))
    del data["plant"]["variables"]["x_e"], data["plant"]["variables"]["k_e"]
    r = run_scenario(scenario_from_dict(data))
    assert np.all(np.isnan(r.columns["x_e"]))
    fig = plots.position_figure(r.columns)
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "x [m]", "x_d (free space) [m]", "x_e (true): not available,\nthe plant has no x_e output"]


@pytest.mark.slow
def test_report_verdict_carries_the_warning(py_plants, tmp_path):
    import io
    from fatcosim.studies.report import generate_report
    text = PY_SCENARIO.read_text().replace('fmu = "../../fmus/FingerPlantPy.fmu"',
                                           f'fmu = "{py_plants["finger"]}"').replace(
        'f_e = {name = "tip_force", factor = -1.0}', 'f_e = "tip_force"').replace(
        "stop_time = 0.6", "stop_time = 0.2")
    (tmp_path / "s.toml").write_text(text)
    # the wrong sign never touches the wall: not stable (implausible: no contact), exit 1 (issue 23)
    assert generate_report([tmp_path / "s.toml"], tmp_path / "rep", 1, stream=io.StringIO()).failed == 1
    report = (tmp_path / "rep" / "report.md").read_text()
    row = next(line for line in report.splitlines() if line.startswith("| `4.1_ke40k_pythonfmu`"))
    assert "WARNING: f_e was negative in" in row and "factor = -1}" in row
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert "; WARNING: no contact in the whole run" in json.dumps(summary)
