"""result.csv is lossless (issue 23, item 6): every value reads back as the double the run
computed, so the run's own metrics can be recomputed from the file, to the last bit; and
loading it is one line in pandas and in fmpy."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine.master import run_scenario
from fatcosim.engine.results import COLUMNS, read_csv, save_run
from fatcosim.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parents[1]
#: Two 1 ms paper cases (result.csv holds every control sample): a constant wall, and
#: Case 3, whose e_f is large and whose walls are tables.
CASES = ("4.1_ke40k", "4.2.3_case3")


@pytest.fixture(scope="module")
def runs(plant_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("lossless")
    made = {}
    for name in CASES:
        scenario = load_scenario(ROOT / "scenarios" / "paper" / f"{name}.toml")
        assert scenario.run.output_every == 1
        result = run_scenario(scenario, fmu=plant_fmu)
        save_run(result, scenario, out, plots=False)
        made[name] = (result, out / name)
    return made


def _max_abs_ef(time, contact, e_f, t_eval):
    # the window of results.compute_metrics: contact samples from t_eval on (half a ns of slack)
    window = (contact > 0.5) & (time >= t_eval - 5e-10)
    return float(np.max(np.abs(e_f[window])))


@pytest.mark.parametrize("name", CASES)
def test_every_value_reads_back_exactly(runs, name):
    result, folder = runs[name]
    cols = read_csv(folder / "result.csv")
    assert list(cols) == list(COLUMNS)
    for c in COLUMNS:
        got, want = cols[c], np.asarray(result.columns[c], dtype=float)
        same = (got.view(np.uint64) == want.view(np.uint64)) | (np.isnan(got) & np.isnan(want))
        assert same.all(), (c, want[~same][:3], got[~same][:3])


@pytest.mark.parametrize("name", CASES)
def test_max_abs_ef_from_the_file_equals_metrics_json(runs, name):
    _, folder = runs[name]
    metrics = json.loads((folder / "metrics.json").read_text())
    cols = read_csv(folder / "result.csv")
    mx = _max_abs_ef(cols["time"], cols["contact"], cols["e_f"], metrics["t_eval"])
    assert mx == metrics["max_abs_ef"]  # exactly: the same doubles


def test_one_line_in_pandas(runs):
    pd = pytest.importorskip("pandas")
    result, folder = runs[CASES[1]]
    metrics = json.loads((folder / "metrics.json").read_text())
    df = pd.read_csv(folder / "result.csv")  # pandas >= 3: its default parser is exact
    assert list(df.columns) == list(COLUMNS)
    for c in COLUMNS:
        np.testing.assert_array_equal(df[c].to_numpy(dtype=float), result.columns[c])
    assert _max_abs_ef(df["time"].to_numpy(), df["contact"].to_numpy(), df["e_f"].to_numpy(),
                       metrics["t_eval"]) == metrics["max_abs_ef"]


def test_one_line_in_fmpy(runs):
    from fmpy.util import read_csv as fmpy_read_csv

    result, folder = runs[CASES[0]]
    metrics = json.loads((folder / "metrics.json").read_text())
    rec = fmpy_read_csv(str(folder / "result.csv"))
    assert rec.dtype.names == tuple(COLUMNS)
    for c in COLUMNS:
        np.testing.assert_array_equal(rec[c], result.columns[c])
    assert _max_abs_ef(rec["time"], rec["contact"], rec["e_f"], metrics["t_eval"]) == \
        metrics["max_abs_ef"]
