"""Sanity checks of a run's samples: the signs of a plant that lies, degrees, no contact.

A plant from another tool can meet the contract's names and still give the wrong thing:
the reaction force (-f_e) instead of f_e, angles in degrees where no unit says so, other
link lengths. Such a run may end "stable" with no contact and no metric at all, or stop
on a position limit with no word about why. These checks look at the recorded samples
and return warnings (a list of sentences for ``metrics.json["warnings"]``, the run
summary and the report's verdict). They never stop a run: a user may mean it.

The checks need only running aggregates, so `SanityAccumulator.update` can take the
samples in chunks (a streaming master) and give the same warnings as one call on all
of them (`sanity_warnings`):

- **f_e persistently negative**: at least `MIN_NEGATIVE` samples below -`FORCE_EPS` and
  no fewer than the positive ones: suggest the negated factor;
- **no contact**: no contact sample although ``references.f_d`` is positive at some
  recorded time (evaluated at up to `F_D_POINTS` times a chunk and the table's breakpoints);
  not said when the angles look like degrees (that explains it);
- **degrees**: a joint angle beyond a full turn (|q| > 2 pi), or a tip that the forward
  kinematics reach only when the angles are read as degrees;
- **kinematics**: the plant's tip (x, y) differs from the controller's kinematics applied to
  its joint angles by more than `KINEMATICS_TOL`; the plant notes about link lengths
  (``controller.kinematics.l1 = ..., but the plant's ... is ...``) are kept as warnings.
"""

from __future__ import annotations

import math
from typing import Iterable, Mapping

import numpy as np

from .derived import profile_values

__all__ = ["SanityAccumulator", "sanity_warnings", "FORCE_EPS", "MIN_NEGATIVE",
           "KINEMATICS_TOL", "F_D_POINTS", "DEG", "NO_CONTACT"]

#: |f_e| [N] below which a sample counts as zero force (rounding of a contact law's
#: k (x - x_e) at 1e5 N/m and 1e-11 m; far below the 0.01 N the controller resolves).
FORCE_EPS = 1e-6
#: Negative-force samples needed before the sign warning (a few samples of an unclamped
#: damper pulling as the tip leaves the wall are physics, not a sign error).
MIN_NEGATIVE = 10
#: Tip mismatch [m] of the forward kinematics: 1e-5 of the finger's 80 mm reach; rounding is
#: 1e-17 m, a wrong link length or unit gives millimetres.
KINEMATICS_TOL = 1e-6
#: At most this many f_d evaluations per chunk (f_d is a profile in Python).
F_D_POINTS = 2000
#: Degrees to radians.
DEG = math.pi / 180.0
#: How the no-contact warning begins (`fatcosim.engine.master.implausible` looks for it).
NO_CONTACT = "no contact in the whole run"
_TURN = 2.0 * math.pi


def _fk_errors(q1, q2, x, y, l1, l2) -> tuple[np.ndarray, np.ndarray]:
    """The distance of the tip (x, y) from the kinematics applied to the angles read as radians
    and as degrees: hypot(l1 cos a + l2 cos(a + b) - x, l1 sin a + l2 sin(a + b) - y) with
    (a, b) = (q1, q2) and (DEG q1, DEG q2), one cos and one sin call over both."""
    n = q1.size
    ang = np.empty(4 * n)
    ang[:n] = q1
    np.add(q1, q2, out=ang[n:2 * n])
    np.multiply(DEG, q1, out=ang[2 * n:3 * n])
    np.multiply(DEG, q2, out=ang[3 * n:])
    ang[3 * n:] += ang[2 * n:3 * n]  # DEG q1 + DEG q2
    c, s = np.cos(ang).reshape(2, 2, n), np.sin(ang).reshape(2, 2, n)
    c *= np.array([l1, l2])[None, :, None]  # l1 cos a, l2 cos(a + b), for both scales
    s *= np.array([l1, l2])[None, :, None]
    dx = c[:, 0] + c[:, 1]
    dx -= x
    dy = s[:, 0] + s[:, 1]
    dy -= y
    err = np.hypot(dx, dy)
    return err[0], err[1]


def _max(a: np.ndarray) -> float:
    """The largest finite value (-inf if none)."""
    if a.size:
        m = float(a.max())  # NaN if any is, +inf if any is: then filter
        if math.isfinite(m):
            return m
    a = a[np.isfinite(a)]
    return float(a.max()) if a.size else -math.inf


class SanityAccumulator:
    """The checks of this module over samples given in chunks.

    Parameters
    ----------
    scenario : fatcosim.scenario.schema.Scenario
        For ``references.f_d``, ``controller.kinematics`` and the names in
        ``plant.variables`` (messages).
    plant_notes : iterable of str
        `fatcosim.plant.fmu.FMUPlant.notes` (and the master's); the link-length ones are
        kept as warnings.
    """

    def __init__(self, scenario, plant_notes: Iterable[str] = ()) -> None:
        self.scenario = scenario
        self.plant_notes = list(plant_notes)
        self.n = 0
        self.n_neg = self.n_pos = 0
        self.f_min, self.t_f_min = math.inf, None
        self.contact = False
        self.f_d_max, self.t_f_d_max = -math.inf, None
        self.q_max = -math.inf
        self.fk_rad = self.fk_deg = -math.inf
        self.t_first = self.t_last = None

    def update(self, chunk: Mapping[str, np.ndarray]) -> None:
        """Add samples: a mapping of recorded columns (``time, q1, q2, x, y, f_e, contact``
        at least), all of one length."""
        t = np.asarray(chunk["time"], dtype=float)
        if t.size == 0:
            return
        self.n += t.size
        self.t_first = float(t[0]) if self.t_first is None else self.t_first
        self.t_last = float(t[-1])
        f = np.asarray(chunk["f_e"], dtype=float)
        self.n_neg += int(np.count_nonzero(f < -FORCE_EPS))
        self.n_pos += int(np.count_nonzero(f > FORCE_EPS))
        fin = np.where(np.isfinite(f), f, np.inf)
        i = int(np.argmin(fin))
        if fin[i] < self.f_min:
            self.f_min, self.t_f_min = float(fin[i]), float(t[i])
        self.contact = self.contact or bool(np.any(np.asarray(chunk["contact"]) > 0.5))
        self._f_d(t)
        q1, q2 = (np.asarray(chunk[k], dtype=float) for k in ("q1", "q2"))
        self.q_max = max(self.q_max, _max(np.abs(q1)), _max(np.abs(q2)))
        x, y = (np.asarray(chunk[k], dtype=float) for k in ("x", "y"))
        l1, l2 = self.scenario.controller.kinematics
        rad, deg = _fk_errors(q1, q2, x, y, l1, l2)
        self.fk_rad = max(self.fk_rad, _max(rad))
        self.fk_deg = max(self.fk_deg, _max(deg))

    def _f_d(self, t: np.ndarray) -> None:
        f_d = self.scenario.references.f_d
        step = max(1, t.size // F_D_POINTS)
        table = getattr(f_d, "table", ())
        rows = [tt for tt, _ in table if t[0] <= tt <= t[-1]]
        times = np.concatenate((t[::step], t[-1:], np.asarray(rows, dtype=float)))
        # vectorised over the chunk (a Python call per point cost more than the rest of the checks)
        v = profile_values(f_d, times)
        i = int(np.argmax(v))  # the first of equal maxima, as a scan with ">" takes
        if v[i] > self.f_d_max:
            self.f_d_max, self.t_f_d_max = float(v[i]), float(times[i])

    # -- the verdict ----------------------------------------------------------------------
    def _fmu_name(self, contract: str) -> tuple[str, float]:
        v = self.scenario.plant.variables.get(contract)
        return (v.name, v.factor) if v is not None else (contract, 1.0)

    def warnings(self, plant_notes: Iterable[str] | None = None) -> list[str]:
        """The warnings for the samples so far (empty: nothing suspicious); ``plant_notes``
        replaces the constructor's (a streamed run knows them only from the child)."""
        if plant_notes is not None:
            self.plant_notes = list(plant_notes)
        out: list[str] = []
        if self.n == 0:
            return out
        if self.n_neg >= MIN_NEGATIVE and self.n_neg >= self.n_pos:
            name, factor = self._fmu_name("f_e")
            out.append(
                f"f_e was negative in {self.n_neg} of {self.n} samples (down to {self.f_min:.4g} N "
                f"at t = {self.t_f_min:.6g} s) and positive in {self.n_pos}: the contract's f_e is "
                "the force the finger exerts on the wall (>= 0 in contact). If the plant reports "
                "the wall's force on the finger, negate it: [plant.variables] f_e = "
                f'{{name = "{name}", factor = {-factor:g}}}')
        degrees = self.q_max > _TURN or (self.fk_rad > KINEMATICS_TOL
                                          and self.fk_deg <= KINEMATICS_TOL)
        if degrees:
            names = ", ".join(self._fmu_name(k)[0] for k in ("q1", "q2"))
            evidence = []
            if self.q_max > _TURN:
                evidence.append(f"|q| reaches {self.q_max:.4g}, more than a full turn in radians")
            if self.fk_deg <= KINEMATICS_TOL < self.fk_rad:
                evidence.append("the tip (x, y) matches the controller's kinematics only when the "
                                f"angles are read as degrees (mismatch {1e3 * self.fk_rad:.3g} mm "
                                f"as radians, {1e3 * self.fk_deg:.2g} mm as degrees)")
            out.append(f"the joint angles look like degrees ({'; '.join(evidence)}): map {names} "
                       f"(and the rates) with factor = {DEG!r} in [plant.variables]")
        # (not when the angles are off: then the finger is not under control at all)
        if not self.contact and self.f_d_max > 0.0 and not degrees:
            out.append(
                f"{NO_CONTACT} (f_e never rose above 0), although references.f_d "
                f"reaches {self.f_d_max:.4g} N (at t = {self.t_f_d_max:.6g} s): the finger never "
                "pressed on the wall. Check the wall ([environment], or the plant's own), x_d, "
                "and the sign of f_e")
        kin_notes = [n for n in self.plant_notes if n.startswith("controller.kinematics")]
        if self.fk_rad > KINEMATICS_TOL and not degrees:
            l1, l2 = self.scenario.controller.kinematics
            fk = (f"the plant's tip (x, y) is up to {1e3 * self.fk_rad:.3g} mm from the "
                  f"controller's kinematics (l1 = {l1:g} m, l2 = {l2:g} m) applied to its joint "
                  "angles")
            if kin_notes:
                kin_notes[-1] += f" (on the samples: {fk})"
            else:
                out.append(f"{fk}: the link lengths or the angle convention (q1 from +x, q2 "
                           "relative to link 1) differ; set controller.kinematics to the plant's")
        out += kin_notes
        return out


def sanity_warnings(columns: Mapping[str, np.ndarray], scenario,
                    plant_notes: Iterable[str] = ()) -> list[str]:
    """The warnings of `SanityAccumulator` for all of a run's recorded columns at once."""
    acc = SanityAccumulator(scenario, plant_notes)
    acc.update(columns)
    return acc.warnings()
