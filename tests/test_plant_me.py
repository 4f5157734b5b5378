"""The plant's FMI 2.0 Model Exchange interface and the ME runner (fatcosim.plant.me).

Our FMU carries both interfaces; an ME-only copy is made by deleting <CoSimulation> from its
model description (tests/fmu_edit.py). Tolerances are justified where they are asserted.
"""

from __future__ import annotations

import ctypes
import re
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from fatcosim.engine.master import run_scenario
from fatcosim.plant.build import MODEL_DIR, _hold_torques
from fatcosim.plant.fmu import FMUPlant, PlantError, select_interface
from fatcosim.plant.me import MEPlant
from fatcosim.plant.opening import open_plant as open_fmu
from fatcosim.scenario.schema import load_scenario

from fmu_edit import rewrite_model_description

REPO = Path(__file__).resolve().parents[1]
KE40K = REPO / "scenarios" / "paper" / "4.1_ke40k.toml"
#: CVode's relative tolerance in the closed-loop comparison (absolute: the same times the
#: states' nominal values, 1 rad and 1 rad/s).
RTOL = 1e-8


def _drop_cosimulation(xml: str) -> str:
    out = re.sub(r"\s*<CoSimulation.*?</CoSimulation>", "", xml, flags=re.S)
    assert out != xml
    return out


@pytest.fixture(scope="module")
def me_only_fmu(plant_fmu, tmp_path_factory) -> Path:
    return rewrite_model_description(plant_fmu, tmp_path_factory.mktemp("me") / "FingerPlantME.fmu",
                                     _drop_cosimulation)


def test_one_fmu_with_both_interfaces_validates(plant_fmu, me_only_fmu):
    md = read_model_description(str(plant_fmu))
    assert md.coSimulation is not None and md.modelExchange is not None
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == "FingerPlant"
    assert md.numberOfContinuousStates == 4 and md.numberOfEventIndicators == 1
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == ["q1", "q2", "dq1", "dq2"]
    assert [d.variable.name for d in md.derivatives] == ["dq1", "dq2", "der(dq1)", "der(dq2)"]
    assert validate_fmu(str(plant_fmu)) == []
    assert validate_fmu(str(me_only_fmu)) == []


def test_fmpy_simulates_the_model_exchange_interface(plant_fmu):
    """fmpy's own ME master (CVode) on the cross-check input reproduces the co-simulation
    reference. The reference is RK4 at h_int = 1e-4 s; its ReadMe measures that cutting h_int
    to 1e-5 moves x by < 3e-8 m, so the ME result may differ by that much (and f_e by k_e times
    it, 40000 N/m * 3e-8 m = 1.2e-3 N)."""
    ref = read_csv(MODEL_DIR / "FingerPlant_ref.csv")
    result = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", stop_time=0.6,
                          output_interval=1e-3, relative_tolerance=1e-8, record_events=False,
                          input=read_csv(MODEL_DIR / "FingerPlant_in.csv"), output=["x", "f_e"])
    assert len(result) == len(ref)
    assert np.max(np.abs(result["x"] - ref["x"])) < 3e-8
    assert np.max(np.abs(result["f_e"] - ref["f_e"])) < 1.2e-3
    assert result["f_e"].max() > 0.4  # the wall does strike the finger


def test_an_me_only_fmu_gets_the_me_runner(plant_fmu, me_only_fmu):
    assert select_interface(me_only_fmu) == "me" and select_interface(plant_fmu) == "cs"
    with open_fmu(me_only_fmu) as p:
        assert isinstance(p, MEPlant) and p.interface == "me" and p.rtol == 1e-8
    with open_fmu(plant_fmu) as p:
        assert type(p) is FMUPlant
    with open_fmu(plant_fmu, interface="me") as p:  # a both-interface FMU, run as ME on request
        assert isinstance(p, MEPlant)
    # FMUPlant itself is the co-simulation plant and nothing else: it refuses an ME-only FMU
    with pytest.raises(PlantError, match="has no co-simulation interface .*offers Model Exchange"):
        FMUPlant(me_only_fmu)


@pytest.mark.slow
def test_ke40k_model_exchange_matches_cosimulation(plant_fmu, me_only_fmu):
    """Issue 11: 4.1_ke40k on the ME-only copy gives max |e_f| within 1e-3 N of co-simulation
    (CVode rtol = 1e-8). Measured: 1.5e-7 N; the e_f traces differ by at most 7.4e-4 N (the
    contact onset sample), mostly the co-simulation's own RK4 error: co-simulation at
    h_int = 1e-6 s and ME at rtol = 1e-10 agree to 6e-6 N in every sample."""
    scenario = load_scenario(KE40K)
    cs = run_scenario(scenario, fmu=plant_fmu)
    me = run_scenario(load_scenario(KE40K, [f"plant.rtol={RTOL!r}"]), fmu=me_only_fmu)
    assert me.metrics["plant_interface"] == "me" and cs.metrics["plant_interface"] == "cs"
    assert cs.stable and me.stable
    assert cs.metrics["max_abs_ef"] > 0.05  # a run with real force errors to compare
    assert abs(me.metrics["max_abs_ef"] - cs.metrics["max_abs_ef"]) < 1e-3
    assert np.max(np.abs(me.columns["e_f"] - cs.columns["e_f"])) < 2e-3

    # both converge to the same continuous-time answer
    fine = run_scenario(load_scenario(KE40K, ["plant.parameters.h_int=1e-6"]), fmu=plant_fmu)
    tight = run_scenario(load_scenario(KE40K, ["plant.rtol=1e-10"]), fmu=me_only_fmu)
    assert np.max(np.abs(tight.columns["e_f"] - fine.columns["e_f"])) < 2e-5
    assert abs(tight.metrics["max_abs_ef"] - fine.metrics["max_abs_ef"]) < 1e-7


def test_state_and_time_events(me_only_fmu):
    """Contact is a state event (the indicator crosses zero where f_e starts); the rows of a
    profile table are time events (x_e has a kink at each)."""
    rows = {"xe_n": 3, "xe_t[1]": 0.0, "xe_t[2]": 0.0125, "xe_t[3]": 0.0305,
            "xe_v[1]": 0.0, "xe_v[2]": -0.001, "xe_v[3]": -0.003,
            "xe_offset": 0.036, "xe_amplitude": 0.0}
    tau1, tau2 = _hold_torques()  # the tip stays at x0 = 0.034 m until the wall reaches it
    with open_fmu(me_only_fmu, rows) as p:
        y = p.initialize(0.0, 0.05)
        assert p.events == {"time": 0, "state": 0, "step": 0}
        f_e = []
        for n in range(50):
            y = p.step(n * 1e-3, 1e-3, tau1, tau2)
            f_e.append(y[8])
        # t = 0 is the start itself; 0.0125 and 0.0305 are inside the run
        assert p.events["time"] == 2
        assert p.events["state"] >= 1 and max(f_e) > 0
        assert p.events["step"] == 0  # our plant never asks for one
    # a chirp's start is a time event too (its slope jumps there)
    with open_fmu(me_only_fmu, {**rows, "xe_chirp_amplitude": 1e-4, "xe_chirp_f0": 20.0,
                                "xe_chirp_t0": 0.02}) as p:
        p.initialize(0.0, 0.05)
        for n in range(50):
            p.step(n * 1e-3, 1e-3, tau1, tau2)
        assert p.events["time"] == 3


def test_me_runner_refuses_bad_steps(me_only_fmu):
    with open_fmu(me_only_fmu) as p:
        p.initialize(0.0, 0.1)
        p.step(0.0, 1e-3, 0.0, 0.0)
        with pytest.raises(PlantError, match="plant is at t = 0.001"):
            p.step(0.5, 1e-3, 0.0, 0.0)
        with pytest.raises(PlantError, match="step size must be > 0"):
            p.step(1e-3, 0.0, 0.0, 0.0)
        with pytest.raises(PlantError, match="fmi2SetReal returned Error .*must be finite"):
            p.step(1e-3, 1e-3, float("nan"), 0.0)



@pytest.mark.parametrize("interface", ["cs", "me"])
def test_a_binary_that_does_not_load_is_a_plant_error(plant_fmu, tmp_path, interface, monkeypatch):
    """Both runners turn fmpy's 'Failed to load shared library' into the same one-line PlantError
    (they share FMUPlant._initialization_errors). The binary is there, so the load-time check by
    name passes; its bytes are not a shared object, so dlopen refuses it at initialize()."""
    import os
    import zipfile
    monkeypatch.chdir(tmp_path)  # the test's own folder, so that a failure here leaves the suite's alone
    bad = tmp_path / "FingerPlantBadSo.fmu"
    with zipfile.ZipFile(plant_fmu) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, b"not an ELF file" if item.filename.endswith(".so") else data)
    with open_fmu(bad, interface=interface) as p:
        assert p.interface == interface
        with pytest.raises(PlantError, match=r"no usable binary for this platform: Failed to load "
                                             r"shared library .*FingerPlant\.so") as err:
            p.initialize(0.0, 0.1)
        # fmpy changed into the binary's folder and stayed there when the load failed: the
        # plant puts the working directory back (that folder goes with close())
        assert os.getcwd() == str(tmp_path)
    assert os.getcwd() == str(tmp_path)
    assert "\n" not in str(err.value)


# ---------------------------------------------------------------- the C side of ME


@pytest.fixture
def me_instance(plant_unzipdir, plant_model_description):
    from fmpy.fmi2 import FMU2Model
    messages = []
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, defaultCallbacks
    from fmpy.logging import addLoggerProxy

    def log(env, name, status, category, message):
        messages.append(message.decode())
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(log)
    cb.allocateMemory, cb.freeMemory = defaultCallbacks.allocateMemory, defaultCallbacks.freeMemory
    addLoggerProxy(ctypes.byref(cb))
    fmu = FMU2Model(guid=plant_model_description.guid, unzipDirectory=str(plant_unzipdir),
                    modelIdentifier="FingerPlant", instanceName="me")
    fmu.instantiate(callbacks=cb)
    fmu.messages = messages
    yield fmu
    fmu.freeInstance()


def _arr(n):
    return (ctypes.c_double * n)()


def test_me_state_machine_and_arguments(me_instance, plant_model_description):
    f = me_instance
    vr = {v.name: v.valueReference for v in plant_model_description.modelVariables}
    x = _arr(4)
    with pytest.raises(FMICallException):  # not before initialisation
        f.setTime(0.0)
    assert "fmi2SetTime: Illegal call sequence (the instance is in state Instantiated)" in f.messages[-1]
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    with pytest.raises(FMICallException):  # event mode: no continuous states yet
        f.setContinuousStates(x, 4)
    assert "state EventMode" in f.messages[-1]
    info = f.newDiscreteStates()
    assert info[0] is False and info[1] is False and info[4] is False  # no table: no time event
    f.enterContinuousTimeMode()
    f.getContinuousStates(x, 4)
    q = list(x)
    assert q[2:] == [0.0, 0.0] and q[:2] == f.getReal([vr["q1"], vr["q2"]])
    for bad_n in (3, 5):
        with pytest.raises(FMICallException):
            f.getDerivatives(_arr(5), bad_n)
        assert f"nx = {bad_n}, but this FMU has 4" in f.messages[-1]
    with pytest.raises(FMICallException):
        f.getEventIndicators(_arr(2), 2)
    assert "ni = 2, but this FMU has 1" in f.messages[-1]
    bad = _arr(4)
    bad[:] = [0.0, float("inf"), 0.0, 0.0]
    with pytest.raises(FMICallException):
        f.setContinuousStates(bad, 4)
    assert "x[1] must be finite" in f.messages[-1]
    with pytest.raises(FMICallException):
        f.setReal([vr["der(dq1)"]], [0.0])
    assert "der(dq1) is a state derivative and cannot be set" in f.messages[-1]
    do_step = f.dll.fmi2DoStep  # a co-simulation function: fmpy types it only for CS
    do_step.argtypes, do_step.restype = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                         ctypes.c_int], ctypes.c_int
    assert do_step(f.component, 0.0, 1e-3, 1) == 3
    assert f.messages[-1].startswith("fmi2DoStep: Illegal call sequence")
    f.terminate()
    status = f.dll.fmi2GetRealStatus  # allowed in Terminated, but only for co-simulation
    status.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.POINTER(ctypes.c_double)]
    status.restype = ctypes.c_int
    assert status(f.component, 2, ctypes.byref(ctypes.c_double())) == 3
    assert "fmi2GetRealStatus: Illegal call: this is a Model Exchange instance" in f.messages[-1]


def test_me_derivatives_are_the_model(me_instance, plant_model_description):
    """der(q) = dq exactly; der(dq) from fmi2GetDerivatives equals der(dq1), der(dq2) from
    fmi2GetReal, and is gravity's pull when the finger is at rest and tau = 0 (it falls)."""
    f = me_instance
    vr = {v.name: v.valueReference for v in plant_model_description.modelVariables}
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.newDiscreteStates()
    f.enterContinuousTimeMode()
    x, dx = _arr(4), _arr(4)
    x[:] = [1.2, -1.9, 0.3, -0.7]
    f.setContinuousStates(x, 4)
    f.setTime(0.01)
    f.getDerivatives(dx, 4)
    assert list(dx)[:2] == [0.3, -0.7]
    assert list(dx)[2:] == f.getReal([vr["der(dq1)"], vr["der(dq2)"]])
    assert f.getReal([vr["q1"], vr["dq2"]]) == [1.2, -0.7]  # outputs follow the set states


def test_a_cosimulation_instance_refuses_me_functions(open_plant):
    p = open_plant()
    fn = p.fmu.dll.fmi2GetDerivatives  # fmpy types it only for ME: type it here
    fn.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.c_size_t]
    fn.restype = ctypes.c_int
    assert fn(p.fmu.component, _arr(4), 4) == 3  # fmi2Error
    assert p.errors()[-1].startswith("fmi2GetDerivatives: Illegal call")


# ---------------------------------------------------------------- the runner's event paths,
# driven by an FMU that asks for more than ours does (fmpy's FMU2Model methods wrapped)


def _run(fmu, n=40):
    out = []
    tau1, tau2 = _hold_torques()
    with open_fmu(fmu, {"xe_offset": 0.0345, "xe_amplitude": 0.001}) as p:
        p.initialize(0.0, n * 1e-3)
        for k in range(n):
            out.append(list(p.step(k * 1e-3, 1e-3, tau1 + 0.002, tau2)))
        return np.array(out), dict(p.events)


def test_step_events_are_handled(me_only_fmu, monkeypatch):
    """A step event after every integrator return: the runner enters event mode, iterates and
    restarts the integrator each time. The integrator returns at communication points and at
    the contact event, where it restarts anyway, so the trajectory is the same to the bit."""
    from fmpy.fmi2 import FMU2Model

    plain, plain_events = _run(me_only_fmu)
    original = FMU2Model.completedIntegratorStep
    monkeypatch.setattr(FMU2Model, "completedIntegratorStep",
                        lambda self, *a: (original(self, *a)[0] or True, False))
    stepped, events = _run(me_only_fmu)
    assert plain_events["step"] == 0 and events["step"] >= 40
    assert plain_events["state"] >= 1 and plain[:, 8].max() > 0  # contact in this run
    assert np.array_equal(stepped, plain)


def test_termination_and_endless_event_iterations_are_plant_errors(me_only_fmu, monkeypatch):
    from fmpy.fmi2 import FMU2Model

    original = FMU2Model.completedIntegratorStep
    with monkeypatch.context() as mp:
        mp.setattr(FMU2Model, "completedIntegratorStep", lambda self, *a: (False, True))
        with pytest.raises(PlantError, match=r"asked to terminate the simulation at t = 0\.001 "
                                             r"\(fmi2CompletedIntegratorStep\)"):
            _run(me_only_fmu)
    new = FMU2Model.newDiscreteStates
    with monkeypatch.context() as mp:
        mp.setattr(FMU2Model, "newDiscreteStates", lambda self: (True,) + tuple(new(self))[1:])
        with pytest.raises(PlantError, match="did not settle in 100 rounds"):
            _run(me_only_fmu)
    assert FMU2Model.completedIntegratorStep is original
    # an event indicator that chatters: a state event every 1e-7 s
    from fmpy.sundials import CVodeSolver
    with monkeypatch.context() as mp:
        mp.setattr(CVodeSolver, "step", lambda self, t, t_next: (True, None, t + 1e-7))
        with pytest.raises(PlantError, match="more than 1000 events in the step from t = 0.0"):
            _run(me_only_fmu)


def test_scenario_chooses_the_interface(plant_fmu, tmp_path):
    """[plant] interface / rtol: the both-interface FMU run as ME from a scenario; the choice is
    in the metrics; bad values name the key."""
    from fatcosim.scenario.schema import ScenarioError

    short = ["run.stop_time=0.05"]
    cs = run_scenario(load_scenario(KE40K, short), fmu=plant_fmu)
    me = run_scenario(load_scenario(KE40K, short + ['plant.interface="me"', "plant.rtol=1e-9"]),
                      fmu=plant_fmu)
    assert cs.metrics["plant_interface"] == "cs" and me.metrics["plant_interface"] == "me"
    assert np.max(np.abs(me.columns["x"] - cs.columns["x"])) < 1e-7
    with pytest.raises(ScenarioError, match=r"plant\.interface: must be one of 'auto', 'cs', 'me'"):
        load_scenario(KE40K, ['plant.interface="modelexchange"'])
    with pytest.raises(ScenarioError, match=r"plant\.rtol: must be >= 1e-14"):
        load_scenario(KE40K, ["plant.rtol=0"])


def test_an_me_instance_is_reused_after_reset(me_only_fmu):
    """fmi2Reset brings the instance back to Instantiated; initialize then reuses it (no second
    instance) and the run repeats to the bit."""
    tau1, tau2 = _hold_torques()
    with open_fmu(me_only_fmu, {"xe_offset": 0.0345, "xe_amplitude": 0.001}) as p:
        runs = []
        for _ in range(2):
            y = [list(p.initialize(0.0, 0.02))]
            for k in range(20):
                y.append(list(p.step(k * 1e-3, 1e-3, tau1 + 0.002, tau2)))
            runs.append(y)
            fmu, component = p._fmu, p._fmu.component
            p._fmu.terminate()
            p._fmu.reset()
        assert p._fmu is fmu and p._fmu.component == component
        assert runs[0] == runs[1] and max(y[8] for y in runs[0]) > 0
