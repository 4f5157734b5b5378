"""The FMI 3.0 controller FMU (`fatcosim export controller --fmi 3`) and the direct-feedthrough
variant (``--feedthrough``, FMI 2.0 and 3.0): built on the FMI framework shared with the plant
(plant_src/common), valid, equal to the built-in kernel when fatcosim steps them, their state
saved and restored, and the feedthrough declared and real."""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fatcosim.cli import main
from fatcosim.engine.master import run_scenario
from fatcosim.export import fmu_controller
from fatcosim.export.controller import OUTPUTS, build_controller_fmu, guid
from fatcosim.scenario.config import fmu_variant
from fatcosim.scenario.schema import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
CASE = PAPER / "4.1_ke40k.toml"
OUT_VR = [10 + k for k in range(len(OUTPUTS))]
IN_VR = [1, 2, 3, 4, 5]
H = 1e-3


@pytest.fixture(scope="module")
def fat3(tmp_path_factory) -> Path:
    return build_controller_fmu(load_scenario(CASE), tmp_path_factory.mktemp("fat3") / "FAT3.fmu",
                                fmi=3)


@pytest.fixture(scope="module")
def fat3_ft(tmp_path_factory) -> Path:
    return build_controller_fmu(load_scenario(CASE), tmp_path_factory.mktemp("fat3ft") / "F.fmu",
                                fmi=3, feedthrough=True)


@pytest.fixture(scope="module")
def fat2_ft(tmp_path_factory) -> Path:
    return build_controller_fmu(load_scenario(CASE), tmp_path_factory.mktemp("fat2ft") / "F.fmu",
                                feedthrough=True)


@pytest.fixture(scope="module")
def trace(plant_fmu):
    """A sequential 4.1 run (contact from about 0.08 s on, so the weights move)."""
    s = load_scenario(CASE)
    s = dataclasses.replace(s, plant=dataclasses.replace(s.plant, fmu=str(plant_fmu)))
    return run_scenario(s).columns


def _slave3(fmu: Path, name: str = "c"):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(fmu))
    f = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    f.log = []

    def log_message(env, status, category, message):
        f.log.append((int(status), message.decode()))

    f.instantiate(logMessage=log_message)
    return f


def _inputs(cols, n):
    return [cols["q1"][n], cols["q2"][n], cols["dq1"][n], cols["dq2"][n], cols["f_e"][n]]


def _init3(f, cols):
    f.enterInitializationMode(startTime=0.0)
    f.setFloat64(IN_VR, _inputs(cols, 0))
    f.exitInitializationMode()


@pytest.mark.parametrize("which", ["fat3", "fat3_ft", "fat2_ft"])
def test_fmu_is_valid(which, request):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    fmu = request.getfixturevalue(which)
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.fmiVersion == ("3.0" if which.startswith("fat3") else "2.0")
    names = set(zipfile.ZipFile(fmu).namelist())
    glue = "fmi3_glue.c" if which.startswith("fat3") else "fmi2_glue.c"
    assert {f"sources/{glue}", "sources/fc_fmu.c", "sources/fmu_core.c", "sources/fmu_core.h",
            "documentation/index.html"} <= names


def test_fmi3_has_the_fmi2_variables(fat3, fat_fmu_2):
    from fmpy import read_model_description

    v2 = {v.name: v for v in read_model_description(str(fat_fmu_2)).modelVariables}
    v3 = {v.name: v for v in read_model_description(str(fat3)).modelVariables}
    assert v3.pop("time").causality == "independent"
    assert set(v3) == set(v2)
    types = {"Real": "Float64", "Integer": "Int32"}
    for name, v in v2.items():
        w = v3[name]
        assert (w.valueReference, w.causality, w.variability, w.type, w.unit, w.start) == \
               (v.valueReference, v.causality, v.variability, types[v.type], v.unit, v.start), name


@pytest.fixture(scope="module")
def fat_fmu_2(tmp_path_factory) -> Path:
    return build_controller_fmu(load_scenario(CASE), tmp_path_factory.mktemp("fat2") / "F.fmu")


def test_variants_have_their_own_guid(fat3, fat3_ft, fat2_ft, fat_fmu_2):
    from fmpy import read_model_description

    tokens = [read_model_description(str(f)).guid for f in (fat3, fat3_ft, fat2_ft, fat_fmu_2)]
    assert len(set(tokens)) == 4
    assert tokens[3] == guid(load_scenario(CASE))


def test_only_fmi3_symbols_are_exported(fat3, tmp_path):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) is not installed")
    from fmpy import platform_tuple

    so = tmp_path / "FatController.so"
    so.write_bytes(zipfile.ZipFile(fat3).read(f"binaries/{platform_tuple}/FatController.so"))
    out = subprocess.run([nm, "-D", "--defined-only", str(so)], capture_output=True, text=True,
                         check=True).stdout
    symbols = {line.split()[-1] for line in out.splitlines() if line.split()[1:2] == ["T"]}
    assert symbols and all(s.startswith("fmi3") for s in symbols), symbols
    assert not {"fat_step", "fmu_core_new", "fmu_do_step"} & symbols


@pytest.mark.parametrize("coupling", ["sequential", "jacobi"])
@pytest.mark.parametrize("impl", ["fmu3", "fmu3-feedthrough", "fmu-feedthrough"])
def test_fmu_variant_equals_the_kernel(plant_fmu, impl, coupling):
    """``controller.implementation = "fmu3"`` / ``"...-feedthrough"``: fatcosim stepping the
    FMI 3.0 FMU, or the feedthrough variant (read after the inputs of t_k are set: a
    sequential loop over it), gives the built-in kernel's run. The same kernel source on the
    same doubles in the same order: equal to the bit, which the 1e-12 N of the FMI 2.0 test
    (40 ulp of 25 N) contains."""
    sets = [f"plant.fmu={plant_fmu}", f"run.coupling={coupling}"]
    a = run_scenario(load_scenario(CASE, sets))
    b = run_scenario(load_scenario(CASE, sets + [f"controller.implementation={impl}"]))
    assert len(a.columns["f_e"]) == len(b.columns["f_e"])
    assert (a.metrics["status"], a.metrics["reason"]) == (b.metrics["status"], b.metrics["reason"])
    for k in ("f_e", "tau1", "tau2", "x", "y", "w_norm"):
        np.testing.assert_allclose(b.columns[k], a.columns[k], rtol=0, atol=1e-12, err_msg=k)
        np.testing.assert_array_equal(b.columns[k], a.columns[k], err_msg=k)


@pytest.mark.parametrize("impl, fmi, feedthrough", [
    ("fmu", 2, False), ("fmu3", 3, False), ("fmu-feedthrough", 2, True), ("fmu3-feedthrough", 3, True)])
def test_the_implementation_names_the_fmu_variant(impl, fmi, feedthrough):
    assert fmu_variant(impl) == (fmi, feedthrough)
    assert load_scenario(CASE, [f"controller.implementation={impl}"]).controller.implementation == impl


def test_a_non_fmu_implementation_has_no_variant():
    with pytest.raises(ValueError, match="'fast'"):
        fmu_variant("fast")
    with pytest.raises(ScenarioError, match="controller.implementation.*'fmu3'"):
        load_scenario(CASE, ["controller.law=adaptive_pid", "controller.implementation=fmu3"])


def test_fmi3_state_round_trip_restores_weights_and_integrators(fat3, trace):
    """Get, serialize and deserialize the FMI 3.0 state in contact, step on, restore it (in the
    same and in a second instance), step the same inputs again: the same outputs to the bit."""
    f = _slave3(fat3, "a")
    _init3(f, trace)
    n_save, n_more = 200, 60
    for n in range(1, n_save + 1):
        f.setFloat64(IN_VR, _inputs(trace, n - 1))
        f.doStep((n - 1) * H, H)
    at_save = f.getFloat64(OUT_VR)
    assert at_save[6] == 1.0 and at_save[12] > 0  # contact, w_norm: the weights have moved
    state = f.getFMUState()
    blob = f.serializeFMUState(state)

    def run_on(g):
        outs = []
        for n in range(n_save + 1, n_save + n_more + 1):
            g.setFloat64(IN_VR, _inputs(trace, n - 1))
            g.doStep((n - 1) * H, H)
            outs.append(g.getFloat64(OUT_VR))
        return np.array(outs)

    first = run_on(f)
    assert not np.array_equal(first[-1], np.array(at_save))
    f.setFMUState(state)
    assert f.getFloat64(OUT_VR) == at_save
    assert f.getFloat64([0]) == [n_save * H]  # time came back too
    np.testing.assert_array_equal(run_on(f), first)
    g = _slave3(fat3, "b")
    _init3(g, trace)
    restored = g.deserializeFMUState(blob)
    g.setFMUState(restored)
    np.testing.assert_array_equal(run_on(g), first)
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):  # one byte short
        g.deserializeFMUState(blob[:-1])
    assert "a serialized state of this FMU has at least" in g.log[-1][1]
    for inst, st in ((f, state), (g, restored)):
        inst.freeFMUState(st)
        inst.terminate()
        inst.freeInstance()


def test_fmi3_refuses_bad_calls(fat3, trace):
    from fmpy.fmi1 import FMICallException

    f = _slave3(fat3)
    with pytest.raises(FMICallException):
        f.doStep(0.0, H)  # before initialization
    assert "Illegal call sequence" in f.log[-1][1]
    _init3(f, trace)
    for bad in (lambda: f.doStep(0.0, 2 * H), lambda: f.doStep(0.0, -H),
                lambda: f.setFloat64([1], [float("nan")]), lambda: f.setFloat64([100], [2e-3]),
                lambda: f.setFloat64([0], [1.0]), lambda: f.getInt32([1]),
                lambda: f.getFloat64([99999])):
        with pytest.raises(FMICallException):
            bad()
    errors = [m for s, m in f.log if s != 0]
    assert len(errors) == 1 + 7 and all(len(m.splitlines()) == 1 for m in errors)
    assert any("fixed" in m for m in errors) and any("finite" in m for m in errors)
    f.doStep(0.0, H)  # still usable: a refused call changed nothing
    f.terminate()
    f.freeInstance()


def test_fmi3_state_functions_name_a_null_argument(fat3):
    """The FMU-state entry points (plant_src/common/fmu_entries.h) leave every pointer check to
    the framework, in the order of the arguments, as the plant's: a NULL state is named, not
    taken for a foreign one; Get/SetFMUState keep the controller's mask (not in Instantiated)."""
    from ctypes import byref, c_size_t, c_ubyte

    from fmpy.fmi1 import FMICallException

    f = _slave3(fat3)
    size = c_size_t(0)
    calls = {"fmi3SerializedFMUStateSize": lambda: f.fmi3SerializedFMUStateSize(f.component, None,
                                                                                byref(size)),
             "fmi3SerializeFMUState": lambda: f.fmi3SerializeFMUState(f.component, None,
                                                                      (c_ubyte * 8)(), 8),
             "fmi3FreeFMUState": lambda: f.fmi3FreeFMUState(f.component, None)}
    for name, call in calls.items():
        with pytest.raises(FMICallException):
            call()
        assert f.log[-1] == (3, f"{name}: Invalid argument FMUState = NULL."), name
    with pytest.raises(FMICallException):
        f.getFMUState()
    assert f.log[-1] == (3, "fmi3GetFMUState: Illegal call sequence (the instance is in state "
                            "Instantiated).")
    f.freeInstance()


@pytest.mark.parametrize("which", ["fat3_ft", "fat2_ft"])
def test_feedthrough_is_declared_and_real(which, request, trace):
    """ModelStructure: every output depends on every input. And it does: at a communication
    point in contact, other inputs give other outputs at once, the inputs set back give the
    outputs back (nothing was committed), and doStep commits the sample of the inputs set."""
    fmu = request.getfixturevalue(which)
    md = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    fmi3 = which == "fat3_ft"
    if fmi3:
        outs = md.findall("ModelStructure/Output")
        assert all(o.get("dependencies").split() == [str(v) for v in IN_VR] for o in outs)
    else:
        outs = md.find("ModelStructure/Outputs")
        index = [i + 1 for i, v in enumerate(md.find("ModelVariables"))
                 if v.get("causality") == "input"]
        assert all(u.get("dependencies").split() == [str(i) for i in index] for u in outs)
    assert len(outs) == len(OUTPUTS)
    if fmi3:
        f = _slave3(fmu)
        _init3(f, trace)
        set_, get = f.setFloat64, f.getFloat64
    else:
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        f = FMU2Slave(guid=read_model_description(str(fmu)).guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier="FatController", instanceName="ft")
        log: list = []
        cb = fmu_controller._callbacks(log)
        f.instantiate(callbacks=cb)
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.setReal(IN_VR, _inputs(trace, 0))
        f.exitInitializationMode()
        set_, get = f.setReal, f.getReal
    n = 150
    for k in range(n):
        set_(IN_VR, _inputs(trace, k))
        get(OUT_VR)
        f.doStep(k * H, H)
    set_(IN_VR, _inputs(trace, n))
    at_n = get(OUT_VR)
    set_(IN_VR, [x + 0.01 for x in _inputs(trace, n)])
    other = get(OUT_VR)
    assert other[0] != at_n[0] and other[1] != at_n[1]  # tau at t_n follows the inputs at t_n
    set_(IN_VR, _inputs(trace, n))
    assert get(OUT_VR) == at_n
    f.doStep(n * H, H)  # commits the sample of t_n from the inputs it had
    set_(IN_VR, _inputs(trace, n + 1))
    assert get(OUT_VR) != at_n
    f.terminate()
    f.freeInstance()


def test_cli_fmi3_and_feedthrough(tmp_path, capsys):
    from fmpy import read_model_description

    out = tmp_path / "F3.fmu"
    assert main(["export", "controller", str(CASE), "--fmi", "3", "--feedthrough",
                 "--out", str(out)]) == 0
    md = read_model_description(str(out))
    assert md.fmiVersion == "3.0" and all(u.dependencies for u in md.outputs)
    assert main(["export", "ssp", str(CASE), "--fmi", "3", "--out", str(tmp_path / "x.ssp")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--fmi 3" in err
    assert not (tmp_path / "x.ssp").exists()


def test_one_framework_for_both_fmus(fat3, fat_fmu_2):
    """The controller's FMI layer is the plant's framework: the same fmu_core.c in both FMUs'
    sources, and the controller's own part (fc_fmu.c/h) and model never see an FMI type."""
    import re

    from fatcosim.plant.build import DEFAULT_FMU, ensure_fmu

    ensure_fmu()
    plant_core = zipfile.ZipFile(DEFAULT_FMU).read("sources/fmu_core.c")
    for fmu in (fat3, fat_fmu_2):
        assert zipfile.ZipFile(fmu).read("sources/fmu_core.c") == plant_core
    src = ROOT / "plant_src"
    for path in (src / "FatController" / "fc_fmu.c", src / "FatController" / "fc_fmu.h",
                 src / "FatController" / "model.c", src / "FatController" / "model.h"):
        assert not re.search(r"\bfmi[23][A-Z]|#include \"fmi", path.read_text()), path
    # the glues hold no state machine or FMU-state code of their own
    for glue in ("fmi2_glue.c", "fmi3_glue.c"):
        text = (src / "FatController" / glue).read_text()
        assert "Illegal call sequence" not in text and "memcpy" not in text
        # nor the entry points every glue defines alike (plant_src/common/fmu_entries.h)
        assert "FMUstate(" not in text and "FMUState(" not in text and "Terminate(" not in text
    for h in ("fmi3_entries.h", "fmi3_unprovided.h", "fmu_entries.h", "fmu_model.h"):
        assert zipfile.ZipFile(fat3).read(f"sources/{h}") == (src / "common" / h).read_bytes()
