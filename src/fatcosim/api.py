"""The front door: run a scenario from Python as ``fatcosim run`` does, and get its numbers back.

``fatcosim.simulate`` loads a scenario (a file, a shipped scenario's name or a loaded
`fatcosim.scenario.schema.Scenario`), applies ``--set``-style overrides and parameter overlay
files, builds the default plant FMU when it is missing or stale, checks the plant against the
scenario, and runs it with the plant in a child process of its own (`fatcosim.engine.child`),
exactly as the command line does: a plant that crashes or hangs costs only the run, which the
result reports with its ``status``. The samples come back as a numpy structured array, as
``fmpy.simulate_fmu`` returns them, with the unit of each column in its ``units``; the figures
as the dict ``metrics.json`` holds. With ``out`` the run folder is written too
(``out/<name>/``, by `fatcosim.engine.batch.run_batch`, as ``fatcosim run --out`` writes it) and
the samples are read back from its ``result.csv``, which holds them to the last bit.

This module is imported on first use of ``fatcosim.simulate`` (``import fatcosim`` stays cheap).
See docs/api.md.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

__all__ = ["simulate", "SimulationResult", "Trace", "SimulationError", "as_scenario"]


class SimulationError(RuntimeError):
    """A run that could not be started or whose results could not be written (one line).

    Attributes
    ----------
    exit_status : int
        The status ``fatcosim run`` exits with in the same case (1 writing failed, 2 bad input,
        such as an output folder fatcosim did not write).
    """

    def __init__(self, message: str, exit_status: int) -> None:
        super().__init__(message)
        self.exit_status = exit_status


class Trace(np.ndarray):
    """A run's samples: a numpy structured array (one float64 field per column of result.csv,
    :data:`fatcosim.engine.results.COLUMNS`, ``time`` first) with ``units``, the unit of each
    field (:data:`fatcosim.engine.results.COLUMN_UNITS`; ``"1"`` dimensionless)."""

    units: dict[str, str]

    def __array_finalize__(self, obj) -> None:
        self.units = dict(getattr(obj, "units", None) or {})


@dataclass
class SimulationResult:
    """What one `simulate` call produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario as run (overrides applied).
    metrics : dict
        The run's figures and outcome, as ``metrics.json`` holds them (``max_abs_ef``,
        ``rms_ef``, ``stable``, ``status``, ``reason``, ...; docs/scenarios.md).
    data : Trace
        The recorded samples (every ``run.output_every``-th and the last), a structured array
        with ``data.units``.
    log : list of (status, category, message)
        What the plant logged.
    folder : Path or None
        The run folder written (``out/<name>/``), None without ``out``.
    """

    scenario: object
    metrics: dict
    data: Trace
    log: list = field(default_factory=list)
    folder: Path | None = None

    @property
    def status(self) -> str:
        """``"complete"``, ``"diverged"``, ``"crashed"``, ``"timeout"``, ``"failed"`` or
        ``"interrupted"`` (`fatcosim.engine.tasks.STATUSES`)."""
        return str(self.metrics.get("status"))

    @property
    def stable(self) -> bool:
        """True when the run completed bounded and plausible (what ``fatcosim run`` exits 0 for)."""
        return self.metrics.get("status") == "complete" and bool(self.metrics.get("stable"))


def _trace(columns: dict[str, np.ndarray]) -> Trace:
    from .engine.results import COLUMN_UNITS, COLUMNS

    names = [c for c in COLUMNS if c in columns]
    n = len(columns[names[0]]) if names else 0
    table = np.zeros(n, dtype=[(c, np.float64) for c in names])
    for c in names:
        table[c] = columns[c]
    out = table.view(Trace)
    out.units = {c: COLUMN_UNITS.get(c) for c in names}
    return out


def as_scenario(scenario, sets: Iterable[str] = (), params=None, *, force: bool = False):
    """The `Scenario` of a `simulate` call: loaded from a path or shipped name (found as every
    command finds it, `fatcosim.data.resolve_scenario_path`), or a loaded one revalidated with
    the overrides. ``params`` files' overrides come first, ``sets`` after (so they win), as
    ``--params`` and ``--set`` on the command line.

    Raises
    ------
    ScenarioError
        A file that cannot be read, a bad override or value (one line naming file and key).
    """
    from .scenario.overlay import overlay_sets
    from .scenario.schema import Scenario, load_scenario, scenario_from_dict, scenario_to_dict

    if isinstance(sets, str):
        sets = [sets]
    if params is None:
        params = []
    elif isinstance(params, (str, os.PathLike)):
        params = [params]
    overrides: list[str] = []
    for f in params:
        overrides += overlay_sets(f)
    overrides += list(sets)
    if isinstance(scenario, Scenario):
        if not overrides:
            return scenario
        return scenario_from_dict(scenario_to_dict(scenario), scenario.source, overrides, force=force)
    return load_scenario(scenario, overrides, force=force)


def _plant_for(s) -> Path:
    """The checked plant FMU of ``s`` (the default one built when missing or stale)."""
    from .engine.master import open_plant, resolve_fmu
    from .scenario.schema import ScenarioError

    if s.plant.fmu is not None and not Path(s.plant.fmu).is_file():
        raise ScenarioError(str(s.source or "<scenario>"), "plant.fmu", f"{s.plant.fmu}: no such FMU file")
    fmu = resolve_fmu(s)  # BuildError when the default plant cannot be built
    open_plant(s, fmu).close()  # PlantError: the contract, the parameters, the platform's binary
    return fmu


def _stopped(signum: int):
    import signal

    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return SystemExit(128 + int(signum))


def simulate(scenario, *, set: Iterable[str] = (), params=None, out: str | os.PathLike | None = None,
             plots: bool = True, force: bool = False) -> SimulationResult:
    """Run one scenario with its plant isolated in a child process, as ``fatcosim run`` does.

    Parameters
    ----------
    scenario : str, Path or Scenario
        A scenario file, a shipped scenario (``"4.1_ke40k"``, ``"paper/4.1_ke40k"``; from any
        directory), or a `Scenario` (`fatcosim.load_scenario`).
    set : iterable of str
        ``"dotted.key=value"`` overrides, as ``--set`` (``["controller.k_f=20"]``).
    params : str, Path or list of them, optional
        Parameter overlay files (``--params``, e.g. tune's ``best.toml``), applied before ``set``.
    out : str or Path, optional
        Also write the run folder ``out/<name>/`` (result.csv, metrics.json, plots, ...) as
        ``fatcosim run --out out`` does; None writes nothing.
    plots : bool
        Draw force.png and position.png in the run folder (with ``out`` only).
    force : bool
        Accept more than `fatcosim.scenario.schema.MAX_STEPS` steps (``--force``).

    Returns
    -------
    SimulationResult
        ``.metrics`` (dict) and ``.data`` (structured array with ``.units``). A run that diverged,
        crashed or timed out is a result too (``.status``, ``.metrics["reason"]``), with its
        samples up to the stop: ``fatcosim run`` exits 1 for it.

    Raises
    ------
    ScenarioError
        Bad scenario, override or overlay file (``fatcosim run`` exits 2).
    PlantError
        The plant FMU does not fit the scenario (exit status 2).
    BuildError
        The default plant FMU could not be built (exit status 3).
    SimulationError
        The output folder cannot be used (``exit_status`` 2) or writing it failed (1).
    KeyboardInterrupt
        SIGINT during the run (SIGTERM: ``SystemExit(143)``); the run's child is stopped first.
    """
    s = as_scenario(scenario, set, params, force=force)
    fmu = _plant_for(s)
    if out is None:
        return _run_in_memory(s, fmu)
    return _run_to_folder(s, fmu, Path(out), plots)


def _run_in_memory(s, fmu: Path) -> SimulationResult:
    from .engine.child import ChildRunner, run_isolated
    from .engine.interrupt import StopSignals
    from .engine.stream import Recorder

    with ChildRunner() as runner, StopSignals(on_stop=lambda sig: runner.interrupt()) as stop:
        rec = Recorder(s, keep=True)
        status, metrics, log = run_isolated(runner, s, fmu, rec)
    if stop.signum is not None:
        raise _stopped(stop.signum)
    return SimulationResult(s, metrics, _trace(rec.columns()), log)


def _run_to_folder(s, fmu: Path, out: Path, plots: bool) -> SimulationResult:
    from .engine.batch import run_batch
    from .engine.results import read_csv

    done: list = []
    messages = io.StringIO()
    from .outcome import InputError, WriteFailed
    from .studies.plots import run_figures

    try:
        outcome = run_batch([s], [fmu], out, plots=run_figures if plots else None,
                            report=lambda m, folder: done.append((m, folder)), stream=messages)
    except InputError as exc:  # the statuses `fatcosim run` exits with in the same case
        raise SimulationError(" ".join(str(exc).split()), 2) from None
    except WriteFailed as exc:
        raise SimulationError(" ".join(str(exc).split()).removeprefix("error: "), 1) from None
    if outcome.signum is not None:  # the run (if it started) was saved, marked interrupted
        raise _stopped(outcome.signum)
    if not done:
        raise SimulationError(f"{out}: the run was not written", 1)
    metrics, folder = done[0]
    columns = read_csv(folder / "result.csv")
    # the figures' notes (plot_error) and the units map are in the file, not in the dict given
    import json
    metrics = json.loads((folder / "metrics.json").read_text())
    metrics.pop("units", None)
    return SimulationResult(s, metrics, _trace(columns), [], folder)
