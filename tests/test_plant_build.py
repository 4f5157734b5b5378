"""The plant FMU as an artifact: build, staleness, validation, interface, cross-check
reference, rebuild from its sources."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.util import read_csv, validate_result
from fmpy.validation import validate_fmu

from fatcosim.plant import build
from fatcosim.plant.build import BuildError, build_fmu, ensure_fmu, fmu_is_stale

MODEL_DIR = build.MODEL_DIR
PLANT_OUTPUTS = build.OUTPUTS


def test_validate_fmu_reports_no_problems(plant_fmu):
    assert validate_fmu(str(plant_fmu)) == []


def test_fmu_contents(plant_fmu):
    names = set(zipfile.ZipFile(plant_fmu).namelist())
    assert names == {
        "modelDescription.xml",
        "binaries/linux64/FingerPlant.so",
        "sources/model.c", "sources/fmu_common.c", "sources/fmi2_glue.c", "sources/config.h",
        "sources/model.h", "sources/fmu_common.h", "sources/buildDescription.xml",
        "sources/fmu_core.c", "sources/fmu_core.h", "sources/fmu_model.h", "sources/fmu_entries.h",
        "documentation/FingerPlant_in.csv", "documentation/FingerPlant_ref.csv",
        "documentation/FingerPlant_ref.opt", "documentation/ReadMe.md",
        "documentation/index.html", "licenses/license.txt",
    }
    # the FMI headers come from fmpy at build time, never from the repository
    assert not list(build.PLANT_SRC.rglob("fmi2*.h"))


@pytest.mark.skipif(shutil.which("nm") is None, reason="nm (binutils) not installed")
def test_only_fmi2_functions_are_exported(plant_unzipdir):
    so = plant_unzipdir / "binaries" / "linux64" / "FingerPlant.so"
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True,
                         text=True, check=True).stdout
    symbols = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert symbols and all(s.startswith("fmi2") for s in symbols), symbols
    assert "fmi2DoStep" in symbols and "fmi2DeSerializeFMUstate" in symbols


def test_interface_as_in_architecture_md(plant_model_description):
    md = plant_model_description
    by_causality = {}
    for v in md.modelVariables:
        by_causality.setdefault(v.causality, []).append(v)
    assert [v.name for v in by_causality["input"]] == ["tau1", "tau2"]
    assert tuple(v.name for v in by_causality["output"]) == PLANT_OUTPUTS
    params = {v.name: v for v in by_causality["parameter"]}
    scalars = ["l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g", "b1", "b2", "Jm1", "Jm2",
               "d_e", "h_int", "use_tip_start", "x0", "y0", "q1_0", "q2_0", "xe_n", "ke_n"]
    scalars += [f"{p}_{k}" for p in ("xe", "ke") for k in ("offset", "amplitude", "period", "phase")]
    tables = [f"{p}_{c}[{i}]" for p in ("xe", "ke") for c in ("t", "v") for i in range(1, 17)]
    # issue 15: table files, sums of sines, chirps
    scalars += [f"{p}_{k}" for p in ("xe", "ke") for k in (
        "table_file", "sines_n", "chirp_amplitude", "chirp_f0", "chirp_rate", "chirp_t0")]
    tables += [f"{p}_sine_{c}[{i}]" for p in ("xe", "ke") for c in ("amplitude", "period", "phase")
               for i in range(1, 17)]
    assert set(params) == set(scalars) | set(tables)
    assert (params["xe_table_file"].type, params["ke_sines_n"].type) == ("String", "Integer")
    assert all(v.variability == "fixed" for v in params.values())
    assert (params["xe_n"].type, params["ke_n"].type, params["use_tip_start"].type) == (
        "Integer", "Integer", "Boolean")
    units = {"tau1": "N.m", "q1": "rad", "dq2": "rad/s", "x": "m", "vy": "m/s", "f_e": "N",
             "x_e": "m", "k_e": "N/m", "b1": "N.m.s/rad", "Jm2": "kg.m2", "d_e": "N.s/m",
             "h_int": "s", "xe_t[3]": "s", "ke_v[2]": "N/m", "xe_phase": "s"}
    by_name = {v.name: v for v in md.modelVariables}
    for name, unit in units.items():
        assert by_name[name].unit == unit, name
    assert all(v.unit for v in md.modelVariables if v.type == "Real")
    cs = md.coSimulation
    assert cs.modelIdentifier == "FingerPlant"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize
    de = md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 0.6, 1e-3)
    assert [c.name for c in md.logCategories] == ["logEvents", "logStatusError", "logAll"]


def test_start_values_are_equations_md_section_2(plant_defaults, plant_model_description):
    """Tolerance 1e-15 relative for I = m l^2 / 12 (the XML holds the rounded product)."""
    p = plant_defaults
    for name, value in dict(l1=0.045, l2=0.035, m1=0.040, m2=0.025, lc1=0.0225, lc2=0.0175,
                            g=9.81, b1=0, b2=0, Jm1=0, Jm2=0, d_e=0, h_int=1e-4,
                            x0=0.034, y0=0.025).items():
        assert p[name] == value, name
    assert p["I1"] == pytest.approx(0.040 * 0.045 ** 2 / 12, rel=1e-15)
    assert p["I2"] == pytest.approx(0.025 * 0.035 ** 2 / 12, rel=1e-15)
    # default wall: paper (60) and k_e = 40000
    assert (p["xe_offset"], p["xe_amplitude"], p["xe_phase"]) == (0.0375, 0.004, 0.0833)
    assert p["xe_period"] == pytest.approx(2 / 3, rel=1e-15)
    assert (p["ke_offset"], p["ke_amplitude"]) == (40000.0, 0.0)
    ints = {v.name: v.start for v in plant_model_description.modelVariables
            if v.type in ("Integer", "Boolean")}
    assert int(ints["xe_n"]) == 0 and int(ints["ke_n"]) == 0
    assert ints["use_tip_start"] in ("true", True)


def test_c_side_agrees_with_the_model_description(open_plant, plant_model_description):
    """Every variable of the XML is the C variable of that value reference: start values
    read back exactly, and the C error messages name each variable as the XML does."""
    p = open_plant(initialize=False)
    p.fmu.setupExperiment(startTime=0.0)
    p.fmu.enterInitializationMode()
    for v in plant_model_description.modelVariables:
        if v.start is None:
            continue
        if v.type == "Real":
            assert p.fmu.getReal([v.valueReference]) == [float(v.start)], v.name
        elif v.type == "Integer":
            assert p.fmu.getInteger([v.valueReference]) == [int(v.start)], v.name
        elif v.type == "String":
            assert p.fmu.getString([v.valueReference]) == [v.start.encode()], v.name
        else:
            assert p.fmu.getBoolean([v.valueReference]) == [v.start in ("true", True)], v.name
    q1_0, q2_0, x0, y0 = p.get("q1_0", "q2_0", "x0", "y0")
    q1, q2, x, y = p.get("q1", "q2", "x", "y")
    assert (q1, q2) == pytest.approx((q1_0, q2_0), abs=1e-15)  # q*_0 start = IK of (x0, y0)
    assert (x, y) == pytest.approx((x0, y0), abs=1e-15)
    p.fmu.exitInitializationMode()
    for v in plant_model_description.modelVariables:
        setter = {"Real": p.fmu.setReal, "Integer": p.fmu.setInteger,
                  "Boolean": p.fmu.setBoolean, "String": p.fmu.setString}[v.type]
        value = float("nan") if v.causality == "input" else "" if v.type == "String" else 0
        with pytest.raises(FMICallException):
            setter([v.valueReference], [value])
        expected = {"input": f"Variable {v.name} must be finite",
                    "output": f"Variable {v.name} is an output",
                    "parameter": f"Variable {v.name} can only be set",
                    "local": f"Variable {v.name} is a state derivative"}[v.causality]
        assert expected in p.errors()[-1], v.name


def test_reference_result_is_reproduced(plant_fmu):
    """simulate_fmu with the shipped input reproduces the shipped reference (FMI
    cross-check band rule: validate_result == 0, no sample outside the band)."""
    ref = read_csv(MODEL_DIR / "FingerPlant_ref.csv")
    assert ref.dtype.names == ("time", *PLANT_OUTPUTS)
    opts = build.read_opt(MODEL_DIR / "FingerPlant_ref.opt")
    assert opts == {"StartTime": 0.0, "StopTime": 0.6, "StepSize": 0.001, "RelTol": 0.0001}
    result = simulate_fmu(str(plant_fmu), start_time=opts["StartTime"],
                          stop_time=opts["StopTime"], output_interval=opts["StepSize"],
                          input=read_csv(MODEL_DIR / "FingerPlant_in.csv"),
                          output=list(PLANT_OUTPUTS))
    assert validate_result(result, ref) == 0
    assert ref["f_e"].max() > 0  # the reference has contact
    with zipfile.ZipFile(plant_fmu) as zf:
        assert zf.read("documentation/FingerPlant_ref.csv") == (
            MODEL_DIR / "FingerPlant_ref.csv").read_bytes()


def test_build_description_is_valid(plant_fmu):
    from fmpy.model_description import read_build_description

    configs = read_build_description(str(plant_fmu), validate=True)
    assert [c.modelIdentifier for c in configs] == ["FingerPlant"]
    assert configs[0].sourceFileSets[0].sourceFiles == ["model.c", "fmu_common.c", "fmi2_glue.c", "fmu_core.c"]
    md = read_model_description(str(plant_fmu))
    assert md.buildConfigurations[0].sourceFileSets[0].sourceFiles == ["model.c", "fmu_common.c", "fmi2_glue.c", "fmu_core.c"]


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is needed by fmpy's build")
def test_fmpy_rebuilds_the_fmu_from_its_sources(plant_fmu, tmp_path):
    """fmpy 0.3.32 has no util.compile_platform_binary; fmpy.build.build_platform_binary
    (CMake) compiles sources/ with fmpy's headers. The rebuilt binary gives the same
    trajectory to 1e-12 (different optimisation flags may reorder nothing we rely on)."""
    from fmpy import extract
    from fmpy.build import build_platform_binary

    unzipdir = Path(extract(str(plant_fmu), str(tmp_path / "fmu")))
    shutil.rmtree(unzipdir / "binaries")
    (tmp_path / "cmake").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "cmake")
    assert (unzipdir / "binaries" / "linux64" / "FingerPlant.so").is_file()
    kwargs = dict(stop_time=0.3, output=list(PLANT_OUTPUTS), start_values={"d_e": 5.0},
                  input=read_csv(MODEL_DIR / "FingerPlant_in.csv"))
    rebuilt = simulate_fmu(str(unzipdir), **kwargs)
    original = simulate_fmu(str(plant_fmu), **kwargs)
    for name in PLANT_OUTPUTS:
        np.testing.assert_allclose(rebuilt[name], original[name], rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------- build.py itself

def test_build_fmu_skips_when_up_to_date_and_ensure_fmu_rebuilds_when_stale(tmp_path):
    fmu = tmp_path / "FingerPlant.fmu"
    assert fmu_is_stale(fmu)
    assert build_fmu(fmu) == fmu and fmu.is_file()
    assert not fmu_is_stale(fmu)
    built = fmu.stat().st_mtime_ns
    assert build_fmu(fmu) == fmu and fmu.stat().st_mtime_ns == built  # up to date: skipped
    os.utime(fmu, ns=(0, 0))  # older than every source
    assert fmu_is_stale(fmu)
    assert ensure_fmu(fmu) == fmu
    assert not fmu_is_stale(fmu) and fmu.stat().st_mtime_ns > 0
    build_fmu(fmu, force=True)
    assert validate_fmu(str(fmu)) == []
    assert not list(tmp_path.glob(".*part"))  # no partial files left behind


def test_compiler_errors_raise_build_error_with_stderr(tmp_path):
    fake = tmp_path / "fakecc"
    fake.write_text("#!/bin/sh\necho 'model.c:1:1: error: this compiler refuses' >&2\nexit 1\n")
    fake.chmod(0o755)
    with pytest.raises(BuildError) as info:
        build_fmu(tmp_path / "x.fmu", force=True, cc=str(fake))
    assert "this compiler refuses" in str(info.value)
    assert "this compiler refuses" in info.value.stderr
    assert not (tmp_path / "x.fmu").exists()
    with pytest.raises(BuildError, match="not found"):
        build_fmu(tmp_path / "x.fmu", force=True, cc="no-such-compiler-here")


def test_python_m_build_is_fatcosim_build(tmp_path):
    """One build command: the module's is `fatcosim build`, its output and exit statuses (3: failed)."""
    out = tmp_path / "cli.fmu"
    proc = subprocess.run([sys.executable, "-m", "fatcosim.plant.build", "--out", str(out), "--force"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"built {out}" and out.is_file()
    bad = subprocess.run([sys.executable, "-m", "fatcosim.plant.build", "--out", str(tmp_path / "x.fmu"),
                          "--cc", "no-such-compiler"], capture_output=True, text=True)
    assert bad.returncode == 3 and "no-such-compiler" in bad.stderr and not (tmp_path / "x.fmu").exists()
    assert subprocess.run([sys.executable, "-m", "fatcosim.plant.build", "--no-such-option"],
                          capture_output=True, text=True).returncode == 2


def test_read_opt_uses_fmpys_checks(tmp_path):
    """The cross-check .opt is read by fmpy.util.read_ref_opt_file, which checks its required keys."""
    opts = build.read_opt(MODEL_DIR / "FingerPlant_ref.opt")
    assert (opts["StartTime"], opts["StopTime"], opts["StepSize"]) == (0.0, 0.6, 0.001)
    bad = tmp_path / "bad_ref.opt"
    bad.write_text("StartTime, 0.0\nStopTime, 0.6\nStepSize, 0.001\n")
    with pytest.raises(Exception, match="RelTol"):
        build.read_opt(bad)
