"""Issue 11, item 6: FMUs a tool user (Simulink, Dymola, OpenModelica) can pick up: metadata,
bounds, documentation/index.html, licenses/, portable build flags, a win64 binary."""

from __future__ import annotations

import datetime as dt
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fatcosim import __version__
from fatcosim.plant import build
from fatcosim.plant.build import BuildError, build_fmu, build_fmu3, fmi_headers_dir, mingw_compiler

from pe_exports import IMAGE_FILE_MACHINE_AMD64, read_pe

needs_mingw = pytest.mark.skipif(
    mingw_compiler() is None,
    reason=f"the mingw-w64 cross compiler {build.MINGW_CC} is not installed "
           "(apt-get install gcc-mingw-w64-x86-64; .ci/run installs it)")


@pytest.fixture(scope="module")
def plant3_fmu(tmp_path_factory) -> Path:
    return build_fmu3(tmp_path_factory.mktemp("fmu3") / "FingerPlant3.fmu", force=True)


@pytest.fixture(scope="module")
def both(plant_fmu, plant3_fmu):
    return {2: plant_fmu, 3: plant3_fmu}


@pytest.mark.parametrize("fmi", [2, 3])
def test_metadata(both, fmi, monkeypatch, tmp_path):
    md = read_model_description(str(both[fmi]))
    assert md.author == "fatcosim authors"
    assert md.version == __version__
    assert md.copyright.startswith("Copyright (c) fatcosim authors")
    assert md.license.startswith("MIT")
    built = dt.datetime.strptime(md.generationDateAndTime, "%Y-%m-%dT%H:%M:%SZ")
    age = dt.datetime.now(dt.timezone.utc).replace(tzinfo=None) - built
    assert dt.timedelta(0) <= age < dt.timedelta(hours=12)  # stamped by this session's build
    # a reproducible build takes its time from SOURCE_DATE_EPOCH
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    out = (build_fmu if fmi == 2 else build_fmu3)(tmp_path / "r.fmu", force=True)
    assert read_model_description(str(out)).generationDateAndTime == "2023-11-14T22:13:20Z"
    assert validate_fmu(str(out)) == []


#: Parameters the C side refuses below 0 (> 0 or >= 0), and the tables' row counts.
NONNEGATIVE = ("l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "b1", "b2", "Jm1", "Jm2", "d_e",
               "xe_period", "ke_period")


def test_bounds_are_declared_and_enforced(plant_model_description, open_plant):
    """Each declared min/max is a bound the FMU refuses to cross when it leaves initialization
    mode, and every bound the C code checks on a single parameter is declared."""
    by_name = {v.name: v for v in plant_model_description.modelVariables}
    bounded = {n for n, v in by_name.items() if v.min is not None or v.max is not None}
    counts = {"xe_n", "ke_n", "xe_sines_n", "ke_sines_n"}
    assert bounded == set(NONNEGATIVE) | counts | {"f_e", "k_e", "h_int"}
    for name in NONNEGATIVE:
        assert float(by_name[name].min) == 0.0 and by_name[name].max is None, name
    # h_int >= 1e-12 s (issue 19: 0 passed the declared min and failed in the FMU)
    assert float(by_name["h_int"].min) == 1e-12 and by_name["h_int"].max is None
    for name in counts:
        assert (int(by_name[name].min), int(by_name[name].max)) == (0, 16)
    for name in ("f_e", "k_e"):  # outputs: the model guarantees them
        assert by_name[name].causality == "output" and float(by_name[name].min) == 0.0
    for v in plant_model_description.modelVariables:
        if v.causality != "parameter" or (v.min is None and v.max is None):
            continue
        bad = {"Real": float(v.min) - 1e-3, "Integer": int(v.max or 0) + 1}[v.type]
        p = open_plant(initialize=False)
        p.fmu.setupExperiment(startTime=0.0)
        p.fmu.enterInitializationMode()
        p.set({v.name: bad})
        with pytest.raises(FMICallException):
            p.fmu.exitInitializationMode()
        assert v.name in p.errors()[-1], (v.name, p.errors()[-1])


@pytest.mark.parametrize("fmi", [2, 3])
def test_documentation_and_licenses(both, fmi):
    with zipfile.ZipFile(both[fmi]) as zf:
        page = zf.read("documentation/index.html").decode()
        license_txt = zf.read("licenses/license.txt").decode()
        xml = zf.read("modelDescription.xml").decode()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    # rendered from docs/plant.md: headings, the equations, the tables
    source = build.PLANT_DOC.read_text()
    for heading in re.findall(r"^## (.+)$", source, flags=re.M):
        assert f"<h2>{heading}</h2>" in page, heading
    assert "M(q) q'' + C(q, q') q' + G(q)" in page
    assert "f_e = max(0, k_e(t) (x - x_e(t)) + d_e vx)" in page
    assert page.count("<table>") >= 4 and "| name |" not in page  # markdown tables became HTML
    # and the variables of this FMU, from its model description
    root = ET.fromstring(xml)
    names = [v.get("name") for v in root.find("ModelVariables")]
    assert len(names) > 100
    for name in names:
        assert f"<td>{name}</td>" in page, name
    assert f"FMI {'2.0' if fmi == 2 else '3.0'}" in page
    header = page.split("<body>")[1].split("</em>")[0]  # what this FMU offers
    assert ("and Model Exchange" in header) == (fmi == 2) and "co-simulation" in header
    assert "MIT License" in license_txt and "Copyright (c) fatcosim authors" in license_txt


@pytest.mark.parametrize("fmi", [2, 3])
def test_build_description_has_portable_flags(both, fmi):
    """No gcc-only flags in the build description: a rebuild with another compiler (MSVC,
    clang-cl) must not fail on them. Internal symbols stay hidden through model.h /
    fmu_common.h themselves (test_plant_build rebuilds with fmpy's CMake)."""
    with zipfile.ZipFile(both[fmi]) as zf:
        text = zf.read("sources/buildDescription.xml").decode()
    root = ET.fromstring(text)
    sets = root.findall(".//SourceFileSet")
    assert sets and all(s.get("compilerOptions") is None for s in sets)
    assert not re.search(r"-W|-f[a-z]|-std", text)


def _declared(fmi: int) -> set[str]:
    header = (fmi_headers_dir() / f"fmi{fmi}Functions.h").read_text()
    return set(re.findall(rf"FMI{fmi}_Export\s+\w+TYPE\s+(fmi{fmi}\w+);", header))


@needs_mingw
def test_platform_all_packs_a_win64_dll_beside_linux64(tmp_path):
    out2, out3 = tmp_path / "FingerPlant.fmu", tmp_path / "FingerPlant3.fmu"
    for fmi, out in ((2, out2), (3, out3)):
        proc = subprocess.run([sys.executable, "-m", "fatcosim.cli", "build", "--platform", "all",
                               "--fmi", str(fmi), "-o", str(out)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    expected = {2: ("binaries/linux64/FingerPlant.so", "binaries/win64/FingerPlant.dll"),
                3: ("binaries/x86_64-linux/FingerPlant.so", "binaries/x86_64-windows/FingerPlant.dll")}
    for fmi, out in ((2, out2), (3, out3)):
        with zipfile.ZipFile(out) as zf:
            binaries = sorted(n for n in zf.namelist() if n.startswith("binaries/"))
            assert binaries == sorted(expected[fmi])
            dll = tmp_path / f"fmi{fmi}.dll"
            dll.write_bytes(zf.read(expected[fmi][1]))
        pe = read_pe(dll)
        assert pe.machine == IMAGE_FILE_MACHINE_AMD64 and pe.is_dll and pe.pe32_plus
        assert pe.dll_name == "FingerPlant.dll"
        # libgcc linked in: nothing beyond the Windows C runtime is needed
        assert sorted(n.lower() for n in pe.imports) == ["kernel32.dll", "msvcrt.dll"]
        # exactly the FMI functions of the header: 44 for FMI 2.0 (CS and ME), 75 for FMI 3.0
        assert set(pe.exports) == _declared(fmi)
        assert len(pe.exports) == {2: 44, 3: 75}[fmi]
        assert validate_fmu(str(out)) == []
    # and the linux binary beside it still runs
    with zipfile.ZipFile(out2) as zf:
        assert zf.read("binaries/linux64/FingerPlant.so")[:4] == b"\x7fELF"


def test_win64_without_mingw_is_a_clear_build_error(monkeypatch, tmp_path):
    monkeypatch.setenv("FATCOSIM_MINGW_CC", "no-such-mingw-gcc")
    assert mingw_compiler() is None
    with pytest.raises(BuildError, match="apt-get install gcc-mingw-w64-x86-64"):
        build_fmu(tmp_path / "x.fmu", force=True, platform="all")
    assert not (tmp_path / "x.fmu").exists()
    with pytest.raises(BuildError, match="unknown platform 'win32'"):
        build_fmu(tmp_path / "x.fmu", force=True, platform="win32")
