"""Crafted FMU states (issue 9, item 8): SetFMUstate and DeSerializeFMUstate check every field
of a state the way initialization checks the parameters, and refuse the rest with an error.

FMI 2.0: tests/state_attack.c (32 mutations of a serialized and of an in-memory state, every
double field of the model data set in turn to NaN, +-inf, +-1e308 and a denormal, and 8 bad
table files through the reader's error paths),
natively and under valgrind. FMI 3.0: the same code path through fmi3_glue.c, checked
from Python with the field found by the bytes it changes."""
from __future__ import annotations

import ctypes
import math
import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from fatcosim.plant import build
from fatcosim.scenario.profiles import Profile

ATTACK_SRC = Path(__file__).with_name("state_attack.c")


@pytest.fixture(scope="module")
def attack(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("attack") / "state_attack"
    subprocess.run([*build._compiler(None), "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-g",
                    "-I", str(build.fmi_headers_dir()), "-I", str(build.MODEL_DIR),
                    str(ATTACK_SRC), "-o", str(out), "-ldl", "-lm"],
                   check=True, capture_output=True, text=True)
    return out


@pytest.fixture(scope="module")
def table_file(tmp_path_factory) -> Path:
    ts = [i * 1e-3 for i in range(400)]
    rows = tuple((t, 0.0375 + 0.004 * math.sin(2 * math.pi * (t - 0.0833) / (2 / 3))) for t in ts)
    return Profile(table=rows).plant_table().write(tmp_path_factory.mktemp("tab") / "x_e.csv")


def _run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=170)


def test_crafted_states_refused(attack, plant_unzipdir, table_file):
    so = plant_unzipdir / "binaries" / "linux64" / "FingerPlant.so"
    proc = _run([str(attack), str(so), str(table_file)])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "state_attack: 32 mutations," in proc.stdout and ", 0 failures" in proc.stdout
    # issue 19, item 10: every double field of the model data in turn set to NaN, +-inf, +-1e308
    # and a denormal; the 627 non-finite ones are refused naming the field, and no accepted one
    # steps to a non-finite x_e or k_e (on main, k_e = NaN with f_e = 0 for time = +-1e308,
    # ke_sine_period[2] = 4e-320 and ke_sine_phase[2] = +-1e308: the wall vanished)
    assert "state_attack: 209 fields x 6 values:" in proc.stdout


@pytest.mark.valgrind
@pytest.mark.skipif(shutil.which("valgrind") is None,
                    reason="valgrind is not installed (apt-get install -y valgrind)")
def test_crafted_states_under_valgrind(attack, plant_unzipdir, table_file):
    so = plant_unzipdir / "binaries" / "linux64" / "FingerPlant.so"
    proc = _run(["valgrind", "--error-exitcode=1", "--leak-check=full",
                 "--errors-for-leak-kinds=definite,indirect,possible", "--track-origins=yes",
                 str(attack), str(so), str(table_file)])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert ", 0 failures" in proc.stdout
    assert "ERROR SUMMARY: 0 errors from 0 contexts" in proc.stderr
    assert "All heap blocks were freed -- no leaks are possible" in proc.stderr


@pytest.fixture(scope="module")
def fmu3_dir(tmp_path_factory):
    fmu = build.build_fmu3(tmp_path_factory.mktemp("s3") / "FingerPlant3.fmu", force=True)
    return fmu, Path(extract(str(fmu), str(tmp_path_factory.mktemp("s3u"))))


def _fmu3(fmu3_dir, log):
    from fmpy.fmi3 import FMU3Slave

    fmu, unzip = fmu3_dir
    md = read_model_description(str(fmu))
    f = FMU3Slave(guid=md.guid, unzipDirectory=str(unzip), modelIdentifier="FingerPlant",
                  instanceName="s3")
    f.instantiate(loggingOn=False, logMessage=lambda env, status, cat, msg: log.append(
        msg.decode()))
    return f, {v.name: v.valueReference for v in md.modelVariables}


def test_fmi3_state_with_xe_n_2_31_minus_1_refused(fmu3_dir):
    """The issue's state (xe_n = 2^31-1), made by writing that number where xe_n lives (found
    as the only bytes two states differing in xe_n differ in), is refused by
    fmi3DeserializeFMUState and, in memory, by fmi3SetFMUState."""
    log: list[str] = []
    f, vr = _fmu3(fmu3_dir, log)
    try:
        blobs = []
        for n in (0, 5):
            f.setInt32([vr["xe_n"]], [n])
            st = f.getFMUState()
            blobs.append(f.serializeFMUState(st))
            f.freeFMUState(st)
        diff = [i for i, (a, b) in enumerate(zip(*blobs)) if a != b]
        assert len(diff) == 1 and blobs[1][diff[0]] == 5  # one byte of a little-endian int
        at = diff[0]
        f.setInt32([vr["xe_n"]], [0])
        f.enterInitializationMode(startTime=0.0)
        f.exitInitializationMode()
        f.doStep(0.0, 1e-3)
        good = f.serializeFMUState(f.getFMUState())
        bad = bytearray(good)
        bad[at:at + 4] = struct.pack("<i", 2**31 - 1)
        with pytest.raises(FMICallException):
            f.deserializeFMUState(bytes(bad))
        assert log[-1] == ("fmi3DeserializeFMUState: The FMUState is not a valid state of this "
                           "FMU: xe_n = 2147483647 must be in 0..16.")
        with pytest.raises(FMICallException):
            f.deserializeFMUState(good[:-1])
        assert "size" in log[-1]
        st = f.deserializeFMUState(good)  # the untouched bytes are fine
        f.setFMUState(st)
        mem = f.getFMUState()  # in memory: the same layout
        ctypes.memmove(mem.value + at, struct.pack("<i", 2**31 - 1), 4)
        with pytest.raises(FMICallException):
            f.setFMUState(mem)
        assert log[-1].endswith("xe_n = 2147483647 must be in 0..16.")
        f.doStep(1e-3, 1e-3)  # the instance is as it was
        assert f.getInt32([vr["xe_n"]]) == [0]
    finally:
        f.terminate()
        f.freeInstance()


@pytest.mark.parametrize("sets,at,message", [
    # a denormal period: 2 pi / period is inf, sin(inf) is NaN; refused where a zero one is
    ({"xe_amplitude": 1e-3, "xe_period": 4e-320}, "init", "xe_period = 3.99996e-320 is too small"),
    ({"ke_sines_n": 1, "ke_sine_amplitude[1]": 1e3, "ke_sine_period[1]": 4e-320}, "init",
     "ke_sine_period[1] = 3.99996e-320 is too small"),
    ({"xe_chirp_amplitude": 1e-3, "xe_chirp_f0": 1e308}, "init", "xe_chirp_f0 = 1e+308 and"),
    ({"ke_offset": 1e308, "ke_amplitude": 1e308}, "init", "The ke profile can overflow"),
    # a phase of 1e308 passes initialization, and the step where the profile overflows is refused
    ({"ke_sines_n": 1, "ke_sine_amplitude[1]": 1e3, "ke_sine_phase[1]": 1e308}, "step",
     "The wall's profiles are not finite at t = 0.001 (x_e = 0.0346993, k_e = "),
])
def test_fmi3_a_profile_that_overflows_is_an_error_never_a_vanished_wall(fmu3_dir, sets, at, message):
    """Issue 19, item 10: a wall profile that evaluates to NaN made f_e = 0 (x > NaN is false)."""
    log: list[str] = []
    f, vr = _fmu3(fmu3_dir, log)
    try:
        f.enterInitializationMode(startTime=0.0)
        for name, value in sets.items():
            if name.endswith("_n"):
                f.setInt32([vr[name]], [value])
            else:
                f.setFloat64([vr[name]], [value])
        if at == "init":
            with pytest.raises(FMICallException):
                f.exitInitializationMode()
        else:
            f.exitInitializationMode()
            with pytest.raises(FMICallException):
                f.doStep(0.0, 1e-3)
        assert message in log[-1], log[-1]
    finally:
        f.freeInstance()
