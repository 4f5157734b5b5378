"""Many runs as tasks: the small API that report, sweep and tune stand on.

A caller builds :class:`RunSpec` objects (a loaded, validated scenario plus a
label of its own) and hands them to :meth:`Engine.run_many`, which yields one
:class:`RunOutcome` per spec as the runs finish. An outcome always comes back:
a run that fails is an outcome with a ``status`` other than ``"complete"``,
never an exception in the caller.

Up to `LOCAL_RUNS` runs in one call, with no scheduler named, execute on the
engine's own plant children (one per job, each driven by a thread of this
process; no cluster starts). More runs execute on Dask distributed: a local
cluster sized to the cores by default, or an existing cluster
(``Engine(scheduler=ADDRESS)``, or the environment variable ``FATCOSIM_SCHEDULER``),
which is always used when named. Each Dask task hands its run to a
child process its worker owns (`fatcosim.engine.child`), so a plant that crashes,
hangs or exits costs only its own run (``crashed`` / ``timeout``, with the
samples it reached) and the task itself never fails: Dask never retries a run.
The plant FMU's bytes go to the workers with the tasks, and the samples come
back in the outcome: the workers need not share the client's disk.
``scheduler="inline"`` runs the specs one after the other in a child process of
this one, without Dask (the same isolation; what ``fatcosim run`` uses).
See docs/execution.md.
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Iterator

import numpy as np

from ..scenario.schema import Scenario
from .dask_worker import _dask_batch, _interrupt_children
from .interrupt import StopSignals, Stopped

__all__ = ["STATUSES", "RunSpec", "RunOutcome", "run_spec", "Engine", "EngineError", "SCHEDULER_ENV"]

#: The values of ``metrics["status"]``: what became of a run.
STATUSES = ("complete", "diverged", "interrupted", "crashed", "timeout", "failed", "lost")


@dataclass(frozen=True)
class RunSpec:
    """One run to do: a validated scenario and the caller's label for it.

    Attributes
    ----------
    scenario : Scenario
        Loaded with its overrides applied (``load_scenario(file, sets)``).
    label : str
        The caller's key for this run (a sweep point, a tune evaluation);
        defaults to the scenario's name.
    keep_samples : bool
        Return the recorded columns in the outcome (``False``: metrics only).
    """

    scenario: Scenario
    label: str = ""
    keep_samples: bool = True

    @property
    def key(self) -> str:
        """The label, or the scenario's name when no label was given."""
        return self.label or self.scenario.name


@dataclass
class RunOutcome:
    """What came back from one run.

    Attributes
    ----------
    label : str
        The spec's key.
    status : str
        One of :data:`STATUSES`; also ``metrics["status"]``.
    metrics : dict
        As in ``metrics.json`` (with ``status`` and ``reason``).
    columns : dict of str to ndarray, or None
        The recorded samples, when the spec asked for them (an ``interrupted`` run's thinned
        to at most :data:`STOPPED_ROWS` rows; ``metrics["thinned"]`` then says how).
    log : list of str
        The plant's log messages.
    """

    label: str
    status: str
    metrics: dict
    columns: dict[str, np.ndarray] | None = None
    log: list[str] = field(default_factory=list)


class EngineError(RuntimeError):
    """The engine cannot start (e.g. no scheduler at the address given); one line."""


#: Environment variable naming the Dask scheduler to use (``tcp://host:8786``).
SCHEDULER_ENV = "FATCOSIM_SCHEDULER"


def _failed_outcome(spec: RunSpec, reason: str, status: str = "failed", wall: float = 0.0) -> RunOutcome:
    s = spec.scenario
    metrics = {"scenario": s.name, "status": status, "stable": False, "interrupted": status == "interrupted",
               "reason": reason, "t_fail": None, "t_reached": None,
               "t_eval": s.run.t_eval, "max_abs_ef": None, "rms_ef": None,
               "max_abs_ef_contact": None, "max_abs_ey": None, "t_contact": None,
               "step": s.run.step, "steps": 0, "planned_steps": s.run.n_steps,
               "wall_s": wall, "expected_max_abs_ef": s.expected_max_abs_ef,
               "expected_rms_ef": s.expected_rms_ef, **s.expected}
    return RunOutcome(spec.key, status, metrics, None, [])


#: Rows an interrupted run's outcome brings back, at most (every k-th recorded row and the last;
#: ``metrics["thinned"]`` says k): after a signal the command exits within seconds, however long
#: the runs were (docs/execution.md).
STOPPED_ROWS = 50_000


def _spec_fmu(spec: RunSpec) -> Path:
    """The spec's plant FMU on this machine (the default one is built here if needed)."""
    from .master import resolve_fmu
    return resolve_fmu(spec.scenario)


def _run_in(runner, spec: RunSpec, fmu: str | Path, shown_fmu: str | None = None) -> RunOutcome:
    from .child import run_isolated
    from .stream import Recorder

    rec = Recorder(spec.scenario, keep=spec.keep_samples)
    status, metrics, log = run_isolated(runner, spec.scenario, fmu, rec)
    if shown_fmu is not None:
        metrics["fmu"] = shown_fmu
    columns = None
    if spec.keep_samples:
        # a run cut short by a signal comes back thinned: the command must exit within
        # seconds, and the samples of long runs take far longer to move and write in full
        limit = STOPPED_ROWS if status == "interrupted" else None
        every = rec.thin_every(limit)
        columns = rec.columns(limit)
        if every > 1:
            metrics["thinned"] = {"every": every, "rows_recorded": rec.n_kept, "rows_kept": len(columns["time"])}
    return RunOutcome(spec.key, status, metrics, columns, log)


_LOCAL = threading.local()


def _local_runner():
    """This thread's child process (started on first use, reused for every run)."""
    from .child import ChildRunner
    runner = getattr(_LOCAL, "runner", None)
    if runner is None:
        runner = _LOCAL.runner = ChildRunner()
    return runner


def run_spec(spec: RunSpec) -> RunOutcome:
    """Run one spec in a child process of this one and return its outcome; never raises for a bad run.

    The child (one per thread, kept for the next call) loads the FMU once and resets it
    between runs.
    """
    t0 = time.perf_counter()
    try:
        fmu = _spec_fmu(spec)
    except Exception as exc:  # the default FMU could not be built
        return _failed_outcome(spec, f"run failed: {type(exc).__name__}: {exc}", wall=time.perf_counter() - t0)
    return _run_in(_local_runner(), spec, fmu)


# --------------------------------------------------------------------------- Dask tasks (the worker side: `fatcosim.engine.dask_worker`)


def _batches(specs: list, workers: int, batch: int | None) -> list[list]:
    """Consecutive groups of specs, one group per Dask task: ``batch`` specs each, or by
    default runs of together at least `BATCH_STEPS` steps, at most enough to give every
    worker two tasks."""
    if batch is not None:
        n = max(1, int(batch))
        return [specs[i:i + n] for i in range(0, len(specs), n)]
    cap = max(1, -(-len(specs) // (2 * max(1, workers))))
    groups, cur, steps = [], [], 0
    for item in specs:  # a spec, or a tuple whose first element is one
        cur.append(item)
        spec = item[0] if isinstance(item, tuple) else item
        steps += spec.scenario.run.n_steps + 1
        if steps >= BATCH_STEPS or len(cur) >= cap:
            groups.append(cur)
            cur, steps = [], 0
    if cur:
        groups.append(cur)
    return groups


#: Steps a Dask task should hold at least, when specs are grouped automatically (a few
#: tenths of a second of loop: Dask's own latency per task is some milliseconds).
BATCH_STEPS = 20_000


# --------------------------------------------------------------------------- the engine's own children

#: The most runs one :meth:`Engine.run_many` call makes without a Dask cluster, when no scheduler
#: was named: up to this many, the engine's own plant children (one per job, each driven by a
#: thread of this process) run them, and no cluster starts; more start the local cluster. Decided
#: by measurement (docs/execution.md, "When the engine starts a cluster").
LOCAL_RUNS = 256


def _local_worker(engine: "Engine", runner, todo, lock, results, stop, name: str) -> None:
    """One thread of the engine's own children: the next spec, in ``runner``'s child, until
    none is left or the engine is halted; each outcome (its ``metrics["worker"]`` is ``name``,
    as a Dask task's is its worker's address), then None, into ``results``."""
    try:
        while True:
            with lock:
                if engine._halt or (stop is not None and stop.signum is not None) or not todo:
                    break
                spec, fmu = todo.popleft()
            t0 = time.perf_counter()
            try:
                outcome = _run_in(runner, spec, fmu)
            except Exception as exc:  # pragma: no cover - a bug on this side: this run's failure only
                outcome = _failed_outcome(spec, f"run failed: {type(exc).__name__}: {exc}",
                                          wall=time.perf_counter() - t0)
            outcome.metrics["worker"] = name
            results.put(outcome)
    finally:
        results.put(None)


# --------------------------------------------------------------------------- the engine


class Engine:
    """Runs many specs and yields their outcomes as they finish.

    Parameters
    ----------
    jobs : int, optional
        Worker processes of the local cluster (default: the number of cores). Not used
        with an existing cluster (its workers are what they are).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``, as printed by
        ``dask scheduler``); default ``$FATCOSIM_SCHEDULER``, else a local cluster.
        ``"inline"``: no Dask, the runs one after the other in a child process of this one.
    stream : text stream, optional
        Where the start of a local cluster is shown (``starting a local Dask cluster of 2 worker
        process(es) ...``, then how long it took); None shows nothing.

    Entering starts nothing unless a scheduler is named (then it is connected to); the first
    :meth:`run_many` of more than `LOCAL_RUNS` runs starts the local cluster, fewer run on the
    engine's own plant children (kept for the next call). :meth:`start` starts the local
    cluster at once.

    Use as a context manager::

        with Engine(jobs=2) as engine:
            for outcome in engine.run_many(specs):
                ...

    Raises
    ------
    EngineError
        On entry, when the scheduler cannot be reached or the cluster not started.
    """

    def __init__(self, jobs: int | None = None, scheduler: str | None = None, stream=None) -> None:
        self.jobs, self.stream = jobs, stream
        self.scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
        self.client = self.cluster = None
        self._pending: dict = {}
        self._stopping = False
        self._halt = False  # the engine's own children take no further spec
        self._runners: list = []  # the engine's own plant children (ChildRunner), kept between calls
        self.lost = None

    def __enter__(self) -> "Engine":
        if self.scheduler:  # a named cluster is always used, and connected to now
            self.start()
        return self  # a local cluster starts with the first run_many that needs one

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        """Connect to the scheduler or start the local cluster (``with`` does it for a named
        scheduler; a local cluster starts here or with a `run_many` of more than `LOCAL_RUNS`
        runs)."""
        if self.client is not None or self.scheduler == "inline":
            return
        import logging

        import dask
        from distributed import Client, LocalCluster

        t0 = time.perf_counter()
        if not self.scheduler:  # (connecting to a running scheduler takes no time worth showing)
            self._say(f"starting a local Dask cluster of {max(1, self.jobs or os.cpu_count() or 1)} "
                      "worker process(es) ...")
        try:
            if self.scheduler:
                # as for the local cluster (silence_logs): a lost scheduler is the runs' status
                # (lost) and one line of the command's, never Dask's tracebacks on stderr
                for name in ["distributed", *logging.root.manager.loggerDict]:
                    if name.split(".")[0] == "distributed":
                        logging.getLogger(name).setLevel(logging.CRITICAL)
                self.client = Client(self.scheduler, timeout="10s")
            else:
                n = max(1, self.jobs or os.cpu_count() or 1)
                # The worker processes ignore SIGINT and SIGTERM (`dask_worker.dask_setup`, run first thing
                # in each of them): the signal that timeout, systemd, docker stop or a Ctrl-C sends to
                # the whole process group never kills them, the command stops the runs (stop()) and
                # closes the cluster. This process keeps its handlers meanwhile: a signal that comes
                # while the workers start is not lost.
                # a task never fails (the plant runs in a child process), so a task that fails means
                # a lost worker: never run it again blindly
                with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
                    # CRITICAL, not ERROR: a worker whose scheduler has just closed (a signal
                    # stops the report) logs its failed heartbeat as an ERROR with a traceback;
                    # a run's own failures come back as outcomes, never through these logs
                    self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                dashboard_address=None, silence_logs=logging.CRITICAL,
                                                preload=["fatcosim.engine.dask_worker"])
                self.client = Client(self.cluster)
        except Exception as exc:
            self.close()
            where = f"the Dask scheduler at {self.scheduler}" if self.scheduler else "a local Dask cluster"
            raise EngineError(f"cannot use {where}: {' '.join(str(exc).split()) or type(exc).__name__}") from None
        if not self.scheduler:
            self._say(f"... Dask up in {time.perf_counter() - t0:.1f} s")

    def _say(self, text: str) -> None:
        if self.stream is not None:
            print(text, file=self.stream, flush=True)

    def close(self) -> None:
        """Release the workers (a local cluster is shut down; its children go with it)."""
        client, cluster = self.client, self.cluster
        self.client = self.cluster = None
        for thing in (client, cluster):
            if thing is not None:
                try:
                    thing.close()
                except Exception:  # pragma: no cover - closing a broken cluster
                    pass
        runner = getattr(_LOCAL, "runner", None)
        if self.scheduler == "inline" and runner is not None:
            runner.close()
            _LOCAL.runner = None
        runners, self._runners = self._runners, []
        for runner in runners:
            runner.close()

    @property
    def info(self) -> dict:
        """Where the runs execute, for ``summary.json``: engine, scheduler address, workers."""
        if self.scheduler == "inline":
            return {"engine": "inline", "scheduler": None, "workers": 1, "local_cluster": False}
        if self.client is None and not self.scheduler:  # no cluster (yet): the engine's own children
            return {"engine": "local", "scheduler": None, "workers": self._local_jobs(), "local_cluster": False}
        if self.client is None:
            return {"engine": "dask", "scheduler": self.scheduler, "workers": None,
                    "local_cluster": self.scheduler is None}
        try:
            workers = len(self.client.scheduler_info().get("workers", {}))
        except Exception:  # pragma: no cover
            workers = None
        return {"engine": "dask", "scheduler": self.client.scheduler.address, "workers": workers,
                "local_cluster": self.cluster is not None}

    def run_many(self, specs: Iterable[RunSpec],
                 progress: Callable[[int, int], None] | None = None,
                 batch: int | None = None, stop: StopSignals | None = None) -> Iterator[RunOutcome]:
        """Yield one outcome per spec, in the order the runs finish.

        ``progress(done, total)`` is called after each run. After :meth:`stop`, the
        runs not started are not run (no outcome for them). On Dask, short runs are
        grouped into tasks of some `BATCH_STEPS` steps (their outcomes come together);
        ``batch=N`` asks for N specs a task (``batch=1``: one task per spec).

        ``stop``: the command's `fatcosim.engine.interrupt.StopSignals` (made with
        ``on_stop=engine.interrupt``). After its first SIGINT/SIGTERM the runs in progress
        are interrupted (:meth:`stop`), their outcomes (``interrupted``, reason
        ``"interrupted by SIGINT"``) and those of runs that had finished are yielded, and
        no further run starts. A run the engine lost (its worker died, or the connection to
        the scheduler: :attr:`lost`) is an outcome with the status ``lost``.
        """
        specs = list(specs)
        total = len(specs)
        self._stopping = False
        if self.scheduler == "inline":
            for i, spec in enumerate(specs):
                if self._stopping or (stop is not None and stop.signum is not None):
                    return
                outcome = self._mark(run_spec(spec), stop)
                if progress is not None:
                    progress(i + 1, total)
                yield outcome
            return
        if self.client is None and not self.scheduler and total <= LOCAL_RUNS:
            yield from self._run_local(specs, progress, stop)
            return
        self.start()
        from distributed import as_completed

        client = self.client
        shipped: dict[str, tuple] = {}
        paths: dict = {}  # plant.fmu -> the FMU (the default one's staleness checked once a call)
        early, ready = [], []
        try:
            for spec in specs:
                try:
                    if spec.scenario.plant.fmu not in paths:
                        paths[spec.scenario.plant.fmu] = _spec_fmu(spec)
                    path = paths[spec.scenario.plant.fmu]
                    key = str(path)
                    if key not in shipped:
                        data = Path(path).read_bytes()
                        shipped[key] = (path.name, hashlib.sha256(data).hexdigest()[:16],
                                        client.scatter(data, hash=False))
                except Exception as exc:  # the default FMU could not be built or read (or no scheduler)
                    if not self._connected():
                        raise
                    early.append(_failed_outcome(spec, f"run failed: {type(exc).__name__}: {exc}"))
                    continue
                ready.append((spec, key))
            token = self._token = os.urandom(8).hex()
            real = []
            for group in _batches(ready, self.info.get("workers") or 1, batch):
                items = [(spec, shipped[key][0], shipped[key][1], key) for spec, key in group]
                blobs = {shipped[key][1]: shipped[key][2] for _, key in group}
                fut = client.submit(_dask_batch, items, blobs, token, pure=False,
                                    key=f"fatcosim-runs-{group[0][0].key}-{os.urandom(4).hex()}")
                self._pending[fut.key] = ([spec for spec, _ in group], fut)
                real.append(fut)
        except Exception as exc:  # the scheduler went away before every run was handed over
            self._lose(exc)
            handled = {o.label for o in early} | {spec.key for group, _ in self._pending.values() for spec in group}
            early += [self._lost_outcome(spec) for spec in specs if spec.key not in handled]
            real = [fut for _, fut in self._pending.values()]
        done = 0
        for outcome in early:
            done += 1
            if progress is not None:
                progress(done, total)
            yield outcome
        pending = as_completed(real)
        while stop is None or stop.signum is None:
            if stop is not None:
                stop.armed = True
            try:
                fut = next(pending)
            except (StopIteration, Stopped):
                break
            finally:
                if stop is not None:
                    stop.armed = False
            entry = self._pending.pop(fut.key, None)
            if entry is None:  # cancelled or handed out by stop()
                continue
            for outcome in self._outcomes(entry[0], fut):
                done += 1
                if progress is not None:
                    progress(done, total)
                yield outcome
        if stop is not None and stop.signum is not None:
            for outcome in self.stop():
                done += 1
                if progress is not None:
                    progress(done, total)
                yield self._mark(outcome, stop)

    def _local_jobs(self) -> int:
        return max(1, self.jobs or os.cpu_count() or 1)

    def _run_local(self, specs: list, progress, stop) -> Iterator[RunOutcome]:
        """`run_many` on the engine's own plant children, without Dask: one `ChildRunner` per job
        (at most one per spec), each driven by a thread of this process; the children are kept for
        the next call (a tune's next generation finds them warm, their FMUs loaded)."""
        import collections
        import queue

        from .child import ChildRunner, can_fork

        self._halt = False
        total, done = len(specs), 0
        todo = collections.deque()
        early = []
        paths: dict = {}  # plant.fmu -> the FMU: the default one's staleness is checked once a call
        for spec in specs:  # resolved here, before any thread (the default FMU may be built)
            key = spec.scenario.plant.fmu
            try:
                if key not in paths:
                    paths[key] = _spec_fmu(spec)
                todo.append((spec, paths[key]))
            except Exception as exc:  # the default FMU could not be built
                early.append(_failed_outcome(spec, f"run failed: {type(exc).__name__}: {exc}"))
        for outcome in early:
            done += 1
            if progress is not None:
                progress(done, total)
            yield outcome
        n = min(self._local_jobs(), len(todo))
        while len(self._runners) < n:
            self._runners.append(ChildRunner())
        runners = self._runners[:n]
        for runner in runners:  # forked here, while this is the only thread (else each starts its own)
            if can_fork() and not (stop is not None and stop.signum is not None):
                runner.start_child()
        lock = threading.Lock()
        results: queue.Queue = queue.Queue()
        threads = [threading.Thread(target=_local_worker, args=(self, r, todo, lock, results, stop, f"local-{i}"),
                                    name=f"fatcosim-local-{i}", daemon=True) for i, r in enumerate(runners)]
        for t in threads:
            t.start()
        left = len(threads)
        try:
            while left:
                try:
                    outcome = results.get(timeout=0.05)
                except queue.Empty:
                    continue
                if outcome is None:
                    left -= 1
                    continue
                done += 1
                if progress is not None:
                    progress(done, total)
                yield self._mark(outcome, stop)
        finally:  # also when the caller stops iterating: no further spec, the runs in progress end
            with lock:
                todo.clear()
            for t in threads:
                t.join()

    @staticmethod
    def _mark(outcome: RunOutcome, stop: StopSignals | None) -> RunOutcome:
        """An interrupted outcome says which signal stopped it."""
        if stop is not None and stop.name and outcome.status == "interrupted":
            outcome.metrics["reason"] = f"interrupted by {stop.name}"
        return outcome

    def interrupt(self, signum: int | None = None) -> None:
        """The ``on_stop`` of a command's StopSignals: interrupt the inline run in progress (a
        Dask wait is left by the `Stopped` exception instead; :meth:`stop` does the rest)."""
        if self.scheduler == "inline":
            runner = getattr(_LOCAL, "runner", None)
            if runner is not None:
                runner.interrupt()
        self._halt_local()

    def _halt_local(self) -> None:
        """The engine's own children: no further spec, the runs in progress interrupted."""
        self._halt = True
        for runner in list(self._runners):
            runner.interrupt()

    #: Why the engine lost its scheduler (None while connected); set by :meth:`run_many`.
    lost: str | None = None

    def _connected(self) -> bool:
        client = self.client
        try:
            return client is not None and client.status == "running" and \
                client.scheduler_comm is not None and not client.scheduler_comm.closed()
        except Exception:  # pragma: no cover
            return False

    def _lose(self, exc: BaseException | None = None) -> None:
        if self.lost is None:
            where = f"the Dask scheduler at {self.scheduler}" if self.scheduler else "the local Dask cluster"
            why = f" ({type(exc).__name__})" if exc is not None else ""
            self.lost = f"the connection to {where} was lost{why}"

    def _lost_outcome(self, spec: RunSpec, why: str | None = None) -> RunOutcome:
        return _failed_outcome(spec, f"not finished: {why or self.lost or 'the engine lost this run'}",
                               status="lost")

    def _outcomes(self, specs: list, fut) -> list[RunOutcome]:
        if fut.cancelled() or fut.status == "cancelled":
            if self._stopping:
                return []
            self._lose()  # cancelled by Dask itself: the client lost its scheduler
            return [self._lost_outcome(spec) for spec in specs]
        try:
            return list(fut.result())
        except Exception as exc:  # the worker itself was lost: these runs are reported, not retried
            if not self._connected():
                self._lose(exc)
                return [self._lost_outcome(spec) for spec in specs]
            return [self._lost_outcome(spec, f"the Dask worker running it was lost ({type(exc).__name__}: "
                                             f"{' '.join(str(exc).split())})") for spec in specs]

    def stop(self, grace: float = 10.0) -> list[RunOutcome]:
        """Interrupt the runs in progress, cancel those not started, and return the outcomes
        of the interrupted ones (partial samples, status ``interrupted``) within ``grace`` s."""
        self._stopping = True
        if self.scheduler == "inline":
            runner = getattr(_LOCAL, "runner", None)
            if runner is not None:
                runner.interrupt()
            return []
        if self.client is None:  # the engine's own children: their outcomes come through run_many
            self._halt_local()
            return []
        pending = dict(self._pending)
        self._pending.clear()
        running = []
        try:
            processing = self.client.processing()
            started = {k for keys in processing.values() for k in keys}
        except Exception:  # pragma: no cover
            started = set(pending)
        for key, (group, fut) in pending.items():
            if key in started or fut.done():
                running.append((group, fut))
            else:
                fut.cancel()
        try:
            self.client.run(_interrupt_children, getattr(self, "_token", None))
        except Exception:  # pragma: no cover - a worker gone meanwhile
            pass
        outcomes = []
        deadline = time.monotonic() + grace
        for group, fut in running:
            try:
                fut.result(timeout=max(0.1, deadline - time.monotonic()))
            except Exception:
                pass
            if fut.done():
                outcomes += self._outcomes(group, fut)
            else:  # recorded, never silently dropped
                fut.cancel()
                why = f"its task was in progress at the signal and did not come back within {grace:g} s"
                outcomes += [self._lost_outcome(spec, why) for spec in group]
        return outcomes
