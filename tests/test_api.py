"""The front door: ``fatcosim.simulate``, ``fatcosim.load_scenario``, ``python -m fatcosim``.

The numbers of ``simulate`` are those of ``fatcosim run``: the same child-process run, so the
samples are compared bit for bit with the CLI's result.csv (written lossless with %.17g), not
within a tolerance.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fatcosim

#: A shortened §4.1 case (contact from about 0.1 s; the metrics window from t_eval = 0.15 s)
SHORT = ["run.stop_time=0.25"]


def _plant(plant_fmu) -> list[str]:
    return [f"plant.fmu={plant_fmu}"]


def test_import_fatcosim_loads_no_heavy_module():
    code = ("import sys, fatcosim; print(sorted(m for m in ('numpy', 'fmpy', 'matplotlib', 'dask', "
            "'fatcosim.api', 'fatcosim.scenario.schema') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_lazy_names_resolve_and_unknown_name_is_an_attribute_error():
    from fatcosim.scenario.schema import load_scenario

    assert fatcosim.load_scenario is load_scenario
    assert "simulate" in dir(fatcosim)
    with pytest.raises(AttributeError, match="no_such_thing"):
        fatcosim.no_such_thing  # noqa: B018


def test_load_scenario_finds_shipped_scenarios_from_an_empty_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    by_name = fatcosim.load_scenario("4.1_ke40k")
    by_set = fatcosim.load_scenario("paper/4.1_ke40k")
    by_readme_path = fatcosim.load_scenario("scenarios/paper/4.1_ke40k.toml")
    assert by_name == by_set == by_readme_path
    assert by_name.source.parent.name == "paper"
    with pytest.raises(fatcosim.ScenarioError, match="no_such_case"):
        fatcosim.load_scenario("no_such_case")


def test_simulate_from_an_empty_folder_gives_the_numbers_of_fatcosim_run(tmp_path, monkeypatch):
    # the default plant FMU (found and built as the CLI does), a shipped scenario by name
    cwd = tmp_path / "empty"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    r = fatcosim.simulate("4.1_ke40k", set=SHORT)
    assert list(cwd.iterdir()) == []  # without out nothing is written
    assert r.status == "complete" and r.stable and r.folder is None
    from fatcosim.cli import main

    assert main(["run", "4.1_ke40k", "--set", SHORT[0], "--out", str(tmp_path / "cli"), "--quiet",
                 "--no-plots"]) == 0
    folder = tmp_path / "cli" / r.scenario.name
    cli = np.genfromtxt(folder / "result.csv", delimiter=",", names=True)
    assert cli.dtype.names == r.data.dtype.names
    for name in cli.dtype.names:  # to the last bit (result.csv is %.17g)
        assert np.array_equal(cli[name], r.data[name], equal_nan=True), name
    metrics = json.loads((folder / "metrics.json").read_text())
    for key in ("max_abs_ef", "rms_ef", "t_max_abs_ef", "max_abs_ey", "t_contact", "n_eval", "steps"):
        assert r.metrics[key] == metrics[key], key
    # the grid: t = t0 + n h on the kept samples (output_every = 1 here), to 1 ulp of 0.25
    h = r.scenario.run.step
    n = np.arange(len(r.data))
    assert np.allclose(r.data["time"], r.scenario.run.start_time + n * h, rtol=0, atol=1e-15)
    assert r.data["time"][-1] == pytest.approx(0.25, abs=1e-12)


def test_data_is_a_structured_array_with_units(plant_fmu):
    from fatcosim.engine.results import COLUMN_UNITS, COLUMNS

    r = fatcosim.simulate("4.1_ke40k", set=SHORT + _plant(plant_fmu))
    assert r.data.dtype.names == COLUMNS
    assert r.data.units == {c: COLUMN_UNITS[c] for c in COLUMNS}
    assert r.data.units["f_e"] == "N" and r.data.units["time"] == "s"
    part = r.data[10:20]  # a slice keeps its units
    assert part.units == r.data.units and len(part) == 10
    # the metric is the figure of the samples: max |e_f| over contact at t >= t_eval
    window = (r.data["contact"] > 0.5) & (r.data["time"] >= r.scenario.run.t_eval - 5e-10)
    assert r.metrics["max_abs_ef"] == float(np.max(np.abs(r.data["e_f"][window])))


def test_simulate_with_out_writes_the_folder_and_returns_the_same_samples(plant_fmu, tmp_path):
    sets = SHORT + _plant(plant_fmu)
    mem = fatcosim.simulate("paper/4.1_ke40k", set=sets)
    disk = fatcosim.simulate("paper/4.1_ke40k", set=sets, out=tmp_path / "out", plots=False)
    assert disk.folder == tmp_path / "out" / mem.scenario.name
    assert (disk.folder / "metrics.json").is_file() and (disk.folder / ".fatcosim-owner.json").is_file()
    for name in mem.data.dtype.names:
        assert np.array_equal(mem.data[name], disk.data[name], equal_nan=True), name
    assert disk.data.units == mem.data.units
    for key in ("max_abs_ef", "rms_ef", "max_abs_ey", "status", "stable"):
        assert disk.metrics[key] == mem.metrics[key], key
    # a folder in the way that fatcosim did not write is refused, as `fatcosim run` refuses it
    mine = tmp_path / "mine" / mem.scenario.name
    mine.mkdir(parents=True)
    (mine / "notes.txt").write_text("mine")
    with pytest.raises(fatcosim.SimulationError) as err:
        fatcosim.simulate("paper/4.1_ke40k", set=sets, out=tmp_path / "mine", plots=False)
    assert err.value.exit_status == 2 and "notes.txt" in str(err.value)
    assert (mine / "notes.txt").read_text() == "mine"


def test_a_loaded_scenario_takes_overrides_and_params_files(plant_fmu, tmp_path):
    s = fatcosim.load_scenario("4.1_ke40k")
    overlay = tmp_path / "best.toml"
    overlay.write_text("[controller]\nk_f = 20.0\n[run]\nstop_time = 0.5\n")
    r = fatcosim.simulate(s, params=overlay, set=["run.stop_time=0.2"] + _plant(plant_fmu))
    assert r.scenario.controller.k_f == 20.0  # from the overlay
    assert r.scenario.run.stop_time == 0.2  # set wins over the overlay, as --set over --params
    assert r.data["time"][-1] == pytest.approx(0.2, abs=1e-12)
    assert s.run.stop_time == 0.6 and s.controller.k_f != 20.0  # the loaded one is unchanged


def test_bad_input_raises_the_one_line_errors_of_the_cli(plant_fmu, tmp_path):
    with pytest.raises(fatcosim.ScenarioError, match=r"controller\.k_ff"):
        fatcosim.simulate("4.1_ke40k", set=["controller.k_ff=2"])
    with pytest.raises(fatcosim.ScenarioError, match="no such FMU file"):
        fatcosim.simulate("4.1_ke40k", set=[f"plant.fmu={tmp_path / 'none.fmu'}"])


def test_a_diverging_run_is_a_result_not_an_exception(plant_fmu):
    # the paper's gains at 1 ms diverge within a few ms (README, "Two gain regimes")
    r = fatcosim.simulate("paper-gains/4.1_ke40k_at_1ms", set=_plant(plant_fmu))
    assert not r.stable and r.metrics["stable"] is False
    assert r.metrics["reason"]
    assert r.data["time"][-1] < r.scenario.run.stop_time


def test_a_crashing_plant_costs_only_its_run(tmp_path):
    # the plant raises SIGSEGV in doStep from t = FAULT_T: were it loaded in this process, the
    # test process would die; isolated, the run is a result "crashed" with its samples up to then
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from fault_plants import FAULT_T, build_fault_fmu

    fmu = build_fault_fmu("segv", tmp_path)
    r = fatcosim.simulate("4.1_ke40k", set=[f"plant.fmu={fmu}"])
    assert r.status == "crashed" and "SIGSEGV" in r.metrics["reason"]
    assert 0 < r.data["time"][-1] <= FAULT_T + 1e-12


def test_python_m_fatcosim_is_the_command_line(tmp_path):
    run = subprocess.run([sys.executable, "-m", "fatcosim", "--version"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert run.returncode == 0 and fatcosim.__version__ in run.stdout
    bad = subprocess.run([sys.executable, "-m", "fatcosim", "run", "no_such_case"], capture_output=True,
                         text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "no_such_case" in bad.stderr
