"""A plant's own process: the runs execute in a child process that may crash, hang or exit.

A plant FMU is foreign code. Whatever it does (a signal, ``exit()``, an endless loop,
eating memory) must cost only its own run. So the co-simulation loop
(`fatcosim.engine.master.run_stream`) runs in a child process, and the caller (the
command line, or a Dask task on a worker) only talks to it over a pipe:

- :class:`ChildRunner` (the parent's side, this module; the child's loop is
  `fatcosim.engine.serve`, the messages `fatcosim.engine.frames`) starts ``python -m fatcosim.engine.child``
  once and sends it one run at a time. The child loads each FMU once and serves many
  runs: between runs the instance is reset (fmi2Reset / fmi3Reset) and initialised
  with the next run's parameters; a new instance is made only when the FMU or its
  variable mapping changes, or after a Fatal status.
- The child writes every recorded row into a shared-memory ring the parent made
  (`fatcosim.engine.ring`), published as soon as it is made; the parent takes the rows as
  the run goes, and once more after the child ended, whatever the way: a crash, an
  ``_exit`` or a kill after a hang loses at most the step in progress.
- Nothing the child sends is ever executed: the messages (the plant's facts, the run's
  end) are JSON, the samples plain float64 rows. The scenario goes to the child as data
  too (`fatcosim.scenario.schema.scenario_to_dict`, validated again there).
- The child's plants are keyed by the FMU's content (a digest of the file), never by its
  path or name. An FMU that cannot be unloaded cleanly (a Python-based one, PythonFMU:
  its binary runs the slave module in the process's own interpreter, which keeps the
  module imported by its class name) gets a child of its own: a child that has loaded such
  an FMU loads no other FMU, and such an FMU is never loaded by a child that has loaded
  another (:func:`fmu_facts`).
- If the child dies, the run is ``crashed`` (with the signal or exit status); if it
  overruns its wall-clock budget it is killed and the run is ``timeout``; an
  interruption (:meth:`ChildRunner.interrupt`) is forwarded as SIGINT and the run ends
  ``interrupted`` (killed after a grace period if the plant does not give control
  back). In every case what arrived is kept, and the next run gets a fresh child.

The child is in its own session (a Ctrl-C on the terminal reaches only the parent,
which forwards it), its stdout is the message channel (the FMU's own prints go to stderr),
its address space is limited (``FATCOSIM_CHILD_MEMORY_MB``, default 4096) and it exits
when its parent is gone, so it never outlives the process that started it.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable

# the messages (ProtocolError and MAX_MESSAGE re-exported) and the child's own side
from .frames import MAX_MESSAGE, ProtocolError, _FrameReader, _write_frame  # noqa: F401
from .serve import OUTSIDE_LOOP, serve

__all__ = ["ChildRunner", "ChildResult", "run_isolated", "all_runners", "fmu_facts", "can_fork", "CHILD_NAME",
           "CHILD_START_ENV"]

#: Seconds a plant has to give control back after an interruption before it is killed.
GRACE_S = 3.0
#: The parent takes the ring's rows at least this often while a run goes [s].
POLL_S = 0.01
#: The longest a new child may take to be ready before runs are sent anyway [s].
START_S = 60.0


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


_FACTS: dict = {}
_GENERATION_TOOL = re.compile(rb'generationTool\s*=\s*"([^"]*)"')


def fmu_facts(path: str | Path) -> tuple[str, bool]:
    """``(digest, unloadable)`` of an FMU file: the SHA-256 of its bytes, and whether it cannot
    be unloaded cleanly from a process (a Python-based FMU: PythonFMU's ``resources/slavemodule.txt``
    or ``resources/pythonfmu/``, or a ``generationTool`` naming PythonFMU). Cached by the
    file's path, size and modification time."""
    import zipfile

    from ..native import sha256

    path = Path(path)
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    facts = _FACTS.get(key)
    if facts is None:
        h = sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        unloadable = False
        try:
            with zipfile.ZipFile(path) as z:
                names = z.namelist()
                unloadable = any(n == "resources/slavemodule.txt" or n.startswith("resources/pythonfmu/")
                                 for n in names)
                if not unloadable and "modelDescription.xml" in names:
                    with z.open("modelDescription.xml") as md:  # its head only, not all of it inflated
                        m = _GENERATION_TOOL.search(md.read(4096))
                    unloadable = bool(m and b"pythonfmu" in m.group(1).lower())
        except (zipfile.BadZipFile, OSError, KeyError):  # not an FMU: the child says so
            pass
        facts = _FACTS[key] = (h.hexdigest(), unloadable)
    return facts


#: ``FATCOSIM_CHILD_START=exec`` starts every plant child as a fresh interpreter (the way
#: before issue 24), ``fork`` (the default) forks it from this process where that is safe.
CHILD_START_ENV = "FATCOSIM_CHILD_START"
#: The name a plant child gives itself (``/proc/PID/comm``, psutil's ``Process.name()``).
CHILD_NAME = b"fatcosim-plant"


def can_fork() -> bool:
    """True when a plant child may be forked from this process instead of started as a new
    interpreter: a POSIX system, this the main thread and the only Python thread (a fork
    copies only the calling thread; a lock another thread holds would stay locked in the
    child), no FMU's code ever loaded here (`fatcosim.plant.fmu.code_loaded`: the child must
    start with none, as a fresh interpreter does), and ``FATCOSIM_CHILD_START`` not ``exec``."""
    if not hasattr(os, "fork") or os.environ.get(CHILD_START_ENV, "fork") == "exec":
        return False
    if threading.active_count() != 1 or threading.current_thread() is not threading.main_thread():
        return False
    from ..plant.fmu import code_loaded
    return not code_loaded()


def _name_process() -> None:
    """Call this process :data:`CHILD_NAME` (prctl PR_SET_NAME; nothing where it is missing)."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(15, CHILD_NAME, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


class _ForkedChild:
    """A plant child forked from this process, with the part of `subprocess.Popen`'s interface
    `ChildRunner` uses (``pid``, ``stdin``, ``stdout``, ``poll``, ``wait``, ``kill``).

    The fork shares the imports this process has made (numpy, fmpy, the engine: what a new
    interpreter spends most of its start on) and its caches (a model description already
    read). In the child, before `serve`: a session of its own, the pipes as its stdin and
    stdout and the runner's temporary file as its stderr, every other inherited descriptor
    but the ring's pointed at /dev/null (so nothing of the parent's, such as an output lock,
    stays open in it, and no number is reused under a stale Python object), the default
    handlers of the stop signals; it never returns into the parent's code (``os._exit``)."""

    def __init__(self, pid: int, stdin_fd: int, stdout_fd: int) -> None:
        self.pid = pid
        self.stdin = os.fdopen(stdin_fd, "wb", buffering=0)
        self.stdout = os.fdopen(stdout_fd, "rb", buffering=0)
        self.returncode: int | None = None

    @classmethod
    def start(cls, ring_fd: int, stderr_fd: int) -> "_ForkedChild":
        from . import master  # noqa: F401  (imported here once, shared by every child forked)
        from ..scenario import schema  # noqa: F401
        from .ring import SampleRing  # noqa: F401

        in_r, in_w = os.pipe()
        out_r, out_w = os.pipe()
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError, AttributeError):
                pass
        pid = os.fork()
        if pid == 0:  # the child
            code = 1
            try:
                os.setsid()
                os.dup2(in_r, 0)
                os.dup2(out_w, 1)
                os.dup2(stderr_fd, 2)
                null = os.open(os.devnull, os.O_RDWR)
                try:
                    fds = [int(n) for n in os.listdir("/proc/self/fd")]
                except OSError:  # pragma: no cover - no /proc
                    fds = list(range(3, 256))
                for fd in fds:
                    if fd > 2 and fd not in (ring_fd, null):
                        try:
                            os.dup2(null, fd)
                        except OSError:
                            pass
                os.close(null)
                for sig in STOP_SIGNALS_CHILD:
                    signal.signal(sig, signal.SIG_DFL)
                try:
                    signal.set_wakeup_fd(-1)
                except (ValueError, OSError):  # pragma: no cover
                    pass
                _name_process()
                serve(ring_fd)
                code = 0
            except BaseException:  # noqa: BLE001 - whatever it was, never back into the parent's code
                try:
                    import traceback
                    traceback.print_exc()
                    sys.stderr.flush()
                except BaseException:  # noqa: BLE001
                    pass
            finally:
                os._exit(code)
        os.close(in_r)
        os.close(out_w)
        return cls(pid, in_w, out_r)

    def poll(self) -> int | None:
        if self.returncode is None:
            try:
                pid, status = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:  # reaped elsewhere
                self.returncode = -signal.SIGKILL
                return self.returncode
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        end = None if timeout is None else time.monotonic() + timeout
        delay = 0.0005
        while self.poll() is None:
            if end is not None and time.monotonic() > end:
                raise subprocess.TimeoutExpired(f"plant child {self.pid}", timeout)
            time.sleep(delay)
            delay = min(2 * delay, 0.02)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


STOP_SIGNALS_CHILD = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT, signal.SIGUSR1,
                      signal.SIGUSR2, signal.SIGALRM)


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
        self.ring = None  # the shared ring of rows (made with the first child)
        self.loaded: set[str] = set()  # digests of the FMUs the current child has loaded
        self.unloadable = False  # the current child has loaded an FMU that cannot be unloaded
        self.forked = False  # the current child was forked from this process (not a new interpreter)
        with _RUNNERS_LOCK:
            _RUNNERS.add(self)

    # lifecycle
    def _start(self, fresh: bool = False) -> None:
        """Start a child: forked where `can_fork` allows it, else (or with ``fresh``) a new interpreter."""
        if self._stderr is not None:  # the previous child's, read by now
            self._stderr.close()
        self._stderr = tempfile.TemporaryFile(prefix="fatcosim-child-")
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        if self.ring is None:
            from .ring import SampleRing
            self.ring = SampleRing()
        self.forked = not fresh and can_fork()
        if self.forked:
            self.proc = _ForkedChild.start(self.ring.fd, self._stderr.fileno())
        else:
            self.proc = subprocess.Popen([sys.executable, "-m", "fatcosim.engine.child", str(self.ring.fd)],
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
                                         start_new_session=True, env=env, close_fds=True,
                                         pass_fds=(self.ring.fd,))
        self._reader = _FrameReader(self.proc.stdout.fileno())
        self.runs_served = 0
        self.loaded, self.unloadable = set(), False
        # wait for the child's imports (a run's timeout counts from here, not from the
        # interpreter's start, which takes seconds on a loaded machine)
        end = time.monotonic() + START_S
        while time.monotonic() < end and not self._interrupt:
            try:
                msg = self._reader.next(POLL_S * 10)
            except EOFError:
                return
            if msg is not None:
                return

    def start_child(self) -> None:
        """Start the child now, if it is not running (a run starts it when needed): the engine
        starts its children from its main thread, where they can be forked (`can_fork`)."""
        if self.proc is None or self.proc.poll() is not None:
            self._kill()
            self._start()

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
        self.close_child()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        if self.ring is not None:
            self.ring.close()
            self.ring = None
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

    def _fresh_child_for(self, digest: str, unloadable: bool) -> bool:
        """True when the FMU ``digest`` must not be loaded by the current child: it has loaded
        an FMU that cannot be unloaded and this is another one, or this one cannot be
        unloaded and the child has loaded another FMU."""
        if not self.loaded or digest in self.loaded:
            return False
        return self.unloadable or unloadable

    # one run
    def run(self, scenario, fmu: str | Path, on_chunk: Callable | None = None,
            timeout: float | None = None) -> ChildResult:
        """Run ``scenario`` on the plant ``fmu`` in the child; ``on_chunk(rows)`` for the rows
        taken from the ring (at least every :data:`POLL_S` s while rows come).

        Never raises for what the plant does; see :class:`ChildResult`.
        """
        from ..scenario.schema import scenario_to_dict
        from .ring import RingError

        t0 = begun = time.monotonic()
        # self._interrupt is cleared when a run ends, not here: an interrupt() that came between
        # two runs (the engine's threads take their next spec while the command stops) stops
        # this run too, instead of being forgotten
        try:
            digest, unloadable = fmu_facts(fmu)
        except OSError as exc:  # the child reports a missing FMU in its own words
            digest, unloadable = f"unreadable:{fmu}:{exc.errno}", False
        # a Python-based FMU imports its slave module by name into the child's interpreter: a
        # forked child would hand it a module of that name the parent had imported (the user's
        # own, or the script a test built it from), so it always runs in a new interpreter
        if self.proc is not None and (self._fresh_child_for(digest, unloadable) or (unloadable and self.forked)):
            self.close_child()
        if self.proc is None or self.proc.poll() is not None:
            self._kill()
            self._start(fresh=unloadable)
            begun = time.monotonic()  # the run's timeout counts from the child's being ready
        job = {"scenario": scenario_to_dict(scenario), "fmu": str(fmu), "digest": digest}
        start: dict = {}
        self.busy = True
        ring = self.ring
        ring.reset()

        def take() -> float:
            """Hand on the rows published; how long to wait before the next look (soon when
            the child is filling the ring fast, so that it does not wait for room)."""
            rows = ring.take()
            if rows is None:
                return POLL_S
            if on_chunk is not None:
                on_chunk(rows)
            return POLL_S if len(rows) < ring.capacity // 8 else 0.001

        def take_rest() -> None:
            """The rows the child published before it was killed or ended (the ring outlives it)."""
            try:
                take()
            except RingError:
                pass

        try:
            try:
                _write_frame(self.proc.stdin.fileno(), ["run", job])
            except OSError:  # the child died between runs
                self._kill()
                self._start(fresh=unloadable)
                _write_frame(self.proc.stdin.fileno(), ["run", job])
            self.loaded.add(digest)
            self.unloadable = self.unloadable or unloadable
            deadline = begun + timeout if timeout else None
            interrupted_at = None
            while True:
                if self._interrupt and interrupted_at is None:
                    interrupted_at = last_signal = time.monotonic()
                    self.interrupt()
                try:
                    msg = self._reader.next(take())
                    if msg is not None and msg[0] != "start":
                        take()  # every row the child published before its last message
                except (EOFError, RingError) as exc:  # the child ended, or wrote what is not ours
                    broken = type(exc) is not EOFError
                    if broken:
                        self._kill()
                    rc = self.proc.wait() if self.proc is not None else None
                    take_rest()
                    tail = self._stderr_tail()
                    self._kill()
                    if broken:
                        return ChildResult(kind="crashed", start=start, wall=time.monotonic() - t0,
                                           reason=f"plant process broke the protocol ({exc}) and was killed")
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
                        take_rest()
                        return ChildResult(kind="interrupted", start=start, wall=now - t0,
                                           reason=f"interrupted by the user (the plant did not give control "
                                                  f"back within {GRACE_S:g} s and was killed)")
                    if deadline is not None and now > deadline:
                        self._kill()
                        take_rest()
                        return ChildResult(kind="timeout", start=start, wall=now - t0,
                                           reason=f"run.timeout = {timeout:g} s of wall-clock time exceeded; "
                                                  "the plant process was killed")
                    continue
                kind, body = msg[0], msg[1] if len(msg) > 1 else None
                if kind == "ready":  # a child that took longer than START_S to start
                    continue
                if kind == "start" and isinstance(body, dict):
                    start = body
                elif kind == "done" and isinstance(body, dict):
                    self.runs_served += 1
                    return ChildResult(kind="done", start=start, info=body, wall=now - t0)
                elif kind == "failed" and isinstance(body, str):
                    self.runs_served += 1
                    # only this runner's SIGINT reaches the child (it runs in its own session)
                    if body == OUTSIDE_LOOP or (interrupted_at is not None and "interrupted" in body):
                        return ChildResult(kind="interrupted", start=start, wall=now - t0,
                                           reason="interrupted by the user (before the loop began)")
                    return ChildResult(kind="failed", start=start, reason=body, wall=now - t0)
                else:
                    self._kill()
                    take_rest()
                    return ChildResult(kind="crashed", start=start, wall=time.monotonic() - t0,
                                       reason=f"plant process broke the protocol (an unknown message "
                                              f"{kind!r}) and was killed")
        finally:
            self.busy = False
            self._interrupt = False

    def close_child(self) -> None:
        """Stop the current child (the next run starts a fresh one; the ring stays)."""
        p = self.proc
        if p is not None and p.poll() is None:
            try:
                _write_frame(p.stdin.fileno(), ["quit"])
                p.wait(timeout=2)
            except (OSError, subprocess.TimeoutExpired, ValueError):
                pass
        self._kill()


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


if __name__ == "__main__":
    _name_process()
    serve(int(sys.argv[1]))
