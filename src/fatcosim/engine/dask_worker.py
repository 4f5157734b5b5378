"""What runs on a Dask worker for `fatcosim.engine.tasks.Engine`: the tasks and the worker's hooks.

A task gets its spec, the plant FMU's name and digest and the FMU's bytes (written once per
content on the worker, so the workers need not share the client's disk) and runs the spec in the
worker's own plant child (`fatcosim.engine.child`): a plant that crashes, hangs or exits costs
only its run, and the task itself never fails. :func:`_dask_batch` runs several short specs in
one task; :func:`_interrupt_children` (through ``Client.run``) interrupts the runs in progress;
:func:`dask_setup` is the preload hook of the engine's local cluster (the workers ignore SIGINT
and SIGTERM). See docs/execution.md.
"""

from __future__ import annotations

import os
import signal
import tempfile
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ..atomic import write_atomic
from .interrupt import STOP_SIGNALS

if TYPE_CHECKING:  # (tasks imports this module: its names only for the annotations)
    from .tasks import RunOutcome, RunSpec

__all__ = ["dask_setup"]


def _worker_fmu(digest: str, name: str, data: bytes) -> Path:
    """The FMU's bytes as a file on this worker (written once per content)."""
    folder = Path(tempfile.gettempdir()) / f"fatcosim-fmus-{os.getuid()}" / digest
    path = folder / name
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        write_atomic(path, data, folder / f".{name}.{os.getpid()}.{threading.get_ident()}.part")
    return path


def _dask_task(spec: RunSpec, fmu_name: str, digest: str, data: bytes, shown_fmu: str) -> RunOutcome:
    """A Dask task: the run in this worker's child process. Never raises for what the plant does."""
    from .tasks import _failed_outcome, _local_runner, _run_in

    t0 = time.perf_counter()
    try:
        path = _worker_fmu(digest, fmu_name, data)
        outcome = _run_in(_local_runner(), spec, path, shown_fmu)
    except Exception as exc:  # pragma: no cover - a bug on the worker's side: this run's failure only
        outcome = _failed_outcome(spec, f"run failed on the worker: {type(exc).__name__}: {exc}",
                                  wall=time.perf_counter() - t0)
    try:
        from distributed import get_worker
        outcome.metrics["worker"] = get_worker().address
    except Exception:  # pragma: no cover - not on a worker
        pass
    return outcome


#: Tokens of the run_many calls stopped on this worker (their batches run no further spec).
_STOPPED: set = set()


def _dask_batch(items: list, blobs: dict, token: str) -> list[RunOutcome]:
    """A Dask task of several short runs, one after the other in this worker's child process
    (amortises Dask's per-task latency); stops early when its ``run_many`` was stopped."""
    outs = []
    for spec, fmu_name, digest, shown in items:
        if token in _STOPPED:
            break
        outs.append(_dask_task(spec, fmu_name, digest, blobs[digest], shown))
        if outs[-1].status == "interrupted":
            break
    return outs


def _interrupt_children(token: str | None = None) -> int:
    """On a worker (``Client.run``): interrupt the runs in progress (and stop the batches of
    ``token``); how many runs there were."""
    from .child import all_runners
    if token is not None:
        _STOPPED.add(token)
    busy = [r for r in all_runners() if r.busy]
    for r in busy:
        r.interrupt()
    return len(busy)


def dask_setup(worker) -> None:
    """Dask's preload hook, run in each worker process of the engine's local cluster as it starts:
    ignore SIGINT and SIGTERM, which reach the whole process group (the command decides; its
    :meth:`Engine.stop` interrupts the runs, :meth:`Engine.close` ends the workers). The plant's
    child processes set their own handlers."""
    if threading.current_thread() is threading.main_thread():
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
