"""One driver for the studies that run many specs on the engine into an owned folder.

A study (`fatcosim report`, `fatcosim sweep`, `fatcosim baselines`, `fatcosim tune` and its
``--verify``) says what to run and what to write; the driver (:func:`drive`) does the rest,
the same way for each:

1. SIGINT and SIGTERM are recorded from the start, never fatal
   (`fatcosim.engine.interrupt.StopSignals`): the runs in progress end ``interrupted`` with
   their samples, no further run starts, what finished is written, and the outcome carries
   the signal however late it came;
2. the folder's lock is taken (`fatcosim.engine.outdir.run_locked`: a second study into the
   same folder is refused, :class:`StudyInputError`, before anything is checked);
3. :meth:`Study.check` loads and checks everything before anything runs, raising
   :class:`StudyInputError` (one line) or :class:`BuildFailed`;
4. the folder becomes the study's (`fatcosim.engine.outdir.OwnedFolder`: an earlier study's
   files go, every one listed in its marker; a folder fatcosim did not write is refused;
   a resumed study keeps its files) and :meth:`Study.claim` lists the files it will write.
   A study with :attr:`Study.staged` (the report) is written under a temporary name instead
   (`fatcosim.engine.outdir.StagedDir`) and replaces the folder whole once
   :meth:`Study.whole` says it is (an earlier folder stays until then);
5. :meth:`Study.run` runs on one `fatcosim.engine.tasks.Engine`: by default the specs in one
   batch, each outcome to :meth:`Study.record`, the progress line to :meth:`Study.progress`,
   the runs the engine lost counted and said in one line (a tune runs a batch per generation
   on the same engine, its plant children warm);
6. :meth:`Study.finish` writes the summary last (its file is what says the folder is whole)
   and returns the study's `fatcosim.outcome.Outcome`; a write that fails (a full disk) raises
   :class:`WriteFailed` (its one line), with no summary.

No exit status is chosen here: ``cli.py`` maps the outcome and the errors to one.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from ..outcome import BuildFailed, CommandError, Outcome, WriteFailed
from ..outcome import InputError as StudyInputError

__all__ = ["Study", "StudyInputError", "BuildFailed", "WriteFailed", "Outcome", "Finished", "drive"]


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
    #: Said after ``SIGINT: `` when the signal came while the engine started.
    engine_stopped = "no run started"
    #: Said after ``SIGINT: `` when the signal came after the study had counted its runs (None: nothing).
    late_signal: str | None = None
    #: Said after ``SIGINT: `` when the signal came during :meth:`check` (None: the study goes on
    #: to the engine, which starts no run); the folder is then not touched.
    stopped_before: str | None = None
    #: Carry on in the study's own folder (a tune's ``--resume``): its files are kept.
    resume = False
    #: Write the folder under a temporary name and replace ``out`` whole (step 4).
    staged = False
    #: Take the folder as it is: no lock, no marker of its own (a verification writing one file).
    unowned = False

    def check(self, stream: TextIO) -> list | None:
        """Every spec to run (`fatcosim.engine.tasks.RunSpec`), all checked before anything runs,
        or None when there is nothing to do (the study said why); raise
        :class:`StudyInputError` or :class:`BuildFailed`."""
        raise NotImplementedError

    def engine_jobs(self, jobs: int | None) -> int | None:
        """The engine's worker count for ``--jobs`` ``jobs`` (after :meth:`check`)."""
        return jobs

    def claim(self, owned) -> None:
        """List the files the study writes in the folder's marker (`OwnedFolder.claim`); a
        failure here is bad input, as the folder's own checks are."""

    def run(self, engine, done: "Finished") -> "Outcome | None":
        """The runs on ``engine``: ``done.specs`` in one batch (`Engine.run_many`) by default.
        None goes on to :meth:`finish`; an `Outcome` ends the study with it."""
        self.started(engine)
        for outcome in engine.run_many(done.specs, self.progress, stop=done.stop):
            done.n_lost += outcome.status == "lost"
            self.record(outcome)
        done.engine_info = dict(engine.info)  # after the runs: whether they needed a cluster
        return None

    def begin(self, owned, stream: TextIO) -> None:
        """The folder ``owned`` (an `fatcosim.engine.outdir.OwnedFolder`, or the
        `fatcosim.engine.outdir.StagedDir` of a staged study) is the study's: claim the files,
        say what runs (before the engine starts)."""

    def started(self, engine) -> None:
        """The engine is up (before the first run)."""

    def progress(self, done: int, total: int) -> None:
        """``done`` of ``total`` runs are back."""

    def record(self, outcome) -> None:
        """One run's `fatcosim.engine.tasks.RunOutcome` (in the order the runs finish)."""

    def close(self) -> None:
        """After the engine loop, also when it raised (close what :meth:`begin` opened)."""

    def finish(self, done: Finished, stream: TextIO) -> Outcome:
        """Write what the outcomes give (the summary last) and return the study's outcome."""
        raise NotImplementedError

    def whole(self) -> bool:
        """A staged study: whether its folder may replace ``out`` (its summary is written)."""
        return True

    def write_failed(self) -> None:
        """A write failed: remove what would look like a summary (e.g. its temporary file)."""


def drive(study: Study, out: str | Path, *, jobs: int | None = None, scheduler: str | None = None,
          stream: TextIO | None = None) -> Outcome:
    """Run ``study`` into the folder ``out`` (steps 1-6 of the module docstring).

    Returns
    -------
    Outcome
        :meth:`Study.finish`'s (or :meth:`Study.run`'s), with ``signum`` set after SIGINT /
        SIGTERM, whatever happened after it; ``Outcome(folder=None)`` when there was nothing
        to do.

    Raises
    ------
    StudyInputError
        Bad input, a folder fatcosim may not write or that is locked, an engine that could not
        start (one line; nothing run).
    BuildFailed
        The default plant FMU could not be built (its line written).
    WriteFailed
        A write failed (a full disk): its one line; no summary.

    The error's ``signum`` is the signal that came before it, if one did.
    """
    from ..engine.interrupt import StopSignals
    from ..engine.outdir import OutputError, run_locked

    out = Path(out)
    with StopSignals() as stop:
        try:
            body = lambda: _checked(study, out, stop, jobs, scheduler, stream or sys.stderr)  # noqa: E731
            outcome = body() if study.unowned else run_locked(out, body)
        except OutputError as exc:
            exc = StudyInputError(str(exc))
            exc.signum = stop.signum
            raise exc from None
        except CommandError as exc:
            exc.signum = stop.signum
            raise
    if stop.signum is not None:
        outcome.signum = stop.signum
    return outcome


def _checked(study: Study, out: Path, stop, jobs, scheduler, stream: TextIO) -> Outcome:
    from ..engine.outdir import OutputError, OwnedFolder, write_failure

    specs = study.check(stream)
    if specs is None:
        return Outcome(folder=None)
    if stop.signum is not None and study.stopped_before:
        print(f"{stop.name}: {study.stopped_before}", file=stream)
        return Outcome(planned=len(specs), complete=False)
    jobs = study.engine_jobs(jobs)
    if study.staged:
        return _staged(study, out, specs, stop, jobs, scheduler, stream)
    try:  # an earlier study's files go (all listed in its marker; never a file fatcosim did not write)
        owned = out if study.unowned else OwnedFolder(out, study.kind, resume=study.resume)
        study.claim(owned)
    except OutputError as exc:
        raise StudyInputError(str(exc)) from None
    except OSError as exc:
        raise StudyInputError(f"{out}: cannot write {study.what} here: {exc.strerror or exc}") from None
    try:
        return _begin_run_finish(study, owned, specs, stop, jobs, scheduler, stream)
    except OSError as exc:  # a full disk: one line, no summary (the folder never looks complete)
        study.write_failed()
        raise WriteFailed(write_failure(str(out), exc, study.not_written)) from None


def _staged(study: Study, out: Path, specs, stop, jobs, scheduler, stream: TextIO) -> Outcome:
    """Steps 4-6 of a staged study: the folder written under a temporary name, replacing ``out``
    whole (only a folder of the study's kind fatcosim wrote, every file listed) when
    :meth:`Study.whole`; an earlier folder stays until then."""
    from ..engine.outdir import OutputError, StagedDir, check_output_root, check_replaceable, remove_stale, write_failure

    try:
        check_replaceable(out, study.kind)
        check_output_root(out.parent if str(out.parent) else Path("."), [out.name], kind=None)
    except OutputError as exc:
        raise StudyInputError(str(exc)) from None
    remove_stale(out.parent, out.name + ".")  # what a killed study into OUT left
    staged = None
    try:
        staged = StagedDir(out.parent, out.name, study.kind)
        outcome = _begin_run_finish(study, staged, specs, stop, jobs, scheduler, stream)
        if not study.whole():
            return outcome  # nothing ran: the earlier folder (if any) stays
        staged.commit()
        if stop.signum is not None and outcome.signum is None and study.late_signal:
            print(f"{stop.name}: {study.late_signal}", file=stream)
        return outcome
    except OutputError as exc:  # the folder in the way changed during the runs
        raise StudyInputError(str(exc)) from None
    except OSError as exc:  # a full disk, a folder removed under us: nothing that looks complete
        study.write_failed()
        raise WriteFailed(write_failure(str(out), exc, study.not_written)) from None
    finally:
        if staged is not None:
            staged.discard()


def _begin_run_finish(study: Study, folder, specs, stop, jobs, scheduler, stream: TextIO) -> Outcome:
    """:meth:`Study.begin` in ``folder`` (an `OwnedFolder` or a staged one), then steps 5 and 6."""
    study.begin(folder, stream)
    done = _run(study, specs, stop, jobs, scheduler, stream)
    return done if isinstance(done, Outcome) else study.finish(done, stream)


def _run(study: Study, specs, stop, jobs, scheduler, stream: TextIO) -> Finished | Outcome:
    """The engine and :meth:`Study.run`; an `Outcome` to end with (the engine could not start
    after a signal: its line written; or the study's own)."""
    from ..engine.tasks import Engine, EngineError

    done = Finished(stop, specs=specs)
    try:
        try:
            with Engine(jobs=jobs, scheduler=scheduler, stream=stream) as engine:
                stop.on_stop = engine.interrupt
                done.engine_info = dict(engine.info)
                outcome = study.run(engine, done)
                lost = engine.lost
        finally:
            study.close()
    except EngineError as exc:
        if stop.signum is None:
            raise StudyInputError(str(exc)) from None
        print(f"{stop.name}: {study.engine_stopped}", file=stream)
        return Outcome(planned=len(specs), complete=False)
    if outcome is not None:
        return outcome
    if lost or done.n_lost:
        print(f"error: {lost or 'the engine lost runs'}: {done.n_lost} of {len(specs)} run(s) not finished "
              f"(status lost){study.lost_suffix}", file=stream)
    return done
