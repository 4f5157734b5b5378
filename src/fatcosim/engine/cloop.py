"""The master's closed loop in C, a chunk of samples per foreign call (``native/fat_loop.c``).

`fatcosim.engine.master.run_stream` runs its loop here when it can: the law has a C kernel
(`fatcosim.control.fast.FastFATController`: FAT or B0) and evaluates its profiles itself,
the force sensor is perfect, and the plant is a co-simulation `FMUPlant` (FMI 2.0 or 3.0,
factors and offsets included). Everything else (the reference controller, B1, B2, an
imperfect sensor, profiles the kernel does not know, Model Exchange plants) runs the
Python loop, which stays the definition: the C loop repeats it operation by operation and
records the same rows to the last bit (tests/test_cloop.py), with the same stops and the
same messages.

Why: the Python loop costs about 9 us per step with the C controller, 2.5 times fmpy's
own empty loop, and most of it is the interpreter between the foreign calls (the checks,
the row, three ctypes calls into the FMU). In C a step costs what the plant and the
controller cost (benchmarks/bench_loop.py). Python keeps what only it can do, between
calls: progress, Ctrl-C and SIGTERM (the C loop hands back control after 20 ms of wall
time even when a slow plant has not filled its ring yet), and the error messages. The C
loop writes each row into a ring (`fatcosim.engine.ring`) and publishes it at once: in
the plant's child process the ring is shared with the parent, which takes the rows as they
come (a crash loses at most the step in progress); in one process it is a private ring of
:data:`fatcosim.engine.master.CHUNK` rows that the loop empties into the sink.

A crash inside the plant costs the process either way (the same call from C as from
ctypes), which is what the engine's child processes are for.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np

from ..control.fast import FastFATController, KernelUnavailable
from ..control.sensed import SensedController
from ..plant.fmu import FMUPlant
from .derived import MEASURED
from .ring import SampleRing
# FatLoop.stop's codes (fat_loop.h): one table, in engine/stops.py
from .stops import END, FMI, FMI3_STOPPED, FORCE, OUTPUT_NONFINITE, POSITION, RUNNING, TORQUE, TORQUE_NONFINITE, stop_reason  # noqa: F401

__all__ = ["CLoop", "LoopUnavailable", "why_not", "load_loop"]

_D, _I, _L, _B = ctypes.c_double, ctypes.c_int32, ctypes.c_int64, ctypes.c_bool
_V = ctypes.c_void_p



class LoopUnavailable(RuntimeError):
    """The C loop cannot be built or loaded here (the Python loop gives the same results)."""


class _FatLoop(ctypes.Structure):
    _fields_ = [
        ("component", _V), ("set_real", _V), ("do_step", _V), ("get_real", _V),
        ("vr_in", _V), ("vr_out", _V), ("y", _V), ("scale_idx", _V), ("scale_fo", _V),
        ("in_scale", _D * 4), ("u", _D * 2),
        ("fmi_version", _I), ("n_out", _I), ("n_scale", _I), ("has_in_scale", _I),
        ("ctl", _V), ("ctl_step", _V), ("f_m", _D),
        ("t0", _D), ("h", _D), ("max_f", _D), ("max_tau", _D), ("max_pos", _D),
        ("n", _L), ("N", _L), ("ix_e", _I), ("ik_e", _I),
        ("rows", _V), ("head", _V), ("tail", _V), ("filled", _L), ("capacity", _L), ("slot", _L),
        ("max_wall_s", _D),
        ("stop", _I), ("fmi_status", _I), ("fmi_function", _I), ("pad0_", _I),
        ("fail_t", _D), ("fail_h", _D),
        ("event", _B), ("term", _B), ("early", _B), ("pad1_", _B), ("last_time", _D),
        ("jacobi", _I), ("pad2_", _I), ("seen", _D * 9),
    ]


_run = None


def load_loop():
    """The compiled loop's ``fl_run`` (built on first use; once per process).

    Raises
    ------
    LoopUnavailable
        No C compiler, a failed build, or a library whose struct layout differs from ours.
    """
    global _run
    if _run is None:
        from ..native import NativeBuildError, library
        checks = [("sizeof", ctypes.sizeof(_FatLoop)), ("width", len(MEASURED))]
        checks += [(n, getattr(_FatLoop, n).offset) for n, _ in _FatLoop._fields_]
        try:  # PyDLL keeps the GIL: the FMU's logger calls back into Python
            lib = library("fat_engine").load("fl_layout", checks)
        except NativeBuildError as exc:
            raise LoopUnavailable(f"the engine's C loop is unavailable: {exc}") from None
        run = lib.fl_run
        run.argtypes, run.restype = [ctypes.c_void_p], ctypes.c_int
        _run = run
    return _run


def why_not(ctl, plant) -> str | None:
    """Why this controller and plant must run the Python loop (None: the C loop can run them).

    Decided from the objects' types and settings only. A step replaced on a class or an object
    (a test, an experiment) is not seen here: such a run asks for the Python loop itself
    (``run_stream(..., loop="python")``)."""
    if type(ctl) is not SensedController or not ctl.sensor.perfect:
        return "the force sensor is not perfect (its model is Python)"
    law = ctl.law
    if type(law) is not FastFATController:
        return (f"controller.law {ctl.name!r} with implementation "
                f"{getattr(law, 'implementation', 'reference')!r} has no C kernel")
    if law._given:
        return "a reference profile the kernel does not evaluate itself"
    if type(plant) is not FMUPlant or plant.interface != "cs":
        return "the plant is not a co-simulation FMU driven by FMUPlant"
    try:
        from ..native import fat_kernel  # compiled and loaded by native.py, not by control/
        load_loop()
        fat_kernel()
    except (LoopUnavailable, KernelUnavailable) as exc:
        return str(exc)
    return None


def _address(f) -> int:
    return ctypes.cast(f, ctypes.c_void_p).value


class CLoop:
    """One run's loop state: :meth:`run` records up to ``chunk`` samples per call.

    Parameters
    ----------
    ctl : SensedController
        Around a `FastFATController`, with a perfect sensor (see :func:`why_not`).
    plant : FMUPlant
        Initialised: ``plant.y`` holds the outputs at ``t0``.
    t0, h, N : float, float, int
        The grid t_n = t0 + n h, n = 0 .. N.
    limits : (float, float, float)
        ``run.max_force``, ``run.max_torque``, ``run.max_position_error``.
    chunk : int
        Rows of the private ring made when no ``ring`` is given (:meth:`take` empties it).
    max_wall_s : float
        A call of :meth:`run` returns after this much wall time even if the ring is not
        full (0: only when full), so that signals and progress are seen in time however
        slow the plant is.
    ring : SampleRing, optional
        The ring to write the rows into (`fatcosim.engine.ring`: shared with the parent
        process, which takes them as they are published).
    jacobi : bool
        ``run.coupling = "jacobi"``: the controller at t_n sees the outputs of t_(n-1)
        (at t_0 the first ones), as in the Python loop.
    """

    def __init__(self, ctl, plant: FMUPlant, t0: float, h: float, N: int,
                 limits: tuple[float, float, float], chunk: int, max_wall_s: float = 0.02,
                 ring: SampleRing | None = None, jacobi: bool = False) -> None:
        self._run = load_loop()
        self.ctl, self.plant, self.law = ctl, plant, ctl.law
        L = self.state = _FatLoop()
        self._addr = ctypes.addressof(L)
        L.component = plant._c if isinstance(plant._c, int) else ctypes.cast(plant._c, _V).value
        L.set_real, L.do_step, L.get_real = (_address(f) for f in (plant._set_real, plant._do_step,
                                                                  plant._get_real))
        L.vr_in, L.vr_out, L.y = (ctypes.addressof(a) for a in (plant._vr_in, plant._vr_out, plant.y))
        scale = plant._out_scale
        self._idx = (ctypes.c_int32 * max(1, len(scale)))(*(i for i, _, _ in scale))
        self._fo = (ctypes.c_double * max(1, 2 * len(scale)))(*(v for _, f, o in scale for v in (f, o)))
        L.scale_idx, L.scale_fo, L.n_scale = ctypes.addressof(self._idx), ctypes.addressof(self._fo), len(scale)
        if plant._in_scale is not None:
            L.has_in_scale, L.in_scale[:] = 1, plant._in_scale
        L.fmi_version, L.n_out = plant.fmi_version, plant._n_out
        L.ctl, L.ctl_step = ctypes.addressof(self.law), _address(self.law._step)  # its kernel
        L.f_m = ctl.f_m
        L.t0, L.h, L.N, L.n = t0, h, N, 0
        L.max_f, L.max_tau, L.max_pos = limits
        names = plant.output_names
        L.ix_e = names.index("x_e") if "x_e" in names else -1
        L.ik_e = names.index("k_e") if "k_e" in names else -1
        L.max_wall_s = max_wall_s
        L.jacobi = int(bool(jacobi))
        self.ring = ring if ring is not None else SampleRing(int(chunk), shared=False)
        r = self.ring
        r.start()
        L.rows, L.head, L.tail = r.rows_address, r.head_address, r.tail_address
        L.filled, L.capacity, L.slot = r.written, r.capacity, r.written % r.capacity

    @property
    def n_done(self) -> int:
        """Samples recorded so far."""
        return self.state.n

    def run(self) -> int:
        """Record samples until the ring is full, the run stops or ``max_wall_s`` has passed;
        the stop code (``RUNNING``: the run goes on)."""
        stop = self._run(self._addr)
        self.ring.synced(self.state.filled)
        return stop

    @property
    def full(self) -> bool:
        """True when the ring holds as many rows as it can (none taken since)."""
        return self.ring.waiting >= self.ring.capacity

    def take(self) -> np.ndarray:
        """The rows recorded since the last take (of the private ring)."""
        rows = self.ring.take()
        return rows if rows is not None else np.empty((0, len(MEASURED)))

    @property
    def filled(self) -> int:
        """Rows in the ring not yet taken."""
        return self.ring.waiting

    def after_stop(self, stop: int) -> str | None:
        """The Python loop's ``reason`` for a stop (raises the plant's `PlantError` for an FMI failure).

        The controller's sample of a stopped run is the law's state, so the messages read the
        same numbers the Python loop reads.
        """
        L, law, plant = self.state, self.law, self.plant
        m = plant.y
        if stop in (OUTPUT_NONFINITE, FORCE, TORQUE_NONFINITE, TORQUE, POSITION):
            bad = [name for name, v in zip(plant.output_names, m) if not math.isfinite(v)]
            return stop_reason(stop, bad_outputs=bad, f_e=m[8], tau=(law.tau1, law.tau2), max_force=L.max_f,
                               max_torque=L.max_tau, max_position_error=L.max_pos)
        if stop == FMI:
            plant._check(L.fmi_status, plant._names[L.fmi_function])
        if stop == FMI3_STOPPED:
            plant._term.value, plant._early.value = L.term, L.early
            plant._last_time.value = L.last_time
            plant._stopped(L.fail_t, L.fail_h)
        if stop in (FMI, FMI3_STOPPED):  # pragma: no cover - _check/_stopped raise
            raise AssertionError(f"C loop stop {stop} without a plant error")
        return None
