"""Packaging (issue 11, item 5): what a wheel carries, where an installed fatcosim finds its
files, and a wheel installed into a fresh venv running the paper's 4.1 case from a
temporary directory."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
import venv
from pathlib import Path

import pytest

import fatcosim.data as data

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_package_list_holds_every_package_under_src():
    # pyproject lists the packages (it maps plant_src/ and scenarios/ into the package, which
    # packages.find cannot); a new subpackage left out of the list would be missing from wheels
    found = {".".join(p.parent.relative_to(ROOT / "src").parts)
             for p in (ROOT / "src" / "fatcosim").rglob("__init__.py")}
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    mapped = set(PYPROJECT["tool"]["setuptools"]["package-dir"]) - {""}
    assert mapped == {"fatcosim.data.docs", "fatcosim.data.plant_src", "fatcosim.data.scenarios"}
    assert listed == found | mapped


def test_dependency_metadata():
    project = PYPROJECT["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]
    assert "Copyright (c) 2026 the fatcosim authors" in (ROOT / "LICENSE").read_text()
    deps = {d.split(">")[0].split("<")[0].split("=")[0].strip(): d for d in project["dependencies"]}
    assert "<0.4" in deps["fmpy"]  # we use fmpy's internals
    assert "Pillow" in deps  # studies.compare imports PIL
    assert "scipy" in deps  # kept at run time: pchip profiles (issue 15) and the tuner (issue 10)


def test_project_metadata():
    # issue 23, item 10: who, for which system; no invented URLs
    project = PYPROJECT["project"]
    assert project["authors"] == [{"name": "fatcosim developers"}]
    classifiers = project["classifiers"]
    assert "Operating System :: POSIX :: Linux" in classifiers  # fcntl in engine/outdir.py
    assert not [c for c in classifiers if c.startswith("License ::")]  # PEP 639: the SPDX field says it
    for c in classifiers:  # each names a Python version the package accepts
        if c.startswith("Programming Language :: Python :: 3."):
            minor = int(c.rsplit(".", 1)[1])
            assert minor >= int(project["requires-python"].split(".")[1]), c
    assert "urls" not in project
    assert "Linux" in (ROOT / "README.md").read_text().split("## What this is")[0]


def test_checkout_paths():
    assert data.checkout_root() == ROOT
    assert data.plant_src_dir() == ROOT / "plant_src"
    assert data.scenarios_dir() == ROOT / "scenarios"


def test_fmu_dir_outside_a_checkout(monkeypatch, tmp_path):
    monkeypatch.setattr(data, "checkout_root", lambda: None)
    monkeypatch.delenv("FATCOSIM_FMU_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    from fatcosim import __version__
    assert data.fmu_dir() == tmp_path / "fatcosim" / __version__ / "fmus"
    assert data.plant_src_dir() == Path(data.__file__).resolve().parent / "plant_src"
    monkeypatch.setenv("FATCOSIM_FMU_DIR", str(tmp_path / "mine"))
    assert data.fmu_dir() == tmp_path / "mine"


def test_scenario_paths_fall_back_to_the_shipped_copy(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    shipped = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
    assert data.resolve_scenario_path("scenarios/paper/4.1_ke40k.toml") == shipped
    assert data.resolve_scenario_path("scenarios/paper") == ROOT / "scenarios" / "paper"
    # a file of the user's wins; other missing paths stay as given (reported missing later)
    (tmp_path / "scenarios" / "paper").mkdir(parents=True)
    (tmp_path / "scenarios" / "paper" / "4.1_ke40k.toml").write_text("x")
    assert data.resolve_scenario_path("scenarios/paper/4.1_ke40k.toml") == Path(
        "scenarios/paper/4.1_ke40k.toml")
    assert data.resolve_scenario_path("scenarios/nope.toml") == Path("scenarios/nope.toml")
    assert data.resolve_scenario_path("my.toml") == Path("my.toml")


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert proc.returncode == 0, f"{cmd} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_runs_from_any_directory(tmp_path):
    """Build a wheel, install it (and its dependencies, from PyPI or pip's cache) into a new
    venv, and from an empty directory: build the plant FMU into the user cache, run the
    paper's 4.1 case by its README path, and get the figure the checkout gets."""
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)])
    (wheel,) = wheels.glob("fatcosim-*.whl")
    # every file of plant_src/ and scenarios/ (tables beside the scenarios too), docs/plant.md and
    # docs/equations.md
    import zipfile
    with zipfile.ZipFile(wheel) as zf:
        shipped = {n for n in zf.namelist() if n.startswith("fatcosim/data/")}
    for top in ("plant_src", "scenarios"):
        files = {f"fatcosim/data/{p.relative_to(ROOT).as_posix()}"
                 for p in (ROOT / top).rglob("*") if p.is_file() and "__pycache__" not in p.parts}
        assert files <= shipped, files - shipped
    # every doc a command, a report or the FMU cites (issue 23: an installed report said
    # docs/reproduction.md was "not written yet")
    docs = {f"fatcosim/data/docs/{p.name}" for p in (ROOT / "docs").glob("*.md")}
    assert {"fatcosim/data/docs/plant.md", "fatcosim/data/docs/equations.md"} <= docs <= shipped, docs - shipped
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    _run([str(py), "-m", "pip", "install", "-q", str(wheel)])
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FATCOSIM_FMU_DIR")}
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
    fatcosim = str(env_dir / "bin" / "fatcosim")

    where = _run([str(py), "-c", "import fatcosim.data as d, fatcosim.plant.build as b; "
                  "print(d.checkout_root()); print(b.DEFAULT_FMU); print(b.MODEL_DIR)"],
                 cwd=work, env=env).stdout.split()
    assert where[0] == "None"  # the installed copy, not this checkout
    assert Path(where[1]).is_relative_to(tmp_path / "cache")
    assert Path(where[2]).is_relative_to(env_dir) and (Path(where[2]) / "model.c").is_file()
    # beside plant_src/ as in the checkout: docs/plant.md (the FMU's documentation is made from it)
    assert (Path(where[2]).parents[1] / "docs" / "plant.md").is_file()

    built = _run([fatcosim, "build"], cwd=work, env=env).stdout
    assert Path(where[1]).is_file() and where[1] in built
    out = tmp_path / "results"
    _run([fatcosim, "run", "scenarios/paper/4.1_ke40k.toml", "--out", str(out), "--quiet",
          "--no-plots"], cwd=work, env=env)
    m = json.loads((out / "4.1_ke40k" / "metrics.json").read_text())
    assert m["stable"] and m["fmu"] == where[1]
    # the same FMU source and controller as the checkout's run (tests/test_plant_swap.py)
    assert m["max_abs_ef"] == pytest.approx(0.0920, abs=1e-4)
    assert list(work.iterdir()) == []  # nothing written into the working directory
    # a bare name, and the docs a report cites, from the installed package (issue 23, item 1)
    listed = _run([fatcosim, "scenarios", "list", "--set", "paper"], cwd=work, env=env).stdout
    assert "paper/4.1_ke40k " in listed
    docs = _run([str(py), "-c", "import fatcosim.data as d; print(d.docs_dir())"], cwd=work, env=env).stdout.strip()
    assert Path(docs).is_relative_to(env_dir) and (Path(docs) / "reproduction.md").is_file()
