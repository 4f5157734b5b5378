"""``fatcosim report``: run a set of scenarios in parallel and write one report.

The report (``OUT/report.md``, ``OUT/report.html``) holds the equivalents of the
paper's Figs. 2-13 for the scenarios that were run, a table of our figures
against the paper's claims and the independent figures of docs/equations.md §7, notes
on the differences, and the typo resolutions of ``docs/paper-cases.md`` (copied at
generation time). Machine-readable companions: ``OUT/summary.json`` (every run's
metrics) and ``OUT/figures/figures.json`` (each figure's file, caption and curves).
Each run's own folder is ``OUT/runs/<name>/`` (as written by ``fatcosim run``).

See ``docs/report.md`` for how to read it.
"""

from __future__ import annotations

import datetime as _dt
import html
import json
import math
import os
import re
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from .. import __version__

__all__ = [
    "ReportError",
    "FigureSpec",
    "collect_files",
    "load_all",
    "plan_figures",
    "make_figure",
    "verdict",
    "claim_bound",
    "generate_report",
    "markdown_to_html",
    "AGREE_TOL",
]

#: Samples a run's figures are drawn from, at most (every k-th and the last): a long run's
#: figures take seconds, not minutes; after SIGINT/SIGTERM, :data:`STOPPED_FIGURE_ROWS`, so the
#: interrupted report is written within seconds (docs/execution.md).
FIGURE_ROWS, STOPPED_FIGURE_ROWS = 20000, 2000
#: Seconds after SIGINT/SIGTERM during which a report still draws figures; those left are left
#: out (counted in summary.json's ``figures_left_out``), so the command exits within seconds.
STOPPED_FIGURE_S = 5.0

#: |ours - expected| at or below which a figure "agrees" with docs/equations.md §7 [N].
AGREE_TOL = 1e-3

DEFAULT_SCENARIOS = Path("scenarios/paper")
EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_BUILD = 0, 1, 2, 3


class ReportError(ValueError):
    """Bad input for a report (file, directory, scenario): one line, exit status 2."""


# --------------------------------------------------------------------------- inputs


def _natural_key(path: Path):
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", path.name)]


def collect_files(paths) -> list[Path]:
    """Scenario files of ``paths``: files as given, directories as all their ``*.toml``
    (natural order, so ``kg20k`` comes before ``kg100k``).

    Raises
    ------
    ReportError
        For a path that does not exist or a directory without ``*.toml``.
    """
    from ..data import resolve_scenario_path

    files: list[Path] = []
    for p in map(resolve_scenario_path, paths):
        if p.is_dir():
            found = sorted(p.glob("*.toml"), key=_natural_key)
            if not found:
                raise ReportError(f"{p}: no *.toml scenario files in this directory")
            files.extend(found)
        elif p.exists():
            files.append(p)
        else:
            raise ReportError(f"{p}: no such file or directory")
    return files


def load_all(files, sets=(), force: bool = False) -> list:
    """Load and validate every scenario before anything runs.

    Raises
    ------
    ReportError
        The first bad file (the loader's one-line message), a duplicate scenario
        name (the runs would share ``OUT/runs/<name>/``), or a missing plant FMU.
    """
    from ..scenario.schema import ScenarioError, load_scenario

    scenarios, seen = [], {}
    for f in files:
        try:
            s = load_scenario(f, sets, force=force)
        except ScenarioError as exc:
            raise ReportError(str(exc)) from None
        if s.name in seen:
            raise ReportError(f"{f}: scenario name {s.name!r} is also the name in {seen[s.name]}; "
                              "names must differ (each run writes runs/<name>/)")
        seen[s.name] = f
        if s.plant.fmu is not None and not Path(s.plant.fmu).is_file():
            raise ReportError(f"{f}: plant.fmu: no such file {s.plant.fmu}")
        scenarios.append(s)
    return scenarios


def _jsonable(metrics: dict) -> dict:
    """The metrics as metrics.json holds them (non-finite numbers as None)."""
    from ..engine.results import _jsonable as j, metric_units
    return json.loads(json.dumps(j({**{k: v for k, v in metrics.items() if k != "units"},
                                    "units": metric_units(metrics)})))


# --------------------------------------------------------------------------- verdicts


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


# --------------------------------------------------------------------------- figures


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


# --------------------------------------------------------------------------- included docs


def _section(text: str, title_prefix: str) -> str | None:
    """The ``## title...`` section of a markdown text (to the next ``## ``), or None."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("## ") and line[3:].startswith(title_prefix):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("## "):
                j += 1
            return "\n".join(lines[i:j]).rstrip()
    return None


def _intro(text: str) -> str:
    """The text before the first ``## `` heading, without the ``# `` title."""
    out = []
    for line in text.splitlines():
        if line.startswith("## "):
            break
        if not line.startswith("# "):
            out.append(line)
    return "\n".join(out).strip()


def _demote(text: str, levels: int = 1) -> str:
    """Headings one level down (outside code fences); the text itself unchanged."""
    out, fence = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fence = not fence
        if not fence and re.match(r"#{1,5} ", line):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out)


def _docs_dir() -> Path:
    from ..data import docs_dir
    return docs_dir()


def _plant_table(fmu: Path | None) -> str:
    """The plant FMU's physical parameters (start values of its modelDescription)."""
    if fmu is None or not Path(fmu).is_file():
        return "(plant FMU not available to read its parameters)"
    try:
        from fmpy import read_model_description
        md = read_model_description(str(fmu))
    except Exception as exc:  # pragma: no cover - a broken FMU would have failed the runs
        return f"(could not read {fmu}: {exc})"
    keep = ("l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g", "b1", "b2", "Jm1", "Jm2", "d_e", "h_int",
            "x0", "y0")
    rows = ["| parameter | value | unit | meaning |", "|---|---|---|---|"]
    for v in md.modelVariables:
        if v.causality == "parameter" and v.name in keep:
            rows.append(f"| `{v.name}` | {v.start} | {v.unit or '-'} | {v.description or ''} |")
    return "\n".join(rows)


# --------------------------------------------------------------------------- the report


def _versions() -> dict:
    import matplotlib
    import numpy
    try:
        import fmpy
        fv = fmpy.__version__
    except Exception:  # pragma: no cover
        fv = "not installed"
    return {"fatcosim": __version__, "fmpy": fv, "numpy": numpy.__version__, "matplotlib": matplotlib.__version__,
            "python": sys.version.split()[0]}


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _row(s, r: dict) -> str:
    m = r["metrics"]
    claim = s.paper_claim or "-"
    exp = (f"{_g(m.get('expected_max_abs_ef'))} / {_g(m.get('expected_rms_ef'))}"
           if m.get("expected_max_abs_ef") is not None or m.get("expected_rms_ef") is not None else "-")
    if meant_to_diverge(m):
        exp = "diverges" if exp == "-" else exp + ", diverges"
    v = verdict(m, s.paper_claim)
    h = f"{s.run.step:g}"
    if not m.get("stable"):
        nums = ["—"] * 4
        diff = "—"
    else:
        nums = [_num(m.get("max_abs_ef")), _num(m.get("rms_ef")), _num(m.get("max_abs_ef_contact")),
                _num(None if m.get("max_abs_ey") is None else 1e3 * m["max_abs_ey"], 3)]
        d = diffs(m)
        diff = (f"{'-' if d['max_abs_ef'] is None else format(d['max_abs_ef'], '+.4f')} / "
                f"{'-' if d['rms_ef'] is None else format(d['rms_ef'], '+.4f')}")
        if d["max_abs_ef"] is None and d["rms_ef"] is None:
            diff = "-"
    cells = [f"`{s.name}`", h, *nums, claim, exp, diff, v]
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


TABLE_HEADER = ("| scenario | h [s] | max \\|e_f\\| [N], t >= t_eval | RMS e_f [N], t >= t_eval | "
                "max \\|e_f\\| [N], whole contact | max \\|y - y_d\\| [mm] | paper claim | "
                "independent figure max / RMS [N] (docs/equations.md §7) | diff max / RMS [N] | verdict |\n"
                "|---|---|---|---|---|---|---|---|---|---|")


def _where_line(info: dict | None) -> str:
    if not info:
        return "- Ran on: (not recorded)."
    if info.get("engine") == "dask":
        kind = "a local Dask cluster" if info.get("local_cluster") else "the Dask scheduler"
        return f"- Ran on: {kind} at `{info.get('scheduler')}`, {info.get('workers')} worker(s), each run in a child process of its worker."
    return "- Ran on: a child process of the report's own process (no Dask)."


def _write_report(out: Path, scenarios, results: dict, manifest: list[dict], wall: float,
                  started: str, fmu: Path | None, inputs: list[str], *, interrupted: str | None = None,
                  engine_info: dict | None = None, n_planned: int | None = None) -> str:
    v = _versions()
    regimes: dict[str, list[str]] = {}
    for s in scenarios:
        regimes.setdefault(_regime(s), []).append(s.name)
    n_bad = sum(1 for s in scenarios if not results[s.name]["metrics"].get("stable"))
    L = ["# fatcosim report: the FAT force-tracking impedance controller against the finger plant FMU", ""]
    if interrupted:
        L += [f"**Interrupted** by {interrupted}: {len(scenarios)} of {n_planned} scenario(s) have a result "
              "(runs cut short are marked `interrupted`); the others were not run.", ""]
    not_ok = [(s.name, results[s.name]["metrics"].get("status")) for s in scenarios
              if results[s.name]["metrics"].get("status") not in (None, "complete", "diverged")]
    if not_ok:
        L += ["**Runs that did not end normally:** " + ", ".join(f"`{n}` ({st})" for n, st in not_ok)
              + " (see the verdict column and `summary.json`).", ""]
    L += [f"- Generated: {started}; total wall time {wall:.1f} s.",
          f"- Versions: fatcosim {v['fatcosim']}, fmpy {v['fmpy']}, numpy {v['numpy']}, "
          f"matplotlib {v['matplotlib']}, Python {v['python']}.",
          f"- Inputs: {', '.join(f'`{i}`' for i in inputs)}: {len(scenarios)} scenario(s), "
          f"{len(scenarios) - n_bad} ran to the end, {n_bad} stopped early.",
          f"- Plant FMU: `{fmu}`." if fmu else "- Plant FMU: as given by each scenario.",
          _where_line(engine_info),
          "- Gain regime (from the control period h and the gains):"]
    for k, names in regimes.items():
        L.append(f"  - {k}: {len(names)} scenario(s)" + ("" if len(names) > 6 else f" ({', '.join(names)})"))
    L += ["", "How to read this report: `docs/report.md`. Each run's files (result.csv, metrics.json, "
          "scenario.toml as run, force.png, position.png) are in `runs/<name>/`; all metrics in `summary.json`; "
          "the figure list in `figures/figures.json`.", ""]

    L += ["## Results", "",
          "Force error e_f = f_e - f_d over the contact samples from t_eval (0.15 s unless a file says "
          f"otherwise) and over the whole contact; y error over the whole run. All of them are taken on the control "
          "samples t_n = t0 + n h (every sample, also where result.csv is decimated): a peak between two control "
          "samples is not seen, as a controller sampling at 1/h does not see it either. \"agrees\" means both "
          f"our max and RMS are within {AGREE_TOL:g} N (or the file's `expected_tol`) of the independent figure "
          "of docs/equations.md §7 where it gives one.", "",
          TABLE_HEADER]
    for s in scenarios:
        L.append(_row(s, results[s.name]))
    L.append("")
    from .baselines import baseline_section  # non-FAT laws or a non-perfect sensor: a comparison table
    L += baseline_section(scenarios, results)

    L += ["## Figures", ""]
    for f in manifest:
        L += [f"![{f['id']}]({f['file']})", "", f"*{f['caption']}*", ""]
    if not manifest:
        L += ["(no figures: no run produced samples)", ""]

    L += ["## Notes on differences", ""]
    differ = []
    for s in scenarios:
        m = results[s.name]["metrics"]
        d = diffs(m)
        for key, exp in (("max_abs_ef", "expected_max_abs_ef"), ("rms_ef", "expected_rms_ef")):
            if d[key] is not None and abs(d[key]) > agree_tol(m):
                differ.append(f"- `{s.name}`: {'max |e_f|' if key == 'max_abs_ef' else 'RMS e_f'} ours "
                              f"{m[key]:.4f} N, docs/equations.md §7 {m[exp]:g} N, diff {d[key]:+.4f} N.")
        if not m.get("stable") and (m.get("expected_max_abs_ef") is not None) and not meant_to_diverge(m):
            differ.append(f"- `{s.name}`: stopped early ({verdict(m)}), where docs/equations.md §7 gives "
                          f"{m['expected_max_abs_ef']:g} N.")
    L += differ or [f"No figure differs from docs/equations.md §7 by more than {AGREE_TOL:g} N (or the file's own "
                    "`expected_tol`)."]
    L.append("")
    repro = _docs_dir() / "reproduction.md"
    if repro.is_file():
        L += ["The explanations, from `docs/reproduction.md` (included as it stands; headings two levels down):",
              "", _demote(repro.read_text(), 2).strip(), ""]
    else:
        L += ["The explanations of the differences will be in `docs/reproduction.md` (not written yet).", ""]

    L += ["## Typo resolutions and our choices", "",
          "Copied from `docs/paper-cases.md` at generation time (headings one level down).", ""]
    cases = _docs_dir() / "paper-cases.md"
    if cases.is_file():
        text = cases.read_text()
        intro = _intro(text)
        if intro:
            L += ["### Gain regimes and references (common to all cases)", "", intro, ""]
        for title in ("Typo resolutions", "Where equations.md is wrong"):
            sec = _section(text, title)
            if sec:
                L += [_demote(sec, 1), ""]
    else:
        L += ["(`docs/paper-cases.md` not found.)", ""]
    L += ["### Finger model", "",
          "The paper's finger model (its ref. [23]) is not available; ours is the 2-link planar finger of "
          "docs/equations.md §2 with the wall model of docs/architecture.md. Its parameters, read from the plant "
          "FMU's modelDescription (start values; a scenario's `[plant.parameters]` overrides them):", "",
          _plant_table(fmu), ""]
    overrides = [(s.name, s.plant.parameters) for s in scenarios if s.plant.parameters]
    if overrides:
        L += ["Overrides in the scenarios run:", ""]
        L += [f"- `{n}`: " + ", ".join(f"{k} = {v}" for k, v in p.items()) for n, p in overrides]
        L.append("")
    text = "\n".join(L).rstrip() + "\n"
    (out / "report.md").write_text(text)
    return text


# --------------------------------------------------------------------------- markdown -> html


def _inline(text: str) -> str:
    parts = re.split(r"(`[^`]*`)", text)
    out = []
    for p in parts:
        if p.startswith("`") and p.endswith("`") and len(p) >= 2:
            out.append(f"<code>{html.escape(p[1:-1])}</code>")
            continue
        p = html.escape(p, quote=False).replace("\\|", "|")
        p = re.sub(r"!\[([^\]]*)\]\(([^)]+)\)", r'<img src="\2" alt="\1">', p)
        p = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', p)
        p = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", p)
        p = re.sub(r"(?<![\w*])\*([^*\n]+)\*(?![\w*])", r"<em>\1</em>", p)
        out.append(p)
    return "".join(out)


def _split_row(line: str) -> list[str]:
    cells = re.split(r"(?<!\\)\|", line.strip().strip("|") if line.strip().endswith("|") else line.strip()[1:])
    return [c.strip() for c in cells]


def markdown_to_html(md: str, title: str = "fatcosim report") -> str:
    """A small converter for the markdown the report uses: headings, paragraphs, pipe
    tables, fenced code, bullet and numbered lists, images, links, code, bold, italics."""
    lines = md.splitlines()
    out = [f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>",
           "<style>body{font-family:sans-serif;max-width:80em;margin:auto;padding:1em}"
           "table{border-collapse:collapse;font-size:small}td,th{border:1px solid #aaa;padding:2px 5px}"
           "img{max-width:100%}code{background:#f3f3f3}</style></head><body>"]
    i, para, lst = 0, [], None

    def flush():
        nonlocal para, lst
        if para:
            out.append("<p>" + _inline(" ".join(para)) + "</p>")
            para = []
        if lst:
            out.append(f"</{lst}>")
            lst = None

    while i < len(lines):
        line = lines[i]
        s = line.strip()
        if s.startswith("```"):
            flush()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            out.append("<pre><code>" + html.escape("\n".join(lines[i + 1:j])) + "</code></pre>")
            i = j + 1
            continue
        m = re.match(r"(#{1,6}) (.*)", line)
        if m:
            flush()
            n = len(m.group(1))
            out.append(f"<h{n}>{_inline(m.group(2))}</h{n}>")
        elif s.startswith("|") and i + 1 < len(lines) and re.match(r"\|[-:| ]+\|?$", lines[i + 1].strip()):
            flush()
            out.append("<table><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in _split_row(s)) + "</tr>")
            i += 2
            while i < len(lines) and lines[i].strip().startswith("|"):
                out.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in _split_row(lines[i])) + "</tr>")
                i += 1
            out.append("</table>")
            continue
        elif re.match(r"\s*([-*]|\d+\.) ", line):
            kind = "ol" if re.match(r"\s*\d+\. ", line) else "ul"
            if para:
                out.append("<p>" + _inline(" ".join(para)) + "</p>")
                para = []
            if lst != kind:
                if lst:
                    out.append(f"</{lst}>")
                out.append(f"<{kind}>")
                lst = kind
            item = re.sub(r"\s*([-*]|\d+\.) ", "", line, count=1)
            while i + 1 < len(lines) and lines[i + 1].startswith("   ") and lines[i + 1].strip() \
                    and not re.match(r"\s*([-*]|\d+\.) ", lines[i + 1]):
                i += 1
                item += " " + lines[i].strip()
            out.append(f"<li>{_inline(item)}</li>")
        elif not s:
            flush()
        elif s.startswith("![") and s.endswith(")"):
            flush()
            out.append("<p>" + _inline(s) + "</p>")
        else:
            if lst:
                out.append(f"</{lst}>")
                lst = None
            para.append(s)
        i += 1
    flush()
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- driver


def _write_run(runs_root: Path, scenario, outcome, max_rows: int | None = None, plots: bool = True) -> dict:
    """One outcome's folder ``runs_root/<name>/`` (written here, on the client) and its entry; its
    figures from at most about ``max_rows`` samples (default :data:`FIGURE_ROWS`)."""
    from ..engine.outdir import StagedDir
    from ..engine.results import finish_run, thin_columns, write_csv

    staged = StagedDir(runs_root, scenario.name, "run")
    cols = outcome.columns
    has_csv = cols is not None and len(cols["time"]) > 0
    try:
        if cols is not None:
            write_csv(staged.path / "result.csv", cols)  # decimated on the worker already
        finish_run(staged.path, scenario, outcome.metrics, outcome.log, plots=has_csv and plots,
                   columns=thin_columns(cols, max_rows or FIGURE_ROWS) if has_csv else cols)
        staged.commit()
    finally:
        staged.discard()
    return {"name": scenario.name, "metrics": _jsonable(outcome.metrics),
            "wall_total_s": outcome.metrics.get("wall_s"), "has_csv": has_csv}


def _check_report_out(out: Path) -> None:
    """The report folder is replaced whole: refuse one fatcosim may not replace
    (`fatcosim.engine.outdir.check_replaceable`: only a report folder it wrote, every file listed)."""
    from ..engine.outdir import check_output_root, check_replaceable

    check_replaceable(out, "report")
    check_output_root(out.parent if str(out.parent) else Path("."), [out.name], kind=None)


def generate_report(paths=None, out: str | Path = "report", jobs: int | None = None, *,
                    fmu: str | Path | None = None, stream: TextIO | None = None, sets=(),
                    scheduler: str | None = None, force: bool = False) -> int:
    """Run the scenarios of ``paths`` (files or directories; default ``scenarios/paper/``)
    on the execution engine and write the report in ``out``.

    The runs go to `fatcosim.engine.tasks.Engine`: a local Dask cluster of ``jobs`` worker
    processes (default ``os.cpu_count()``), or the existing cluster at ``scheduler``
    (default ``$FATCOSIM_SCHEDULER``). Each run's plant runs in a child process of its
    worker: a plant that crashes, hangs or exits costs only its own run, which is
    reported with its status. The report folder is written under a temporary name and
    replaces ``out`` whole when done, only when ``out`` is absent, empty or a report folder
    fatcosim wrote with every file listed in its marker; a lock stops a second report into
    the same ``out``.

    ``force`` accepts scenarios of more than 10,000,000 steps (``--force``).
    ``fmu`` replaces the default plant FMU for scenarios without ``plant.fmu`` (default:
    ``fmus/FingerPlant.fmu``, built once here if missing or stale). Progress and errors go
    to ``stream`` (default stderr). ``sets`` are ``--set`` overrides (e.g. from
    ``--params``) applied to every scenario.

    Returns
    -------
    int
        0 all runs ran to the end (or stopped where ``expected_diverges = 1``); 1 some run
        stopped early, crashed, timed out or failed (the report is still written), or writing
        failed (a full disk: one line, nothing of the new report kept); 2 bad input or an
        output folder fatcosim may not replace (one line on ``stream``, nothing run); 3 building the plant FMU failed;
        130 / 143 stopped by SIGINT / SIGTERM (a report of what finished, marked interrupted).
    """
    import dataclasses

    from ..engine.interrupt import StopSignals, exit_status
    from ..engine.outdir import OutputError, OutputLock, StagedDir, remove_stale, write_failure
    from ..engine.tasks import Engine, EngineError, RunSpec

    stream = stream or sys.stderr
    t_start = time.perf_counter()
    started = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    paths = list(paths) if paths else [DEFAULT_SCENARIOS]
    try:
        files = collect_files(paths)
        scenarios = load_all(files, sets, force)
    except ReportError as exc:
        print(f"error: {exc}", file=stream)
        return EXIT_INPUT
    default_fmu = None
    if fmu is not None:
        default_fmu = Path(fmu)
        if not default_fmu.is_file():
            print(f"error: {fmu}: no such plant FMU", file=stream)
            return EXIT_INPUT
    elif any(s.plant.fmu is None for s in scenarios):
        from ..plant.build import ensure_fmu_or_report
        default_fmu = ensure_fmu_or_report(stream)
        if default_fmu is None:
            return EXIT_BUILD
        default_fmu = Path(default_fmu)
    # an explicit fmu replaces the default one only (a scenario's own plant.fmu is kept)
    run_scenarios = [dataclasses.replace(s, plant=dataclasses.replace(s.plant, fmu=default_fmu))
                     if s.plant.fmu is None else s for s in scenarios]
    from ..engine.batch import check_plants
    problem = check_plants(run_scenarios, [s.plant.fmu for s in run_scenarios])
    if problem:
        print(f"error: {problem}", file=stream)
        return EXIT_INPUT
    out = Path(out)
    try:
        _check_report_out(out)
        lock = OutputLock(out.parent / f".{out.name}.lock", str(out)).__enter__()
    except OutputError as exc:
        print(f"error: {exc}", file=stream)
        return EXIT_INPUT
    try:
        remove_stale(out.parent, out.name + ".")  # what a killed report into OUT left
        staged = None
        # from the first run to the report's commit a signal is recorded, never fatal: what had
        # finished is written, however late it comes
        stop = StopSignals()
        try:
            staged = StagedDir(out.parent, out.name, "report")
            with stop:
                status = _run_report(staged.path, files, scenarios, run_scenarios, jobs, scheduler, default_fmu,
                                     paths, started, t_start, stream, Engine, EngineError, RunSpec,
                                     stop, exit_status)
                if status == EXIT_INPUT or not (staged.path / "summary.json").is_file():
                    return status  # nothing ran: the previous report (if any) stays
                staged.commit()
            if stop.signum is not None and status < 128:  # it came while the report was written
                print(f"{stop.name}: came while the report was written; every run is in it", file=stream)
                status = exit_status(stop.signum)
        except OutputError as exc:  # the folder in the way changed during the runs
            print(f"error: {exc}", file=stream)
            return EXIT_INPUT
        except OSError as exc:  # a full disk, a folder removed under us: no report that looks complete
            print(write_failure(str(out), exc, "nothing of this report is kept" + (
                "; the earlier report there is untouched" if out.is_dir() else "")), file=stream)
            return EXIT_FAILED
        finally:
            if staged is not None:
                staged.discard()
    finally:
        lock.__exit__(None, None, None)
    return status


def _run_report(work: Path, files, scenarios, run_scenarios, jobs, scheduler, default_fmu, paths, started,
                t_start, stream, Engine, EngineError, RunSpec, stop, exit_status) -> int:
    runs_root = work / "runs"
    runs_root.mkdir(parents=True, exist_ok=True)
    N = len(scenarios)
    by_name = {s.name: s for s in scenarios}
    file_of = {s.name: str(f) for f, s in zip(files, scenarios)}
    results: dict[str, dict] = {}
    try:
        engine = Engine(jobs=max(1, min(jobs or os.cpu_count() or 1, N)), scheduler=scheduler, stream=stream)
        stop.on_stop = engine.interrupt
        engine.start()  # a signal meanwhile is recorded (and answered just below)
    except EngineError as exc:
        if stop.signum is None:
            print(f"error: {exc}", file=stream)
            return EXIT_INPUT
    if stop.signum is not None:
        engine.close()
        print(f"{stop.name}: stopped while the engine started; no run started, no report written", file=stream)
        return exit_status(stop.signum)
    engine_info = engine.info
    where = (f"a local Dask cluster of {engine_info['workers']} worker(s)" if engine_info.get("local_cluster")
             else f"the Dask scheduler at {engine_info['scheduler']} ({engine_info['workers']} worker(s))"
             if engine_info["engine"] == "dask" else "a child process of this one")
    print(f"fatcosim report: {N} scenario(s) on {where} -> {Path(str(work)).parent / _final_name(work)}/",
          file=stream, flush=True)

    def record(outcome) -> None:
        s = by_name[outcome.label]
        # after a signal the run folders get no figures of their own (under load one run's
        # pair took 17 s; the report's figures below keep their window)
        r = _write_run(runs_root, s, outcome, _max_rows(stop), plots=stop.signum is None)
        r["file"] = file_of[s.name]
        outcome.columns = None  # written: free the samples
        results[s.name] = r
        if outcome.status != "lost":  # the lost runs are one line together, below
            print(f"[{len(results)}/{N}] " + _progress_line(r), file=stream, flush=True)

    specs = [RunSpec(s, s.name, keep_samples=True) for s in run_scenarios]
    try:
        for outcome in engine.run_many(specs, stop=stop):
            if outcome.label not in results:
                record(outcome)
    finally:
        engine.close()
    # a signal that came after every run was back (while the engine closed) interrupted nothing
    interrupted = stop.signum is not None and (len(results) < N or any(
        r["metrics"].get("status") == "interrupted" for r in results.values()))
    n_lost = sum(1 for r in results.values() if r["metrics"].get("status") == "lost")
    if engine.lost or n_lost:
        print(f"error: {engine.lost or 'the engine lost runs'}: {n_lost} of {N} run(s) not finished "
              "(status lost); the report is incomplete", file=stream, flush=True)
    if interrupted:
        print(f"interrupted: writing the report of the {len(results)} finished scenario(s)", file=stream)
    # the report covers the scenarios that have an outcome
    scenarios = [s for s in scenarios if s.name in results]
    specs = plan_figures(scenarios, {n: r["metrics"] for n, r in results.items()})
    manifest = _render_figures(specs, scenarios, work, stream, _max_rows(stop), lambda: _may_draw(stop))
    left_out = len(specs) - len(manifest)  # (after a signal: mostly those not drawn in time)
    if stop.signum is not None and left_out:
        print(f"{stop.name}: {left_out} figure(s) left out to stop quickly (the report again draws them)",
              file=stream)
    wall = time.perf_counter() - t_start
    text = _write_report(work, scenarios, results, manifest, wall, started, default_fmu, [str(p) for p in paths],
                         interrupted=stop.name if interrupted else None, engine_info=engine_info, n_planned=N)
    (work / "report.html").write_text(markdown_to_html(text))
    statuses: dict[str, int] = {}
    for r in results.values():
        st = r["metrics"].get("status", "complete")
        statuses[st] = statuses.get(st, 0) + 1
    summary = {"generated": started, "wall_s": wall, "versions": _versions(),
               "inputs": [str(p) for p in paths], "agree_tol": AGREE_TOL,
               "interrupted": interrupted, "interrupted_by": stop.name if interrupted else None,
               "planned": N, "finished": len(results), "statuses": statuses,
               # every planned run came back with its own result: not interrupted, none lost
               "complete": not interrupted and not n_lost and len(results) == N, "lost": n_lost,
               "figures_left_out": left_out if stop.signum is not None else 0,
               "engine": engine_info, "scenarios": {}}
    status = EXIT_FAILED if interrupted else EXIT_OK
    for s in scenarios:
        r = results[s.name]
        m = r["metrics"]
        d = diffs(m)
        bound = claim_bound(s.paper_claim)
        summary["scenarios"][s.name] = {
            "file": r["file"], "regime": _regime(s), "paper_claim": s.paper_claim, "description": s.description,
            "status": m.get("status"), "reason": m.get("reason"), "t_reached": m.get("t_reached"),
            "metrics": m, "wall_total_s": r["wall_total_s"], "verdict": verdict(m, s.paper_claim),
            "diff_max_abs_ef": d["max_abs_ef"], "diff_rms_ef": d["rms_ef"],
            "claim_bound": bound,
            "claim_holds": (m["max_abs_ef"] < bound) if (bound is not None and m.get("stable")
                                                         and m.get("max_abs_ef") is not None) else None,
            "meant_to_diverge": meant_to_diverge(m)}
        if not m.get("stable") and not (meant_to_diverge(m) and m.get("status") == "diverged"):
            status = EXIT_FAILED
    (work / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    n_bad = sum(1 for s in scenarios if not results[s.name]["metrics"].get("stable"))
    print(f"wrote {Path(str(work)).parent / _final_name(work) / 'report.md'} ({len(manifest)} figures; "
          f"{n_bad} of {len(scenarios)} stopped early) in {wall:.1f} s", file=stream)
    return exit_status(stop.signum) if interrupted else status


def _may_draw(stop) -> bool:
    """Whether a figure may still be drawn: always, or for :data:`STOPPED_FIGURE_S` after a signal."""
    return stop.signum is None or time.monotonic() < stop.at + STOPPED_FIGURE_S


def _max_rows(stop) -> int:
    """How many samples a figure draws of each run: fewer once a signal asked to stop."""
    return FIGURE_ROWS if stop.signum is None else STOPPED_FIGURE_ROWS


def _final_name(work: Path) -> str:
    """The report folder's name from its temporary one (``.<name>.part-...``)."""
    from ..engine.outdir import PART
    name = work.name
    return name[1:name.rindex(PART)] if name.startswith(".") and PART in name else name


def _progress_line(r: dict) -> str:
    m = r["metrics"]
    wall = r.get("wall_total_s")
    wall_text = f", wall {wall:.2f} s" if wall is not None else ""
    thinned = m.get("thinned")
    if thinned:  # an interrupted run's samples came back thinned (engine.tasks.STOPPED_ROWS)
        wall_text += f"; result.csv keeps 1 row in {thinned['every']} of the {thinned['rows_recorded']:,} recorded"
    if not m.get("stable"):
        return f"{r['name']}: {verdict(m)}{wall_text}"
    exp = m.get("expected_max_abs_ef")
    return (f"{r['name']}: max |e_f| = {_num(m.get('max_abs_ef'))} N "
            f"(expected {'-' if exp is None else f'{exp:g}'}){wall_text}")
