"""``fatcosim run``: scenarios one after the other, each isolated, streamed and written atomically.

Every run goes through the same child-process code as the Dask tasks
(`fatcosim.engine.child`), but without a cluster: one child in this process serves
the runs in turn, and each chunk of samples goes straight from the child's pipe into
``result.csv`` in the run's temporary folder (`fatcosim.engine.outdir.StagedDir`). So
memory stays bounded however long the run is (a Dask task returns its samples whole),
a crashing or hanging plant costs only its own run, and nothing waits for a cluster to
start. See docs/execution.md.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable, TextIO

from ..outcome import InputError, Outcome, WriteFailed
from .child import ChildRunner, run_isolated
from .csvout import open_csv
from .interrupt import StopSignals
from .outdir import OutputLock, StagedDir, check_output_root, remove_stale, write_failure
from .results import finish_run
from .stream import Recorder

__all__ = ["run_batch", "check_plants", "duplicate_names", "LOCK_NAME"]

#: The lock file of an output root (``fatcosim run --out``).
LOCK_NAME = ".fatcosim.lock"


def duplicate_names(scenarios, files) -> str | None:
    """An error line when two scenarios share a name (they would share a folder), else None."""
    seen: dict[str, str] = {}
    for s, f in zip(scenarios, files):
        if s.name in seen:
            return (f"{f}: scenario name {s.name!r} is also the name in {seen[s.name]}; "
                    "names must differ (each run writes <out>/<name>/)")
        seen[s.name] = str(f)
    return None


def check_plants(scenarios, fmus) -> str | None:
    """Load and check each distinct plant FMU against its scenario (contract, parameters,
    binary for this platform) before anything runs; the first problem as one line, else None."""
    from ..plant.fmu import PlantError
    from .master import open_plant

    done = set()
    for s, fmu in zip(scenarios, fmus):
        key = (str(fmu), tuple(sorted(s.plant.variables.items())), tuple(sorted(s.plant.parameter_names.items())),
               tuple(sorted(s.plant.parameters.items())))
        if key in done:
            continue
        done.add(key)
        try:
            open_plant(s, Path(fmu)).close()
        except PlantError as exc:  # several problems of a contract check one a line (issue 11)
            where = f"{s.source}: " if s.source is not None else ""
            if len(exc.problems) > 1:
                return where + "\n".join(exc.lines())
            return where + " ".join(str(exc).split())
    return None


def run_batch(scenarios, fmus, out: str | Path, *, plots: Callable | None = None,
              progress: Callable[[str], Callable[[int, int], None] | None] | None = None,
              report: Callable[[dict, Path], None] | None = None, stream: TextIO | None = None) -> Outcome:
    """Run ``scenarios`` (with their plant FMU paths ``fmus``) into ``out/<name>/``.

    ``plots`` draws each run's figures (`fatcosim.studies.plots.run_figures`; None: none, as
    ``--no-plots``). ``progress(name)`` gives the progress callback of a run (or None); ``report(metrics,
    folder)`` is called after each run.

    Returns
    -------
    Outcome
        ``failed`` the runs that diverged, crashed, timed out or failed; ``signum`` after
        SIGINT / SIGTERM (the run in progress saved and marked interrupted, no further run
        started, ``complete`` False).

    Raises
    ------
    InputError
        The output location is unusable (nothing ran), or the folder in the way changed during a run.
    WriteFailed
        Writing failed (a full disk): its one line; nothing half-written stays.
    """
    stream = stream or sys.stderr
    from .outdir import OutputError

    out = Path(out)
    try:
        check_output_root(out, [s.name for s in scenarios])
        lock = OutputLock(out / LOCK_NAME, str(out)).__enter__()
    except OutputError as exc:
        raise InputError(str(exc)) from None
    done = Outcome(out, planned=len(scenarios))
    try:
        remove_stale(out)
        with ChildRunner() as runner, StopSignals(on_stop=lambda sig: runner.interrupt()) as stop:
            for scenario, fmu in zip(scenarios, fmus):
                if stop.signum is not None:
                    break
                try:
                    staged = StagedDir(out, scenario.name, "run")
                except OSError as exc:
                    raise WriteFailed(write_failure(str(out), exc, "no further scenario run")) from None
                try:
                    with open_csv(staged.path / "result.csv") as csv:
                        rec = Recorder(scenario, csv=csv)
                        run_status, metrics, log = run_isolated(
                            runner, scenario, fmu, rec,
                            progress=progress(scenario.name) if progress else None)
                    if run_status == "interrupted" and stop.name:
                        metrics["reason"] = f"interrupted by {stop.name}"
                    finish_run(staged.path, scenario, metrics, log, plots=plots)
                    folder = staged.commit()
                except OutputError as exc:  # the folder in the way changed during the run
                    raise InputError(str(exc)) from None
                except OSError as exc:  # a full disk, a folder removed under us: nothing half-written stays
                    raise WriteFailed(write_failure(scenario.name, exc, "nothing of this run is kept")) from None
                finally:
                    staged.discard()
                done.finished += 1
                if report is not None:
                    report(metrics, folder)
                if run_status != "complete" or not metrics.get("stable"):  # not bounded and plausible
                    done.failed += 1
            if stop.signum is not None:
                print(f"{stop.name}: the samples up to the interruption are saved and marked interrupted; "
                      "no further scenario run", file=stream)
                done.signum, done.complete = stop.signum, False
    finally:
        lock.__exit__(None, None, None)
    return done
