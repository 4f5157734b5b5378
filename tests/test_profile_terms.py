"""Issue 15, the controller's side: jumps, table files, sums of sines, chirps, pchip."""
import math
import re

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from fatcosim.plant.environment import env_parameters
from fatcosim.scenario.profiles import Chirp, Profile, Sine, read_table_file
from fatcosim.scenario.schema import ScenarioError, load_scenario, scenario_from_dict, scenario_to_dict
from test_scenario import MINIMAL, REPO, replace, write


# --------------------------------------------------------------------------- jumps


def test_jump_takes_the_right_hand_value_and_slope():
    # 0 -> 10 over [0, 1], jump to 30 at t = 1, then 30 -> 10 over [1, 2]
    p = Profile(table=((0.0, 0.0), (1.0, 10.0), (1.0, 30.0), (2.0, 10.0)))
    assert p.eval(1.0) == (30.0, -20.0, 0.0)  # right-hand value, right-hand slope
    v, dv, _ = p.eval(math.nextafter(1.0, 0.0))
    assert v == pytest.approx(10.0) and dv == 10.0  # left of it: the first segment
    assert p.eval(1.5) == (20.0, -20.0, 0.0)


def test_jump_at_the_ends():
    p = Profile(table=((0.5, 1.0), (0.5, 2.0), (1.0, 2.0), (1.0, 5.0)))
    assert p.value(0.4) == 1.0   # before the first row: the first value
    assert p.value(0.5) == 2.0   # at the jump: right-hand
    assert p.eval(1.0) == (5.0, 0.0, 0.0)  # the last row's value, held
    assert p.value(7.0) == 5.0


def test_jump_in_a_reference_reaches_the_controller():
    """The f_d the controller uses at the jump sample is the right-hand one."""
    from fatcosim.engine.master import make_controller

    s = load_scenario(REPO / "scenarios" / "paper" / "4.1_ke40k.toml",
                      ["references.f_d.table=[[0.0, 0.0], [0.08, 0.0], [0.13, 25.0], "
                       "[0.3, 25.0], [0.3, 20.0]]"])
    ctl = make_controller(s)
    assert s.references.f_d.eval(0.3) == (20.0, 0.0, 0.0)
    assert s.references.f_d.eval(0.299)[0] == 25.0
    assert ctl.refs[2].eval(300 * s.run.step)[0] == 20.0


# --------------------------------------------------------------------------- sines, chirp


def test_sum_of_sines_is_the_sum():
    sines = (Sine(0.5, 0.1, 0.02), Sine(-0.25, 0.37, 0.0))
    p = Profile(offset=1.0, amplitude=2.0, period=0.5, phase=0.1, sines=sines)
    for t in (0.0, 0.033, 0.41):
        want = 1.0 + 2.0 * math.sin(2 * math.pi * (t - 0.1) / 0.5) + sum(
            a * math.sin(2 * math.pi * (t - ph) / T) for a, T, ph in sines)
        assert p.value(t) == pytest.approx(want, abs=1e-15)


def test_sines_switched_on_at_start_with_the_first_one():
    p = Profile(amplitude=1.0, period=0.2, sines=(Sine(1.0, 0.3),), start=0.5)
    assert p.eval(0.4) == (0.0, 0.0, 0.0)
    assert p.value(0.55) == pytest.approx(math.sin(2 * math.pi * 0.55 / 0.2)
                                          + math.sin(2 * math.pi * 0.55 / 0.3))


def test_chirp_value_is_the_formula_and_zero_before_t0():
    # the f_d: 20 + 5 sin(2 pi (2 s + 4 s^2)), s = t - 0.13
    p = Profile(offset=20.0, chirp=Chirp(5.0, 2.0, 8.0, 0.13))
    assert p.eval(0.1) == (20.0, 0.0, 0.0)
    for t in (0.13, 0.2, 0.45, 0.6):
        s = t - 0.13
        assert p.value(t) == pytest.approx(20 + 5 * math.sin(2 * math.pi * (2 * s + 4 * s * s)),
                                           abs=1e-13)
    # at t0 the slope is the start frequency's: A 2 pi f0
    assert p.eval(0.13)[1] == pytest.approx(5 * 2 * math.pi * 2.0, rel=1e-15)


@pytest.mark.parametrize("t", [0.14, 0.2, 0.33, 0.5, 0.59])
def test_chirp_derivatives_against_finite_differences(t):
    """Central differences with d = 1e-5 s: the slope's truncation error is d^2/6 |p'''|
    (|p'''| <= A w^3 with w = 2 pi 6 Hz at the end: 2.7e5, so 4.5e-6 N/s) plus rounding
    eps |p| / d (5e-10); the second derivative from central differences of the analytic
    slope, d^2/6 |p''''| (A w^4 = 1e7: 1.7e-4 N/s^2) plus eps |p'| / d (4e-9); from three
    values, d^2/12 |p''''| plus 4 eps |p| / d^2 (0.22 N/s^2)."""
    p = Profile(offset=20.0, chirp=Chirp(5.0, 2.0, 8.0, 0.13))
    d = 1e-5
    v, dv, d2v = p.eval(t)
    fd1 = (p.value(t + d) - p.value(t - d)) / (2 * d)
    fd2 = (p.value(t + d) - 2 * v + p.value(t - d)) / (d * d)
    fd2_from_slopes = (p.eval(t + d)[1] - p.eval(t - d)[1]) / (2 * d)
    assert abs(dv - fd1) <= 5e-6
    assert abs(d2v - fd2_from_slopes) <= 2e-4
    assert abs(d2v - fd2) <= 0.3


def test_chirp_slope_is_what_the_controller_uses():
    """FATController takes f_d's slope from eval(): the chirp's analytic one."""
    from fatcosim.engine.master import make_controller

    s = load_scenario(REPO / "scenarios" / "examples" / "fd_chirp.toml")
    f_d = make_controller(s).refs[2]
    s_ = 0.4 - 0.13
    _, dv, d2v = f_d.eval(0.4)
    assert dv == pytest.approx(5 * math.cos(2 * math.pi * (2 * s_ + 4 * s_ ** 2))
                               * 2 * math.pi * (2 + 8 * s_), rel=1e-14)


# --------------------------------------------------------------------------- pchip


def _noisy_table(n=200, seed=3):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(1e-3, 4e-3, n))
    v = 0.0375 + 0.004 * np.sin(2 * np.pi * t / 0.4) + rng.normal(0, 2e-5, n)
    return tuple(zip(t.tolist(), v.tolist()))


def test_pchip_is_scipys():
    """Our evaluation of scipy's coefficients is scipy's PPoly to rounding (the same
    coefficients, the same order of operations): within 4 ulp of the values' size."""
    table = _noisy_table()
    p = Profile(table=table, interpolation="pchip")
    ref = PchipInterpolator(*map(np.array, zip(*table)))
    ts = np.linspace(table[0][0], table[-1][0], 3001)[:-1]
    ours = np.array([p.eval(t) for t in ts])
    for k in range(3):
        want = ref(ts, nu=k)
        scale = np.max(np.abs(want))
        assert np.max(np.abs(ours[:, k] - want)) <= 4 * np.finfo(float).eps * scale, k


def test_pchip_has_a_continuous_slope_and_keeps_the_shape():
    table = ((0.0, 0.0), (1.0, 1.0), (2.0, 1.0), (3.0, 4.0))
    p = Profile(table=table, interpolation="pchip")
    for tk in (1.0, 2.0):
        left, right = p.eval(math.nextafter(tk, 0.0))[1], p.eval(tk)[1]
        assert left == pytest.approx(right, abs=1e-9)
    # flat data stays flat (no overshoot between the two rows at 1.0)
    assert all(p.value(t) == pytest.approx(1.0, abs=1e-15) for t in (1.25, 1.5, 1.75))


def test_pchip_with_a_jump_is_pchip_on_each_side():
    left = ((0.0, 0.0), (0.1, 0.3), (0.2, 0.2), (0.3, 0.5))
    right = ((0.3, 2.0), (0.4, 2.5), (0.5, 2.1))
    p = Profile(table=left + right, interpolation="pchip")
    ref_l = PchipInterpolator(*map(np.array, zip(*left)))
    ref_r = PchipInterpolator(*map(np.array, zip(*right)))
    assert p.value(0.25) == pytest.approx(float(ref_l(0.25)), abs=1e-15)
    assert p.value(0.3) == 2.0
    assert p.value(0.45) == pytest.approx(float(ref_r(0.45)), abs=1e-15)


# --------------------------------------------------------------------------- table files


def _scenario_with_file(tmp_path, csv_text, key="environment.x_e", extra=""):
    (tmp_path / "wall.csv").write_text(csv_text)
    text = replace(MINIMAL, "[environment.x_e]\noffset = 0.0375",
                   f'[environment.x_e]\ntable_file = "wall.csv"\n{extra}') if key == \
        "environment.x_e" else MINIMAL
    return write(tmp_path, text)


def test_table_file_header_separators_comments(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("\ufeff# scan 3\n\ntime, x_e\n0.0, 1.5\n0.1;2.5\n0.2\t3.5\n0.2 4.0\n")
    assert read_table_file(path) == ((0.0, 1.5), (0.1, 2.5), (0.2, 3.5), (0.2, 4.0))


def test_table_file_resolved_against_the_scenario_file(tmp_path, monkeypatch):
    sub = tmp_path / "cases"
    sub.mkdir()
    path = _scenario_with_file(sub, "t,v\n0,0.03\n0.3,0.03\n0.3,0.04\n")
    monkeypatch.chdir(tmp_path)  # not where the CSV is
    s = load_scenario(path)
    assert s.environment.x_e.table == ((0.0, 0.03), (0.3, 0.03), (0.3, 0.04))
    assert s.environment.x_e.source == "wall.csv"
    # the dict (and scenario.toml) holds the rows: it stands alone
    assert scenario_from_dict(scenario_to_dict(s)) == s


def test_long_table_file_any_length(tmp_path):
    rows = "\n".join(f"{i * 1e-5!r},{0.0375 + 1e-3 * math.sin(i * 1e-3)!r}" for i in range(60001))
    s = load_scenario(_scenario_with_file(tmp_path, "t,x\n" + rows + "\n"))
    assert len(s.environment.x_e.table) == 60001
    p = env_parameters(s)
    assert p["xe_n"] == 0 and len(p["xe_table_file"].rows) == 60001


@pytest.mark.parametrize("csv, message", [
    ("t,v\n0,1\n0.2,2\n0.1,3\n", "row 4 of {f}: times must not decrease, got t = 0.1 after 0.2"),
    ("t,v\n0,1\n0.2,2\n0.2,3\n0.2,4\n", "row 5 of {f}: a third row at t = 0.2"),
    ("0,1\n0.1,2,3\n", "row 2 of {f}: expected 2 columns (time, value), got 3"),
    ("0,1\n0.1,abc\n", "row 2 of {f}: not a number: 'abc'"),
    ("0,1\n0.1,nan\n", "row 2 of {f}: values must be finite"),
    ("# only a comment\nt,v\n", "{f}: no data rows"),
])
def test_table_file_errors_name_file_key_and_row(tmp_path, csv, message):
    path = _scenario_with_file(tmp_path, csv)
    f = tmp_path / "wall.csv"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}: environment.x_e.table_file: "
                                      + message.format(f=f))


def test_table_file_missing_or_both(tmp_path):
    path = write(tmp_path, replace(MINIMAL, "[environment.x_e]\noffset = 0.0375",
                                   '[environment.x_e]\ntable_file = "nope.csv"'))
    with pytest.raises(ScenarioError, match=re.escape(
            f"{path}: environment.x_e.table_file: no such file: {tmp_path / 'nope.csv'}")):
        load_scenario(path)
    path = _scenario_with_file(tmp_path, "0,1\n", extra="table = [[0, 1]]")
    with pytest.raises(ScenarioError, match="table_file: give either table or table_file"):
        load_scenario(path)


def test_reference_table_file(tmp_path):
    (tmp_path / "fd.csv").write_text("t,f\n0,0\n0.08,0\n0.13,25\n")
    text = MINIMAL.replace("[references.f_d]", '[references.f_d]\ntable_file = "fd.csv"\n#')
    s = load_scenario(write(tmp_path, text))
    assert s.references.f_d.table == ((0.0, 0.0), (0.08, 0.0), (0.13, 25.0))


# --------------------------------------------------------------------------- schema, env_parameters


def test_sines_and_chirp_keys_and_bounds(tmp_path):
    base = write(tmp_path, MINIMAL)
    s = load_scenario(base, ['environment.x_e.sines=[{amplitude=1e-4, period=0.05}, '
                             '{amplitude=2e-4, period=0.02, phase=0.01}]',
                             'environment.k_e.chirp={amplitude=100.0, f0=1.0, rate=2.0}'])
    assert s.environment.x_e.sines == (Sine(1e-4, 0.05, 0.0), Sine(2e-4, 0.02, 0.01))
    assert s.environment.k_e.chirp == Chirp(100.0, 1.0, 2.0, 0.0)
    p = env_parameters(s)
    assert (p["xe_sines_n"], p["xe_sine_period[2]"], p["xe_sine_phase[2]"]) == (2, 0.02, 0.01)
    assert (p["ke_chirp_amplitude"], p["ke_chirp_f0"], p["ke_chirp_rate"], p["ke_chirp_t0"]) == (
        100.0, 1.0, 2.0, 0.0)
    assert "ke_sines_n" not in p and "xe_chirp_f0" not in p  # only what is used
    for sets, msg in [
        (["environment.x_e.sines=[{amplitude=1.0, period=0.0}]"],
         "environment.x_e.sines[0].period: must be > 0"),
        (["environment.x_e.sines=[{amplitude=1.0, period=1.0, freq=2}]"],
         "environment.x_e.sines[0].freq: unknown key"),
        (["environment.x_e.sines=[" + ", ".join(["{amplitude=0.0, period=1.0}"] * 17) + "]"],
         "environment.x_e.sines: at most 16 sinusoids"),
        (["references.f_d.chirp={amplitude=1.0, f0=-1.0, rate=0.0}"],
         "references.f_d.chirp.f0: must be >= 0"),
        (["references.f_d.chirp={amplitude=1.0, f0=1e300, rate=1e300}"],
         "references.f_d.chirp: overflows within the run"),
        (['references.f_d.interpolation="cubic"'], "references.f_d.interpolation: must be one of"),
    ]:
        with pytest.raises(ScenarioError, match=re.escape(msg)):
            load_scenario(base, sets)


def test_short_linear_tables_keep_the_classic_parameters(tmp_path):
    """A wall the 16 scalar rows can hold is sent as before, so plants that have only those
    parameters (another tool's) keep working."""
    s = load_scenario(REPO / "scenarios" / "examples" / "ke_drop_0.3s.toml")
    p = env_parameters(s)
    assert p["ke_n"] == 3 and (p["ke_t[2]"], p["ke_t[3]"], p["ke_v[3]"]) == (0.3, 0.3, 15000.0)
    assert not any("table_file" in k or "sine" in k or "chirp" in k for k in p)
    # pchip tables go as a file (the plant needs the cubic's coefficients)
    s = load_scenario(REPO / "scenarios" / "examples" / "scanned_wall.toml")
    table = env_parameters(s)["xe_table_file"]
    assert not table.linear and len(table.rows) == 3001


def test_plant_table_file_round_trips_the_doubles(tmp_path):
    p = Profile(table=_noisy_table(50), interpolation="pchip")
    written = p.plant_table().write(tmp_path / "x.csv")
    lines = written.read_text().splitlines()
    assert lines[0] == "t,a0,a1,a2,a3"
    back = tuple(tuple(float(x) for x in line.split(",")) for line in lines[1:])
    assert back == p.plant_table().rows


def test_sines_chirp_pchip_round_trip_through_scenario_toml():
    import tomllib

    from fatcosim.scenario.schema import dumps_toml

    s = load_scenario(REPO / "scenarios" / "examples" / "fd_chirp.toml",
                      ["environment.x_e.sines=[{amplitude=1e-4, period=0.05}]",
                       'references.f_d.interpolation="pchip"'])
    assert scenario_from_dict(tomllib.loads(dumps_toml(scenario_to_dict(s)))) == s


def test_a_stiffness_that_can_become_negative_is_refused_at_load(tmp_path):
    base = write(tmp_path, MINIMAL)
    with pytest.raises(ScenarioError, match=re.escape(
            f"{base}: environment.k_e: can become negative: the lowest table value 0.0 plus "
            "offset 40000.0 minus the sinusoid and chirp amplitudes 45000.0 is -5000.0 N/m < 0")):
        load_scenario(base, ["environment.k_e.sines=[{amplitude=30000.0, period=0.1}]",
                             "environment.k_e.chirp={amplitude=-15000.0, f0=1.0, rate=0.0}"])
    load_scenario(base, ["environment.k_e.sines=[{amplitude=30000.0, period=0.1}]"])  # fine
