"""The FMI 3.0 build of the plant: same model.c as the FMI 2.0 one, its own glue and description."""
from __future__ import annotations

import ctypes
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave

from fatcosim.plant.build import C_SOURCES3, MODEL_DIR, build_fmu3, fmi_headers_dir
from fatcosim.plant.fmu import FMUPlant, PlantError
from fatcosim.plant.opening import open_plant

OUTPUTS = ("q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e", "x_e", "k_e")
FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


@pytest.fixture(scope="session")
def plant3_fmu(tmp_path_factory) -> Path:
    return build_fmu3(tmp_path_factory.mktemp("fmu3") / "FingerPlant3.fmu", force=True)


@pytest.fixture(scope="session")
def plant3_unzipdir(plant3_fmu, tmp_path_factory) -> Path:
    return Path(extract(str(plant3_fmu), str(tmp_path_factory.mktemp("fmu3_unzipped"))))


class Instance3:
    """An FMU3Slave of the plant with a recording logger."""

    def __init__(self, unzipdir, md, initialize=True, start_values=None):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier="FingerPlant", instanceName="p3")
        self.fmu.instantiate(logMessage=self._log)
        self.t = 0.0
        if initialize:
            for name, value in (start_values or {}).items():
                self.set(name, value)
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()

    def _log(self, env, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def set(self, name, value):
        v = next(v for v in self.md.modelVariables if v.name == name)
        getattr(self.fmu, f"set{v.type}")([v.valueReference], [value])

    def outputs(self):
        return np.array(self.fmu.getFloat64([self.vr[n] for n in OUTPUTS]))

    def step(self, h, tau=None):
        if tau is not None:
            self.fmu.setFloat64([self.vr["tau1"], self.vr["tau2"]], list(tau))
        self.fmu.doStep(self.t, h)
        self.t += h
        return self.outputs()

    def errors(self):
        return [m for s, _, m in self.messages if s == 3]


@pytest.fixture
def open3(plant3_unzipdir, plant3_fmu):
    md = read_model_description(str(plant3_fmu))
    made = []

    def factory(**kwargs):
        inst = Instance3(plant3_unzipdir, md, **kwargs)
        made.append(inst)
        return inst

    yield factory
    for inst in made:
        inst.fmu.freeInstance()


def test_fmi3_fmu_validates_and_exports_every_fmi3_function(plant3_fmu, plant3_unzipdir):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(plant3_fmu)) == []
    md = read_model_description(str(plant3_fmu))
    assert md.fmiVersion == "3.0" and md.coSimulation is not None and md.modelExchange is None
    with zipfile.ZipFile(plant3_fmu) as z:
        names = set(z.namelist())
    assert {"modelDescription.xml", "sources/buildDescription.xml", "sources/fmi3_glue.c",
            "sources/model.c", "sources/fmu_common.c", "sources/config.h", "sources/model.h",
            "sources/fmu_common.h", "sources/fmu_core.c", "sources/fmu_core.h"} <= names
    from fmpy import platform_tuple
    lib = plant3_unzipdir / "binaries" / platform_tuple / "FingerPlant.so"
    if sys.platform.startswith("linux"):
        nm = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True)
        exported = {line.split()[-1] for line in nm.stdout.splitlines() if " T " in line}
        header = (fmi_headers_dir() / "fmi3Functions.h").read_text()
        import re
        declared = set(re.findall(r"FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", header))
        assert len(declared) == 75 and exported == declared


def test_fmi3_description_matches_the_fmi2_one_variable_for_variable():
    md2 = read_model_description(str(MODEL_DIR / "modelDescription.xml"))
    md3 = read_model_description(str(MODEL_DIR / "modelDescription3.xml"))
    v3 = {v.name: v for v in md3.modelVariables}
    assert v3.pop("time").causality == "independent"
    # FMI 2.0's extra variables: the Model Exchange state derivatives (FMI 3.0 is co-simulation)
    me_only = {"der(dq1)", "der(dq2)"}
    assert len(v3) == len(md2.modelVariables) - len(me_only)
    for v in md2.modelVariables:
        if v.name in me_only:
            continue
        w = v3[v.name]
        assert (w.valueReference, w.causality, w.variability, w.type, w.unit, w.start) == \
               (v.valueReference, v.causality, v.variability, FMI3_TYPE[v.type], v.unit, v.start), v.name
    assert md3.guid == md2.guid
    root = ET.parse(MODEL_DIR / "modelDescription3.xml").getroot()
    outputs = [int(o.get("valueReference")) for o in root.find("ModelStructure").findall("Output")]
    assert outputs == [v.valueReference for v in md2.modelVariables if v.causality == "output"]


def test_fmi3_sources_are_the_fmi2_model(plant3_fmu):
    assert C_SOURCES3[:3] == ("model.c", "fmu_common.c", "fmi3_glue.c")
    assert [Path(f).name for f in C_SOURCES3[3:]] == ["fmu_core.c"]
    text = (MODEL_DIR / "fmi3_glue.c").read_text()
    assert "fmi2" not in text.replace("fmi2_glue.c", "")
    # the shared framework is FMI-version-free: no fmi2*/fmi3* type, function or header
    for path in (MODEL_DIR / "fmu_common.c", MODEL_DIR / "fmu_common.h",
                 MODEL_DIR.parent / "common" / "fmu_core.c", MODEL_DIR.parent / "common" / "fmu_core.h",
                 MODEL_DIR.parent / "common" / "fmu_model.h"):
        assert not re.search(r"\bfmi[23][A-Z]|#include \"fmi", path.read_text())
    # the entry points both FMUs define alike are the shared header's, carried in the sources
    assert "fmi3DoStep(" not in text and "fmi3GetFMUState" not in text
    with zipfile.ZipFile(plant3_fmu) as z:
        for h in ("fmi3_entries.h", "fmi3_unprovided.h", "fmu_entries.h", "fmu_model.h"):
            assert z.read(f"sources/{h}") == (MODEL_DIR.parent / "common" / h).read_bytes()


def test_fmi3_and_fmi2_open_loop_bit_identical(plant3_fmu, plant_fmu):
    kw = dict(stop_time=0.6, output_interval=1e-3, output=list(OUTPUTS),
              start_values={"tau1": 0.02, "tau2": -0.004, "ke_offset": 20000.0})
    r2, r3 = simulate_fmu(str(plant_fmu), **kw), simulate_fmu(str(plant3_fmu), **kw)
    assert len(r2) == len(r3) == 601
    assert r2["f_e"].max() > 1.0  # the finger reaches the wall
    for n in OUTPUTS:
        np.testing.assert_array_equal(r3[n], r2[n], err_msg=n)


def test_fmi3_error_paths(open3):
    p = open3(initialize=False)
    with pytest.raises(FMICallException):
        p.fmu.doStep(0.0, 1e-3)
    assert "fmi3DoStep: Illegal call sequence (the instance is in state Instantiated)." in p.errors()
    p.fmu.enterInitializationMode(startTime=0.0)
    p.set("xe_n", 17)
    with pytest.raises(FMICallException):
        p.fmu.exitInitializationMode()
    assert "fmi3ExitInitializationMode: xe_n = 17 must be in 0..16." in p.errors()
    p.set("xe_n", 0)  # correct it and carry on
    p.fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        p.fmu.setFloat64([p.vr["tau2"]], [float("nan")])
    assert "fmi3SetFloat64: Variable tau2 must be finite but was nan." in p.errors()
    with pytest.raises(FMICallException):
        p.fmu.setFloat64([p.vr["l1"]], [0.05])
    assert p.errors()[-1] == ("fmi3SetFloat64: Variable l1 can only be set after instantiation "
                              "or in initialization mode.")
    with pytest.raises(FMICallException):
        p.fmu.getInt32([p.vr["l1"]])
    assert p.errors()[-1] == ("fmi3GetInt32: Value reference 30 (l1) is a Float64 variable, "
                              "not a Int32 variable.")
    with pytest.raises(FMICallException):
        p.fmu.getFloat64([999])
    assert p.errors()[-1] == "fmi3GetFloat64: Unknown value reference 999."
    with pytest.raises(FMICallException):
        p.fmu.getUInt8([p.vr["tau1"]])
    with pytest.raises(FMICallException):
        p.fmu.doStep(0.0, 0.0)
    assert p.errors()[-1] == "fmi3DoStep: Communication step size must be > 0 but was 0."
    with pytest.raises(FMICallException):
        p.fmu.doStep(0.5, 1e-3)
    assert "does not match the FMU's time 0" in p.errors()[-1]
    # nValues != nValueReferences: no array variables here
    f = p.fmu.dll.fmi3GetFloat64
    vr = (ctypes.c_uint32 * 1)(p.vr["q1"])
    out = (ctypes.c_double * 2)()
    assert f(p.fmu.component, vr, 1, out, 2) == 3
    assert "nValues = 2 does not match nValueReferences = 1" in p.errors()[-1]
    # the instance is still usable; time is Float64 vr 0
    p.step(1e-3, (0.0, 0.0))
    assert p.fmu.getFloat64([0]) == [pytest.approx(1e-3, abs=0)]


def test_fmi3_typed_parameters_and_state_round_trip(open3):
    p = open3(start_values={"ke_n": 2, "ke_t[1]": 0.0, "ke_v[1]": 30000.0, "ke_t[2]": 0.1,
                            "ke_v[2]": 50000.0, "ke_offset": 0.0, "use_tip_start": True})
    assert p.fmu.getInt32([p.vr["ke_n"]]) == [2]
    assert p.fmu.getBoolean([p.vr["use_tip_start"]]) == [True]
    for _ in range(50):
        p.step(1e-3, (0.02, 0.0))
    state = p.fmu.getFMUState()
    ser = p.fmu.serializeFMUState(state)
    t_saved = p.t
    a = [p.step(1e-3) for _ in range(20)]
    p.fmu.setFMUState(p.fmu.deserializeFMUState(ser))
    p.t = t_saved
    b = [p.step(1e-3) for _ in range(20)]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    p.fmu.freeFMUState(state)


def test_fmi3_unsupported_interfaces_refused(open3, plant3_unzipdir, plant3_fmu):
    p = open3()
    with pytest.raises(FMICallException):
        p.fmu.enterEventMode()
    with pytest.raises(FMICallException):
        p.fmu.getClock([1])
    assert "this FMU has no clocks" in p.errors()[-1]
    md = read_model_description(str(plant3_fmu))
    from fmpy.fmi3 import FMU3Model
    me = FMU3Model(guid=md.guid, unzipDirectory=str(plant3_unzipdir), modelIdentifier="FingerPlant")
    msgs = []
    with pytest.raises(Exception):
        me.instantiate(logMessage=lambda e, s, c, m: msgs.append(m.decode()))
    assert msgs == ["fmi3InstantiateModelExchange: FingerPlant supports co-simulation only."]


def test_fmi3_wrong_token_refused(plant3_unzipdir, plant3_fmu):
    md = read_model_description(str(plant3_fmu))
    f = FMU3Slave(guid="{nope}", unzipDirectory=str(plant3_unzipdir), modelIdentifier="FingerPlant",
                  instanceName="x")
    msgs = []
    with pytest.raises(Exception, match="Failed to instantiate"):
        f.instantiate(logMessage=lambda e, s, c, m: msgs.append(m.decode()))
    assert msgs and "Wrong instantiationToken" in msgs[0] and md.guid in msgs[0]


def test_fmu_plant_wrapper_runs_fmi3(plant3_fmu):
    with FMUPlant(plant3_fmu, {"h_int": 5e-5}) as p:
        assert p.fmi_version == 3 and p.output_names[-2:] == ("x_e", "k_e")
        y0 = list(p.initialize(0.0, 0.1))
        y = list(p.step(0.0, 1e-3, 0.0, 0.0))
        assert y != y0 and p.environment_sent is False  # no environment given here
        with pytest.raises(PlantError, match="fmi3DoStep returned Error .*does not match"):
            p.step(0.5, 1e-3, 0.0, 0.0)


def test_fmi3_model_exchange_only_is_refused_clearly(plant3_fmu, tmp_path):
    bad = tmp_path / "me3.fmu"
    with zipfile.ZipFile(plant3_fmu) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b"<CoSimulation", b"<ModelExchange")
            zout.writestr(item, data)
    with pytest.raises(PlantError, match="offers Model Exchange only, in FMI 3.0"):
        open_plant(bad)  # what a run opens: the Model Exchange plant, which refuses FMI 3.0
