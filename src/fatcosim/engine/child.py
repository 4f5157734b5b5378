"""A plant's own process: the runs execute in a child process that may crash, hang or exit.

A plant FMU is foreign code. Whatever it does (a signal, ``exit()``, an endless loop,
eating memory) must cost only its own run. So the co-simulation loop
(`fatcosim.engine.master.run_stream`) runs in a child process, and the caller (the
command line, or a Dask task on a worker) only talks to it over a pipe:

- :class:`ChildRunner` (the parent's side) starts ``python -m fatcosim.engine.child``
  once and sends it one run at a time. The child loads each FMU once and serves many
  runs: between runs the instance is reset (fmi2Reset / fmi3Reset) and initialised
  with the next run's parameters; a new instance is made only when the FMU or its
  variable mapping changes, or after a Fatal status.
- The child streams the samples back in chunks as the run goes, then the run's end.
- If the child dies, the run is ``crashed`` (with the signal or exit status); if it
  overruns its wall-clock budget it is killed and the run is ``timeout``; an
  interruption (:meth:`ChildRunner.interrupt`) is forwarded as SIGINT and the run ends
  ``interrupted`` (killed after a grace period if the plant does not give control
  back). In every case what arrived is kept, and the next run gets a fresh child.

The child is in its own session (a Ctrl-C on the terminal reaches only the parent,
which forwards it), its stdout is the protocol (the FMU's own prints go to stderr),
its address space is limited (``FATCOSIM_CHILD_MEMORY_MB``, default 4096) and it exits
when its parent is gone, so it never outlives the process that started it.
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable

__all__ = ["ChildRunner", "ChildResult", "run_isolated", "all_runners"]

_HEADER = struct.Struct("<Q")
#: Seconds a plant has to give control back after an interruption before it is killed.
GRACE_S = 3.0
_SLICE_S = 0.2


# --------------------------------------------------------------------------- framing


def _write_frame(fd: int, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


#: Bytes the pipe from the child holds (Linux's limit for a user, /proc/sys/fs/pipe-max-size).
PIPE_BYTES = 1 << 20


def _widen_pipe(fd: int) -> int:
    """Let the pipe from the child hold :data:`PIPE_BYTES` (about 22 chunks of 256 rows) where the
    system allows it, instead of the default 64 kB (one chunk): while the parent's Recorder works
    on a batch (about 10 ms for 4096 rows), the child's loop keeps running instead of waiting to
    write. Returns the pipe's size (unchanged where it cannot be set)."""
    import fcntl
    try:
        return fcntl.fcntl(fd, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
    except (AttributeError, OSError):  # not Linux, or above the system's limit
        try:
            return fcntl.fcntl(fd, fcntl.F_GETPIPE_SZ)
        except (AttributeError, OSError):
            return 0


class _FrameReader:
    """Reads length-prefixed pickles from a file descriptor, never blocking past a deadline."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buf = bytearray()

    def _take(self):
        if len(self.buf) < _HEADER.size:
            return None
        (n,) = _HEADER.unpack_from(self.buf)
        if len(self.buf) < _HEADER.size + n:
            return None
        data = bytes(self.buf[_HEADER.size:_HEADER.size + n])
        del self.buf[:_HEADER.size + n]
        return pickle.loads(data)

    def next(self, wait: float):
        """The next message, or None when nothing complete arrived within ``wait`` seconds.

        Raises EOFError when the other side closed the pipe (a partial frame is dropped).
        """
        msg = self._take()
        if msg is not None:
            return msg
        end = time.monotonic() + wait
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([self.fd], [], [], left)
            if not ready:
                return None
            data = os.read(self.fd, 1 << 20)
            if not data:
                raise EOFError
            self.buf += data
            msg = self._take()
            if msg is not None:
                return msg


# --------------------------------------------------------------------------- the parent's side


class ChildResult(dict):
    """How a run in the child ended: ``kind`` (``done``, ``failed``, ``crashed``, ``timeout``,
    ``interrupted``), ``info`` (`run_stream`'s dict, for ``done``), ``start`` (the plant's
    facts sent before the loop), ``reason`` (text, for the others), ``wall`` [s]."""


_RUNNERS: "set[ChildRunner]" = set()
_RUNNERS_LOCK = threading.Lock()


def all_runners() -> list["ChildRunner"]:
    """The runners of this process (to interrupt them all, e.g. on a Dask worker)."""
    with _RUNNERS_LOCK:
        return list(_RUNNERS)


def _signal_name(sig: int) -> str:
    try:
        return signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"


class ChildRunner:
    """A child process that runs scenarios, one at a time (see the module docstring).

    Not thread-safe: one runner per thread. :meth:`interrupt` may be called from any
    thread or a signal handler.
    """

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None
        self._reader: _FrameReader | None = None
        self._stderr = None
        self._interrupt = False
        self.busy = False
        self.runs_served = 0
        with _RUNNERS_LOCK:
            _RUNNERS.add(self)

    # lifecycle
    def _start(self) -> None:
        self._stderr = tempfile.TemporaryFile(prefix="fatcosim-child-")
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        self.proc = subprocess.Popen([sys.executable, "-m", "fatcosim.engine.child"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
                                     start_new_session=True, env=env, close_fds=True)
        _widen_pipe(self.proc.stdout.fileno())
        self._reader = _FrameReader(self.proc.stdout.fileno())
        self.runs_served = 0

    def _kill(self) -> int | None:
        """Kill the child (if alive) and reap it; its exit status."""
        p, self.proc = self.proc, None
        if p is None:
            return None
        try:
            if p.poll() is None:
                p.kill()
            rc = p.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):  # pragma: no cover - a zombie that will not die
            rc = None
        for f in (p.stdin, p.stdout):
            try:
                f.close()
            except OSError:
                pass
        return rc

    def _stderr_tail(self, n: int = 400) -> str:
        f = self._stderr
        if f is None:
            return ""
        try:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - n))
            text = f.read().decode("utf-8", "replace")
            f.seek(0)
            f.truncate()
        except OSError:
            return ""
        return " ".join(text.split())

    def close(self) -> None:
        """Stop the child (it is also stopped when this process exits)."""
        p = self.proc
        if p is not None and p.poll() is None:
            try:
                _write_frame(p.stdin.fileno(), ("quit",))
                p.wait(timeout=2)
            except (OSError, subprocess.TimeoutExpired, ValueError):
                pass
        self._kill()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        with _RUNNERS_LOCK:
            _RUNNERS.discard(self)

    def __enter__(self) -> "ChildRunner":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def interrupt(self) -> None:
        """Ask the run in progress to stop (SIGINT to the child); safe from a signal handler."""
        self._interrupt = True
        p = self.proc
        if p is not None and self.busy:
            try:
                os.kill(p.pid, signal.SIGINT)
            except OSError:
                pass

    # one run
    def run(self, scenario, fmu: str | Path, on_chunk: Callable | None = None,
            timeout: float | None = None, chunk: int | None = None) -> ChildResult:
        """Run ``scenario`` on the plant ``fmu`` in the child; ``on_chunk(rows)`` for each chunk.

        Never raises for what the plant does; see :class:`ChildResult`.
        """
        from .master import CHUNK

        t0 = time.monotonic()
        self._interrupt = False
        if self.proc is None or self.proc.poll() is not None:
            self._kill()
            self._start()
        job = {"scenario": scenario, "fmu": str(fmu), "chunk": chunk or CHUNK}
        start: dict = {}
        self.busy = True
        try:
            try:
                _write_frame(self.proc.stdin.fileno(), ("run", job))
            except OSError:  # the child died between runs
                self._kill()
                self._start()
                _write_frame(self.proc.stdin.fileno(), ("run", job))
            deadline = t0 + timeout if timeout else None
            interrupted_at = None
            while True:
                if self._interrupt and interrupted_at is None:
                    interrupted_at = last_signal = time.monotonic()
                    self.interrupt()
                try:
                    msg = self._reader.next(_SLICE_S)
                except EOFError:
                    rc = self.proc.wait() if self.proc is not None else None
                    tail = self._stderr_tail()
                    self._kill()
                    if interrupted_at is not None:
                        return ChildResult(kind="interrupted", start=start, wall=time.monotonic() - t0,
                                           reason="interrupted by the user (the plant process ended)")
                    how = (f"killed by {_signal_name(-rc)}" if rc is not None and rc < 0
                           else f"exited with status {rc}")
                    return ChildResult(kind="crashed", start=start, wall=time.monotonic() - t0,
                                       reason=f"plant process {how}" + (f" ({tail})" if tail else ""))
                now = time.monotonic()
                if msg is None:
                    if interrupted_at is not None and now > last_signal + 0.5:
                        last_signal = now  # again: the first may have come between the child's runs
                        self.interrupt()
                    if interrupted_at is not None and now > interrupted_at + GRACE_S:
                        self._kill()
                        return ChildResult(kind="interrupted", start=start, wall=now - t0,
                                           reason=f"interrupted by the user (the plant did not give control "
                                                  f"back within {GRACE_S:g} s and was killed)")
                    if deadline is not None and now > deadline:
                        self._kill()
                        return ChildResult(kind="timeout", start=start, wall=now - t0,
                                           reason=f"run.timeout = {timeout:g} s of wall-clock time exceeded; "
                                                  "the plant process was killed")
                    continue
                kind = msg[0]
                if kind == "chunk":
                    if on_chunk is not None:
                        on_chunk(msg[1])
                elif kind == "start":
                    start = msg[1]
                elif kind == "done":
                    self.runs_served += 1
                    return ChildResult(kind="done", start=start, info=msg[1], wall=now - t0)
                elif kind == "failed":
                    self.runs_served += 1
                    if interrupted_at is not None and "interrupted" in msg[1]:
                        return ChildResult(kind="interrupted", start=start, wall=now - t0,
                                           reason="interrupted by the user (before the loop began)")
                    return ChildResult(kind="failed", start=start, reason=msg[1], wall=now - t0)
        finally:
            self.busy = False


def run_isolated(runner: ChildRunner, scenario, fmu: str | Path, recorder,
                 timeout: float | None = None, progress: Callable | None = None) -> tuple[str, dict, list]:
    """One run in ``runner``'s child, its chunks into ``recorder`` (`fatcosim.engine.stream.Recorder`).

    Returns ``(status, metrics, log)``: the status (see `fatcosim.engine.tasks.STATUSES`),
    the metrics as ``metrics.json`` holds them, and the plant's log. Never raises for
    what the plant does. ``progress(n, n_steps)`` is called after each chunk.
    """
    from .master import run_metrics

    on_chunk = recorder.add
    if progress is not None:
        N = scenario.run.n_steps

        def on_chunk(rows):
            recorder.add(rows)
            progress(min(recorder.n_samples - 1, N), N)

    r = runner.run(scenario, fmu, on_chunk,
                   timeout=scenario.run.timeout_s if timeout is None else timeout)
    recorder.finish()
    start = r.get("start") or {}
    if r["kind"] == "done":
        info = r["info"]
        status = None
    else:
        n = recorder.n_samples
        reason = r["reason"]
        status = {"failed": "failed", "crashed": "crashed", "timeout": "timeout",
                  "interrupted": "interrupted"}[r["kind"]]
        if status == "failed" and not reason.startswith(("plant failed", "run failed")):
            reason = f"run failed: {reason}"
        info = {"reason": reason, "t_fail": recorder.last_time, "interrupted": status == "interrupted",
                "n_done": n, "t_reached": recorder.last_time, "wall": r["wall"], "loop": r["wall"],
                "has_truth": start.get("has_truth", False), "fmu": str(fmu),
                "fmi_version": start.get("fmi_version"), "environment_sent": start.get("environment_sent", False),
                "notes": start.get("notes", []), "interface": start.get("interface"), "log": [],
                "status": status}
    metrics = run_metrics(scenario, info, recorder.metrics.result(),
                          recorder.sanity.warnings(info.get("notes") or []))
    return metrics["status"], metrics, list(info.get("log") or [])


# --------------------------------------------------------------------------- the child's side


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
    """The child's loaded plants: one per FMU file and variable mapping, reset between runs."""

    def __init__(self) -> None:
        self.plants: dict = {}

    def get(self, scenario, path: Path):
        from ..scenario.schema import env_parameters
        from .master import open_plant

        st = path.stat()
        pc = scenario.plant
        key = (str(path), st.st_mtime_ns, st.st_size, tuple(sorted(pc.variables.items())),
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


def _serve_run(job: dict, out: int, pool: _PlantPool) -> None:
    from ..plant.fmu import PlantError
    from .master import run_stream

    scenario, path = job["scenario"], Path(job["fmu"])
    try:
        _State.running, _State.interrupted = True, False
        try:
            plant = pool.get(scenario, path)
            _send(out, ("start", {"has_truth": len(plant.output_names) > 9, "fmi_version": plant.fmi_version,
                                  "environment_sent": plant.environment_sent, "notes": list(plant.notes),
                                  "interface": plant.interface}))
            info = run_stream(scenario, lambda rows: _send(out, ("chunk", rows)), fmu=path, plant=plant,
                              chunk=job["chunk"])
        finally:
            _State.running = False
        if _State.interrupted and info["reason"] and not info["interrupted"]:
            # the KeyboardInterrupt was raised in the plant's own code (a Python-based FMU),
            # which turned it into an error status: the run was interrupted, not failed
            info.update(interrupted=True, reason="interrupted by the user")
    except KeyboardInterrupt:  # between the loop's end and here
        pool.discard_broken()
        _send(out, ("failed", "run failed: interrupted outside the loop"))
    except PlantError as exc:
        pool.discard_broken()
        _send(out, ("failed", "run failed: interrupted outside the loop" if _State.interrupted
                    else " ".join(str(exc).split())))
    except MemoryError:
        pool.discard_broken()
        _send(out, ("failed", "run failed: out of memory (FATCOSIM_CHILD_MEMORY_MB)"))
    except Exception as exc:  # a bug or a bad input: this run's failure, the child lives on
        pool.discard_broken()
        _send(out, ("failed", f"run failed: {type(exc).__name__}: {' '.join(str(exc).split())}"))
    else:
        pool.discard_broken()
        _send(out, ("done", info))


def serve() -> None:
    """The child's main loop: read run requests on stdin, answer on (the original) stdout."""
    out = os.dup(1)
    os.dup2(2, 1)  # the FMU's prints must not corrupt the protocol
    sys.stdout = sys.stderr
    signal.signal(signal.SIGINT, _on_sigint)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    _limit_memory()
    reader = _FrameReader(0)
    pool = _PlantPool()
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
        if msg[0] == "run":
            _serve_run(msg[1], out, pool)
    for plant in pool.plants.values():
        plant.close()


if __name__ == "__main__":
    serve()
