"""Reference traces and the signal rules of ``fatcosim compare`` (`fatcosim.studies.compare`).

A trace is a run's :data:`TRACE_SIGNALS` at every :data:`DECIMATE`-th sample, every sample next
to a change of ``contact`` and the last one, in the FMI cross-check CSV form. A result is aligned
onto a reference's sample times (:func:`align`: taken directly on a common grid, else
interpolated, ``contact`` held) and each signal checked by the band rule of fmpy's
``validate_result`` and the per-signal tolerance rule (:data:`TOLERANCES`, :func:`compare_signal`).
The verdicts, figures and the reference folder are `fatcosim.studies.compare`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..engine.results import write_csv

__all__ = ["TRACE_SIGNALS", "DECIMATE", "TIME_ATOL", "Tolerance", "TOLERANCES", "DEFAULT_TOLERANCE",
           "tolerance_for", "trace_rows", "make_trace", "write_trace", "SignalCheck",
           "compare_signal", "align"]

#: Signals kept in a reference trace, time first.
TRACE_SIGNALS = ("time", "x", "y", "x_e", "f_e", "f_d", "e_f", "e_y",
                 "tau1", "tau2", "w_norm", "contact")
#: Keep every DECIMATE-th sample (plus the samples around contact changes and the last one).
DECIMATE = 5
#: Two sample times are the same grid point when they differ by at most this [s].
TIME_ATOL = 1e-9


@dataclass(frozen=True)
class Tolerance:
    """``|result - reference| <= atol + rtol * |reference|`` (``exact``: equality)."""

    atol: float
    rtol: float
    unit: str = ""
    exact: bool = False

    def bound(self, ref: np.ndarray) -> np.ndarray:
        """The allowed |result - reference| at each sample: atol + rtol |ref| (0 if exact)."""
        if self.exact:
            return np.zeros_like(ref, dtype=float)
        return self.atol + self.rtol * np.abs(ref)

    def text(self) -> str:
        """The rule in words, for messages and --help."""
        if self.exact:
            return "exact"
        return f"atol {self.atol:g}{' ' + self.unit if self.unit else ''} + rtol {self.rtol:g}"


_POS = Tolerance(1e-9, 1e-6, "m")
_FORCE = Tolerance(1e-6, 1e-6, "N")
_TORQUE = Tolerance(1e-9, 1e-6, "N m")
#: Per-signal tolerances; signals not listed get :data:`DEFAULT_TOLERANCE`.
TOLERANCES = {
    "x": _POS, "y": _POS, "x_e": _POS, "e_y": _POS,
    "f_e": _FORCE, "f_d": _FORCE, "e_f": _FORCE,
    "tau1": _TORQUE, "tau2": _TORQUE,
    "w_norm": Tolerance(1e-6, 1e-6, ""),
    "contact": Tolerance(0.0, 0.0, "", exact=True),
}
DEFAULT_TOLERANCE = Tolerance(1e-9, 1e-6, "")


def tolerance_for(name: str) -> Tolerance:
    """The tolerance rule of signal ``name`` (:data:`TOLERANCES`, else :data:`DEFAULT_TOLERANCE`)."""
    return TOLERANCES.get(name, DEFAULT_TOLERANCE)


def trace_rows(columns: dict, every: int = DECIMATE) -> np.ndarray:
    """Indices of the samples kept in a trace: every ``every``-th, both samples
    around each change of ``contact``, and the last one."""
    n = len(columns["time"])
    if n == 0:
        return np.zeros(0, dtype=int)
    keep = set(range(0, n, max(1, int(every))))
    keep.add(n - 1)
    if "contact" in columns:
        c = np.asarray(columns["contact"], dtype=float)
        for i in np.flatnonzero(np.diff(c) != 0):
            keep.update((int(i), int(i) + 1))
    return np.array(sorted(keep), dtype=int)


def make_trace(columns: dict, every: int = DECIMATE) -> dict[str, np.ndarray]:
    """The reference trace of a run's columns (:data:`TRACE_SIGNALS` at :func:`trace_rows`)."""
    missing = [s for s in TRACE_SIGNALS if s not in columns]
    if missing:
        raise KeyError(f"result has no column(s) {', '.join(missing)}")
    idx = trace_rows(columns, every)
    return {s: np.asarray(columns[s], dtype=float)[idx] for s in TRACE_SIGNALS}


def write_trace(path: str | Path, trace: dict) -> None:
    """Write a trace in the FMI cross-check CSV form (quoted header, time first)."""
    write_csv(path, trace, quoted=True)



@dataclass
class SignalCheck:
    """Outcome of :func:`compare_signal`; deviations are ``result - reference``."""

    name: str
    ok: bool
    n: int
    n_out: int = 0              # samples outside the tolerance rule
    band_fraction: float = 0.0  # fmpy validate_result: fraction outside the band
    band_note: str = ""
    worst_index: int | None = None
    worst_dev: float = 0.0
    worst_rel: float = 0.0
    worst_ref: float = 0.0
    worst_bound: float = 0.0
    t_worst: float | None = None
    t_first: float | None = None
    max_abs_dev: float = 0.0

    def message(self, tol: Tolerance) -> str:
        """What failed, in one line: the worst deviation and where, the count outside ``tol``,
        the band rule's fraction."""
        u = f" {tol.unit}" if tol.unit else ""
        parts = []
        if self.n_out:
            if math.isinf(self.worst_dev) or math.isnan(self.worst_dev):
                dev = "NaN vs a number"
            else:
                rel = (f"{self.worst_rel:.3g} of |ref| = {abs(self.worst_ref):.6g}{u}"
                       if self.worst_ref != 0 else "ref = 0")
                dev = f"worst deviation {self.worst_dev:+.3g}{u} (relative {rel})"
            parts.append(f"{dev} at t = {self.t_worst:.6g} s; {self.n_out}/{self.n} samples "
                         f"outside {tol.text()}, the first at t = {self.t_first:.6g} s")
        if self.band_fraction > 0:
            parts.append(f"fmpy band rule: {100 * self.band_fraction:.1f} % of the samples "
                         "outside the band")
        if self.band_note:
            parts.append(self.band_note)
        return "; ".join(parts)


def _band_fraction(t: np.ndarray, y_ref: np.ndarray, y_res: np.ndarray, name: str) -> float:
    """fmpy's cross-check rule on one signal: the fraction of result samples outside the band."""
    from fmpy.util import validate_result

    dtype = [("time", np.float64), (name, np.float64)]
    ref = np.empty(len(t), dtype=dtype)
    res = np.empty(len(t), dtype=dtype)
    ref["time"], ref[name] = t, y_ref   # fresh copies: validate_signal edits t_ref in place
    res["time"], res[name] = t, y_res
    return float(validate_result(result=res, reference=ref))


def compare_signal(name: str, t: np.ndarray, ref: np.ndarray, res: np.ndarray,
                   tol: Tolerance | None = None) -> SignalCheck:
    """Compare a result signal with its reference, both on the reference's times ``t``.

    Applies the band rule (fmpy) and the tolerance rule (module docstring).
    """
    tol = tol or tolerance_for(name)
    t = np.asarray(t, dtype=float)
    ref = np.asarray(ref, dtype=float)
    res = np.asarray(res, dtype=float)
    n = len(t)
    chk = SignalCheck(name, True, n)
    if n == 0:
        return chk
    both_nan = np.isnan(ref) & np.isnan(res)
    with np.errstate(invalid="ignore"):
        dev = np.where(both_nan, 0.0, res - ref)
    dev = np.where(np.isnan(dev), np.inf, dev)      # NaN against a number
    bound = tol.bound(np.nan_to_num(ref))
    out = np.abs(dev) > bound
    finite = np.isfinite(dev)
    chk.max_abs_dev = float(np.max(np.abs(dev))) if n else 0.0
    if out.any():
        chk.ok = False
        chk.n_out = int(out.sum())
        with np.errstate(divide="ignore", invalid="ignore"):
            excess = np.where(bound > 0, np.abs(dev) / bound, np.where(dev != 0, np.inf, 0.0))
        excess = np.where(finite, excess, np.inf)
        i = int(np.argmax(excess))
        chk.worst_index = i
        chk.worst_dev = float(dev[i])
        chk.worst_ref = float(ref[i])
        chk.worst_rel = (float(abs(dev[i]) / abs(ref[i])) if ref[i] != 0 and np.isfinite(ref[i])
                          else math.inf)
        chk.worst_bound = float(bound[i])
        chk.t_worst = float(t[i])
        chk.t_first = float(t[np.flatnonzero(out)[0]])
    # band rule (needs finite values and two samples)
    if n >= 2 and np.all(np.isfinite(ref)) and np.all(np.isfinite(res)):
        chk.band_fraction = _band_fraction(t, ref, res, name)
        if chk.band_fraction > 0:
            chk.ok = False
            if chk.t_worst is None:  # outside the band but inside the tolerance: name the worst sample
                i = int(np.argmax(np.abs(dev)))
                chk.worst_index, chk.t_worst, chk.worst_dev = i, float(t[i]), float(dev[i])
    elif n >= 2:
        chk.band_note = "band rule skipped (non-finite values)"
    return chk


def align(t_ref: np.ndarray, res: dict) -> tuple[dict | None, str]:
    """The result's columns at the reference times.

    Returns (columns on the grid, note). Samples are taken directly when every
    reference time is on the result's grid, else interpolated linearly
    (``contact``: the last sample at or before). Reference times outside the
    result's span get NaN.
    """
    t_res = np.asarray(res["time"], dtype=float)
    if len(t_res) == 0:
        return None, "result has no samples"
    idx = np.clip(np.searchsorted(t_res, t_ref - TIME_ATOL), 0, len(t_res) - 1)
    on_grid = np.abs(t_res[idx] - t_ref) <= TIME_ATOL
    inside = (t_ref >= t_res[0] - TIME_ATOL) & (t_ref <= t_res[-1] + TIME_ATOL)
    out: dict[str, np.ndarray] = {}
    note = ""
    if on_grid[inside].all():
        for name, v in res.items():
            a = np.asarray(v, dtype=float)[idx]
            out[name] = np.where(inside, a, np.nan)
    else:
        note = "result interpolated onto the reference's time grid"
        prev = np.clip(np.searchsorted(t_res, t_ref + TIME_ATOL, side="right") - 1, 0, len(t_res) - 1)
        for name, v in res.items():
            a = np.asarray(v, dtype=float)
            if name == "contact":
                b = a[prev]
            else:
                b = np.interp(t_ref, t_res, a)
            out[name] = np.where(inside, b, np.nan)
    out["time"] = np.where(inside, t_ref, np.nan)
    return out, note


# --------------------------------------------------------------------------
# evidence plots
# --------------------------------------------------------------------------
