"""The FAT controller with its control sample in C: a drop-in for `FATController`, about 10x faster.

`FATController` (controller.py and its parts) stays the reference: readable,
with the paper's equation numbers. `FastFATController` computes the same
sample in ``fast_kernel/fat_kernel.c``, which follows the reference operation
by operation (so both agree to rounding; ``tests/test_fast.py`` checks 1e-12
in every paper scenario), and is called through ctypes once per sample.

Why C through ctypes, and not numba or a flattened Python: the reference
spends its time in about thirty Python-level calls per sample (a dozen small
numpy calls on 11-element arrays among them, each about 1 us), which no
pure-Python rewrite removes; numba would add a dependency and a JIT warm-up of
seconds to every fresh process; C needs only the compiler the plant needs
anyway, builds in a fraction of a second once per machine (cached, see
`fatcosim.native`, which compiles and loads it: `fatcosim.native.fat_kernel` is the ``kernel``
the constructor takes; this module only binds it) and costs one foreign call per sample.

Why a ``ctypes.Structure``: the controller *is* the kernel's state. The
attributes the master reads after each sample (``x_d``, ``e_f``, ``z_x``, ...)
are fields the kernel has just written, read without any copying; the weight
matrix is a numpy view of the kernel's memory.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import warnings
from typing import Sequence

import numpy as np

from .adaptive import FATWeights
from .basis import FourierBasis
from .controller import MEASUREMENT_NAMES, FATController
from .impedance import FreeSpaceAxis

__all__ = ["FastFATController", "FastWeights", "KernelUnavailable", "layout_checks", "bind_kernel",
           "make_fast_controller", "make_fast_impedance_controller", "FAST_LAWS"]

_D, _I = ctypes.c_double, ctypes.c_int32
_P = ctypes.POINTER(ctypes.c_double)

# reference kinds, as enum in fat_kernel.h
_GIVEN, _TABLE, _QUINTIC = 0, 1, 2
#: Fields of the profile classes the kernel evaluates itself; any other profile (a
#: new kind, or these classes with new fields) is evaluated in Python and handed over.
_PROFILE_FIELDS = {"Profile": {"table", "offset", "amplitude", "period", "phase", "start", "sines",
                               "chirp", "interpolation", "source", "_times", "_coef", "_waves",
                               "_chirp", "_cubic", "_ends"},
                   "Quintic": {"v0", "v1", "t0", "t1"}}


class KernelUnavailable(RuntimeError):
    """The C kernel cannot be built or loaded on this machine (the reference controller still works)."""


class _Profile(ctypes.Structure):
    _fields_ = [("kind", _I), ("n", _I), ("cursor", _I), ("cubic", _I), ("n_waves", _I),
                ("has_chirp", _I), ("offset", _D), ("start", _D),
                ("t_first", _D), ("t_last", _D), ("v_first", _D), ("v_last", _D), ("chirp", _D * 4),
                ("v0", _D), ("v1", _D), ("t0", _D), ("T", _D),
                ("times", _P), ("coef", _P), ("waves", _P)]


_STATE_FIELDS = [
    ("t", _D), ("m", _D * 16), ("ref_in", _D * 9),
    ("tau1", _D), ("tau2", _D), ("x_d", _D), ("y_d", _D), ("f_d", _D), ("e_f", _D),
    ("xr_dot", _D), ("yr_dot", _D), ("xr_ddot", _D), ("yr_ddot", _D),
    ("z_x", _D), ("z_y", _D), ("omega_sum", _D), ("fx", _D), ("fy", _D),
    ("omega5", _D), ("omega6", _D), ("omega_rob", _D), ("w_norm", _D), ("w6_norm", _D),
    ("t_contact_", _D), ("xr_dot_prev", _D), ("contact_", _I), ("has_prev", _I),
    ("h", _D), ("l1", _D), ("l2", _D), ("contact_threshold", _D),
    ("b_d", _D), ("k_d", _D), ("k_f", _D), ("k_e_guess", _D), ("x_e_guess", _D),
    ("gains_x", _D * 5), ("gains_y", _D * 5), ("rob_delta", _D), ("rob_delta_ef", _D),
    ("rob_sgn", _I), ("pad0_", _I), ("free_x", _D * 4), ("free_y", _D * 4),
    ("basis_omega", _D), ("n_basis", _I), ("n_harmonics", _I),
    ("n_rows", _I), ("n_lin", _I), ("varying", _I), ("decay_on", _I),
    ("w6", _D), ("w6_decay", _D), ("stiff_coef", _D),
    ("M", _P), ("v", _P), ("z", _P), ("omega_coef", _P), ("decay", _P), ("h_q_sc", _P),
    ("prof", _Profile * 3),
]
#: Python names of C fields that clash with the reference's attributes of another type.
_C_NAME = {"t_contact_": "t_contact", "contact_": "contact"}


def layout_checks() -> list[tuple[str, int]]:
    """The ``(name, offset or size)`` pairs of the ctypes mirror (`FastFATController`, its
    profiles), which the compiled kernel's ``fat_layout`` must return alike
    (`fatcosim.native.CLibrary.load`)."""
    checks = [("sizeof", ctypes.sizeof(FastFATController)), ("sizeof.prof", ctypes.sizeof(_Profile))]
    checks += [(_C_NAME.get(n, n), getattr(FastFATController, n).offset) for n, _ in _STATE_FIELDS]
    checks += [("prof." + n, getattr(_Profile, n).offset) for n, _ in _Profile._fields_]
    return checks


def bind_kernel(lib):
    """The kernel's ``fat_step(state *)`` of a loaded library, typed for ctypes.

    Parameters
    ----------
    lib : ctypes.PyDLL
        The compiled ``fat_kernel`` library (`fatcosim.native.fat_kernel` builds and loads it;
        a PyDLL: the call keeps the GIL, since releasing and taking it back for a 0.3 us call
        that never calls into Python costs about 70 ns, 8 % of a sample).
    """
    step = lib.fat_step
    step.argtypes, step.restype = [ctypes.c_void_p], ctypes.c_int
    return step


def _native_kind(p) -> int:
    """How the kernel evaluates profile ``p``: itself for today's Profile and Quintic (those very
    classes of `fatcosim.scenario.profiles` with today's fields), else given (a profile of
    another class, e.g. a subclass with its own arithmetic, is evaluated by its ``eval``)."""
    cls = type(p)
    name = cls.__name__
    if (name in _PROFILE_FIELDS and cls.__module__.endswith("scenario.profiles")
            and dataclasses.is_dataclass(p)
            and {f.name for f in dataclasses.fields(p)} == _PROFILE_FIELDS[name]):
        return _TABLE if name == "Profile" else _QUINTIC
    return _GIVEN


class FastWeights:
    """The fast controller's adaptive weights: the reference's `FATWeights` interface on the kernel's memory.

    ``W`` and the W6v row are numpy views of the matrix the kernel updates;
    :meth:`norm` and :meth:`stiffness_norm` return the norms the kernel
    computed after its last update (the weights change nowhere else).
    """

    def __init__(self, ctl: "FastFATController", ref: FATWeights, M: np.ndarray, v: np.ndarray) -> None:
        self._ctl = ctl
        self.variant, self.varying, self.names = ref.variant, ref.varying, ref.names
        self.n, self.k_e_guess, self.k_f = ref.n, ref.k_e_guess, ref.k_f
        self.sigma, self.sigma6, self.q6 = ref.sigma, ref.sigma6, ref.q6
        self._m = len(ref.names)
        self._M, self._v = M, v
        self.W = M[: self._m]
        self._sc_over_ke = ref._sc_over_ke

    @property
    def w6(self) -> np.ndarray:
        """W6 (length-1 array) or W6v (a view of length n)."""
        return self._M[self._m] if self.varying else np.array([self._ctl.w6])

    def norm(self) -> float:
        """Euclidean norm of all weights together."""
        return self._ctl.w_norm

    def stiffness_norm(self) -> float:
        """|W6| or ||W6v||."""
        return self._ctl.w6_norm

    def linear_omegas(self, z: np.ndarray | None = None) -> np.ndarray:
        """Omega_i = s c (W_i . Z) / k'_e of each linear law; without ``z``, those of the last sample."""
        v = self._v[: self._m] if z is None else self.W @ z
        return self._sc_over_ke * v

    def as_dict(self) -> dict[str, np.ndarray]:
        """Copies of the weights by the paper's names (W1..W4, W6 or W6v, W7v)."""
        out = {name: self.W[i].copy() for i, name in enumerate(self.names)}
        out["W6v" if self.varying else "W6"] = self.w6.copy()
        return out

    def norms(self) -> dict[str, float]:
        """Euclidean norm of each weight vector."""
        return {k: float(np.linalg.norm(v)) for k, v in self.as_dict().items()}


class FastFATController(ctypes.Structure):
    """`FATController` with its sample computed in C: the same constructor, `step` and attributes.

    Parameters
    ----------
    config, x_d, y_d, f_d, h, contact_threshold
        As `FATController`.
    kernel : callable
        ``kernel()`` returns the compiled sample ``fat_step`` (`fatcosim.native.fat_kernel`:
        the control layer compiles nothing itself) or raises `KernelUnavailable`.

    Attributes
    ----------
    contact, t_contact, weights, e_f, f_d, x_d, y_d, xr_dot, yr_dot, xr_ddot, yr_ddot, z_x, z_y,
    omega_sum, fx, fy
        As `FATController` (fields of the kernel's state, read without copying).
    w_norm, w6_norm : float
        ``weights.norm()`` and ``weights.stiffness_norm()`` after the last sample.
    implementation : str
        ``"fast"``.

    Raises
    ------
    KernelUnavailable
        If no kernel is given, or it cannot be built or loaded (see `make_fast_controller` for
        the fallback).
    ValueError
        For the same bad configurations as `FATController`.
    """

    _fields_ = _STATE_FIELDS
    implementation = "fast"

    def __init__(self, config, x_d, y_d, f_d, h: float, contact_threshold: float = 0.0, *,
                 kernel=None) -> None:
        super().__init__()
        if kernel is None:
            raise KernelUnavailable("no C kernel given (kernel=fatcosim.native.fat_kernel builds "
                                    "and loads it)")
        self._step = kernel()
        self._addr = ctypes.addressof(self)
        c = self.config = config
        self.refs = (x_d, y_d, f_d)
        self.h = float(h)
        self.contact_threshold = float(contact_threshold)
        self.basis = FourierBasis(c.n_basis, c.basis_period)
        a = c.adaptation
        ref = FATWeights(c.variant, c.n_basis, b_d=c.B_d[0], k_d=c.K_d[0], k_f=c.k_f, k_e_guess=c.k_e_guess,
                         Q={"Q1": a.Q1, "Q2": a.Q2, "Q3": a.Q3, "Q4": a.Q4, "Q6": a.Q6, "Q6v": a.Q6v,
                            "Q7v": a.Q7v}, sigma=a.sigma, sigma6=a.sigma6)
        for axis, i in ((self.free_x, 0), (self.free_y, 1)):
            fs = FreeSpaceAxis(c.M_d[i], c.B_d[i], c.K_d[i], c.free_space_root[i])
            axis[:] = (fs.m_d, fs.alpha, fs.eta, fs.e_fl)
        self.l1, self.l2 = c.kinematics.l1, c.kinematics.l2
        self.b_d, self.k_d, self.k_f = c.B_d[0], c.K_d[0], c.k_f
        self.k_e_guess, self.x_e_guess = c.k_e_guess, c.x_e_guess
        self.gains_x[:] = tuple(g[0] for g in (c.K, c.K1, c.K2, c.K3, c.dz))
        self.gains_y[:] = tuple(g[1] for g in (c.K, c.K1, c.K2, c.K3, c.dz))
        self.rob_delta, self.rob_delta_ef = c.robust.delta, c.robust.delta_ef
        self.rob_sgn = c.robust.function == "sgn"
        self.basis_omega, self.n_basis, self.n_harmonics = self.basis.omega, self.basis.n, self.basis.n // 2
        # the weights and every per-row constant, computed by the reference's own code
        rows = ref._M.shape[0]
        self.n_rows, self.n_lin, self.varying = rows, len(ref.names), ref.varying
        self.decay_on = bool(ref.sigma or ref.sigma6)
        self.w6_decay = 1.0 - self.h * ref.sigma6 * ref.q6
        self.stiff_coef = -self.h * ref.q6 * ref.k_f
        M, v, z = np.zeros((rows, ref.n)), np.zeros(rows), np.zeros(ref.n)
        consts = [np.ascontiguousarray(ref._omega_coef, dtype=float),
                  np.ascontiguousarray((1.0 - self.h * ref._q_sigma), dtype=float),
                  np.ascontiguousarray(self.h * ref._q_sc, dtype=float)]
        for name, arr in zip(("M", "v", "z", "omega_coef", "decay", "h_q_sc"), (M, v, z, *consts)):
            setattr(self, name, arr.ctypes.data_as(_P))
        self._keep = [M, v, z, *consts]
        self.weights = FastWeights(self, ref, M, v)
        self._given = []
        for i, p in enumerate(self.refs):
            self._set_profile(self.prof[i], p, i)
        self._mbuf = self.m

    def _set_profile(self, cp: _Profile, p, i: int) -> None:
        kind = _native_kind(p)
        cp.kind = kind
        if kind == _TABLE:
            # the profile's own precomputed numbers (Profile.__post_init__), read in place
            # (tables may have millions of rows); the profile is kept alive with self.refs
            cp.n, cp.cursor, cp.cubic = len(p._times), 1, bool(p._cubic)
            if cp.n:
                cp.times = ctypes.cast(p._times.buffer_info()[0], _P)
                cp.coef = ctypes.cast(p._coef.buffer_info()[0], _P)
                cp.t_first, cp.t_last, cp.v_first, cp.v_last = p._ends
            cp.offset, cp.start = p.offset, p.start
            waves = np.array(p._waves, dtype=float).reshape(-1, 5)
            self._keep.append(waves)
            cp.n_waves, cp.waves = len(waves), waves.ctypes.data_as(_P)
            if p._chirp is not None:
                cp.has_chirp, cp.chirp[:] = 1, p._chirp
        elif kind == _QUINTIC:
            cp.v0, cp.v1, cp.t0, cp.T = p.v0, p.v1, p.t0, p.t1 - p.t0
        else:
            self._given.append((3 * i, p.eval))

    @property
    def contact(self) -> bool:
        """Whether the contact phase has begun."""
        return bool(self.contact_)

    @property
    def t_contact(self) -> float | None:
        """Time of the first contact sample (None before)."""
        return self.t_contact_ if self.contact_ else None

    @property
    def phase(self) -> str:
        """``"free"`` or ``"contact"``."""
        return "contact" if self.contact_ else "free"

    @property
    def omegas(self) -> dict[str, float]:
        """The compensators of the last sample by the paper's names (as `FATController.omegas`)."""
        w = self.weights
        lin = w.linear_omegas() if self.contact_ else np.zeros(len(w.names))
        out = {"Omega" + n[1:]: float(v) for n, v in zip(w.names, lin)}
        out["Omega5"] = self.omega5
        out["Omega6v" if w.varying else "Omega6"] = self.omega6
        out["Omega_robust"] = self.omega_rob
        return out

    def step(self, t: float, m: Sequence[float]) -> tuple[float, float]:
        """One control sample: as `FATController.step` (``m`` in the order of MEASUREMENT_NAMES, extra values ignored)."""
        self.t = t
        n = len(m)
        if 9 <= n <= 16:
            self._mbuf[:n] = m
        elif n > 16:
            self._mbuf[:9] = m[:9]
        else:
            raise IndexError(f"a measurement has 9 values ({', '.join(MEASUREMENT_NAMES)}), got {n}")
        if self._given:
            r = self.ref_in
            for k, ev in self._given:
                r[k], r[k + 1], r[k + 2] = ev(t)
        self._step(self._addr)
        return self.tau1, self.tau2


def make_fast_controller(config, x_d, y_d, f_d, h: float, contact_threshold: float = 0.0, *,
                         kernel=None):
    """A `FastFATController` on ``kernel`` (as its constructor), or the reference `FATController`
    with a warning when the C kernel is unavailable."""
    try:
        return FastFATController(config, x_d, y_d, f_d, h, contact_threshold, kernel=kernel)
    except KernelUnavailable as exc:
        warnings.warn(f"{exc}; using the reference controller (same results, about 10x slower "
                      "per sample)", RuntimeWarning, stacklevel=2)
        return FATController(config, x_d, y_d, f_d, h, contact_threshold)


def make_fast_impedance_controller(config, x_d, y_d, f_d, h: float, contact_threshold: float = 0.0, *,
                                   kernel=None):
    """B0 (``controller.law = "impedance"``, `fatcosim.control.laws.impedance_controller`) on the
    kernel: the fast FAT controller with every adaptation gain Q^-1 set to 0."""
    zero = dataclasses.replace(config.adaptation, Q1=0.0, Q2=0.0, Q3=0.0, Q4=0.0, Q6=0.0, Q6v=0.0, Q7v=0.0)
    return make_fast_controller(dataclasses.replace(config, adaptation=zero), x_d, y_d, f_d, h,
                                contact_threshold, kernel=kernel)


#: ``controller.law`` -> the constructor of its kernel-backed controller, for the laws that have
#: one (the others, B1 and B2, run in Python whatever ``controller.implementation`` says); the
#: caller passes ``kernel`` (`fatcosim.engine.master.make_controller`: `fatcosim.native.fat_kernel`).
FAST_LAWS = {"fat": make_fast_controller, "impedance": make_fast_impedance_controller}
