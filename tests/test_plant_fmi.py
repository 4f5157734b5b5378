"""FMI 2.0 behaviour of the plant FMU through fmpy: error paths with their logged
messages, two instances, FMU states, logging categories, reset."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error, fmi2OK, fmi2FMUstate, fmi2Real, fmi2ValueReference

LAST_SUCCESSFUL_TIME = 2  # fmi2LastSuccessfulTime


def _raises_error(call, *args, **kwargs):
    with pytest.raises(FMICallException) as info:
        call(*args, **kwargs)
    assert info.value.status == fmi2Error
    return info.value


def _last_error(plant):
    errors = plant.errors()
    assert errors, "no error message was logged"
    return errors[-1]


def _tau_run(plant, n, t0=0.0):
    """n steps of 1 ms under a torque that pushes into the default wall."""
    out = []
    for k in range(n):
        t = t0 + k * 1e-3
        out.append(plant.step(1e-3, (0.02 + 0.01 * math.sin(40 * t), 0.01)))
    return np.array(out)


# ---------------------------------------------------------------- bad calls, one each

@pytest.mark.parametrize("call, expected", [
    ("GetReal vr", "fmi2GetReal: Invalid argument vr = NULL."),
    ("GetReal value", "fmi2GetReal: Invalid argument value = NULL."),
    ("SetReal value", "fmi2SetReal: Invalid argument value = NULL."),
    ("GetFMUstate", "fmi2GetFMUstate: Invalid argument FMUstate = NULL."),
    ("SerializedFMUstateSize", "fmi2SerializedFMUstateSize: Invalid argument FMUstate = NULL."),
    ("SetDebugLogging", "fmi2SetDebugLogging: Invalid argument categories = NULL."),
    ("GetRealStatus", "fmi2GetRealStatus: Invalid argument value = NULL."),
])
def test_null_pointer_arguments(open_plant, call, expected):
    """Pointers fmpy would never pass as NULL, through ctypes directly."""
    p = open_plant()
    dll, c = p.fmu.dll, p.fmu.component
    vr = (fmi2ValueReference * 1)(p.vr["x"])
    val = (fmi2Real * 1)()
    status = {
        "GetReal vr": lambda: dll.fmi2GetReal(c, None, 1, val),
        "GetReal value": lambda: dll.fmi2GetReal(c, vr, 1, None),
        "SetReal value": lambda: dll.fmi2SetReal(c, vr, 1, None),
        "GetFMUstate": lambda: dll.fmi2GetFMUstate(c, None),
        "SerializedFMUstateSize": lambda: dll.fmi2SerializedFMUstateSize(
            c, None, ctypes.byref(ctypes.c_size_t())),
        "SetDebugLogging": lambda: dll.fmi2SetDebugLogging(c, 1, 1, None),
        "GetRealStatus": lambda: dll.fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, None),
    }[call]()
    assert status == fmi2Error
    assert _last_error(p) == expected


def test_null_instance(open_plant):
    """No instance, no logger to report to: every function just returns fmi2Error."""
    dll = open_plant().fmu.dll
    assert dll.fmi2DoStep(None, 0.0, 1e-3, 0) == fmi2Error
    assert dll.fmi2GetReal(None, (fmi2ValueReference * 1)(10), 1, (fmi2Real * 1)()) == fmi2Error
    assert dll.fmi2Reset(None) == fmi2Error
    dll.fmi2FreeInstance(None)  # must not crash


@pytest.mark.parametrize("h", [0.0, -1e-3, float("nan")])
def test_do_step_with_nonpositive_step(open_plant, h):
    p = open_plant()
    _raises_error(p.fmu.doStep, currentCommunicationPoint=0.0, communicationStepSize=h)
    assert "fmi2DoStep: Communication step size must be > 0" in _last_error(p)
    assert p.fmu.getRealStatus(LAST_SUCCESSFUL_TIME) == 0.0


def test_do_step_too_long_for_h_int(open_plant):
    """More than 1e9 substeps is refused rather than looping for hours."""
    p = open_plant()
    _raises_error(p.fmu.doStep, currentCommunicationPoint=0.0, communicationStepSize=1e6)
    assert "would take more than 1e9 substeps" in _last_error(p)


def test_do_step_at_the_wrong_communication_point(open_plant):
    p = open_plant()
    p.step(1e-3)
    _raises_error(p.fmu.doStep, currentCommunicationPoint=0.002, communicationStepSize=1e-3)
    assert _last_error(p) == ("fmi2DoStep: currentCommunicationPoint = 0.002 does not match "
                              "the FMU's time 0.001.")
    # a rounding-level difference (well within 1e-12 relative) is accepted
    p.fmu.doStep(currentCommunicationPoint=0.001 + 1e-16, communicationStepSize=1e-3)


def test_unknown_value_reference(open_plant):
    p = open_plant()
    _raises_error(p.fmu.getReal, [999])
    assert _last_error(p) == "fmi2GetReal: Unknown value reference 999."
    _raises_error(p.fmu.setReal, [p.vr["tau1"], 12345], [0.0, 1.0])
    assert _last_error(p) == "fmi2SetReal: Unknown value reference 12345."
    _raises_error(p.fmu.getInteger, [p.vr["l1"]])
    assert "(l1) is a Real variable, not a Integer variable" in _last_error(p)


def test_fixed_parameter_after_initialization(open_plant):
    p = open_plant()
    _raises_error(p.fmu.setReal, [p.vr["l1"]], [0.05])
    assert _last_error(p) == ("fmi2SetReal: Variable l1 can only be set after instantiation "
                              "or in initialization mode.")
    _raises_error(p.fmu.setInteger, [p.vr["ke_n"]], [2])
    assert "Variable ke_n can only be set" in _last_error(p)
    assert p.get("l1") == [0.045]


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_input(open_plant, value):
    p = open_plant()
    p.fmu.setReal([p.vr["tau1"]], [0.01])
    _raises_error(p.fmu.setReal, [p.vr["tau1"], p.vr["tau2"]], [0.5, value])
    assert _last_error(p).startswith("fmi2SetReal: Variable tau2 must be finite but was ")
    assert p.get("tau1", "tau2") == [0.01, 0.0]  # nothing of the refused call was applied


def test_setting_an_output(open_plant):
    p = open_plant()
    _raises_error(p.fmu.setReal, [p.vr["f_e"]], [1.0])
    assert _last_error(p) == "fmi2SetReal: Variable f_e is an output and cannot be set."


def test_illegal_call_sequence(open_plant):
    p = open_plant(initialize=False)
    _raises_error(p.fmu.doStep, currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    assert _last_error(p) == ("fmi2DoStep: Illegal call sequence (the instance is in state "
                              "Instantiated).")
    _raises_error(p.fmu.getReal, [p.vr["x"]])
    assert _last_error(p).startswith("fmi2GetReal: Illegal call sequence")
    p.initialize({})
    _raises_error(p.fmu.enterInitializationMode)
    assert _last_error(p).startswith("fmi2EnterInitializationMode: Illegal call sequence")
    p.fmu.terminate()
    _raises_error(p.fmu.doStep, currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    assert "state Terminated" in _last_error(p)


BAD_PARAMETERS = {
    "times decreasing": ({"xe_n": 3, "xe_t[1]": 0.0, "xe_t[2]": 0.2, "xe_t[3]": 0.1},
                         "xe_t[3] = 0.1 must not be less than xe_t[2] = 0.2"),
    "three rows at one time": ({"xe_n": 3, "xe_t[1]": 0.2, "xe_t[2]": 0.2, "xe_t[3]": 0.2},
                               "xe_t[1..3] all equal 0.2 (two rows at one time make a jump"),
    "sines_n too large": ({"xe_sines_n": 17}, "xe_sines_n = 17 must be in 0..16."),
    "sine period zero": ({"ke_sines_n": 2, "ke_sine_period[2]": 0.0},
                         "ke_sine_period[2] = 0 must be > 0."),
    "sines can make k_e negative": ({"ke_sines_n": 1, "ke_sine_amplitude[1]": 30000.0,
                                     "ke_chirp_amplitude": 20000.0},
                                    "minus the amplitudes of its sinusoids and chirp (50000 in "
                                    "all), gives -10000 < 0."),
    "table file and rows": ({"xe_n": 1, "xe_table_file": "/nonexistent.csv"},
                            "xe_n = 1 and xe_table_file are both given"),
    "table file missing": ({"xe_table_file": "/nonexistent/wall.csv"},
                           "xe_table_file: cannot open /nonexistent/wall.csv."),
    "n too large": ({"ke_n": 17}, "ke_n = 17 must be in 0..16."),
    "n negative": ({"xe_n": -1}, "xe_n = -1 must be in 0..16."),
    "negative table value": ({"ke_n": 2, "ke_t[2]": 0.1, "ke_v[1]": 40000.0, "ke_v[2]": -5.0,
                              "ke_offset": 0.0}, "ke_v[2] = -5"),
    "offset below amplitude": ({"ke_offset": 1000.0, "ke_amplitude": -2000.0},
                               "ke_offset = 1000 minus |ke_amplitude| = 2000 gives -1000 < 0."),
    "table + sine minimum": ({"ke_n": 2, "ke_t[2]": 0.1, "ke_v[1]": 30000.0,
                              "ke_v[2]": 10000.0, "ke_offset": 0.0, "ke_amplitude": 15000.0},
                             "min(ke_v[1..2]) = ke_v[2] = 10000, plus ke_offset = 0, minus "
                             "|ke_amplitude| = 15000, gives -5000 < 0."),
    "period zero": ({"xe_period": 0.0}, "xe_period = 0 must be > 0."),
    "period negative": ({"ke_period": -0.5}, "ke_period = -0.5 must be > 0."),
    "tip out of reach": ({"x0": 0.1}, "is out of reach"),
    "h_int zero": ({"h_int": 0.0}, "h_int = 0 must be >= 1e-12."),
}


@pytest.mark.parametrize("case", BAD_PARAMETERS)
def test_bad_parameters_refused_at_exit_initialization_mode(open_plant, case):
    params, expected = BAD_PARAMETERS[case]
    p = open_plant(initialize=False)
    p.fmu.setupExperiment(startTime=0.0)
    p.fmu.enterInitializationMode()
    p.set(params)
    _raises_error(p.fmu.exitInitializationMode)
    message = _last_error(p)
    assert message.startswith("fmi2ExitInitializationMode: ")
    assert expected in message
    # still in initialization mode, nothing half done: put the defaults back and go on
    defaults = {v.name: (v.start if v.type != "Real" else float(v.start))
                for v in p.md.modelVariables if v.name in params}
    p.set({k: int(v) if p.types[k] == "Integer" else v for k, v in defaults.items()})
    p.fmu.exitInitializationMode()
    p.step(1e-3)


def test_negative_table_lifted_by_the_offset_is_accepted(open_plant):
    """The stiffness check is on the whole profile (conservatively), not per entry."""
    p = open_plant({"ke_n": 1, "ke_v[1]": -1000.0, "ke_offset": 5000.0})
    assert p.outputs()[10] == 4000.0


def test_errors_leave_the_instance_consistent(open_plant):
    """Every refused call between steps leaves the trajectory bit-identical to a clean run."""
    clean = _tau_run(open_plant(name="clean"), 100)
    p = open_plant(name="abused")
    out = []
    for k in range(100):
        t = k * 1e-3
        for bad in (lambda: p.fmu.setReal([p.vr["tau1"]], [float("nan")]),
                    lambda: p.fmu.setReal([p.vr["m1"]], [1.0]),
                    lambda: p.fmu.getReal([4242]),
                    lambda: p.fmu.doStep(currentCommunicationPoint=t + 1.0,
                                         communicationStepSize=1e-3),
                    lambda: p.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=-1.0)):
            with pytest.raises(FMICallException):
                bad()
        out.append(p.step(1e-3, (0.02 + 0.01 * math.sin(40 * t), 0.01)))
    assert np.array_equal(np.array(out), clean)
    assert len(p.errors()) == 500


def test_non_finite_state_is_rejected(open_plant):
    p = open_plant()
    p.step(1e-3)
    before = p.outputs()
    p.fmu.setReal([p.vr["tau1"], p.vr["tau2"]], [1e300, -1e300])
    _raises_error(p.fmu.doStep, currentCommunicationPoint=p.t, communicationStepSize=1e-3)
    assert "The state became non-finite" in _last_error(p)
    assert np.array_equal(p.outputs(), before)
    assert p.fmu.getRealStatus(LAST_SUCCESSFUL_TIME) == p.t


# ---------------------------------------------------------------- instances and states

def test_two_instances_do_not_interfere(open_plant):
    """Stepped alternately, each gives bit-identical results to a run alone."""
    alone_a = _tau_run(open_plant(name="alone a"), 300)
    alone_b = _tau_run(open_plant({"xe_offset": 0.036, "d_e": 5.0}, name="alone b"), 300)
    a = open_plant(name="a")
    b = open_plant({"xe_offset": 0.036, "d_e": 5.0}, name="b")
    out_a, out_b = [], []
    for k in range(300):
        out_a.append(_tau_run(a, 1, t0=k * 1e-3)[0])
        out_b.append(_tau_run(b, 1, t0=k * 1e-3)[0])
    assert np.array_equal(np.array(out_a), alone_a)
    assert np.array_equal(np.array(out_b), alone_b)
    assert not np.array_equal(alone_a, alone_b)
    assert alone_a[:, 8].max() > 0  # with contact


def test_get_set_fmu_state_rolls_back(open_plant):
    p = open_plant()
    _tau_run(p, 100)
    state = p.fmu.getFMUstate()
    t_saved = p.t
    first = _tau_run(p, 200, t0=t_saved)
    p.fmu.setFMUstate(state)
    p.t = t_saved
    assert p.fmu.getRealStatus(LAST_SUCCESSFUL_TIME) == t_saved
    again = _tau_run(p, 200, t0=t_saved)
    p.fmu.freeFMUstate(state)
    assert np.array_equal(first, again)
    assert first[:, 8].max() > 0  # the replay crosses contact


def test_serialized_state_restores_in_another_instance(open_plant):
    p = open_plant()
    _tau_run(p, 100)
    state = p.fmu.getFMUstate()
    blob = p.fmu.serializeFMUstate(state)
    p.fmu.freeFMUstate(state)
    t_saved = p.t
    first = _tau_run(p, 200, t0=t_saved)

    q = open_plant(name="restored", initialize=False)  # just instantiated
    restored = q.fmu.deSerializeFMUstate(blob)
    q.fmu.setFMUstate(restored)
    q.fmu.freeFMUstate(restored)
    q.t = t_saved
    assert np.array_equal(_tau_run(q, 200, t0=t_saved), first)

    _raises_error(q.fmu.deSerializeFMUstate, blob[:-1])
    assert "a serialized state of this FMU has" in _last_error(q)
    _raises_error(q.fmu.deSerializeFMUstate, b"\0" * len(blob))
    assert "not a state serialized by this FMU" in _last_error(q)


def test_reset_restores_the_defaults(open_plant):
    p = open_plant({"xe_offset": 0.036, "d_e": 5.0})
    _tau_run(p, 50)
    p.fmu.reset()
    p.initialize({})
    again = _tau_run(p, 100)
    assert np.array_equal(again, _tau_run(open_plant(name="fresh"), 100))


# ---------------------------------------------------------------- logging

def test_errors_are_logged_with_logging_off_events_are_not(open_plant):
    p = open_plant(logging_on=False)
    _tau_run(p, 100)
    assert p.messages == []
    _raises_error(p.fmu.getReal, [999])
    assert p.messages == [(fmi2Error, "logStatusError", "fmi2GetReal: Unknown value reference 999.")]


def test_log_categories(open_plant):
    p = open_plant(logging_on=True)
    cats = {c for _, c, _ in p.messages}
    assert cats == {"logAll", "logEvents"}
    assert any(m.startswith("fmi2ExitInitializationMode: t = 0, q1 = ") for _, _, m in p.messages)

    p.fmu.setDebugLogging(False, [])
    p.messages.clear()
    with pytest.raises(FMICallException):
        p.fmu.getReal([999])
    assert p.messages == []  # everything off, errors included

    p.fmu.setDebugLogging(True, ["logEvents"])
    out = _tau_run(p, 300)
    assert out[:, 8].max() > 0
    events = [m for s, c, m in p.messages if c == "logEvents"]
    assert any("Contact begins at t = " in m for m in events)
    assert all(s == fmi2OK for s, _, _ in p.messages)

    p.fmu.setDebugLogging(True, ["logStatusError"])
    _raises_error(p.fmu.setDebugLogging, True, ["logNonsense"])
    assert "Unknown log category" in _last_error(p)
