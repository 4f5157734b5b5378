"""One scenario lookup for every command and the Python API; `fatcosim scenarios list|copy`
(issue 23, item 1)."""
from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.data import SET_ORDER, resolve_scenario_path, scenarios_dir
from fatcosim.scenario.catalog import CatalogError, copy_scenario, entries, sets
from fatcosim.scenario.schema import load_scenario

SHIPPED = scenarios_dir()


@pytest.fixture
def elsewhere(tmp_path, monkeypatch):
    """The current folder is an empty one outside the checkout, as for an installed user."""
    d = tmp_path / "elsewhere"
    d.mkdir()
    monkeypatch.chdir(d)
    return d


@pytest.mark.parametrize("given, expected", [
    ("4.1_ke40k", "paper/4.1_ke40k.toml"),             # a bare name: the first set of SET_ORDER
    ("4.1_ke40k.toml", "paper/4.1_ke40k.toml"),
    ("paper-gains/4.1_ke40k", "paper-gains/4.1_ke40k.toml"),
    ("paper-gains/4.1_ke40k.toml", "paper-gains/4.1_ke40k.toml"),
    ("scenarios/paper/4.1_ke10k.toml", "paper/4.1_ke10k.toml"),
    ("fd_chirp", "examples/fd_chirp.toml"),
    ("4.1_ke40k__fat", "baselines/4.1_ke40k__fat.toml"),
    ("tuned/robust_all/4.1_ke40k", "tuned/robust_all/4.1_ke40k.toml"),
    ("paper", "paper"),
])
def test_lookup_from_any_folder(elsewhere, given, expected):
    assert resolve_scenario_path(given) == SHIPPED / expected


def test_lookup_keeps_what_exists_and_what_is_unknown(elsewhere):
    (elsewhere / "4.1_ke40k.toml").write_text("name = 'mine'\n")
    assert resolve_scenario_path("4.1_ke40k.toml") == Path("4.1_ke40k.toml")  # the user's own file wins
    assert resolve_scenario_path("no_such_case") == Path("no_such_case")
    assert resolve_scenario_path("") == Path("")


def test_set_order_names_real_sets():
    assert set(SET_ORDER) <= set(sets())


def test_load_scenario_takes_a_name_from_any_folder(elsewhere):
    s = load_scenario("4.1_ke40k")
    assert s.name == "4.1_ke40k" and s.source == SHIPPED / "paper" / "4.1_ke40k.toml"
    assert load_scenario("paper-gains/4.1_ke40k").run.step == 1e-6


def test_study_loaders_find_shipped_scenarios_from_any_folder(elsewhere):
    """sweep, tune and baselines said "no such file" / "missing base scenario" outside a checkout."""
    from fatcosim.studies import baselines, sweep, tune
    specs = sweep.load_specs(["scenarios/paper/4.1_ke40k.toml"], [], [{"controller.k_f": 30.0}],
                             keep_samples=False)
    assert [s.label for s in specs] == ["0/4.1_ke40k"]
    assert [s.name for s in tune._load(["4.1_ke10k"], [])] == ["4.1_ke10k"]
    path, s = baselines._load_base(baselines.DEFAULT_DIR, "4.1_ke40k", "fat")
    assert path == SHIPPED / "baselines" / "4.1_ke40k__fat.toml" and s.name == "4.1_ke40k__fat"


def test_list_gives_each_file_its_description_and_expected_figure(capsys):
    paper = entries("paper")
    files = sorted(p.stem for p in (SHIPPED / "paper").glob("*.toml"))
    assert sorted(e.name for e in paper) == files and all(e.set == "paper" for e in paper)
    for e in paper:
        data = tomllib.loads(e.path.read_text())
        assert e.description == data["description"]
        assert e.expected == data.get("expected_max_abs_ef")
    assert main(["scenarios", "list", "--set", "paper"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(paper)
    row = next(line for line in lines if line.startswith("paper/4.1_ke40k "))
    assert "0.092 N" in row and "k_e = 40000" in row
    assert {e.set for e in entries("tuned")} >= {"tuned", "tuned/robust_all"}
    assert not any("params" in e.set for e in entries())  # overlays are not scenarios


def test_list_unknown_set_names_the_sets(capsys):
    assert main(["scenarios", "list", "--set", "papr"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --set papr: no such scenario set (sets: paper, examples") and err.count("\n") == 1


def test_copy_runs_as_it_is_with_its_table_file(elsewhere, capsys):
    assert main(["scenarios", "copy", "scanned_wall", "mine"]) == 0
    assert sorted(p.name for p in (elsewhere / "mine").iterdir()) == ["scanned_wall.csv", "scanned_wall.toml"]
    copy, shipped = load_scenario("mine/scanned_wall.toml"), load_scenario("examples/scanned_wall")
    assert copy == shipped  # every field (the table's rows included); only .source differs
    assert (elsewhere / "mine" / "scanned_wall.csv").read_bytes() == \
        (SHIPPED / "examples" / "scanned_wall.csv").read_bytes()


def test_copy_makes_a_relative_fmu_absolute(elsewhere):
    written = copy_scenario(SHIPPED / "examples" / "4.1_ke40k_pythonfmu.toml", elsewhere)
    fmu = tomllib.loads(written[0].read_text())["plant"]["fmu"]
    assert Path(fmu).is_absolute() and Path(fmu) == (SHIPPED.parent / "fmus" / "FingerPlantPy.fmu").resolve()


def test_copy_never_overwrites(elsewhere, capsys):
    mine = elsewhere / "4.1_ke40k.toml"
    mine.write_text("# my edits\n")
    assert main(["scenarios", "copy", "paper/4.1_ke40k", "."]) == 2
    err = capsys.readouterr().err
    assert "4.1_ke40k.toml: exists; fatcosim overwrites nothing it did not write" in err
    assert mine.read_text() == "# my edits\n"
    with pytest.raises(CatalogError, match="exists"):
        copy_scenario(SHIPPED / "paper" / "4.1_ke40k.toml", elsewhere)
    assert main(["scenarios", "copy", "no_such_case"]) == 2
    assert "no_such_case: no such scenario" in capsys.readouterr().err
