"""The figures a tune closes with: ``convergence.png`` (every evaluation's objective and the
best so far) and ``<scenario>_before_after.png`` (f_e, f_d and e_f with the scenario's own
values and with the best point), placed by `fatcosim.studies.plots.place_axes`."""

from __future__ import annotations

import numpy as np

from .objective import PENALTY


def convergence_figure(history: list[dict], objective: str):
    """Every evaluation's objective and the best so far, against the evaluation number."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .plots import place_axes

    fig = Figure(figsize=(8, 4.5))  # margins: plots.place_axes (one render)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ev = np.array([h["evaluation"] for h in history])
    val = np.array([h["objective"] for h in history])
    ok = val < PENALTY
    ax.plot(ev[ok], val[ok], ".", color="C0", markersize=4, label="evaluation")
    if (~ok).any():
        ax.plot(ev[~ok], np.full((~ok).sum(), 1.0), "x", color="C3", markersize=5,
                transform=ax.get_xaxis_transform(), label=f"penalised ({(~ok).sum()}: a member failed), top edge")
    best = np.minimum.accumulate(val)
    good = best < PENALTY
    ax.step(ev[good], best[good], where="post", color="k", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("evaluation (0 = the scenario's own values)")
    ax.set_ylabel(objective.replace("_", " ") + " [N]")
    ax.grid(True, which="both", alpha=0.4)
    ax.legend(fontsize="small")
    place_axes(fig)
    return fig


def before_after_figure(name: str, before: dict, after: dict, t_eval: float, mb: dict, ma: dict):
    """f_e and f_d, and e_f, before (the scenario's own values) and after (the best point)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .plots import place_axes

    fig = Figure(figsize=(8, 6.5))  # margins: plots.place_axes (one render)
    FigureCanvasAgg(fig)
    ax_f, ax_e = fig.subplots(2, 1, sharex=True)

    def lab(which, m):
        v = m.get("max_abs_ef")
        return f"{which}: max |e_f| = {v:.4g} N" if v is not None else f"{which}: {m.get('status')}"
    for cols, style, color, which, m in ((before, "-", "C1", "before", mb), (after, "-", "C0", "after", ma)):
        if cols is None or not len(cols["time"]):
            continue
        ax_f.plot(cols["time"], cols["f_e"], style, color=color, label=f"f_e {which}")
        ax_e.plot(cols["time"], cols["e_f"], style, color=color, label=lab(which, m))
    ref = after if after is not None and len(after["time"]) else before
    ax_f.plot(ref["time"], ref["f_d"], "--", color="k", label="f_d")
    ax_e.axvspan(t_eval, float(ref["time"][-1]), color="0.92")
    ax_e.axhline(0.0, color="0.5", linewidth=0.8)
    ax_e.axhspan(-0.1, 0.1, color="C2", alpha=0.15, label="|e_f| < 0.1 N")
    win = [c["e_f"][(c["time"] >= t_eval) & np.isfinite(c["e_f"])] for c in (before, after)
           if c is not None and len(c["time"])]
    lim = max([float(np.max(np.abs(w))) for w in win if w.size] + [0.12])
    ax_e.set_ylim(-1.15 * lim, 1.15 * lim)
    ax_f.set_ylabel("force [N]")
    ax_e.set_ylabel("e_f [N]")
    ax_e.set_xlabel("time [s]")
    for ax in (ax_f, ax_e):
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize="small", loc="best")
    place_axes(fig, fig.suptitle(f"{name}: before and after tuning"))
    return fig
