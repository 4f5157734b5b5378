"""Issue 15, the plant's side: the FMU's wall against the controller's profiles (jumps, long
tables, pchip, sines, chirps), table files and their errors, 4.1_ke40k from a 2000-row
table, validation and the rebuild from sources/ with a table file."""
from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from fatcosim.engine.master import run_scenario
from fatcosim.plant.environment import env_parameters
from fatcosim.plant.fmu import FMUPlant, PlantError
from fatcosim.scenario.profiles import Profile
from fatcosim.scenario.schema import load_scenario, scenario_from_dict, scenario_to_dict

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "scenarios" / "examples"
H = 1e-3
TAU = (0.0058, 0.0035)  # about G(q0): the finger stays near its start posture


@pytest.fixture(scope="module")
def plant3_fmu(tmp_path_factory):
    from fatcosim.plant.build import build_fmu3

    return build_fmu3(tmp_path_factory.mktemp("fmu3p") / "FingerPlant3.fmu", force=True)


def wall_trace(fmu, scenario, n=600):
    """(times, x_e, k_e) the plant reports on the 1 ms grid for the scenario's environment."""
    with FMUPlant(fmu, environment=env_parameters(scenario)) as p:
        assert p.environment_sent
        y = p.initialize(0.0, n * H)
        ix, ik = p.output_names.index("x_e"), p.output_names.index("k_e")
        ts, xs, ks = [0.0], [y[ix]], [y[ik]]
        for k in range(n):
            t = k * H
            y = p.step(t, (k + 1) * H - t, *TAU)
            ts.append((k + 1) * H)
            xs.append(y[ix])
            ks.append(y[ik])
    return np.array(ts), np.array(xs), np.array(ks)


def controller_trace(profile, ts):
    return np.array([profile.value(t) for t in ts])


def _scenario(overrides=(), base="4.1_ke40k.toml"):
    return load_scenario(REPO / "scenarios" / "paper" / base, list(overrides))


def _with_env(s, **env):
    d = scenario_to_dict(s)
    d["environment"].update(env)
    return scenario_from_dict(d, source="test.toml")


# --------------------------------------------------------------------------- plant = controller


def test_jump_right_hand_in_the_plant_and_in_the_controller(plant_fmu):
    s = load_scenario(EXAMPLES / "ke_drop_0.3s.toml")
    ts, _, ks = wall_trace(plant_fmu, s)
    assert ts[300] == 0.3
    assert (ks[299], ks[300], ks[301]) == (40000.0, 15000.0, 15000.0)
    assert s.environment.k_e.value(0.3) == 15000.0
    np.testing.assert_array_equal(ks, controller_trace(s.environment.k_e, ts))


def test_jump_at_a_sample_that_t_plus_h_misses(plant_fmu):
    """0.037 = 37 h exactly, but 0.036 + 0.001 is 1 ulp off: the master steps to the grid
    point itself, so the plant's sample is right-hand there too."""
    assert 36 * H + H != 37 * H
    s = _with_env(_scenario(), k_e={"table": [[0.0, 40000.0], [37 * H, 40000.0],
                                              [37 * H, 20000.0]]})
    ts, _, ks = wall_trace(plant_fmu, s, n=60)
    assert (ks[36], ks[37]) == (40000.0, 20000.0)
    r = run_scenario(s)
    assert (r.columns["k_e"][36], r.columns["k_e"][37]) == (40000.0, 20000.0)


@pytest.mark.parametrize("env", [
    # sines and chirps in both profiles
    {"x_e": {"offset": 0.0375, "amplitude": 0.004, "period": 2 / 3, "phase": 0.0833,
             "sines": [{"amplitude": 5e-5, "period": 0.04, "phase": 0.01},
                       {"amplitude": -2e-5, "period": 0.013}],
             "chirp": {"amplitude": 1e-4, "f0": 3.0, "rate": 40.0, "t0": 0.2}},
     "k_e": {"offset": 40000.0, "sines": [{"amplitude": 3000.0, "period": 0.1}],
             "chirp": {"amplitude": 2000.0, "f0": 1.0, "rate": 10.0, "t0": 0.1}}},
    # a long linear table with jumps, and a pchip one
    {"x_e": {"table": [[i * 2e-4, 0.0375 + 0.004 * math.sin(i * 1e-3)] for i in range(3000)]
                      + [[0.6, 0.041], [0.6, 0.039]]},
     "k_e": {"table": [[i * 0.01, 40000.0 + 5000.0 * math.cos(i / 7)] for i in range(61)],
             "interpolation": "pchip"}},
])
def test_plant_wall_is_the_controllers_profile(plant_fmu, plant3_fmu, env):
    """Same coefficients, same order of operations: equal to the last bit, measured
    (allowed: 2 ulp of the value's size)."""
    s = _with_env(_scenario(), **env)
    for fmu in (plant_fmu, plant3_fmu):
        ts, xs, ks = wall_trace(fmu, s)
        for got, prof in ((xs, s.environment.x_e), (ks, s.environment.k_e)):
            want = controller_trace(prof, ts)
            assert np.max(np.abs(got - want)) <= 2 * np.finfo(float).eps * np.max(np.abs(want))


def test_2000_row_x_e_table_reproduces_4_1_ke40k(plant_fmu):
    """(60) sampled at 2000 rows over 0.6 s, linear between: the interpolation error is at
    most A w^2 dt^2 / 8 = 0.004 (3 pi)^2 (0.3 ms)^2 / 8 = 4e-9 m, i.e. k_e 4e-9 = 1.6e-4 N of
    force; the closed loop must reproduce the analytic wall's f_e and e_f within 1e-3 N."""
    s = _scenario()
    ts = np.linspace(0.0, 0.6, 2000)
    x = 0.0375 + 0.004 * np.sin(2 * np.pi * (ts - 0.0833) / (2 / 3))
    s2 = _with_env(s, x_e={"table": [[float(a), float(b)] for a, b in zip(ts, x)]})
    assert env_parameters(s2)["xe_n"] == 0  # sent as a table file
    r1, r2 = run_scenario(s, fmu=plant_fmu), run_scenario(s2, fmu=plant_fmu)
    assert r2.metrics["plant_environment"] == "scenario" and r2.metrics["stable"]
    assert np.max(np.abs(r1.columns["x_e"] - r2.columns["x_e"])) < 4.1e-9
    for col in ("f_e", "e_f"):
        assert np.max(np.abs(r1.columns[col] - r2.columns[col])) < 1e-3, col
    assert abs(r1.metrics["max_abs_ef"] - r2.metrics["max_abs_ef"]) < 1e-3


def test_table_file_written_where_the_fmu_is_extracted_and_removed(plant_fmu):
    s = load_scenario(EXAMPLES / "scanned_wall.toml")
    p = FMUPlant(plant_fmu, environment=env_parameters(s))
    try:
        p.initialize(0.0, 0.6)
        path = Path(p._fmu.getString([p._vars["xe_table_file"].valueReference])[0].decode())
        assert path.is_absolute() and path.is_file()
        assert path.parent.parent == Path(p._unzip)
    finally:
        p.close()
    assert not path.exists()


def test_a_plant_without_the_new_parameters_says_what_is_missing(plant_fmu, tmp_path):
    """A plant with only the classic environment parameters takes a classic wall (the
    pythonfmu tests), and names what it lacks for a long table."""
    import re

    from fmu_edit import rewrite_model_description

    fmu = rewrite_model_description(plant_fmu, tmp_path / "old.fmu", lambda xml: re.sub(
        r'<ScalarVariable name="(xe|ke)_table_file".*?</ScalarVariable>', "", xml, flags=re.S))
    s = load_scenario(EXAMPLES / "scanned_wall.toml")
    with pytest.raises(PlantError, match="not xe_table_file .*a long or pchip table needs"):
        FMUPlant(fmu, environment=env_parameters(s))
    with FMUPlant(fmu, environment=env_parameters(load_scenario(
            EXAMPLES / "ke_drop_0.3s.toml"))) as p:
        assert p.environment_sent


# --------------------------------------------------------------------------- table files in the plant


def _init_with(open_plant, values):
    p = open_plant(initialize=False)
    p.fmu.setupExperiment(startTime=0.0)
    p.fmu.enterInitializationMode()
    p.set(values)
    return p


@pytest.mark.parametrize("text, message", [
    ("t,v\n0,1\n0.2,2\n0.1,3\n", "row 4 of {f}: the time 0.10000000000000001 is before the "
                                 "previous row's (times must not decrease)."),
    ("0,1\n0.2,2\n0.2,3\n0.2,4\n", "row 4 of {f}: a third row at the time 0.20000000000000001"),
    ("0,1\n0.1,2,3\n", "row 2 of {f}: expected 2 numbers (t, v), got 3 fields."),
    ("0,1,0,0,0\n0.1,2\n", "row 2 of {f}: expected 5 numbers (t, a0, a1, a2, a3), got 2 fields."),
    ("t,v\n0,1\n0.1,x\n", "row 3 of {f}: not a number."),
    ("0,1\n0.1,inf\n", "row 2 of {f}: inf is not finite."),
    ("# nothing\n\n", "{f} has no data rows."),
    ("0," + "1" * 2000 + "\n", "row 1 of {f}: longer than 1022 characters."),
])
def test_table_file_errors_logged_at_initialization(open_plant, tmp_path, text, message):
    f = tmp_path / "wall.csv"
    f.write_text(text)
    p = _init_with(open_plant, {"xe_table_file": str(f)})
    with pytest.raises(Exception):
        p.fmu.exitInitializationMode()
    assert p.errors()[-1].startswith("fmi2ExitInitializationMode: xe_table_file: "
                                     + message.format(f=f))


def test_table_file_read_and_recovered(open_plant, tmp_path):
    f = tmp_path / "wall.csv"
    f.write_text("time,x_e\n# a comment\n0.0, 0.030\n0.5; 0.040\n0.5\t0.045\n")
    p = _init_with(open_plant, {"xe_table_file": str(f), "xe_offset": 0.0, "xe_amplitude": 0.0})
    p.fmu.exitInitializationMode()
    assert p.get("x_e") == [0.030]
    for k in range(500):
        p.fmu.doStep(k * H, H)
    assert p.get("x_e") == [0.045]  # at the jump: right-hand
    assert p.fmu.getString([p.vr["xe_table_file"]]) == [str(f).encode()]


def test_table_file_parameter_checks(open_plant):
    p = open_plant(initialize=False)
    with pytest.raises(Exception):
        p.fmu.setString([p.vr["xe_table_file"]], ["x" * 5000])
    assert "the file name has 5000 bytes, at most 4095 are taken" in p.errors()[-1]
    p.initialize({})
    with pytest.raises(Exception):
        p.fmu.setString([p.vr["ke_table_file"]], ["a.csv"])
    assert "Variable ke_table_file can only be set after instantiation" in p.errors()[-1]


# --------------------------------------------------------------------------- FMU states with tables


def test_states_carry_the_table(open_plant, tmp_path):
    """A state taken with a table file restores without the file (the table is in the
    state), in the same instance and, serialized, in another one."""
    s = load_scenario(EXAMPLES / "scanned_wall.toml")
    f = s.environment.x_e.plant_table().write(tmp_path / "scan.csv")
    a = _init_with(open_plant, {"xe_table_file": str(f), "xe_offset": 0.0, "xe_amplitude": 0.0,
                                "d_e": 5.0})
    a.fmu.exitInitializationMode()
    for k in range(100):
        a.fmu.doStep(k * H, H)
    state = a.fmu.getFMUstate()
    tail = []
    for k in range(100, 300):
        a.fmu.doStep(k * H, H)
        tail.append(a.get("x", "f_e", "x_e"))
    blob = a.fmu.serializeFMUstate(state)
    f.unlink()
    assert len(blob) > 3001 * 5 * 8
    a.fmu.setFMUstate(state)
    again = []
    for k in range(100, 300):
        a.fmu.doStep(k * H, H)
        again.append(a.get("x", "f_e", "x_e"))
    assert again == tail
    b = open_plant()
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
    other = []
    for k in range(100, 300):
        b.fmu.doStep(k * H, H)
        other.append(b.get("x", "f_e", "x_e"))
    assert other == tail
    a.fmu.freeFMUstate(state)


# --------------------------------------------------------------------------- validation, rebuild


def test_fmus_validate(plant_fmu, plant3_fmu):
    assert validate_fmu(str(plant_fmu)) == []
    assert validate_fmu(str(plant3_fmu)) == []


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is needed by fmpy's build")
def test_rebuilt_from_sources_reads_a_table_file(plant_fmu, tmp_path):
    """fmpy's CMake rebuild of sources/ reads a pchip table file as the shipped binary does."""
    from fmpy import extract
    from fmpy.build import build_platform_binary

    unzipdir = Path(extract(str(plant_fmu), str(tmp_path / "fmu")))
    shutil.rmtree(unzipdir / "binaries")
    (tmp_path / "cmake").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "cmake")
    table = load_scenario(EXAMPLES / "scanned_wall.toml").environment.x_e.plant_table()
    path = table.write(tmp_path / "scan.csv")
    kwargs = dict(stop_time=0.3, output=["x", "f_e", "x_e"],
                  start_values={"d_e": 5.0, "xe_table_file": str(path), "xe_offset": 0.0,
                                "xe_amplitude": 0.0})
    rebuilt = simulate_fmu(str(unzipdir), **kwargs)
    original = simulate_fmu(str(plant_fmu), **kwargs)
    prof = load_scenario(EXAMPLES / "scanned_wall.toml").environment.x_e
    np.testing.assert_allclose(original["x_e"], [prof.value(t) for t in original["time"]],
                               rtol=1e-15)
    for name in ("x", "f_e", "x_e"):
        np.testing.assert_allclose(rebuilt[name], original[name], rtol=1e-12, atol=1e-15)


def _run_in_child(scenario, cwd):
    import os

    os.chdir(cwd)  # another folder, where no table file is
    r = run_scenario(scenario)
    return r.metrics["stable"], r.metrics["plant_environment"], r.columns["x_e"][:400].tolist()


def test_a_run_in_another_process_needs_only_the_scenario(tmp_path):
    """As on a Dask worker's child process: the scenario is pickled, its table file is gone
    and the working folder differs; the plant still gets the table (the Scenario carries the
    rows, the child writes the plant's file beside its own extracted FMU)."""
    import multiprocessing

    from fatcosim.plant.build import ensure_fmu

    ensure_fmu()  # the default FMU, built once here, not in the child
    (tmp_path / "case").mkdir()
    csv = tmp_path / "case" / "wall.csv"
    shutil.copy(EXAMPLES / "scanned_wall.csv", csv)
    toml = tmp_path / "case" / "scan.toml"
    toml.write_text((EXAMPLES / "scanned_wall.toml").read_text())
    s = load_scenario(toml, ["environment.x_e.table_file=wall.csv"])
    csv.unlink()
    (tmp_path / "elsewhere").mkdir()
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        stable, env, x_e = pool.apply(_run_in_child, (s, str(tmp_path / "elsewhere")))
    assert stable and env == "scenario"
    assert x_e == [s.environment.x_e.value(k * H) for k in range(400)]


def test_the_table_read_is_logged(open_plant, tmp_path):
    f = tmp_path / "wall.csv"
    f.write_text("0,0.03\n0.5,0.04\n")
    p = open_plant(initialize=False, logging_on=True)
    p.fmu.setupExperiment(startTime=0.0)
    p.fmu.enterInitializationMode()
    p.set({"xe_table_file": str(f)})
    p.fmu.exitInitializationMode()
    assert any(m == f"fmi2ExitInitializationMode: xe_table_file {f}: 2 rows read."
               for _, _, m in p.messages)
