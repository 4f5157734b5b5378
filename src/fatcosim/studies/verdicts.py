"""The verdicts of a report: a run's figures against its expected figures and the paper's claim.

``verdict`` is the text of the report table's last column (docs/report.md), ``diffs`` the
differences it is made from; `fatcosim report`'s table, summary.json and progress lines use them.
Pure functions of a run's metrics dict (as metrics.json holds it).
"""

from __future__ import annotations

import re

__all__ = ["AGREE_TOL", "meant_to_diverge", "claim_bound", "diffs", "agree_tol", "verdict"]

#: |ours - expected| at or below which a figure "agrees" with docs/equations.md §7 [N].
AGREE_TOL = 1e-3


def _num(v, digits: int = 4) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _g(v) -> str:
    return "-" if v is None else f"{v:g}"


def meant_to_diverge(metrics: dict) -> bool:
    """True when the scenario file says ``expected_diverges = 1``."""
    return bool(metrics.get("expected_diverges"))


def claim_bound(claim: str) -> float | None:
    """The bound of a claim like ``"max |e_f| < 0.1 N"`` or ``"less than 0.5 N error"`` [N].

    The first ``< X N`` (or ``less than X N``) in the text; None when there is none.
    """
    m = re.search(r"(?:<|less than)\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*N\b", claim or "")
    return float(m.group(1)) if m else None


def diffs(metrics: dict) -> dict:
    """ours - expected for the max and RMS of e_f (None where either is missing)."""
    out = {}
    for ours, exp in (("max_abs_ef", "expected_max_abs_ef"), ("rms_ef", "expected_rms_ef")):
        a, b = metrics.get(ours), metrics.get(exp)
        out[ours] = a - b if (a is not None and b is not None and metrics.get("stable")) else None
    return out


def agree_tol(metrics: dict) -> float:
    """The tolerance of "agrees" for one run [N]: the file's ``expected_tol`` (e.g. 0.005 for a figure
    docs/equations.md §7 quotes to two decimals), else :data:`AGREE_TOL`."""
    tol = metrics.get("expected_tol")
    return AGREE_TOL if tol is None else float(tol)


def verdict(metrics: dict, claim: str = "") -> str:
    """The table's verdict for one run (see docs/report.md), with the run's sanity warnings."""
    text = _verdict(metrics, claim)
    warnings = metrics.get("warnings") or ()
    return text + "".join(f"; WARNING: {w}" for w in warnings)


def _verdict(metrics: dict, claim: str = "") -> str:
    m = metrics
    if not m.get("stable"):
        t = m.get("t_fail")
        st = m.get("status") or "diverged"
        if st == "diverged" or st == "complete":
            head = f"diverged at t = {t:.6g} s: {m.get('reason')}" if t is not None else f"failed: {m.get('reason')}"
        else:
            head = f"{st} at t = {t:.6g} s: {m.get('reason')}" if t is not None else f"{st}: {m.get('reason')}"
        return head + (" (meant to diverge: expected_diverges = 1)" if meant_to_diverge(m) else "")
    parts = []
    if meant_to_diverge(m):
        parts.append("did NOT diverge, though the file says expected_diverges = 1")
    d = [v for v in diffs(m).values() if v is not None]
    if d:
        worst = max(d, key=abs)
        tol = agree_tol(m)
        parts.append(f"agrees (|diff| <= {tol:g} N)" if abs(worst) <= tol
                     else f"differs by {worst:+.4f} N — see notes")
    bound = claim_bound(claim)
    if bound is not None and m.get("max_abs_ef") is not None:
        holds = m["max_abs_ef"] < bound
        parts.append(f"paper claim (max |e_f| < {bound:g} N) {'holds' if holds else 'does not hold'}")
    return "; ".join(parts) if parts else "no reference figure"


def _regime(s) -> str:
    """Gain regime from the control period (and the gains): e.g. '1 ms, 1 ms gain set'."""
    h = s.run.step
    period = f"{h * 1e3:g} ms" if h >= 1e-4 else f"{h * 1e6:g} us"
    gains = "paper's gains (59)" if s.controller.K[0] >= 1000 else "1 ms gain set (docs/equations.md §6)"
    return f"h = {period}, {gains}, T_F = {s.controller.basis_period:g} s"
