"""Tests for fatcosim.scenario.schema: loading, validation messages, overrides, round trip."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import pytest

from fatcosim.plant.environment import env_parameters
from fatcosim.scenario.profiles import MAX_TABLE_ROWS, Profile, Quintic
from fatcosim.scenario.schema import (
    AdaptationConfig,
    Kinematics,
    RobustConfig,
    Scenario,
    ScenarioError,
    dumps_toml,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
)

REPO = Path(__file__).resolve().parents[1]

FULL = """\
name = "full"
description = "every key"
paper_claim = "max |e_f| < 0.1 N"
expected_max_abs_ef = 0.092
expected_rms_ef = 0.059
expected_max_abs_ey = 0.00099

[run]
stop_time = 0.6
step = 1e-3
start_time = 0.0
t_eval = 0.2
max_force = 500.0
max_torque = 50
max_position_error = 0.02

[plant]
fmu = "other/Plant.fmu"
[plant.parameters]
h_int = 1e-4
use_tip_start = true
l1 = 0.05
"q1_0" = 1

[environment.x_e]
offset = 0.0375
amplitude = 0.004
period = 0.6666666666666666
phase = 0.0833

[environment.k_e]
kind = "profile"
table = [[0.15, 40000.0], [0.25, 10000.0], [0.35, 10000.0], [0.45, 60000.0]]

[references.x_d]
kind = "quintic"
v0 = 0.034
v1 = 0.040
t0 = 0.0
t1 = 0.15

[references.y_d]
offset = 0.0325
amplitude = 0.0075
period = 1.2
phase = 0.3
start = 0.01

[references.f_d]
table = [[0.0, 0.0], [0.08, 0.0], [0.13, 25.0]]

[controller]
variant = "varying_stiffness"
n_basis = 3
basis_period = 2.5
k_e_guess = 50000.0
x_e_guess = 0.042
K  = [4.2, 0.5]
K1 = [0.01, 0.03]
K2 = [0.02, 0.01]
K3 = [7, 3]
B_d = [1270.0, 110.0]
K_d = [3000.0, 3000.0]
M_d = [2.0, 1.0]
k_f = 30.0
dz = [1.0, 1.0]
free_space_root = ["fast", "slow"]

[controller.adaptation]
Q1 = 30.0
Q2 = 0.3
Q3 = 3.0
Q4 = 0.3
Q6 = 0.3
Q6v = 0.4
Q7v = 0.5
sigma = 0.01

[controller.robust]
delta = 50.0
function = "sgn"
delta_ef = 0.05

[controller.kinematics]
l2 = 0.036
"""

MINIMAL = """\
name = "minimal"

[run]
stop_time = 0.6
step = 1e-3

[environment.x_e]
offset = 0.0375

[environment.k_e]
offset = 40000.0

[references.x_d]
offset = 0.04

[references.y_d]
offset = 0.03

[references.f_d]
offset = 25.0

[controller]
variant = "constant_stiffness"
k_e_guess = 50000.0
x_e_guess = 0.042
K  = [4.2, 0.5]
K1 = [0.01, 0.03]
K2 = [0.02, 0.01]
K3 = [7.0, 3.0]
B_d = [1270.0, 110.0]
K_d = [3000.0, 3000.0]
k_f = 30.0
dz = [1.0, 1.0]
"""


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def replace(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def error_of(path: Path, overrides=()) -> str:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: ")
    return msg


# --------------------------------------------------------------------------- valid files


def test_full_file_loads_with_right_values(tmp_path):
    path = write(tmp_path, FULL)
    s = load_scenario(path)
    assert isinstance(s, Scenario)
    assert s.source == path
    assert (s.name, s.description, s.paper_claim) == ("full", "every key", "max |e_f| < 0.1 N")
    assert s.expected_max_abs_ef == 0.092 and s.expected_rms_ef == 0.059
    assert s.expected == {"expected_max_abs_ey": 0.00099}

    r = s.run
    assert (r.stop_time, r.step, r.start_time, r.t_eval) == (0.6, 1e-3, 0.0, 0.2)
    assert (r.max_force, r.max_torque, r.max_position_error) == (500.0, 50.0, 0.02)
    assert isinstance(r.max_torque, float)
    assert r.n_steps == 600

    assert s.plant.fmu == path.parent / "other/Plant.fmu"  # relative paths: the file's folder
    assert s.plant.parameters == {"h_int": 1e-4, "use_tip_start": True, "l1": 0.05, "q1_0": 1}

    assert s.environment.x_e == Profile(offset=0.0375, amplitude=0.004,
                                        period=0.6666666666666666, phase=0.0833)
    assert s.environment.k_e.table[1] == (0.25, 10000.0)
    assert s.references.x_d == Quintic(0.034, 0.040, 0.0, 0.15)
    assert s.references.y_d.start == 0.01
    assert s.references.f_d.value(0.105) == pytest.approx(12.5)

    c = s.controller
    assert c.variant == "varying_stiffness"
    assert (c.n_basis, c.basis_period, c.k_e_guess, c.x_e_guess) == (3, 2.5, 50000.0, 0.042)
    assert c.K == (4.2, 0.5) and c.K1 == (0.01, 0.03) and c.K2 == (0.02, 0.01)
    assert c.K3 == (7.0, 3.0) and all(isinstance(x, float) for x in c.K3)
    assert c.B_d == (1270.0, 110.0) and c.K_d == (3000.0, 3000.0) and c.M_d == (2.0, 1.0)
    assert c.k_f == 30.0 and c.dz == (1.0, 1.0)
    assert c.free_space_root == ("fast", "slow")
    assert c.adaptation == AdaptationConfig(30.0, 0.3, 3.0, 0.3, 0.3, 0.4, 0.5, 0.01)
    assert c.robust == RobustConfig(50.0, "sgn", 0.05)
    # l1 from plant.parameters, l2 from [controller.kinematics]
    assert c.kinematics == Kinematics(0.05, 0.036) == (0.05, 0.036)


def test_minimal_file_gets_the_defaults(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    assert s.description == "" and s.paper_claim == ""
    assert s.expected_max_abs_ef is None and s.expected_rms_ef is None and s.expected == {}
    assert (s.run.start_time, s.run.t_eval) == (0.0, 0.15)
    assert (s.run.max_force, s.run.max_torque, s.run.max_position_error) == (1000.0, 100.0, 0.05)
    assert s.plant.fmu is None and s.plant.parameters == {}
    assert s.environment.x_e.start == -math.inf
    c = s.controller
    assert (c.n_basis, c.basis_period, c.M_d) == (11, 2.0, (1.0, 1.0))
    assert c.free_space_root == ("slow", "fast")
    assert c.adaptation == AdaptationConfig()
    assert c.robust == RobustConfig(0.0, "continuous", 0.04)
    assert c.kinematics == (0.045, 0.035)


def test_default_fmu_path_means_the_built_fmu(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL), ["plant.fmu=fmus/FingerPlant.fmu"])
    assert s.plant.fmu is None


@pytest.mark.parametrize("name", ["4.1_ke40k", "4.1_ke10k"])
def test_paper_scenarios_load(name):
    s = load_scenario(REPO / "scenarios" / "paper" / f"{name}.toml")
    ke, ke_guess, q = {"4.1_ke40k": (40000.0, 50000.0, 1.0),
                       "4.1_ke10k": (10000.0, 20000.0, 0.4)}[name]
    assert s.name == name
    assert s.environment.k_e == Profile(offset=ke)
    assert s.environment.x_e.value(0.0833) == pytest.approx(0.0375)
    assert s.controller.k_e_guess == ke_guess
    a = s.controller.adaptation
    for got, base in ((a.Q1, 30.0), (a.Q2, 0.3), (a.Q3, 3.0), (a.Q4, 0.3), (a.Q6, 0.3)):
        assert got == pytest.approx(base * q)
    assert s.run.n_steps == 600
    assert s.references.f_d.value(0.2) == 25.0
    # y_d = 0.025 + 0.015 (1 - cos(pi t / 0.6)) / 2
    for t in (0.0, 0.17, 0.6):
        want = 0.025 + 0.015 * (1 - math.cos(math.pi * t / 0.6)) / 2
        assert s.references.y_d.value(t) == pytest.approx(want, abs=1e-15)


# --------------------------------------------------------------------------- errors


def test_error_is_a_value_error_with_fields(tmp_path):
    path = write(tmp_path, replace(MINIMAL, "k_f = 30.0", "k_f = -3.0"))
    with pytest.raises(ValueError) as info:
        load_scenario(path)
    err = info.value
    assert isinstance(err, ScenarioError)
    assert str(err) == f"{path}: controller.k_f: must be >= 0, got -3.0"
    assert (err.key, err.from_set) == ("controller.k_f", False)


def test_unknown_key_lists_allowed(tmp_path):
    path = write(tmp_path, replace(MINIMAL, "k_f = 30.0", "k_f = 30.0\nkf = 3.0"))
    msg = error_of(path)
    assert re.fullmatch(re.escape(f"{path}: controller.kf: unknown key; did you mean 'k_f'? "
                                  "allowed: ") + ".*k_f.*", msg)
    path = write(tmp_path, MINIMAL + "\n[controller.robust]\ndelta = 1.0\nfunc = 'sgn'\n")
    assert "controller.robust.func: unknown key; allowed: delta, function, delta_ef" in error_of(
        path)
    path = write(tmp_path, "bogus = 1\n" + MINIMAL)
    assert "s.toml: bogus: unknown key; allowed: name," in error_of(path)


@pytest.mark.parametrize("old, new, key, hint", [
    ("k_f = 30.0", "k_f = 30.0\nK_f = 3.0", "controller.K_f", "k_f"),        # case only
    ("k_f = 30.0", "k_f = 30.0\nn_basi = 3", "controller.n_basi", "n_basis"),  # one letter missing
    ("k_f = 30.0", "k_f = 30.0\nimplementation = 'fmuu'", "controller.implementation", "fmu"),
    ("k_f = 30.0", "k_f = 30.0\nlaw = 'Fat'", "controller.law", "fat"),
])
def test_a_misspelt_key_or_choice_gets_the_closest_name(tmp_path, old, new, key, hint):
    msg = error_of(write(tmp_path, replace(MINIMAL, old, new)))
    assert msg.startswith(f"{tmp_path / 's.toml'}: {key}: ")
    assert f"did you mean {hint!r}?" in msg


def test_an_unrelated_key_gets_no_guess(tmp_path):
    msg = error_of(write(tmp_path, replace(MINIMAL, "k_f = 30.0", "k_f = 30.0\nbogus = 1")))
    assert "unknown key; allowed: " in msg and "did you mean" not in msg


@pytest.mark.parametrize("old, new, match", [
    ("k_f = 30.0", 'k_f = "30"', r"controller\.k_f: expected a number, got string \"30\"$"),
    ("k_f = 30.0", "k_f = true", r"controller\.k_f: expected a number, got boolean true$"),
    ("K3 = [7.0, 3.0]", "K3 = [7.0, false]",
     r"controller\.K3: element 1 expected a number, got boolean false$"),
    ("K3 = [7.0, 3.0]", "K3 = [7.0, 3.0, 1.0]",
     r"controller\.K3: expected an array of 2 numbers \[x, y\], got array of 3$"),
    ("K3 = [7.0, 3.0]", "K3 = 7.0", r"controller\.K3: expected an array of 2 numbers"),
    ('variant = "constant_stiffness"', "variant = 1",
     r"controller\.variant: expected a string, got integer 1$"),
    ('variant = "constant_stiffness"', 'variant = "constant"',
     r"controller\.variant: must be one of 'constant_stiffness', 'varying_stiffness'"),
    ("k_f = 30.0", "k_f = 30.0\nn_basis = 3.0",
     r"controller\.n_basis: expected an integer, got float 3\.0$"),
    ('name = "minimal"', "name = 4", r"name: expected a string, got integer 4$"),
    ("[references.f_d]\noffset = 25.0", "[references]\nf_d = 25.0",
     r"references\.f_d: expected a table, got float 25\.0$"),
])
def test_wrong_type(tmp_path, old, new, match):
    path = write(tmp_path, replace(MINIMAL, old, new))
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: ") + match):
        load_scenario(path)


def test_int_accepted_where_float_expected(tmp_path):
    s = load_scenario(write(tmp_path, replace(MINIMAL, "k_f = 30.0", "k_f = 30")))
    assert s.controller.k_f == 30.0 and isinstance(s.controller.k_f, float)


@pytest.mark.parametrize("old, new, key", [
    ('name = "minimal"\n', "", "name: required key missing"),
    ("step = 1e-3\n", "", "run.step: required key missing"),
    ("k_f = 30.0\n", "", "controller.k_f: required key missing"),
    ('variant = "constant_stiffness"\n', "", "controller.variant: required key missing"),
    ("dz = [1.0, 1.0]\n", "", "controller.dz: required key missing"),
    ("[references.y_d]\noffset = 0.03\n", "", "references.y_d: required key missing"),
    ("[run]\nstop_time = 0.6\nstep = 1e-3\n", "", "run: required table missing"),
])
def test_missing_required(tmp_path, old, new, key):
    path = write(tmp_path, replace(MINIMAL, old, new))
    with pytest.raises(ScenarioError, match="^" + re.escape(f"{path}: {key}") + "$"):
        load_scenario(path)


@pytest.mark.parametrize("override, match", [
    ("controller.k_f=-3", r"controller\.k_f: must be >= 0, got -3\.0"),
    ("controller.k_e_guess=0", r"controller\.k_e_guess: must be > 0, got 0\.0"),
    ("controller.B_d=[1270, 0]", r"controller\.B_d: element 1 must be > 0, got 0\.0"),
    ("controller.K=[-1, 0]", r"controller\.K: element 0 must be >= 0, got -1\.0"),
    ("controller.n_basis=0", r"controller\.n_basis: must be in 1\.\.101, got 0"),
    ("controller.n_basis=102", r"controller\.n_basis: must be in 1\.\.101, got 102"),
    ("controller.basis_period=0", r"controller\.basis_period: must be > 0"),
    ("controller.free_space_root=['slow', 'medium']", r"controller\.free_space_root: expected"),
    ("controller.adaptation.Q1=-1", r"controller\.adaptation\.Q1: must be >= 0"),
    ("controller.robust.function='smooth'", r"controller\.robust\.function: must be one of"),
    ("controller.robust.delta_ef=0", r"controller\.robust\.delta_ef: must be > 0"),
    ("controller.kinematics.l1=0", r"controller\.kinematics\.l1: must be > 0"),
    ("plant.parameters.l2=-1", r"plant\.parameters\.l2: must be > 0"),
    ("run.stop_time=0", r"run\.stop_time: must be > 0"),
    ("run.step=0", r"run\.step: must be > 0"),
    ("run.step=1.0", r"run\.step: must be <= 0\.6"),
    ("run.step=7e-4", r"run\.step: must divide stop_time - start_time = 0\.6 into a whole"),
    ("run.start_time=0.6", r"run\.start_time: must be < 0\.6"),
    ("run.max_force=0", r"run\.max_force: must be > 0"),
    ("run.max_torque=-1", r"run\.max_torque: must be > 0"),
    ("run.max_position_error=0", r"run\.max_position_error: must be > 0"),
    ("references.y_d.period=0", r"references\.y_d\.period: must be > 0"),
    ("references.x_d.offset=nan", r"references\.x_d\.offset: must be finite, got nan"),
    ("expected_rms_ef=-1", r"expected_rms_ef: must be >= 0"),
    ("name='a/b'", r"name: must be usable as a folder name"),
    ("plant.parameters.h_int='x'", r"plant\.parameters\.h_int: expected a number or boolean"),
    ("plant.parameters.xe_offset=1", r"plant\.parameters\.xe_offset: the environment parameters"),
    ("references.f_d.table=[[0, 0], [-1, 1]]",
     r"references\.f_d\.table\[1\]: times must not decrease"),
    ("references.f_d.table=[[0, 0], [0, 1], [0, 2]]",
     r"references\.f_d\.table\[2\]: a third row at t = 0"),
    ("references.f_d.table=[[0, 0, 1]]", r"references\.f_d\.table\[0\]: expected a row"),
    ("references.x_d={kind='quintic', v0=0.0, v1=1.0, t0=0.2, t1=0.1}",
     r"references\.x_d\.t1: must be > 0\.2, got 0\.1"),
    ("environment.x_e.kind='quintic'", r"environment\.x_e\.kind: must be one of 'profile', got"),
    ("environment.k_e.start=0.1", r"environment\.k_e\.start: not allowed for the environment"),
])
def test_out_of_range_and_from_set(tmp_path, override, match):
    path = write(tmp_path, MINIMAL)
    msg = error_of(path, [override])
    assert re.search(re.escape(f"{path}: ") + match, msg), msg
    assert msg.endswith(" (from --set)")


def test_out_of_range_in_file_has_no_from_set(tmp_path):
    path = write(tmp_path, replace(MINIMAL, "step = 1e-3", "step = 7e-4"))
    msg = error_of(path)
    assert msg.startswith(f"{path}: run.step: must divide") and "--set" not in msg


def test_environment_tables_longer_than_the_scalar_rows_go_as_a_file(tmp_path):
    """Issue 15: the 16-row limit is gone; a longer table is sent as ke_table_file."""
    rows = ", ".join(f"[{i}.0, 1.0]" for i in range(MAX_TABLE_ROWS + 1))
    path = write(tmp_path, replace(MINIMAL, "offset = 40000.0", f"table = [{rows}]"))
    p = env_parameters(load_scenario(path))
    assert p["ke_n"] == 0 and p["ke_table_file"].rows[-1] == (16.0, 1.0, 0.0, 0.0, 0.0)
    assert not any(k.startswith("ke_t[") for k in p)
    rows = ", ".join(f"[{i}.0, 1.0]" for i in range(MAX_TABLE_ROWS))
    path = write(tmp_path, replace(MINIMAL, "offset = 40000.0", f"table = [{rows}]"))
    assert len(load_scenario(path).environment.k_e.table) == MAX_TABLE_ROWS
    assert env_parameters(load_scenario(path))["ke_n"] == MAX_TABLE_ROWS
    # references have no row limit
    s = load_scenario(write(tmp_path, MINIMAL), [
        "references.f_d.table=[" + ", ".join(f"[{i}, 1]" for i in range(40)) + "]"])
    assert len(s.references.f_d.table) == 40


def test_toml_syntax_error(tmp_path):
    path = write(tmp_path, MINIMAL + "\nk_f 30\n")
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: invalid TOML: ") + r".*line \d+"):
        load_scenario(path)


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError, match="^" + re.escape(f"{path}: no such file") + "$"):
        load_scenario(path)


def test_first_error_only(tmp_path):
    text = replace(MINIMAL, "k_f = 30.0", "k_f = -1.0")
    text = replace(text, "dz = [1.0, 1.0]", "dz = [0.0, 1.0]")
    path = write(tmp_path, text)
    assert error_of(path) == f"{path}: controller.k_f: must be >= 0, got -1.0"


# --------------------------------------------------------------------------- overrides


def test_overrides(tmp_path):
    path = write(tmp_path, MINIMAL)
    s = load_scenario(path, ["controller.k_f=20", "plant.fmu=other.fmu", "run.step=1e-6",
                             "controller.robust.delta = 50", "description=a b c",
                             "plant.parameters.b1=0.01", "controller.K=[1, 2]"])
    assert s.controller.k_f == 20.0
    assert s.plant.fmu == Path.cwd() / "other.fmu"  # from --set: the current directory
    assert s.run.step == 1e-6 and s.run.n_steps == 600_000
    assert s.controller.robust.delta == 50.0
    assert s.description == "a b c"
    assert s.controller.K == (1.0, 2.0)
    assert s.source == path
    # later overrides win; quoted TOML strings are strings
    s = load_scenario(path, ["controller.k_f=20", "controller.k_f=21", 'name="x1"'])
    assert s.controller.k_f == 21.0 and s.name == "x1"


def test_override_creating_a_new_table_is_an_unknown_key(tmp_path):
    path = write(tmp_path, MINIMAL)
    msg = error_of(path, ["controller.extra.gain=1"])
    assert msg.startswith(f"{path}: controller.extra: unknown key; allowed: ")
    assert msg.endswith("(from --set)")


def test_override_through_a_non_table(tmp_path):
    path = write(tmp_path, MINIMAL)
    with pytest.raises(ScenarioError,
                       match=re.escape(f"{path}: controller.k_f: is a float, not a table")):
        load_scenario(path, ["controller.k_f.x=1"])


@pytest.mark.parametrize("bad", ["controller.k_f", "=3", "controller..k_f=3"])
def test_malformed_override(tmp_path, bad):
    path = write(tmp_path, MINIMAL)
    with pytest.raises(ScenarioError, match="^" + re.escape(f"{path}: --set: expected "
                                                            "dotted.key=value, got ")):
        load_scenario(path, [bad])


def test_override_bare_word_is_a_string(tmp_path):
    path = write(tmp_path, MINIMAL)
    with pytest.raises(ScenarioError, match=r"controller\.k_f: expected a number, got string "
                                            r"\"abc\" \(from --set\)$"):
        load_scenario(path, ["controller.k_f=abc"])


# --------------------------------------------------------------------------- round trip


@pytest.mark.parametrize("text", [FULL, MINIMAL])
def test_round_trip(tmp_path, text):
    s = load_scenario(write(tmp_path, text))
    out = dumps_toml(scenario_to_dict(s))
    assert tomllib.loads(out) == scenario_to_dict(s)
    s2 = load_scenario(write(tmp_path, out, "again.toml"))
    assert s2 == s
    assert scenario_from_dict(scenario_to_dict(s)) == s


# scenarios/tuned/params/ holds parameter overlays (docs/tuning.md), not scenario files
ALL_SCENARIO_FILES = sorted(f for f in (REPO / "scenarios").rglob("*.toml") if f.parent.name != "params")


def test_every_scenario_folder_is_covered():
    folders = {f.parent.name for f in ALL_SCENARIO_FILES}
    assert {"paper", "paper-gains", "paper-gains-TF1", "examples"} <= folders


@pytest.mark.parametrize("f", ALL_SCENARIO_FILES, ids=lambda f: f"{f.parent.name}/{f.stem}")
def test_round_trip_every_scenario_file(tmp_path, f):
    """tomli_w writes what tomllib reads back: the file's own data, and the scenario as run."""
    raw = tomllib.loads(f.read_text())
    assert tomllib.loads(dumps_toml(raw)) == raw
    s = load_scenario(f)
    d = scenario_to_dict(s)
    out = dumps_toml(d)
    assert tomllib.loads(out) == d
    assert load_scenario(write(tmp_path, out)) == s


def test_dumps_toml_values():
    d = {"a": 1, "b": 0.1, "c": "q\"uo\\te\n", "d": True, "e": [[0.0, 1e-07], [2.0, 3.0]],
         "f": float("inf"), "t": {"x": -0.0, "u": {"v": "w"}}, "empty": {},
         "p": {"xe_t[1]": 0.5}}
    out = dumps_toml(d)
    back = tomllib.loads(out)
    assert back == d
    assert "[t.u]" in out and '"xe_t[1]" = 0.5' in out


def test_scenario_from_dict_does_not_modify_input():
    raw = tomllib.loads(MINIMAL)
    before = repr(raw)
    s = scenario_from_dict(raw, "mem.toml", ["controller.k_f=1", "controller.robust.delta=2"])
    assert repr(raw) == before
    assert s.controller.k_f == 1.0 and s.controller.robust.delta == 2.0
    with pytest.raises(ScenarioError, match=r"^mem\.toml: controller\.k_f: must be >= 0"):
        scenario_from_dict(raw, "mem.toml", ["controller.k_f=-1"])


# --------------------------------------------------------------------------- env_parameters


def test_env_parameters_paper_table_66(tmp_path):
    # (66), slopes corrected (docs/equations.md §2): 40000 to 0.15 s, down to 10000 at 0.25 s,
    # 10000 to 0.35 s, up to 60000 at 0.45 s, then 60000.
    table = "[[0.15, 40000.0], [0.25, 10000.0], [0.35, 10000.0], [0.45, 60000.0]]"
    text = replace(MINIMAL, "offset = 40000.0", f"table = {table}")
    s = load_scenario(write(tmp_path, text))
    p = env_parameters(s)
    assert p == {
        "xe_n": 0, "xe_offset": 0.0375, "xe_amplitude": 0.0, "xe_period": 1.0, "xe_phase": 0.0,
        "ke_n": 4,
        "ke_t[1]": 0.15, "ke_v[1]": 40000.0, "ke_t[2]": 0.25, "ke_v[2]": 10000.0,
        "ke_t[3]": 0.35, "ke_v[3]": 10000.0, "ke_t[4]": 0.45, "ke_v[4]": 60000.0,
        "ke_offset": 0.0, "ke_amplitude": 0.0, "ke_period": 1.0, "ke_phase": 0.0,
    }
    assert isinstance(p["ke_n"], int)
    k_e = s.environment.k_e
    assert k_e.value(0.2) == pytest.approx(-3e5 * 0.2 + 8.5e4)
    assert k_e.value(0.4) == pytest.approx(5e5 * 0.4 - 1.65e5)


def test_env_parameters_sinusoid_60(tmp_path):
    p = env_parameters(load_scenario(REPO / "scenarios" / "paper" / "4.1_ke40k.toml"))
    assert (p["xe_offset"], p["xe_amplitude"], p["xe_period"], p["xe_phase"]) == (
        0.0375, 0.004, 0.6666666666666666, 0.0833)
    assert (p["ke_n"], p["ke_offset"], p["ke_amplitude"]) == (0, 40000.0, 0.0)
