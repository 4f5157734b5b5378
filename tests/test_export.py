"""The controller FMU (`fatcosim export controller`, plant_src/FatController): built, valid, its
start values the scenario's, equal to the built-in kernel when fatcosim steps it
(``controller.implementation = "fmu"``), its state saved and restored, and refusing bad calls and
what it cannot carry."""

from __future__ import annotations

import ctypes
import dataclasses
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fatcosim.export.fmu_controller import _callbacks

from fatcosim.cli import main
from fatcosim.engine.master import run_scenario
from fatcosim.export import ExportError
from fatcosim.export.controller import (INTEGERS, OUTPUTS, REALS, build_controller_fmu, guid,
                                        start_values)
from fatcosim.scenario.schema import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
CASE = PAPER / "4.1_ke40k.toml"
OUT_VR = [10 + k for k in range(len(OUTPUTS))]
IN_VR = [1, 2, 3, 4, 5]


@pytest.fixture(scope="module")
def fat_fmu(tmp_path_factory) -> Path:
    return build_controller_fmu(load_scenario(CASE), tmp_path_factory.mktemp("fat") / "FAT.fmu")


@pytest.fixture(scope="module")
def trace(plant_fmu):
    """A sequential 4.1 run: its measurements drive the FMU in the state tests (contact from
    about 0.08 s on, so the weights move)."""
    s = load_scenario(CASE)
    s = dataclasses.replace(s, plant=dataclasses.replace(s.plant, fmu=str(plant_fmu)))
    return run_scenario(s).columns


class _Log(list):
    """The messages an instance logged, as (status, message): its own callbacks (fmpy's
    default ones forward to a process-wide logger proxy that another fmpy user in this process,
    fatcosim's plant wrapper, may have pointed at a callback it has since freed)."""

    def __init__(self) -> None:
        super().__init__()
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        def logger(env, name, status, category, message):
            self.append((status, message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)


def _slave(fmu: Path, name: str = "c"):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    f.log = _Log()
    f.instantiate(callbacks=f.log.callbacks)
    return f


def _inputs(cols, n):
    return [cols["q1"][n], cols["q2"][n], cols["dq1"][n], cols["dq2"][n], cols["f_e"][n]]


def _init(f, cols):
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setReal(IN_VR, _inputs(cols, 0))
    f.exitInitializationMode()


def test_fmu_is_valid_and_self_contained(fat_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fat_fmu)) == []
    names = zipfile.ZipFile(fat_fmu).namelist()
    for member in ("modelDescription.xml", "binaries/linux64/FatController.so",
                   "documentation/index.html", "licenses/license.txt", "sources/model.c",
                   "sources/fmi2_glue.c", "sources/fat_kernel.c", "sources/fc_start.h"):
        assert member in names


def test_only_fmi_symbols_are_exported(fat_fmu, tmp_path):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) is not installed")
    so = tmp_path / "FatController.so"
    so.write_bytes(zipfile.ZipFile(fat_fmu).read("binaries/linux64/FatController.so"))
    out = subprocess.run([nm, "-D", "--defined-only", str(so)], capture_output=True, text=True,
                         check=True).stdout
    symbols = {line.split()[-1] for line in out.splitlines() if line.split()[1:2] == ["T"]}
    assert symbols and all(s.startswith("fmi2") for s in symbols), symbols
    assert "fat_step" not in symbols


def test_model_structure_declares_no_feedthrough(fat_fmu, trace):
    md = ET.fromstring(zipfile.ZipFile(fat_fmu).read("modelDescription.xml"))
    outs = md.find("ModelStructure/Outputs")
    assert len(outs) == len(OUTPUTS)
    # tau is computed by doStep from the inputs held over the step: no direct dependency
    assert all(u.get("dependencies") == "" for u in outs)
    # the truth of it: other inputs at a communication point leave the outputs as they are,
    # and the next doStep computes from them
    f = _slave(fat_fmu)
    _init(f, trace)
    n = 150
    for k in range(1, n + 1):
        f.setReal(IN_VR, _inputs(trace, k - 1))
        f.doStep((k - 1) * 1e-3, 1e-3)
    before = f.getReal(OUT_VR)
    f.setReal(IN_VR, _inputs(trace, n))
    assert f.getReal(OUT_VR) == before
    f.setReal(IN_VR, [x + 0.01 for x in _inputs(trace, n)])
    assert f.getReal(OUT_VR) == before
    f.doStep(n * 1e-3, 1e-3)
    assert f.getReal(OUT_VR)[0] != before[0]
    f.terminate()
    f.freeInstance()


def test_start_values_are_compiled_in_and_in_the_xml(fat_fmu):
    """An importer that sets no parameter runs the scenario's controller: every parameter the
    instance reads back equals the model description's start value and the scenario's."""
    reals, ints = start_values(load_scenario(CASE))
    md = ET.fromstring(zipfile.ZipFile(fat_fmu).read("modelDescription.xml"))
    xml_start = {v.get("name"): next(iter(v)).get("start") for v in md.find("ModelVariables")
                 if v.get("causality") == "parameter"}
    assert set(xml_start) == set(REALS) | set(INTEGERS)
    f = _slave(fat_fmu)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    got_r = f.getReal([100 + k for k in range(len(REALS))])
    got_i = f.getInteger([1000 + k for k in range(len(INTEGERS))])
    f.freeInstance()
    for name, v in zip(REALS, got_r):
        assert v == reals[name] == float(xml_start[name]), name
    for name, v in zip(INTEGERS, got_i):
        assert v == ints[name] == int(xml_start[name]), name
    assert reals["k_e_guess"] == 50000.0 and reals["h"] == 1e-3 and ints["n_basis"] == 11


# cases that exercise every kind of parameter: the constant and varying-stiffness laws, sigma,
# the robust term, quintic and table and sinusoid references, other gains per case
FMU_CASES = ["4.1_ke40k", "4.2.2_case2_f65", "4.2.4_case4", "4.3_robust3", "4.x_sigma_nb3"]


def test_implementation_fmu_carries_sines_start_and_chirp(plant_fmu):
    """The profile parameters the paper cases leave at zero: a chirp on f_d (the shipped example),
    two more sinusoids on f_d and y_d, switched on at 0.2 s, a jump in the f_d table."""
    sets = [f"plant.fmu={plant_fmu}",
            "references.f_d.sines=[{amplitude = 0.5, period = 0.05, phase = 0.01}]",
            "references.f_d.start=0.2",
            "references.f_d.table=[[0.0, 0.0], [0.08, 0.0], [0.13, 20.0], [0.4, 20.0], [0.4, 22.0]]",
            "references.y_d.sines=[{amplitude = 0.001, period = 0.3}]"]
    example = ROOT / "scenarios" / "examples" / "fd_chirp.toml"
    a = run_scenario(load_scenario(example, sets))
    b = run_scenario(load_scenario(example, sets + ["controller.implementation=fmu"]))
    assert a.metrics["status"] == "complete" and len(a.columns["f_e"]) == len(b.columns["f_e"])
    assert np.ptp(np.asarray(a.columns["f_e"])[-200:]) > 5  # the chirp is tracked
    for k in ("f_e", "tau1", "tau2", "y"):
        np.testing.assert_allclose(b.columns[k], a.columns[k], rtol=0, atol=1e-12, err_msg=k)


@pytest.mark.parametrize("fmi", ["fmu", "fmu3"])
def test_implementation_fmu_leaves_no_folder_behind(plant_fmu, tmp_path, monkeypatch, capsys, fmi):
    """A run with the exported controller builds and unpacks it in the temporary directory; the
    run's plant child (forked, it ends with os._exit: no atexit handler runs) leaves nothing
    there. The temporary directory is this test's own, so only the run's folders can be in it."""
    import tempfile

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))  # the forked child inherits it
    out = tmp_path / "out"
    assert main(["run", str(CASE), "--set", f"plant.fmu='{plant_fmu}'", "--set", "run.stop_time=0.05",
                 "--set", f"controller.implementation={fmi}", "--out", str(out),
                 "--quiet", "--no-plots"]) == 0
    capsys.readouterr()
    assert (out / "4.1_ke40k" / "result.csv").exists()
    assert sorted(p.name for p in tmp.iterdir() if "fmuctl" in p.name or p.name.startswith("tmp")) == []


@pytest.mark.parametrize("coupling", ["sequential", "jacobi"])
@pytest.mark.parametrize("name", FMU_CASES)
def test_implementation_fmu_equals_the_kernel(plant_fmu, name, coupling):
    """fatcosim stepping the exported FMU gives the built-in kernel's run. Both run the same
    kernel source on the same doubles, so any difference beyond 1e-12 N (some 40 ulp of 25 N)
    would be a parameter the export does not carry or derives otherwise."""
    sets = [f"plant.fmu={plant_fmu}", f"run.coupling={coupling}"]
    a = run_scenario(load_scenario(PAPER / f"{name}.toml", sets))
    b = run_scenario(load_scenario(PAPER / f"{name}.toml", sets + ["controller.implementation=fmu"]))
    assert b.metrics["controller_law"] == a.metrics["controller_law"]
    assert len(a.columns["f_e"]) == len(b.columns["f_e"])  # a Jacobi run may stop early: both alike
    assert (a.metrics["status"], a.metrics["reason"]) == (b.metrics["status"], b.metrics["reason"])
    for k in ("f_e", "tau1", "tau2", "x", "y", "w_norm"):
        np.testing.assert_allclose(b.columns[k], a.columns[k], rtol=0, atol=1e-12, err_msg=k)
    assert a.metrics["max_abs_ef"] == pytest.approx(b.metrics["max_abs_ef"], abs=1e-12)


def test_fmu_state_round_trip_restores_weights_and_integrators(fat_fmu, trace):
    """Get, serialize and deserialize the state in contact (weights nonzero), step on, restore
    it (in the same and in a second instance) and step the same inputs again: the same outputs
    to the bit, so weights, integrators, the contact latch and the sample count came back."""
    f = _slave(fat_fmu, "a")
    _init(f, trace)
    n_save, n_more = 200, 60
    for n in range(1, n_save + 1):
        f.setReal(IN_VR, _inputs(trace, n - 1))
        f.doStep((n - 1) * 1e-3, 1e-3)
    at_save = f.getReal(OUT_VR)
    assert at_save[OUTPUTS.index(("contact", "1", "1 from the first sample with f_e above the threshold"))] == 1.0
    assert at_save[12] > 0  # w_norm: the weights have moved
    state = f.getFMUstate()
    blob = f.serializeFMUstate(state)

    def run_on(g):
        outs = []
        for n in range(n_save + 1, n_save + n_more + 1):
            g.setReal(IN_VR, _inputs(trace, n - 1))
            g.doStep((n - 1) * 1e-3, 1e-3)
            outs.append(g.getReal(OUT_VR))
        return np.array(outs)

    first = run_on(f)
    assert not np.array_equal(first[-1], np.array(at_save))  # it moved on
    f.setFMUstate(state)
    assert f.getReal(OUT_VR) == at_save
    np.testing.assert_array_equal(run_on(f), first)
    g = _slave(fat_fmu, "b")
    _init(g, trace)
    restored = g.deSerializeFMUstate(blob)
    g.setFMUstate(restored)
    np.testing.assert_array_equal(run_on(g), first)
    for inst, st in ((f, state), (g, restored)):
        inst.freeFMUstate(st)
        inst.terminate()
        inst.freeInstance()


def test_bad_fmi_calls_are_refused(fat_fmu, trace):
    from fmpy.fmi1 import FMICallException

    f = _slave(fat_fmu)
    with pytest.raises(FMICallException):  # no outputs before initialization mode
        f.getReal(OUT_VR)
    with pytest.raises(FMICallException):  # an unknown law variant
        f.setInteger([1000 + INTEGERS.index("variant")], [2])
    with pytest.raises(FMICallException):  # a basis the FMU cannot hold
        f.setInteger([1000 + INTEGERS.index("n_basis")], [65])
    with pytest.raises(FMICallException):
        f.setReal([100 + REALS.index("h")], [0.0])
    with pytest.raises(FMICallException):
        f.setReal([100 + REALS.index("Q1")], [float("nan")])
    with pytest.raises(FMICallException):  # no such variable
        f.setReal([999], [1.0])
    with pytest.raises(FMICallException):  # outputs cannot be set
        f.setReal([10], [1.0])
    with pytest.raises(FMICallException):
        f.doStep(0.0, 1e-3)  # not initialised
    _init(f, trace)
    with pytest.raises(FMICallException):  # parameters are fixed after initialization
        f.setReal([100 + REALS.index("k_f")], [10.0])
    with pytest.raises(FMICallException):  # a step that is not one sample long
        f.doStep(0.0, 2e-3)
    with pytest.raises(FMICallException):  # a step from where the controller is not
        f.doStep(5e-3, 1e-3)
    with pytest.raises(FMICallException):
        f.setReal([1], [float("inf")])
    with pytest.raises(FMICallException):
        f.deSerializeFMUstate(b"\0" * 64)
    errors = [m for status, m in f.log if status >= 3]
    assert any("communicationStepSize" in m for m in errors)
    assert any("fixed" in m for m in errors)
    assert all(len(m.splitlines()) == 1 for m in errors)
    f.doStep(0.0, 1e-3)  # the refused calls changed nothing: the right step still works
    f.terminate()
    with pytest.raises(FMICallException):
        f.doStep(1e-3, 1e-3)
    f.freeInstance()


def test_wrong_guid_is_refused(fat_fmu):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    f = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}",
                  unzipDirectory=extract(str(fat_fmu)), modelIdentifier="FatController",
                  instanceName="x")
    log: list = []
    # own callbacks: fmpy's default logger proxy may point at a callback freed since (it crashed)
    with pytest.raises(Exception):
        f.instantiate(callbacks=_callbacks(log))
    assert any("Wrong GUID" in m for _, m in log)


def test_guid_follows_the_start_values(fat_fmu):
    """FMUs exported with other values never share a guid (tools cache FMUs by it)."""
    md = ET.fromstring(zipfile.ZipFile(fat_fmu).read("modelDescription.xml"))
    s = load_scenario(CASE)
    assert md.get("guid") == guid(s)
    assert guid(load_scenario(CASE, ["controller.k_f=20"])) != guid(s)
    assert guid(load_scenario(CASE)) == guid(s)


def test_fmu_checks_its_parameters_at_initialization(fat_fmu, trace):
    """A free-space impedance with complex roots (B_d^2 < 4 M_d K_d) is refused by
    fmi2ExitInitializationMode, with the message naming it."""
    from fmpy.fmi1 import FMICallException

    f = _slave(fat_fmu)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.setReal([100 + REALS.index("B_d_y")], [10.0])
    with pytest.raises(FMICallException):
        f.exitInitializationMode()
    assert any("complex roots" in m and "B_d 10" in m for _, m in f.log)
    f.freeInstance()


@pytest.mark.parametrize("sets, field", [
    (["controller.law=adaptive_pid"], "controller.law"),
    (["sensor.noise=0.01"], "sensor"),
    (["references.f_d.interpolation=pchip"], "references.f_d.interpolation"),
])
def test_export_says_what_it_cannot_carry(sets, field, tmp_path, capsys):
    s = load_scenario(CASE, sets)
    with pytest.raises(ExportError, match=field.replace(".", r"\.")):
        start_values(s)
    out = tmp_path / "FAT.fmu"
    argv = ["export", "controller", str(CASE), "--out", str(out)]
    for kv in sets:
        argv += ["--set", kv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert field in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_unknown_law_variant_is_bad_input(tmp_path, capsys):
    with pytest.raises(ScenarioError, match="controller.variant"):
        load_scenario(CASE, ["controller.variant=quadratic"])
    assert main(["export", "controller", str(CASE), "--out", str(tmp_path / "F.fmu"),
                 "--set", "controller.variant=quadratic"]) == 2
    assert "controller.variant" in capsys.readouterr().err


def test_cli_writes_and_only_replaces_its_own(tmp_path, capsys):
    out = tmp_path / "FAT.fmu"
    assert main(["export", "controller", "4.1_ke40k", "--out", str(out)]) == 0
    assert zipfile.is_zipfile(out)
    assert main(["export", "controller", "4.1_ke40k", "--out", str(out)]) == 0  # ours: replaced
    other = tmp_path / "mine.fmu"
    other.write_text("not fatcosim's")
    assert main(["export", "controller", "4.1_ke40k", "--out", str(other)]) == 2
    assert other.read_text() == "not fatcosim's"
    assert "not written by fatcosim" in capsys.readouterr().err


def test_implementation_fmu_needs_a_kernel_law():
    with pytest.raises(ScenarioError, match="controller.implementation"):
        load_scenario(CASE, ["controller.law=adaptive_pid", "controller.implementation=fmu"])


def test_win64_dll_exports_only_fmi(tmp_path):
    """`--platform all` cross-compiles the same sources with mingw-w64 (-Werror): the DLL
    exports the fmi2 functions and nothing of the model or the kernel."""
    from fatcosim.plant.build import mingw_compiler

    cc = mingw_compiler()
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if cc is None or objdump is None:
        pytest.skip("mingw-w64 (gcc-mingw-w64-x86-64, .ci/run installs it) is not installed")
    fmu = build_controller_fmu(load_scenario(CASE), tmp_path / "FAT.fmu", platform="all")
    dll = tmp_path / "FatController.dll"
    dll.write_bytes(zipfile.ZipFile(fmu).read("binaries/win64/FatController.dll"))
    table = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True,
                           check=True).stdout
    exported = [w for w in table.split() if w.startswith("fmi2")]
    assert len(set(exported)) >= 30
    assert "fat_step" not in table and "fc_setup" not in table
