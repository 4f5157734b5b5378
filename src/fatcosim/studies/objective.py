"""The objective of a tune: a candidate's score from its members' metrics, and the penalty of a
member that does not complete (`fatcosim.studies.tune`'s module docstring says how it is made)."""

from __future__ import annotations

import math
from typing import Sequence

from .sweep import SweepError

__all__ = ["PENALTY", "OBJECTIVES", "TuneError", "score"]

#: The score of a candidate whose members all failed at t = 0 is 2 x this [N].
PENALTY = 1000.0
OBJECTIVES = ("worst_max_abs_ef", "mean_rms_ef")


class TuneError(SweepError):
    """Bad input for a tune (one line, exit status 2)."""


def score(members: Sequence[dict], objective: str = "worst_max_abs_ef", ey_weight: float = 0.0) -> float:
    """The objective of one candidate from its members' metrics (see the module docstring)."""
    if objective not in OBJECTIVES:
        raise TuneError(f"unknown objective {objective!r} ({', '.join(OBJECTIVES)})")
    metric = "max_abs_ef" if objective == "worst_max_abs_ef" else "rms_ef"
    missing = []
    for m in members:
        v = m.get(metric)
        if m.get("status") != "complete" or v is None or not math.isfinite(v):
            planned = m.get("planned_steps") or 0
            frac = min(1.0, (m.get("steps") or 0) / planned) if planned else 0.0
            missing.append(1.0 - frac if m.get("status") != "complete" else 0.0)
    if missing:
        return PENALTY * (1.0 + sum(missing) / len(members))
    vals = [_held(m, m[metric]) for m in members]
    out = max(vals) if objective == "worst_max_abs_ef" else sum(vals) / len(vals)
    if ey_weight:
        out += ey_weight * 1e3 * max((m.get("max_abs_ey") or 0.0) for m in members)
    return float(out)


def _held(m: dict, v: float) -> float:
    """A member's metric times its growth factors over the hold (1 without a hold), at most PENALTY."""
    g = max(1.0, m.get("growth_ef") or 1.0) * max(1.0, m.get("growth_w") or 1.0)
    return min(PENALTY, v * g) if g > 1.0 else v


def _worst(members: dict) -> str:
    """The first member's status that is not "complete", or "complete"."""
    for m in members.values():
        if m["status"] != "complete":
            return m["status"]
    return "complete"
