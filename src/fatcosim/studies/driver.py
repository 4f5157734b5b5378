"""One driver for the studies that run many specs on the engine into an owned folder.

A study (`fatcosim sweep`, `fatcosim baselines`) says what to run and what to write; the
driver (:func:`drive`) does the rest, the same way for each:

1. SIGINT and SIGTERM are recorded from the start, never fatal
   (`fatcosim.engine.interrupt.StopSignals`): the runs in progress end ``interrupted`` with
   their samples, no further run starts, what finished is written, and the exit status is
   130 / 143 however late the signal came;
2. the folder's lock is taken (`fatcosim.engine.outdir.run_locked`: a second study into the
   same folder is refused with 2 before anything is checked);
3. :meth:`Study.check` loads and checks everything before anything runs, raising
   :class:`StudyInputError` (one line, 2) or :class:`BuildFailed` (3);
4. the folder becomes the study's (`fatcosim.engine.outdir.OwnedFolder`: an earlier study's
   files go, every one listed in its marker; a folder fatcosim did not write is refused, 2;
   a resumed study keeps its files) and :meth:`Study.claim` lists the files it will write;
5. :meth:`Study.run` runs on one `fatcosim.engine.tasks.Engine`: by default the specs in one
   batch, each outcome to :meth:`Study.record`, the progress line to :meth:`Study.progress`,
   the runs the engine lost counted and said in one line (a tune runs a batch per generation
   on the same engine, its plant children warm);
6. :meth:`Study.finish` writes the summary last (its file is what says the folder is whole)
   and returns the status; a write that fails (a full disk) is one line and 1, with no summary.

The exit statuses are those of `fatcosim.exits`.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from ..exits import EXIT_BUILD, EXIT_FAILED, EXIT_INPUT, EXIT_OK

__all__ = ["Study", "StudyInputError", "BuildFailed", "Finished", "drive"]


class StudyInputError(ValueError):
    """Bad input for a study (a file, a key, a value, a plant): one line, exit status 2."""


class BuildFailed(Exception):
    """The default plant FMU could not be built (its one line already written): exit status 3."""


@dataclass
class Finished:
    """What the engine loop leaves for :meth:`Study.finish`."""

    #: The command's `fatcosim.engine.interrupt.StopSignals` (``signum`` set after a signal).
    stop: object
    #: ``Engine.info`` after the runs.
    engine_info: dict = field(default_factory=dict)
    #: The outcomes with the status ``lost``.
    n_lost: int = 0
    #: The specs `Study.check` gave.
    specs: list = field(default_factory=list)

    @property
    def interrupted(self) -> bool:
        """Whether SIGINT / SIGTERM came."""
        return self.stop.signum is not None


class Study:
    """What a study tells :func:`drive` (override the methods; the defaults do nothing)."""

    #: The folder's kind in its ownership marker (``"sweep"``, ``"baselines"``).
    kind = "study"
    #: How the one line of a folder that cannot be written names the study (``"the sweep"``).
    what = "the study"
    #: Said after the lost runs' line (``"; the study is incomplete"``).
    lost_suffix = ""
    #: Said after a failed write (``"no sweep.json written"``).
    not_written = "no summary written"
    #: Carry on in the study's own folder (a tune's ``--resume``): its files are kept.
    resume = False

    def check(self, stream: TextIO) -> list | None:
        """Every spec to run (`fatcosim.engine.tasks.RunSpec`), all checked before anything runs,
        or None when there is nothing to do (exit status 0, the study said why); raise
        :class:`StudyInputError` or :class:`BuildFailed`."""
        raise NotImplementedError

    def claim(self, owned) -> None:
        """List the files the study writes in the folder's marker (`OwnedFolder.claim`); a
        failure here is bad input (2), as the folder's own checks are."""

    def run(self, engine, done: "Finished") -> int | None:
        """The runs on ``engine``: ``done.specs`` in one batch (`Engine.run_many`) by default.
        None goes on to :meth:`finish`; an int ends the study with that status."""
        self.started(engine)
        for outcome in engine.run_many(done.specs, self.progress, stop=done.stop):
            done.n_lost += outcome.status == "lost"
            self.record(outcome)
        done.engine_info = dict(engine.info)  # after the runs: whether they needed a cluster
        return None

    def begin(self, owned, stream: TextIO) -> None:
        """The folder ``owned`` (an `fatcosim.engine.outdir.OwnedFolder`) is the study's: claim
        the files, say what runs (before the engine starts)."""

    def started(self, engine) -> None:
        """The engine is up (before the first run)."""

    def progress(self, done: int, total: int) -> None:
        """``done`` of ``total`` runs are back."""

    def record(self, outcome) -> None:
        """One run's `fatcosim.engine.tasks.RunOutcome` (in the order the runs finish)."""

    def close(self) -> None:
        """After the engine loop, also when it raised (close what :meth:`begin` opened)."""

    def finish(self, done: Finished, stream: TextIO) -> int:
        """Write what the outcomes give (the summary last) and return the exit status."""
        raise NotImplementedError

    def write_failed(self) -> None:
        """A write failed: remove what would look like a summary (e.g. its temporary file)."""


def drive(study: Study, out: str | Path, *, jobs: int | None = None, scheduler: str | None = None,
          stream: TextIO | None = None) -> int:
    """Run ``study`` into the folder ``out`` (steps 1-6 of the module docstring).

    Returns
    -------
    int
        The status of :meth:`Study.finish`, or 2 for bad input, a folder fatcosim may not write
        or an engine that could not start, 3 for a failed build, 1 for a failed write; 130 /
        143 after SIGINT / SIGTERM, whatever happened after it.
    """
    from ..engine.interrupt import StopSignals
    from ..engine.outdir import run_locked

    with StopSignals() as stop:
        status = run_locked(out, stream, lambda: _checked(study, Path(out), stop, jobs, scheduler,
                                                          stream or sys.stderr))
    return stop.exit_status or status


def _checked(study: Study, out: Path, stop, jobs, scheduler, stream: TextIO) -> int:
    from ..engine.outdir import OutputError, OwnedFolder, write_failure

    try:
        specs = study.check(stream)
    except StudyInputError as exc:
        print(f"error: {exc}", file=stream)
        return EXIT_INPUT
    except BuildFailed:
        return EXIT_BUILD
    if specs is None:
        return EXIT_OK
    try:  # an earlier study's files go (all listed in its marker; never a file fatcosim did not write)
        owned = OwnedFolder(out, study.kind, resume=study.resume)
        study.claim(owned)
    except OutputError as exc:
        print(f"error: {exc}", file=stream)
        return EXIT_INPUT
    except OSError as exc:
        print(f"error: {out}: cannot write {study.what} here: {exc.strerror or exc}", file=stream)
        return EXIT_INPUT
    try:
        study.begin(owned, stream)
        done = _run(study, specs, stop, jobs, scheduler, stream)
        return done if isinstance(done, int) else study.finish(done, stream)
    except OSError as exc:  # a full disk: one line, no summary (the folder never looks complete)
        study.write_failed()
        print(write_failure(str(out), exc, study.not_written), file=stream)
        return EXIT_FAILED


def _run(study: Study, specs, stop, jobs, scheduler, stream: TextIO) -> Finished | int:
    """The engine and :meth:`Study.run`; an int to end with (an engine that could not start:
    its line written; or the study's own)."""
    from ..engine.tasks import Engine, EngineError

    done = Finished(stop, specs=specs)
    try:
        try:
            with Engine(jobs=jobs, scheduler=scheduler, stream=stream) as engine:
                stop.on_stop = engine.interrupt
                done.engine_info = dict(engine.info)
                status = study.run(engine, done)
                lost = engine.lost
        finally:
            study.close()
    except EngineError as exc:
        print(f"error: {exc}" if stop.signum is None else f"{stop.name}: no run started", file=stream)
        return stop.exit_status or EXIT_INPUT
    if status is not None:
        return status
    if lost or done.n_lost:
        print(f"error: {lost or 'the engine lost runs'}: {done.n_lost} of {len(specs)} run(s) not finished "
              f"(status lost){study.lost_suffix}", file=stream)
    return done
