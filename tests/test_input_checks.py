"""Input that passed but should not, or failed late (issue 19, item 9): each refused before
anything runs, with exit status 2 and one line naming the file, key or option."""
from __future__ import annotations

from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.scenario.schema import ScenarioError, load_scenario
from fatcosim.studies import sweep as sweep_mod
from fatcosim.studies.space import count_values
from fatcosim.studies.sweep import MAX_POINTS, SweepError, count_points, plan_points

ROOT = Path(__file__).resolve().parents[1]
KE40 = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
SHORT = "run.stop_time=0.01"


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("error: ") and "Traceback" not in err
    return err


# --------------------------------------------------------------------------- scenario files


def test_an_empty_table_is_refused():
    with pytest.raises(ScenarioError) as info:
        load_scenario(KE40, ["references.f_d.table=[]"])
    assert str(info.value) == (f"{KE40}: references.f_d.table: is empty, and no offset, amplitude, sines or "
                               "chirp is given: the profile would be 0 throughout; give rows [t, v] or an "
                               "offset (from --set)")


def test_an_empty_table_beside_an_offset_is_a_constant_profile():
    """What scenario.toml files are written with (table = [] and the offset), read back."""
    s = load_scenario(KE40, ["references.f_d.table=[]", "references.f_d.offset=2.5"])
    assert s.references.f_d.eval(0.3)[0] == 2.5
    s = load_scenario(KE40, ["environment.x_e.table=[]"])  # the file's x_e has an offset
    assert s.environment.x_e.offset == 0.0375


@pytest.mark.parametrize("start", ["-5", "-1e-9"])
def test_a_negative_start_time_is_refused(start):
    with pytest.raises(ScenarioError) as info:
        load_scenario(KE40, [f"run.start_time={start}"])
    assert str(info.value).startswith(f"{KE40}: run.start_time: must be >= 0, got ")


def test_a_positive_start_time_is_still_accepted():
    s = load_scenario(KE40, ["run.start_time=0.1"])
    assert s.run.start_time == 0.1 and s.run.n_steps == round((s.run.stop_time - 0.1) / s.run.step)


# --------------------------------------------------------------------------- plant parameters


@pytest.mark.parametrize("value", ["0", "-1", "1e-13"])
def test_h_int_outside_the_fmus_declared_bounds_is_refused_before_the_run(value, plant_fmu, tmp_path, capsys):
    rc = main(["run", str(KE40), "--set", SHORT, "--set", f"plant.fmu={plant_fmu}",
               "--set", f"plant.parameters.h_int={value}", "--out", str(tmp_path / "o")])
    err = _one_error_line(capsys)
    assert rc == 2
    assert str(KE40) in err and f"parameter h_int = {value} is outside the FMU's bounds [1e-12, inf]" in err
    assert not (tmp_path / "o").exists()  # nothing ran


def test_h_int_inside_the_bounds_runs(plant_fmu, tmp_path, capsys):
    rc = main(["run", str(KE40), "--set", SHORT, "--set", f"plant.fmu={plant_fmu}", "--quiet",
               "--set", "plant.parameters.h_int=1e-5", "--out", str(tmp_path / "o")])
    assert rc == 0


def test_one_plant_problem_is_one_line(plant_fmu, tmp_path, capsys):
    """On main a single contract problem (here a misspelt parameter) printed a header line and
    the problem on a second line."""
    rc = main(["run", str(KE40), "--set", SHORT, "--set", f"plant.fmu={plant_fmu}",
               "--set", "plant.parameters.h_itn=1e-4", "--out", str(tmp_path / "o")])
    err = _one_error_line(capsys)
    assert rc == 2 and "parameter h_itn: no such variable" in err and str(KE40) in err


# --------------------------------------------------------------------------- --jobs


@pytest.mark.parametrize("jobs", ["0", "-3"])
@pytest.mark.parametrize("command", [
    ["report", str(KE40)],
    ["sweep", str(KE40), "--grid", "controller.k_f=10,20"],
    ["tune", str(KE40), "--param", "controller.k_f=10:30", "--param", "controller.adaptation.Q1=1:3"],
    ["baselines", str(ROOT / "scenarios" / "baselines")],
])
def test_jobs_below_one_is_refused_by_every_command_that_has_it(command, jobs, tmp_path, capsys):
    rc = main(command + ["--jobs", jobs, "--out", str(tmp_path / "o")])
    assert rc == 2
    assert _one_error_line(capsys) == f"error: --jobs must be >= 1, got {jobs}"
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- sweep size


def test_count_values_counts_commas_outside_brackets():
    assert count_values("k=1,2,3") == 3 == len(sweep_mod.parse_grid("k=1,2,3")[1])
    assert count_values("k=[1, 2],[3, 4]") == 2 == len(sweep_mod.parse_grid("k=[1, 2],[3, 4]")[1])
    assert count_points([2000, 2000]) == 4_000_000 and count_points([3], 5) == 15


def test_a_four_million_point_grid_is_counted_not_built(monkeypatch):
    axis = ",".join(str(i) for i in range(2000))

    def never(*a, **k):  # the values are not parsed, nor the product built, before the count
        raise AssertionError("parse_grid called before the points were counted")
    monkeypatch.setattr(sweep_mod, "parse_grid", never)
    with pytest.raises(SweepError) as info:
        plan_points([f"controller.k_f={axis}", f"controller.adaptation.Q1={axis}"])
    assert str(info.value).startswith(
        "4,000,000 points (controller.k_f (2,000 values) x controller.adaptation.Q1 (2,000 values)), more "
        f"than the limit of {MAX_POINTS:,}")
    with pytest.raises(SweepError, match=r"^200,000 points \(200,000 samples\)"):
        plan_points(randoms=["controller.k_f=1:2"], samples=200_000)


def test_the_limit_is_the_documented_one_and_can_be_raised():
    axis = ",".join(str(i) for i in range(1, 318))  # 317^2 = 100,489 > 100,000
    with pytest.raises(SweepError, match="100,489 points"):
        plan_points([f"controller.k_f={axis}", f"controller.adaptation.Q1={axis}"])
    points, _ = plan_points([f"controller.k_f={axis}", f"controller.adaptation.Q1={axis}"], max_points=100_489)
    assert len(points) == 100_489
    assert MAX_POINTS == 100_000
    with pytest.raises(SweepError, match="--samples must be >= 1, got 0"):
        plan_points(randoms=["controller.k_f=1:2"], samples=0)


def test_sweep_cli_refuses_and_max_points_lets_it_plan(tmp_path, capsys):
    axis = ",".join(str(i) for i in range(1, 2001))
    rc = main(["sweep", str(KE40), "--grid", f"controller.k_f={axis}", "--grid", f"controller.adaptation.Q1={axis}",
               "--out", str(tmp_path / "o")])
    assert rc == 2 and "4,000,000 points" in _one_error_line(capsys)
    rc = main(["sweep", str(KE40), "--grid", "controller.k_f=1,2,3", "--max-points", "2",
               "--out", str(tmp_path / "o")])
    assert rc == 2 and "3 points (controller.k_f (3 values)), more than the limit of 2" in _one_error_line(capsys)


def test_a_sweep_of_h_int_refuses_the_values_outside_the_fmus_bounds(plant_fmu, tmp_path, capsys):
    rc = main(["sweep", str(KE40), "--grid", "plant.parameters.h_int=1e-4,0", "--set", SHORT,
               "--set", f"plant.fmu={plant_fmu}", "--out", str(tmp_path / "o"), "--jobs", "1"])
    err = _one_error_line(capsys)
    assert rc == 2 and "parameter h_int = 0 is outside the FMU's bounds [1e-12, inf]" in err
    assert not (tmp_path / "o").exists()
