"""Start-up cost (issue 24): what `fatcosim run` no longer does twice or at all."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
S40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"


def test_parsing_run_imports_no_numpy():
    code = ("import sys; from fatcosim.cli import build_parser; "
            "a = build_parser('run').parse_args(['run', 'x.toml', '--no-plots']); "
            "print(int('numpy' in sys.modules), a.no_plots)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["0", "True"]


def test_the_other_commands_keep_their_help_and_defaults():
    from fatcosim.cli import build_parser
    from fatcosim.studies.compare import IMAGE_TOL
    from fatcosim.studies.baselines import STUDY

    c = build_parser("compare").parse_args(["compare", "a", "b"])
    assert c.image_tol == IMAGE_TOL
    full = build_parser()
    sub = next(a for a in full._actions if a.__class__.__name__ == "_SubParsersAction")
    text = sub.choices["baselines"].format_help()
    assert all(b.name in text for b in STUDY)
    from fatcosim.cli import _wrap_all
    only = build_parser("baselines")  # main wraps it when a help text is printed
    _wrap_all(only)
    assert text == next(a for a in only._actions
                        if a.__class__.__name__ == "_SubParsersAction").choices["baselines"].format_help()


def test_the_model_description_is_read_once_per_process(plant_fmu, monkeypatch):
    """The parent's check and a run's plant share one read of modelDescription.xml."""
    import fatcosim.plant.opening as fmu
    from fatcosim.engine.batch import check_plants
    from fatcosim.engine.master import open_plant
    from fatcosim.scenario.schema import load_scenario

    calls = []
    real = fmu.read_model_description
    monkeypatch.setattr(fmu, "read_model_description", lambda *a, **k: calls.append(a) or real(*a, **k))
    monkeypatch.setattr(fmu, "_DESCRIPTIONS", {})
    s = load_scenario(S40K, [f"plant.fmu='{plant_fmu}'"])
    assert check_plants([s], [plant_fmu]) is None
    open_plant(s, plant_fmu).close()
    assert len(calls) == 1


def test_the_fmi_version_is_read_once_per_file_version(plant_fmu, tmp_path, monkeypatch):
    """`fmi_version_of` reads the zip once per process and file version (the forked child
    inherits it); a rewritten file is read again."""
    import shutil
    import fatcosim.plant.opening as opening

    calls = []
    real = opening._read_fmi_version
    monkeypatch.setattr(opening, "_read_fmi_version", lambda p: calls.append(p) or real(p))
    monkeypatch.setattr(opening, "_VERSIONS", {})
    copy = tmp_path / "p.fmu"
    shutil.copy(plant_fmu, copy)
    assert opening.fmi_version_of(copy) == opening.fmi_version_of(copy) == "2.0"
    assert len(calls) == 1
    stat = copy.stat()
    import os
    os.utime(copy, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000_000))  # a new version of the file
    assert opening.fmi_version_of(copy) == "2.0"
    assert len(calls) == 2


def test_a_run_unpacks_only_what_it_loads(plant_fmu):
    """The plant's temporary folder holds its binary and model description, not the FMU's
    sources/ or documentation/ (which the FMU holds: else this test could not fail); the
    plant runs from it and the folder goes with close()."""
    import zipfile
    from fatcosim.plant.fmu import FMUPlant

    names = zipfile.ZipFile(plant_fmu).namelist()
    assert any(n.startswith("sources/") for n in names) and any(n.startswith("documentation/") for n in names)
    plant = FMUPlant(plant_fmu)
    try:
        y = plant.initialize(0.0, 1.0)
        unzip = Path(plant._unzip)
        got = sorted(str(p.relative_to(unzip)) for p in unzip.rglob("*") if p.is_file())
        assert got == sorted(n for n in names if not n.startswith(("sources/", "documentation/")))
        assert len(y) == len(plant.output_names)
    finally:
        plant.close()
    assert not unzip.exists()


def test_the_command_line_runs_numpy_without_a_blas_thread_pool():
    """`main` sets the BLAS thread counts to 1 before numpy's import, unless the environment
    names them."""
    import os
    code = ("import os, sys; from fatcosim.cli import main; "
            "rc = main(['scenarios', 'list']); "
            "print(rc, os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[-3:] == ["0", "1", "1"]
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env={**env, "OPENBLAS_NUM_THREADS": "2"})
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[-3:] == ["0", "2", "1"]


def _fresh(monkeypatch):
    import fatcosim.scenario.schema as schema
    monkeypatch.setattr(schema, "_PROFILES", {})
    return schema


def test_profiles_read_again_are_the_same_and_a_changed_one_is_new(monkeypatch):
    """A profile table read before gives the profile it gave (the tune's candidates and the
    plant child's runs rebuild the same ones); a changed table, or one read from a file, is
    read anew: every scenario equals one built with an empty memo."""
    schema = _fresh(monkeypatch)
    from fatcosim.scenario.schema import load_scenario, scenario_from_dict, scenario_to_dict

    base = scenario_to_dict(load_scenario(S40K))
    a, b = scenario_from_dict(base), scenario_from_dict(base)
    assert a == b and a.references.y_d is b.references.y_d and len(schema._PROFILES) >= 4
    moved = scenario_to_dict(a)
    moved["references"]["y_d"]["offset"] = base["references"]["y_d"]["offset"] + 0.001
    c = scenario_from_dict(moved)
    assert c.references.y_d != a.references.y_d and c.references.x_d is a.references.x_d
    schema._PROFILES.clear()
    assert scenario_from_dict(moved) == c and scenario_from_dict(base) == a


def test_a_profile_from_a_table_file_is_read_again(monkeypatch, tmp_path):
    _fresh(monkeypatch)
    from fatcosim.scenario.schema import load_scenario, scenario_from_dict, scenario_to_dict

    d = scenario_to_dict(load_scenario(S40K))
    table = tmp_path / "f.csv"
    d["references"]["f_d"] = {"kind": "profile", "table_file": str(table)}
    table.write_text("0, 1\n1, 2\n")
    first = scenario_from_dict(d, source=tmp_path / "s.toml").references.f_d
    table.write_text("0, 1\n1, 3\n")
    second = scenario_from_dict(d, source=tmp_path / "s.toml").references.f_d
    assert first.table == ((0.0, 1.0), (1.0, 2.0)) and second.table == ((0.0, 1.0), (1.0, 3.0))


def test_a_memo_key_tells_the_toml_types_apart():
    from fatcosim.scenario.schema import _frozen
    assert len({_frozen({"a": 1}), _frozen({"a": 1.0}), _frozen({"a": True})}) == 3
    assert _frozen({"t": [[0, 1.0]]}) == _frozen({"t": [[0, 1.0]]})


def test_a_reset_with_the_same_values_gives_what_a_fresh_check_gives(plant_fmu):
    """`FMUPlant.reset` keeps its last parameter check for the next reset with the same values
    (a tune's runs): the parameters sent, the notes and ``environment_sent`` are those of a
    check made anew; another value (also -0.0 for 0.0, 1 for 1.0), or a bad one, is checked."""
    from fatcosim.plant.environment import env_parameters
    from fatcosim.plant.fmu import FMUPlant, PlantError
    from fatcosim.scenario.schema import load_scenario

    s = load_scenario(S40K, [f"plant.fmu='{plant_fmu}'"])
    env = env_parameters(s)
    plant = FMUPlant(plant_fmu, s.plant.parameters, environment=env)
    try:
        plant.initialize(0.0, 0.1)
        fresh = (dict(plant.parameters), list(plant.notes), plant.environment_sent)
        for _ in range(2):
            plant.reset(s.plant.parameters, env)
            assert (plant.parameters, plant.notes, plant.environment_sent) == fresh
        name = next(k for k, v in env.items() if isinstance(v, float) and v == 0.0)
        plant.reset(s.plant.parameters, {**env, name: -0.0})
        assert str(plant.parameters[name]) == "-0.0"
        plant.reset(s.plant.parameters, env)
        assert str(plant.parameters[name]) == "0.0"
        with pytest.raises(PlantError, match=name):
            plant.reset(s.plant.parameters, {**env, name: "x"})
        plant.reset(s.plant.parameters, env)
        assert (plant.parameters, plant.notes, plant.environment_sent) == fresh
    finally:
        plant.close()
