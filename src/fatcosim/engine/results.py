"""Run results: recorded columns, metrics, and the files of a result folder."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..atomic import write_atomic
from .csvout import open_csv, write_rows, write_text

__all__ = ["COLUMNS", "COLUMN_UNITS", "METRIC_UNITS", "RunResult", "compute_metrics", "write_csv", "read_csv",
           "write_metrics", "write_units", "metric_units", "UNITS_SUFFIX", "save_run", "finish_run", "thin_csv", "run_files"]

#: Recorded columns, in file order (time first). Units: s, rad, rad/s, m, m/s, N, N/m, N m.
#: ``f_e`` is the plant's true force, ``f_m`` the sensor's measured one (the controller's
#: input); ``e_f`` is f_e - f_d of the true force.
COLUMNS = (
    "time", "q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e", "x_e", "k_e",
    "x_d", "y_d", "f_d", "e_f", "e_y", "xr_dot", "yr_dot", "z_x", "z_y", "omega_sum", "w_norm", "w6_norm",
    "tau1", "tau2", "contact", "f_m",
)

#: The unit of every recorded column (the ``result.csv.units.json`` sidecar). "1": dimensionless.
#: omega_sum is in the units of the target impedance (8)/(34) (N, as k_d (x - x'_e)); the weight
#: norms mix the units of the different weights and are reported as "mixed".
COLUMN_UNITS = {
    "time": "s", "q1": "rad", "q2": "rad", "dq1": "rad/s", "dq2": "rad/s", "x": "m", "y": "m",
    "vx": "m/s", "vy": "m/s", "f_e": "N", "x_e": "m", "k_e": "N/m", "x_d": "m", "y_d": "m", "f_d": "N",
    "e_f": "N", "e_y": "m", "xr_dot": "m/s", "yr_dot": "m/s", "z_x": "m/s", "z_y": "m/s", "omega_sum": "N",
    "w_norm": "mixed", "w6_norm": "mixed", "tau1": "N.m", "tau2": "N.m", "contact": "1", "f_m": "N",
}

#: The unit of every number in metrics.json that has one (its ``units`` map).
METRIC_UNITS = {
    "t_eval": "s", "n_eval": "1", "max_abs_ef": "N", "t_max_abs_ef": "s", "rms_ef": "N", "max_abs_ef_contact": "N",
    "max_abs_fd": "N", "t_contact": "s", "max_abs_ey": "m", "rms_ey": "m", "t_fail": "s", "t_reached": "s", "steps": "1",
    "planned_steps": "1",
    "step": "s", "wall_s": "s", "us_per_step": "us", "expected_max_abs_ef": "N", "expected_rms_ef": "N",
    "plant_fmi_version": "1", "expected_diverges": "1", "expected_tol": "N",
}

#: The sidecar of a CSV written by :func:`write_csv` that gives each column's unit.
UNITS_SUFFIX = ".units.json"


@dataclass
class RunResult:
    """Everything one run produced.

    Attributes
    ----------
    name : str
        Scenario name.
    columns : dict of str to ndarray
        Recorded signals (:data:`COLUMNS`), one sample per communication point
        actually reached (fewer than planned when the run stopped early).
    metrics : dict
        See :func:`compute_metrics`, plus ``stable``, ``reason``, ``t_fail``,
        ``steps``, ``wall_s``.
    log : list of (status, category, message)
        Messages the plant FMU logged.
    """

    name: str
    columns: dict[str, np.ndarray]
    metrics: dict
    log: list = field(default_factory=list)

    @property
    def stable(self) -> bool:
        return bool(self.metrics.get("stable"))


def _finite_max_abs(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(np.max(np.abs(a))) if a.size else None


def compute_metrics(columns: dict[str, np.ndarray], t_eval: float) -> dict:
    """Force and position tracking figures of one run.

    Returns
    -------
    dict
        ``max_abs_ef``, ``rms_ef``: over contact samples with t >= t_eval;
        ``max_abs_ef_contact``: over all contact samples; ``max_abs_ey``,
        ``rms_ey``: |y - y_d| over the whole run; ``t_contact``: first contact
        sample (None without contact); ``t_max_abs_ef``: when the max occurred;
        ``n_eval``: number of samples in the evaluation window; ``max_abs_fd``: the largest
        |f_d| at t >= t_eval, in contact or not (the bound of "stable"; None without samples there).
        Figures over an empty window are None.
    """
    t = columns["time"]
    contact = columns["contact"] > 0.5
    e_f = columns["e_f"]
    # half a nanosecond of slack: t comes from a counted grid t0 + n h
    window = contact & (t >= t_eval - 5e-10)
    m: dict = {"t_eval": float(t_eval), "n_eval": int(window.sum())}
    if window.any():
        ew = e_f[window]
        i = int(np.argmax(np.abs(ew)))
        m["max_abs_ef"] = float(abs(ew[i]))
        m["t_max_abs_ef"] = float(t[window][i])
        m["rms_ef"] = float(math.sqrt(np.mean(ew * ew)))
    else:
        m["max_abs_ef"] = m["t_max_abs_ef"] = m["rms_ef"] = None
    m["max_abs_fd"] = _finite_max_abs(columns["f_d"][t >= t_eval - 5e-10])
    m["max_abs_ef_contact"] = _finite_max_abs(e_f[contact]) if contact.any() else None
    m["t_contact"] = float(t[contact][0]) if contact.any() else None
    e_y = columns["e_y"]
    m["max_abs_ey"] = _finite_max_abs(e_y)
    fin = e_y[np.isfinite(e_y)]
    m["rms_ey"] = float(math.sqrt(np.mean(fin * fin))) if fin.size else None
    return m


def write_csv(path: str | Path, columns: dict[str, np.ndarray], *, every: int = 1,
              quoted: bool = False) -> None:
    """Write columns as CSV, time first; every ``every``-th row (the last row always kept).

    ``quoted=True`` quotes the header names (the FMI cross-check form).
    """
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    if every > 1 and len(data):
        idx = np.arange(0, len(data), every)
        if idx[-1] != len(data) - 1:
            idx = np.append(idx, len(data) - 1)
        data = data[idx]
    header = ",".join(f'"{n}"' if quoted else n for n in names)
    # the text np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.17g")
    # writes (lossless: every value reads back exactly), formatted in C (csvout)
    with open_csv(path) as f:
        if header:
            write_text(f, header + "\n")
        write_rows(f, data)


def read_csv(path: str | Path) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_csv` (or any CSV with a header row) into columns."""
    with open(path) as f:
        header = f.readline().strip()
    names = [n.strip().strip('"') for n in header.split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        return {n: np.zeros(0) for n in names}
    return {n: data[:, i] for i, n in enumerate(names)}


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.floating, np.integer)):
        return _jsonable(v.item())
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


def metric_units(metrics: dict) -> dict[str, str]:
    """The ``units`` map of ``metrics``: the unit of each of its keys that has one."""
    return {k: METRIC_UNITS[k] for k in metrics if k in METRIC_UNITS}


def write_metrics(path: str | Path, metrics: dict) -> None:
    """Write metrics as JSON (non-finite numbers as null), with a ``units`` map (key -> unit),
    atomically (a temporary file renamed)."""
    out = {k: v for k, v in metrics.items() if k != "units"}
    out["units"] = metric_units(out)
    path = Path(path)
    write_atomic(path, json.dumps(_jsonable(out), indent=2) + "\n", path.with_name(f".{path.name}.tmp-{os.getpid()}"))


def write_units(csv_path: str | Path, names) -> Path:
    """Write the sidecar ``<csv>.units.json`` of a result CSV: ``{"file", "units": {column: unit}}``.

    Kept apart from the CSV so that result.csv stays a plain one-header-row CSV (read by
    ``fmpy.util.read_csv``, :func:`read_csv` and ``fatcosim compare``). Columns without a
    known unit get ``null``.
    """
    csv_path = Path(csv_path)
    side = csv_path.with_name(csv_path.name + UNITS_SUFFIX)
    side.write_text(json.dumps({"file": csv_path.name, "units": {n: COLUMN_UNITS.get(n) for n in names}},
                               indent=2) + "\n")
    return side


def thin_columns(columns: dict[str, np.ndarray], max_rows: int = 20000) -> dict[str, np.ndarray]:
    """Every k-th sample of ``columns`` (and the last), at most about ``max_rows``: the rule of
    :func:`thin_csv` for samples in memory (a figure of a long run, drawn in seconds)."""
    n = len(columns["time"])
    k = max(1, -(-n // max_rows))
    if k == 1:
        return columns
    idx = np.arange(0, n, k)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return {name: np.asarray(c)[idx] for name, c in columns.items()}


def thin_csv(path: str | Path, n_rows: int, max_rows: int = 20000) -> dict[str, np.ndarray]:
    """Every k-th row of a result CSV (and its last), at most about ``max_rows``, read line by
    line: the columns for a figure of a long run without loading the whole file."""
    k = max(1, -(-int(n_rows) // max_rows))
    rows, last, names = [], None, []
    with open(path) as f:
        names = [n.strip() for n in f.readline().strip().split(",")]
        for i, line in enumerate(f):
            if i % k == 0:
                rows.append(line)
                last = None
            else:
                last = line
    if last is not None:
        rows.append(last)
    if not rows:
        return {n: np.zeros(0) for n in names}
    data = np.loadtxt(rows, delimiter=",", ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


def run_files() -> tuple[str, ...]:
    """The names of every file a run folder may hold (result.csv and what :func:`finish_run`
    writes, with metrics.json's temporary name in this process): what a folder written as it
    goes claims for a member's folder before writing it."""
    return ("result.csv", "result.csv" + UNITS_SUFFIX, "scenario.toml", "plant.log", "force.png", "position.png",
            "metrics.json", f".metrics.json.tmp-{os.getpid()}")


def finish_run(folder: str | Path, scenario, metrics: dict, log=(), *,
               columns: dict[str, np.ndarray] | None = None, plots: Callable | None = None) -> None:
    """Complete a run folder whose ``result.csv`` is written: scenario.toml, plant.log, the
    figures, and ``metrics.json`` last (a folder with metrics.json is complete).

    ``plots(folder, scenario, metrics, columns)`` draws the figures (the renderer is passed in
    from above, `fatcosim.studies.plots.run_figures`: the engine draws nothing itself); None
    draws none. ``columns`` are the samples for the figures; None reads them back from
    result.csv, thinned. A figure that cannot be drawn is noted in ``metrics["plot_error"]``,
    never fatal.
    """
    from ..scenario.schema import dumps_toml, scenario_to_dict

    folder = Path(folder)
    if (folder / "result.csv").is_file():
        with open(folder / "result.csv") as f:
            names = [n.strip() for n in f.readline().strip().split(",")]
        write_units(folder / "result.csv", names)
    (folder / "scenario.toml").write_text(
        "# The scenario as run (file plus --set overrides), written by fatcosim.\n"
        + dumps_toml(scenario_to_dict(scenario)))
    if log:
        (folder / "plant.log").write_text("".join(f"[{s}] {c}: {m}\n" for s, c, m in log))
    if plots:
        try:
            if columns is None:
                n = sum(1 for _ in open(folder / "result.csv")) - 1
                columns = thin_csv(folder / "result.csv", n) if n > 0 else None
            if columns is not None and len(columns["time"]):
                plots(folder, scenario, metrics, columns)
        except Exception as exc:  # a figure is not worth the run
            metrics = {**metrics, "plot_error": f"{type(exc).__name__}: {exc}"}
            for png in ("force.png", "position.png"):
                (folder / png).unlink(missing_ok=True)
    write_metrics(folder / "metrics.json", metrics)


def save_run(result: RunResult, scenario, out_root: str | Path, *, plots: Callable | None = None) -> Path:
    """Write a run's folder ``out_root/<name>/``: result.csv, scenario.toml, plots, metrics.json.

    The folder is written under a temporary name, marked and renamed into place when
    complete (an earlier folder of that name is replaced whole when fatcosim wrote all of
    it, see `fatcosim.engine.outdir.check_replaceable`), whatever the run's outcome, so
    a diverged run keeps its samples up to the failure. ``plots``: the renderer of
    :func:`finish_run` (None: no figures). Returns the folder.
    """
    from .outdir import StagedDir

    Path(out_root).mkdir(parents=True, exist_ok=True)
    staged = StagedDir(out_root, result.name, "run")
    try:
        write_csv(staged.path / "result.csv", result.columns, every=scenario.run.output_every)
        finish_run(staged.path, scenario, result.metrics, result.log, columns=result.columns, plots=plots)
        return staged.commit()
    finally:
        staged.discard()
