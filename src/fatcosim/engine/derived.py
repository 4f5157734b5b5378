"""Derived columns of a run, computed in numpy over a streamed chunk of recorded samples.

The master records only what it measures or cannot recompute (:data:`MEASURED`: the
plant's outputs, the torques, the controller state). The reference columns and the
errors (:data:`DERIVED`) are functions of time, the measured outputs and the contact
flag, so they are evaluated here over the whole chunk's time array at once instead of
once per step in the loop:

- ``x_d``, ``y_d``: the reference profiles at t;
- ``f_d``: the desired force profile at t in contact, 0 before contact (the controller
  takes f_d = 0 in free space);
- ``e_f = f_e - f_d`` of the true force (so ``e_f = f_e`` before contact, as the controller
  records it; with a force sensor the law saw ``f_m - f_d``, and ``f_m`` is recorded);
- ``e_y = y - y_d``.

The vectorised profile evaluation follows `fatcosim.scenario.profiles` term by term (table
with jumps and pchip, sinusoids, chirp; tested equal to ``Profile.eval`` and to the
controller's own values to 1e-12).
"""

from __future__ import annotations


import numpy as np

from ..scenario.profiles import Profile, Quintic

__all__ = ["MEASURED", "DERIVED", "profile_values", "derive"]

#: What the master records per sample, in row order.
MEASURED = ("time", "q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e", "x_e", "k_e",
            "xr_dot", "yr_dot", "z_x", "z_y", "omega_sum", "w_norm", "w6_norm", "tau1", "tau2",
            "contact", "f_m")
#: What :func:`derive` adds.
DERIVED = ("x_d", "y_d", "f_d", "e_f", "e_y")

_M = {name: i for i, name in enumerate(MEASURED)}


def profile_values(p: Profile | Quintic, t: np.ndarray) -> np.ndarray:
    """p(t) over an array of times: ``p.values(t)`` (`fatcosim.scenario.profiles.Profile.values`), or
    ``p.value`` time by time for a profile object without it."""
    t = np.asarray(t, dtype=float)
    if hasattr(p, "values"):
        return p.values(t)
    return np.fromiter((p.value(x) for x in t), dtype=float, count=t.size)


def derive(rows: np.ndarray, references, measured: tuple[str, ...] = MEASURED) -> dict[str, np.ndarray]:
    """All columns of a chunk: the ``measured`` ones of ``rows`` (a 2-D array, one row per
    sample, columns in the order of ``measured``, by default :data:`MEASURED`) and the
    :data:`DERIVED` ones from ``references`` (a `fatcosim.scenario.schema.ReferenceConfig`)."""
    rows = np.asarray(rows, dtype=float).reshape(-1, len(measured))
    with np.errstate(over="ignore", invalid="ignore"):
        return _derive(rows, references, measured)


def _derive(rows: np.ndarray, references, measured: tuple[str, ...]) -> dict[str, np.ndarray]:
    cols = {name: rows[:, i] for i, name in enumerate(measured)}
    t = cols["time"]
    contact = cols["contact"] > 0.5
    x_d = profile_values(references.x_d, t)
    y_d = profile_values(references.y_d, t)
    f_d = np.where(contact, profile_values(references.f_d, t), 0.0)
    # the true force error (with a force sensor, the law saw f_m - f_d; f_m is recorded)
    cols.update(x_d=x_d, y_d=y_d, f_d=f_d, e_f=cols["f_e"] - f_d, e_y=cols["y"] - y_d)
    return cols
