"""The plant child's own side: the loop that serves runs (`fatcosim.engine.child` is the parent's).

The child (forked from its parent, or ``python -m fatcosim.engine.child``) calls :func:`serve`:
it reads run requests on stdin (`fatcosim.engine.frames`), keeps its plants loaded between
runs (:class:`_PlantPool`, reset, not reloaded), runs each with
`fatcosim.engine.master.run_stream` into the shared-memory ring, and answers ``start``,
``done`` or ``failed`` on its original stdout. A SIGINT during a run interrupts that run only;
the child exits when its parent is gone (a thread watches the parent's pid) and its address
space is limited (``FATCOSIM_CHILD_MEMORY_MB``). See docs/execution.md.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path

from .frames import _FrameReader, _write_frame

__all__ = ["serve", "OUTSIDE_LOOP"]

#: The child's answer when the parent's SIGINT came while a run was set up or torn down
#: (outside the loop): the run is ``interrupted``, not ``failed``.
OUTSIDE_LOOP = "run failed: interrupted outside the loop"


class _State:
    running = False
    interrupted = False  # a SIGINT came during this run


def _on_sigint(signum, frame) -> None:
    if _State.running:
        _State.interrupted = True
        raise KeyboardInterrupt


def _watch_parent(ppid: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != ppid:
            os._exit(70)


def _limit_memory() -> None:
    try:
        import resource
        mb = int(os.environ.get("FATCOSIM_CHILD_MEMORY_MB", "4096"))
        if mb > 0:
            limit = mb << 20
            soft, hard = resource.getrlimit(resource.RLIMIT_AS)
            if hard != resource.RLIM_INFINITY:
                limit = min(limit, hard)
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    except (ValueError, OSError, ImportError):  # pragma: no cover - no limit where unsupported
        pass


def _send(fd: int, obj) -> None:
    """Send with SIGINT held back, so an interruption never cuts a frame in two."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        _write_frame(fd, obj)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


class _PlantPool:
    """The child's loaded plants: one per FMU content (its digest) and variable mapping,
    reset between runs."""

    def __init__(self) -> None:
        self.plants: dict = {}

    def get(self, scenario, path: Path, digest: str):
        from ..plant.environment import env_parameters
        from .master import open_plant

        pc = scenario.plant
        key = (digest, tuple(sorted(pc.variables.items())),
               tuple(sorted(pc.parameter_names.items())), getattr(pc, "interface", None), getattr(pc, "rtol", None))
        from ..plant.fmu import PlantError

        plant = self.plants.get(key)
        if plant is not None and plant.reusable:
            try:
                plant.reset(pc.parameters, env_parameters(scenario))
                return plant
            except PlantError:  # a plant without a working fmi2Reset: a fresh instance instead
                pass
        if plant is not None:
            plant.close()
        for other in list(self.plants.values()):  # one plant at a time: free the others
            other.close()
        self.plants.clear()
        plant = open_plant(scenario, path)
        self.plants[key] = plant
        return plant

    def discard_broken(self) -> None:
        for key, plant in list(self.plants.items()):
            if not plant.reusable:
                plant.close()
                del self.plants[key]


def _serve_run(job: dict, out: int, pool: _PlantPool, ring) -> None:
    from ..plant.fmu import PlantError
    from ..scenario.schema import _from_own_dict
    from .master import run_stream

    try:
        _State.running, _State.interrupted = True, False
        try:
            scenario = _from_own_dict(job["scenario"], force=True)  # scenario_from_dict, no copy of the job
            path = Path(job["fmu"])
            plant = pool.get(scenario, path, job["digest"])
            _send(out, ["start", {"has_truth": len(plant.output_names) > 9, "fmi_version": plant.fmi_version,
                                  "environment_sent": plant.environment_sent, "notes": list(plant.notes),
                                  "interface": plant.interface}])
            info = run_stream(scenario, None, fmu=path, plant=plant, ring=ring)
        finally:
            _State.running = False
        if _State.interrupted and info["reason"] and not info["interrupted"]:
            # the KeyboardInterrupt was raised in the plant's own code (a Python-based FMU),
            # which turned it into an error status: the run was interrupted, not failed
            info.update(interrupted=True, reason="interrupted by the user")
    except KeyboardInterrupt:  # between the loop's end and here
        pool.discard_broken()
        _send(out, ["failed", OUTSIDE_LOOP])
    except PlantError as exc:
        pool.discard_broken()
        _send(out, ["failed", OUTSIDE_LOOP if _State.interrupted
                    else " ".join(str(exc).split())])
    except MemoryError:
        pool.discard_broken()
        _send(out, ["failed", "run failed: out of memory (FATCOSIM_CHILD_MEMORY_MB)"])
    except Exception as exc:  # a bug or a bad input: this run's failure, the child lives on
        pool.discard_broken()
        _send(out, ["failed", f"run failed: {type(exc).__name__}: {' '.join(str(exc).split())}"])
    else:
        pool.discard_broken()
        _send(out, ["done", info])


def serve(ring_fd: int) -> None:
    """The child's main loop: read run requests on stdin, answer on (the original) stdout,
    the rows into the ring whose file descriptor is ``ring_fd``."""
    from .ring import SampleRing

    ring = SampleRing(fd=ring_fd)
    out = os.dup(1)
    os.dup2(2, 1)  # the FMU's prints must not corrupt the protocol
    sys.stdout = sys.stderr
    signal.signal(signal.SIGINT, _on_sigint)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    _limit_memory()
    from . import master  # noqa: F401  (the imports a run needs, before saying ready)
    from ..scenario import schema  # noqa: F401

    reader = _FrameReader(0)
    pool = _PlantPool()
    _send(out, ["ready"])
    while True:
        try:
            msg = reader.next(3600.0)
        except EOFError:
            break
        except KeyboardInterrupt:  # pragma: no cover - only while running
            continue
        if msg is None:
            continue
        if msg[0] == "quit":
            break
        if msg[0] == "run" and len(msg) > 1 and isinstance(msg[1], dict):
            _serve_run(msg[1], out, pool, ring)
    for plant in pool.plants.values():
        plant.close()
