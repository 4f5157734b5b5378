"""The figures of a report: which to draw for the runs given (the paper's Figs. 2-13 first), and
drawing them from the runs' folders into ``figures/`` with their manifest ``figures.json``."""

from __future__ import annotations

import json
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

__all__ = ["FigureSpec", "plan_figures", "make_figure", "FIGURE_ROWS", "STOPPED_FIGURE_ROWS"]

#: Samples a run's figures are drawn from, at most (every k-th and the last): a long run's
#: figures take seconds, not minutes; after SIGINT/SIGTERM, :data:`STOPPED_FIGURE_ROWS`, so the
#: interrupted report is written within seconds (docs/execution.md).
FIGURE_ROWS, STOPPED_FIGURE_ROWS = 20000, 2000


@dataclass
class FigureSpec:
    """One figure of the report.

    ``kind``: ``"overlay"`` (plots.overlay_figure of ``signal`` over ``runs``),
    ``"weights"`` (plots.weights_figure), ``"copy"`` (the run's own ``source`` PNG
    from save_run, copied into figures/). ``labels`` are the legend labels, one per run.
    """

    id: str
    caption: str
    kind: str
    runs: list[str]
    labels: list[str] = field(default_factory=list)
    signal: str = ""
    source: str = ""
    paper_figure: int | None = None
    extra_ref: str = ""  # a reference column drawn dashed from the first run (e.g. y_d)

    @property
    def file(self) -> str:
        return f"figures/{self.id}.png"


def _label(s, extra: str = "") -> str:
    return s.name + (f" ({extra})" if extra else "")


def plan_figures(scenarios, metrics: dict | None = None) -> list[FigureSpec]:
    """The figures for the runs given, paper figures first, in the paper's order.

    A paper figure comparing several runs is made only when all of them were run
    (the sweep of Fig. 4: at least two of ``4.1.1_*``); every run in no paper
    figure gets its own force and position figures. Runs with sigma-modification
    (or "sigma" in the name) get one weights figure together.
    """
    by = {s.name: s for s in scenarios}
    metrics = metrics or {}
    specs: list[FigureSpec] = []
    used: set[str] = set()

    def note(names):
        bad = [n for n in names if n in metrics and not metrics[n].get("stable")]
        return f" Stopped early: {', '.join(bad)}." if bad else ""

    def have(*names):
        return all(n in by for n in names)

    def overlay(id_, fig, caption, names, signal, labels=None, extra_ref=""):
        specs.append(FigureSpec(id_, f"Paper Fig. {fig}: {caption}{note(names)}", "overlay", list(names),
                                labels or list(names), signal, paper_figure=fig, extra_ref=extra_ref))
        used.update(names)

    def single(fig_f, fig_p, name, what):
        specs.append(FigureSpec(f"fig{fig_f:02d}_{name}_force", f"Paper Fig. {fig_f}: force tracking, {what} "
                                f"(f_e, f_d; e_f below, evaluation window shaded).{note([name])}",
                                "copy", [name], [name], source="force.png", paper_figure=fig_f))
        specs.append(FigureSpec(f"fig{fig_p:02d}_{name}_position", f"Paper Fig. {fig_p}: positions, {what}: x with "
                                f"the true x_e (blue) and the guess x'_e (green), x_d of (5); y, y_d; y error."
                                f"{note([name])}", "copy", [name], [name], source="position.png",
                                paper_figure=fig_p))
        used.add(name)

    pair = ("4.1_ke40k", "4.1_ke10k")
    if have(*pair):
        labels = ["k_e = 40000 N/m, k'_e = 50000", "k_e = 10000 N/m, k'_e = 20000"]
        overlay("fig02_force", 2, "force tracking in x for k_e = 40000 and 10000 N/m (f_e, f_d dashed).",
                pair, "f_e", labels)
        overlay("fig02_error", 2, "force error e_f for k_e = 40000 and 10000 N/m.", pair, "e_f", labels)
        overlay("fig03_y", 3, "position tracking in y for k_e = 40000 and 10000 N/m (y, y_d dashed).",
                pair, "y", labels, extra_ref="y_d")
        overlay("fig03_ey", 3, "y tracking error y - y_d for k_e = 40000 and 10000 N/m.", pair, "e_y", labels)
    sweep = sorted((s for s in scenarios if s.name.startswith("4.1.1_")), key=lambda s: s.controller.k_e_guess)
    if len(sweep) >= 2:
        names = [s.name for s in sweep]
        labels = [f"k'_e = {s.controller.k_e_guess:g} N/m" for s in sweep]
        overlay("fig04_error", 4, f"force error e_f for different k'_e (k_e = 40000 N/m), {len(sweep)} runs.",
                names, "e_f", labels)
        overlay("fig04_force", 4, f"force f_e for different k'_e (k_e = 40000 N/m), {len(sweep)} runs.",
                names, "f_e", labels)
    if have("4.2.1_case1"):
        single(5, 6, "4.2.1_case1", "Case 1, time-varying k_e (61) and x_e (62), f_d (63)")
    case2 = ("4.2.2_case2_f64", "4.2.2_case2_f65")
    if have(*case2):
        overlay("fig07_error", 7, "force error e_f for the desired f_d (64) and (65) (Case 2).", case2, "e_f",
                ["f_d (64)", "f_d (65)"])
    if have("4.2.3_case3"):
        single(8, 9, "4.2.3_case3", "Case 3, piecewise-linear k_e (66) and x_e (67), corrected")
    if have("4.2.4_case4"):
        single(10, 11, "4.2.4_case4", "Case 4, constant k_e = 40000 N/m and x_e = 0.0375 m, time-varying law")
    fig12 = ("4.3_robust3", "4.3_robust3_nb3", "4.3_norobust_nb3")
    if have(*fig12):
        overlay("fig12_error", 12, "force error with the robust term (26)-(27), delta_robust3 = 50, continuous "
                "function: n = 11 and n = 3 with it, n = 3 without.", fig12, "e_f",
                ["n = 11, robust (26)", "n = 3, robust (26)", "n = 3, no robust term"])
    fig13 = ("4.4_robust4_nb3", "4.4_norobust_nb3")
    if have(*fig13):
        labels = ["n = 3, robust (46), delta_robust4 = 3e7", "n = 3, no robust term"]
        overlay("fig13_force", 13, "force response with the robust term (46)-(47) and too few basis functions "
                "(n = 3), against none (f_d dashed).", fig13, "f_e", labels)
        overlay("fig13_error", 13, "force error e_f, robust term (46)-(47) against none, n = 3.", fig13, "e_f",
                labels)
    for s in scenarios:
        if s.name in used:
            continue
        what = s.description or s.name
        specs.append(FigureSpec(f"run_{s.name}_force", f"{s.name}: force tracking ({what}).{note([s.name])}",
                                "copy", [s.name], [s.name], source="force.png"))
        specs.append(FigureSpec(f"run_{s.name}_position", f"{s.name}: positions.{note([s.name])}",
                                "copy", [s.name], [s.name], source="position.png"))
    def sigmas(s):
        a = s.controller.adaptation
        return {k: getattr(a, k) for k in ("sigma", "sigma6") if getattr(a, k, 0)}

    sig = [s for s in scenarios if sigmas(s) or "sigma" in s.name]
    if sig:
        names = [s.name for s in sig]
        labels = [f"{s.name} (" + (", ".join(f"{k} = {v:g}" for k, v in sigmas(s).items()) or "no sigma") + ")"
                  for s in sig]
        specs.append(FigureSpec("weights_sigma", "Norm of all adaptive weights ||w||, sigma-modification (32) "
                                "runs.", "weights", names, labels))
        specs.append(FigureSpec("weights6_sigma", "Norm of the stiffness weight ||W6|| (its law integrates "
                                "e_f^2), sigma-modification (32) runs.", "overlay", names, labels, "w6_norm"))
    return specs


def make_figure(spec: FigureSpec, out: str | Path, t_eval: float | None = 0.15, max_rows: int | None = None):
    """Build an overlay or weights figure from ``out/runs/<name>/result.csv``; returns the Figure.

    Runs whose result.csv is missing or empty are left out (a run that failed
    before its first sample). Each run is drawn from at most about ``max_rows`` samples
    (default :data:`FIGURE_ROWS`; every k-th and the last).
    """
    from .plots import overlay_figure, weights_figure
    from ..engine.results import thin_csv

    runs = []
    for name, label in zip(spec.runs, spec.labels):
        csv = Path(out) / "runs" / name / "result.csv"
        if csv.is_file():
            with open(csv) as f:
                n_rows = sum(1 for _ in f) - 1
            cols = thin_csv(csv, max(1, n_rows), max_rows or FIGURE_ROWS)
            needed = ["w_norm"] if spec.kind == "weights" else [spec.signal, spec.extra_ref]
            if len(cols.get("time", ())) and all(n in cols for n in needed if n):
                runs.append((label, cols))
    if not runs:
        return None
    if spec.kind == "weights":
        return weights_figure(runs, title="")
    fig = overlay_figure(runs, signal=spec.signal, t_eval=t_eval)
    if spec.extra_ref:
        ax = fig.axes[0]
        cols = runs[0][1]
        ax.plot(cols["time"], cols[spec.extra_ref], "--", color="k", label=spec.extra_ref)
        ax.legend(loc="best", fontsize="small")
    return fig


def _render_figures(specs, scenarios, out: Path, stream: TextIO | None = None,
                    max_rows: int | None = None, may_draw=None) -> list[dict]:
    """Make (or copy) every planned figure; one that fails is left out with a warning line.
    ``may_draw()`` False: the figures still to draw are left out (copies are still made)."""
    (out / "figures").mkdir(parents=True, exist_ok=True)
    manifest = []
    for spec in specs:
        if spec.kind != "copy" and may_draw is not None and not may_draw():
            continue
        try:
            entry = _render_one(spec, scenarios, out, max_rows)
        except Exception as exc:  # a figure must not cost the report
            print(f"warning: figure {spec.id} left out: {type(exc).__name__}: {exc}", file=stream or sys.stderr)
            continue
        if entry is not None:
            manifest.append(entry)
    (out / "figures" / "figures.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return manifest


def _render_one(spec: FigureSpec, scenarios, out: Path, max_rows: int | None = None) -> dict | None:
    from .plots import save

    by = {s.name: s for s in scenarios}
    target = out / spec.file
    if spec.kind == "copy":
        src = out / "runs" / spec.runs[0] / spec.source
        if not src.is_file():
            return None
        shutil.copyfile(src, target)
        curves = (["f_e", "f_d", "e_f"] if spec.source == "force.png"
                  else ["x", "x_e", "x'_e", "x_d", "x_d (5)", "y", "y_d", "e_y"])
    else:
        t_eval = by[spec.runs[0]].run.t_eval if spec.signal in ("e_f", "f_e") else None
        fig = make_figure(spec, out, t_eval=t_eval, max_rows=max_rows)
        if fig is None:
            return None
        save(fig, target)
        curves = [line.get_label() for line in fig.axes[0].get_lines()
                  if not line.get_label().startswith("_")]
    return {"id": spec.id, "file": spec.file, "caption": spec.caption,
            "paper_figure": spec.paper_figure, "kind": spec.kind, "signal": spec.signal or None,
            "source": spec.source or None, "runs": spec.runs, "labels": spec.labels, "curves": curves}
