"""Compare run results with committed reference traces and figures (``fatcosim compare``).

A reference folder (``tests/reference/``) holds, per scenario ``<name>/``:

``trace.csv``
    a compact trace of the run in the FMI cross-check CSV form (time first,
    quoted header names, comma separated): the signals :data:`TRACE_SIGNALS`
    at every :data:`DECIMATE`-th sample, every sample next to a change of
    ``contact`` and the last sample;
``force.png``, ``position.png``
    the run's figures, as ``fatcosim run`` drew them (stored losslessly);

and ``VERSIONS.json`` records the software that made them.

Rules (docs/compare.md explains the numbers). A reference signal matches
when both hold at every reference sample:

1. **band rule** -- :func:`fmpy.util.validate_result` (the FMI cross-check
   rule) puts zero samples outside its band: the reference resampled on 1000
   points, widened by a 20-sample running min/max and by 10 % of the
   signal's range;
2. **tolerance rule** -- ``|result - reference| <= atol + rtol * |reference|``
   with the per-signal :data:`TOLERANCES` (``contact`` exactly equal; NaN
   only where the reference is NaN).

The result is taken at the reference's sample times (interpolated linearly,
``contact`` held, when the grids differ). A figure matches when
:func:`matplotlib.testing.compare.compare_images` finds an RMS pixel
difference <= ``image_tol`` (0..255 scale). A figure mismatch fails the
comparison too, unless the matplotlib or FreeType version differs from
``VERSIONS.json``: then it is a warning only (rendering depends on them).
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import subprocess
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np

from ..engine.results import read_csv
# the traces and the signal rules (re-exported: `fatcosim compare`'s public names and the tests')
from .traces import (DECIMATE, TIME_ATOL, TOLERANCES, TRACE_SIGNALS,  # noqa: F401
                     SignalCheck, Tolerance, align as _align, compare_signal, make_trace,
                     tolerance_for, trace_rows, write_trace)

__all__ = [
    "TRACE_SIGNALS", "DECIMATE", "FIGURES", "IMAGE_TOL", "TOLERANCES", "Tolerance",
    "RUN_COMMAND", "Mismatch", "Report", "trace_rows", "make_trace", "write_trace",
    "compare_signal", "compare", "update", "versions", "RULES_TEXT",
]

#: Figures compared, by file name in the scenario folder.
FIGURES = ("force.png", "position.png")
#: Default RMS tolerance of the figure comparison (0..255 colour scale).
IMAGE_TOL = 0.5
TRACE_NAME = "trace.csv"
#: A reference compared by its metrics only (a run whose trajectory depends on the last bit,
#: e.g. the sgn chatter of 4.4): ``{"why", "tolerance": {metric: atol}, "metrics": {metric: value}}``.
METRICS_ONLY_NAME = "metrics-only.json"
VERSIONS_NAME = "VERSIONS.json"
DIFF_DIR_NAME = "_compare"
_MARKER = ".fatcosim-compare"  # marks a diff folder this module may clear
#: How the references are meant to be made (recorded in VERSIONS.json).
RUN_COMMAND = "fatcosim run scenarios/paper/*.toml --out results-ci --quiet"

RULES_TEXT = (
    "Rule: every reference signal must pass both (1) fmpy's FMI cross-check band rule "
    "(fmpy.util.validate_result: reference resampled on 1000 points, band = 20-sample "
    "running min/max +- 10 % of the signal's range; zero samples outside) and (2) "
    "|result - reference| <= atol + rtol*|reference| at every reference sample: positions "
    "x, y, x_e, e_y atol 1e-9 m, forces f_e, f_d, e_f atol 1e-6 N, torques tau1, tau2 "
    "atol 1e-9 N m, w_norm atol 1e-6, all rtol 1e-6; contact exactly. Figures: "
    "matplotlib.testing.compare.compare_images RMS <= --image-tol; a figure mismatch fails "
    "too, but is only a warning when matplotlib or FreeType differ from VERSIONS.json. "
    "See docs/compare.md."
)


@dataclass
class Mismatch:
    """One thing that did not match.

    ``kind``: ``"missing"`` (scenario, result, signal or figure), ``"signal"``
    (numeric), ``"time"`` (grid), ``"image"``. ``fatal`` is False for figure
    mismatches downgraded to warnings.
    """

    scenario: str
    kind: str
    item: str
    message: str
    fatal: bool = True
    evidence: list[Path] = field(default_factory=list)

    def line(self) -> str:
        """One printed line: MISMATCH (fails) or WARNING, scenario, signal or figure, message."""
        tag = "MISMATCH" if self.fatal else "WARNING "
        return f"{tag} {self.scenario} {self.item}: {self.message}"



def _overlay_plot(path: Path, scenario: str, name: str, t_res: np.ndarray, y_res: np.ndarray,
                  t_ref: np.ndarray, y_ref: np.ndarray, y_res_grid: np.ndarray,
                  tol: Tolerance, chk: SignalCheck) -> Path:
    """Reference vs result (top) and result - reference with the tolerance band (bottom)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    u = f" [{tol.unit}]" if tol.unit else ""
    fig = Figure(figsize=(7.0, 5.0))
    FigureCanvasAgg(fig)
    ax, ax_d = fig.subplots(2, 1, sharex=True)
    ax.plot(t_res, y_res, color="C0", label="result")
    ax.plot(t_ref, y_ref, "o", color="k", markersize=2.5, label="reference (trace.csv)")
    ax.set_ylabel(name + u)
    ax.legend(loc="upper right", fontsize="small")
    ax.grid(True)
    with np.errstate(invalid="ignore"):
        d = y_res_grid - y_ref
    bound = tol.bound(np.nan_to_num(y_ref))
    ax_d.fill_between(t_ref, -bound, bound, color="0.85", label=f"tolerance ({tol.text()})")
    ax_d.plot(t_ref, d, ".-", color="C3", markersize=3, label="result - reference")
    if chk.t_worst is not None and chk.worst_index is not None and np.isfinite(d[chk.worst_index]):
        ax_d.plot([chk.t_worst], [d[chk.worst_index]], "x", color="k", markersize=8,
                  label=f"worst, t = {chk.t_worst:.6g} s")
    ax_d.axhline(0.0, color="0.5", linewidth=0.8)
    ax_d.set_xlabel("time [s]")
    ax_d.set_ylabel("difference" + u)
    ax_d.legend(loc="upper right", fontsize="small")
    ax_d.grid(True)
    fig.suptitle(f"{scenario}: {name}, result vs reference")
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.1, top=0.92, hspace=0.1)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return path


# --------------------------------------------------------------------------
# versions
# --------------------------------------------------------------------------


def _cc_version() -> str:
    cc = os.environ.get("CC", "").split() or ["cc"]
    try:
        out = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=20)
        return (out.stdout.splitlines() or ["unknown"])[0].strip()
    except (OSError, subprocess.SubprocessError):
        return "unavailable"


def versions(command: str | None = None) -> dict:
    """The versions that make results and figures (as recorded in VERSIONS.json)."""
    import fmpy
    import matplotlib
    import matplotlib.ft2font
    import scipy

    from .. import __version__
    from ..plant.build import CFLAGS

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "matplotlib": matplotlib.__version__,
        "freetype": matplotlib.ft2font.__freetype_version__,
        "fmpy": fmpy.__version__,
        "fatcosim": __version__,
        "cc": _cc_version(),
        "cflags": " ".join(CFLAGS),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "command": [RUN_COMMAND, command or "fatcosim compare results-ci tests/reference --update"],
        "trace": {"signals": list(TRACE_SIGNALS), "every": DECIMATE,
                  "plus": "both samples around each change of contact, and the last sample"},
        "date_utc": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }


def _rendering_differs(reference_dir: Path) -> tuple[bool, str]:
    """(True, why) when figures were drawn with another matplotlib/FreeType than now."""
    path = reference_dir / VERSIONS_NAME
    if not path.exists():
        return False, f"{path} missing: cannot tell which matplotlib drew the reference figures"
    try:
        rec = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        return False, f"{path} unreadable ({exc})"
    import matplotlib
    import matplotlib.ft2font

    now = {"matplotlib": matplotlib.__version__, "freetype": matplotlib.ft2font.__freetype_version__}
    diffs = [f"{k} {rec.get(k)} (references) vs {v} (here)" for k, v in now.items()
             if rec.get(k) is not None and str(rec.get(k)) != v]
    return (bool(diffs), "; ".join(diffs))


# --------------------------------------------------------------------------
# compare
# --------------------------------------------------------------------------


@dataclass
class Report:
    """What :func:`compare` found.

    ``scenarios``: the references compared; ``not_run``: references without a result folder,
    not compared (unless :func:`compare` was asked for every reference).
    """

    scenarios: list[str] = field(default_factory=list)
    not_run: list[str] = field(default_factory=list)
    mismatches: list[Mismatch] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    diff_dir: Path | None = None

    @property
    def failures(self) -> list[Mismatch]:
        return [m for m in self.mismatches if m.fatal]

    @property
    def warnings(self) -> list[Mismatch]:
        return [m for m in self.mismatches if not m.fatal]

    @property
    def ok(self) -> bool:
        return not self.failures


def _scenario_dirs(root: Path) -> list[Path]:
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith(("_", ".")))


def _prepare_diff_dir(diff_dir: Path) -> None:
    """Clear a diff folder left by an earlier comparison (only one carrying our marker)."""
    if diff_dir.exists() and (diff_dir / _MARKER).exists():
        shutil.rmtree(diff_dir)
    diff_dir.mkdir(parents=True, exist_ok=True)
    (diff_dir / _MARKER).write_text("written by fatcosim compare; cleared on the next run\n")


def _compare_image(expected: Path, actual: Path, tol: float, evidence: Path):
    """None if the figures match, else (message, [evidence files])."""
    from matplotlib.testing.compare import compare_images
    from matplotlib.testing.exceptions import ImageComparisonFailure

    stem = expected.stem
    evidence.mkdir(parents=True, exist_ok=True)
    exp_copy = evidence / f"{stem}-expected.png"
    act_copy = evidence / f"{stem}-actual.png"
    shutil.copyfile(expected, exp_copy)
    shutil.copyfile(actual, act_copy)
    try:
        r = compare_images(str(exp_copy), str(act_copy), tol, in_decorator=True)
    except ImageComparisonFailure as exc:  # e.g. sizes differ
        return f"{' '.join(str(exc).split())}", [exp_copy, act_copy]
    if r is None:
        exp_copy.unlink()
        act_copy.unlink()
        return None
    files = [exp_copy, act_copy]
    diff = r.get("diff") or r.get("diff_image")
    if diff and Path(diff).exists():
        target = evidence / f"{stem}-diff.png"
        os.replace(diff, target)
        files.append(target)
    return f"RMS pixel difference {r['rms']:.3f} > tolerance {tol:g}", files


def _compare_scenario(name: str, ref_folder: Path, res_folder: Path, image_tol: float,
                      images_fatal: bool, evidence: Path) -> list[Mismatch]:
    if (ref_folder / METRICS_ONLY_NAME).exists():
        return _compare_metrics_only(name, ref_folder / METRICS_ONLY_NAME, res_folder)
    found: list[Mismatch] = []
    trace_path = ref_folder / TRACE_NAME
    res_path = res_folder / "result.csv"
    if not trace_path.exists():
        return [Mismatch(name, "missing", TRACE_NAME, f"reference {trace_path} is missing")]
    if not res_path.exists():
        return [Mismatch(name, "missing", "result",
                         f"no result {res_path} (scenario not run, or run into another folder?)")]
    ref = read_csv(trace_path)
    res = read_csv(res_path)
    t_ref = np.asarray(ref["time"], dtype=float)
    on_grid, note = _align(t_ref, res)
    if on_grid is None:
        return [Mismatch(name, "missing", "result", f"{res_path}: {note}")]
    t_res = np.asarray(res["time"], dtype=float)
    uncovered = np.isnan(on_grid["time"])
    if uncovered.any():
        found.append(Mismatch(name, "time", "time",
                              f"result spans t = {t_res[0]:.6g} .. {t_res[-1]:.6g} s, the reference "
                              f"{t_ref[0]:.6g} .. {t_ref[-1]:.6g} s ({int(uncovered.sum())} reference "
                              "samples not covered; the run stopped early?)"))
    for sig in ref:
        if sig == "time":
            continue
        if sig not in res:
            found.append(Mismatch(name, "missing", sig, f"signal {sig!r} is not in {res_path}"))
            continue
        tol = tolerance_for(sig)
        cover = ~uncovered
        chk = compare_signal(sig, t_ref[cover], ref[sig][cover], on_grid[sig][cover], tol)
        if chk.ok:
            continue
        msg = chk.message(tol) + (f" ({note})" if note else "")
        plot = _overlay_plot(evidence / f"{sig}-overlay.png", name, sig, t_res, res[sig],
                             t_ref[cover], ref[sig][cover], on_grid[sig][cover], tol, chk)
        found.append(Mismatch(name, "signal", sig, msg, evidence=[plot]))
    for fig in FIGURES:
        expected = ref_folder / fig
        if not expected.exists():
            continue
        actual = res_folder / fig
        if not actual.exists():
            found.append(Mismatch(name, "missing", fig, f"figure {actual} is missing", fatal=images_fatal))
            continue
        r = _compare_image(expected, actual, image_tol, evidence)
        if r is not None:
            found.append(Mismatch(name, "image", fig, r[0], fatal=images_fatal, evidence=r[1]))
    return found


def _compare_metrics_only(name: str, ref_path: Path, res_folder: Path) -> list[Mismatch]:
    """A metrics-only reference: each metric within its stated absolute tolerance."""
    ref = json.loads(ref_path.read_text())
    res_path = res_folder / "metrics.json"
    if not res_path.exists():
        return [Mismatch(name, "missing", "metrics",
                         f"no result {res_path} (scenario not run, or run into another folder?)")]
    res = json.loads(res_path.read_text())
    found = []
    for key, atol in ref["tolerance"].items():
        want, got = ref["metrics"].get(key), res.get(key)
        if want is None or got is None:
            if want != got:
                found.append(Mismatch(name, "signal", key, f"metric {key} is {got!r}, the reference "
                                      f"{want!r} (metrics-only reference: {ref.get('why', '')})"))
            continue
        if abs(got - want) > atol:
            found.append(Mismatch(name, "signal", key,
                                  f"metric {key} = {got:.6g}, reference {want:.6g}, |dev| "
                                  f"{abs(got - want):.3g} > {atol:g} (metrics-only reference: "
                                  f"{ref.get('why', '')})"))
    return found


def compare(result_dir: str | Path, reference_dir: str | Path, *, diff_dir: str | Path | None = None,
            image_tol: float = IMAGE_TOL, out: Callable[[str], None] | None = print,
            require_all: bool = False) -> Report:
    """Compare the scenarios of ``reference_dir`` that were run with ``result_dir/<name>/``.

    A reference whose result folder ``result_dir/<name>/`` does not exist was not run: it is
    listed as "not run" and does not fail, unless ``require_all`` (``--all``) asks for every
    reference, when it is a mismatch. A result folder that exists but lacks what the
    reference needs is always a mismatch, and so is a comparison that compares nothing.

    Prints each mismatch through ``out`` (None: silent) and writes the
    evidence (expected/actual/diff figures, overlay plots of mismatching
    signals) into ``diff_dir`` (default ``result_dir/_compare``), one folder
    per scenario. Returns the :class:`Report`; ``report.ok`` is the verdict.
    """
    say = out or (lambda _s: None)
    result_dir, reference_dir = Path(result_dir), Path(reference_dir)
    diff_dir = Path(diff_dir) if diff_dir is not None else result_dir / DIFF_DIR_NAME
    report = Report(diff_dir=diff_dir)
    refs = _scenario_dirs(reference_dir)
    if not refs:
        report.mismatches.append(Mismatch("-", "missing", "references",
                                          f"no reference scenario folders in {reference_dir}"))
        say(report.mismatches[-1].line())
        return report
    differs, why = _rendering_differs(reference_dir)
    images_fatal = not differs
    if differs:
        report.notes.append(f"figures were rendered with other versions ({why}): figure "
                            "mismatches are warnings only, they do not fail the comparison")
    elif why:
        report.notes.append(why)
    if not result_dir.is_dir():
        report.notes.append(f"result folder {result_dir} does not exist")
    _prepare_diff_dir(diff_dir)
    for ref_folder in refs:
        name = ref_folder.name
        if not require_all and not (result_dir / name).is_dir():
            report.not_run.append(name)
            continue
        report.scenarios.append(name)
        evidence = diff_dir / name
        found = _compare_scenario(name, ref_folder, result_dir / name, image_tol, images_fatal, evidence)
        for m in found:
            say(m.line())
            for p in m.evidence:
                say(f"         evidence: {p}")
        report.mismatches.extend(found)
        if evidence.is_dir() and not any(evidence.iterdir()):
            evidence.rmdir()
    if not report.scenarios:
        report.mismatches.append(Mismatch("-", "missing", "results",
                                          f"no result folder in {result_dir} has a reference in "
                                          f"{reference_dir}: nothing was compared"))
        say(report.mismatches[-1].line())
    if report.not_run:
        report.notes.append(f"not run (no result folder in {result_dir}; --all makes them fail): "
                            f"{', '.join(report.not_run)}")
    ref_names = {p.name for p in refs}
    extra = sorted(p.name for p in _scenario_dirs(result_dir)
                   if (p / "result.csv").exists() and p.name not in ref_names)
    if extra:
        report.notes.append(f"results without a reference (not compared): {', '.join(extra)}")
    image_only = report.mismatches and all(m.kind == "image" or m.item in FIGURES for m in report.mismatches)
    if image_only:
        report.notes.append("only figures differ: rendering depends on fonts, FreeType and the "
                            "matplotlib version; the numeric traces match")
    for n in report.notes:
        say(f"note: {n}")
    n_fail, n_warn = len(report.failures), len(report.warnings)
    not_run = f"; {len(report.not_run)} not run" if report.not_run else ""
    if report.ok:
        say(f"compare: {len(report.scenarios)} scenarios match the references in {reference_dir}"
            + (f" ({n_warn} figure warning(s))" if n_warn else "") + not_run)
    else:
        say(f"compare: {n_fail} mismatch(es) in "
            f"{len({m.scenario for m in report.failures})} of {len(report.scenarios)} scenarios"
            + (f", {n_warn} warning(s)" if n_warn else "") + not_run + f"; evidence in {diff_dir}")
    if not report.mismatches:
        shutil.rmtree(diff_dir, ignore_errors=True)
    return report


# --------------------------------------------------------------------------
# update
# --------------------------------------------------------------------------


def _save_png(src: Path, dst: Path) -> None:
    """Store a figure losslessly and compactly (opaque RGBA -> RGB, optimised PNG);
    compare_images sees the same pixels."""
    from PIL import Image

    with Image.open(src) as im:
        im.load()
        if im.mode == "RGBA" and im.getextrema()[3][0] == 255:
            im = im.convert("RGB")
        im.save(dst, format="PNG", optimize=True)


def _pixels(path: Path) -> np.ndarray:
    """A PNG's pixels as compare_images sees them: RGB, or RGBA when not opaque."""
    from PIL import Image

    with Image.open(path) as im:
        im = im.convert("RGBA")
        if im.getextrema()[3][0] == 255:
            im = im.convert("RGB")
        return np.asarray(im)


def _image_rms(a: Path, b: Path) -> float | None:
    """RMS pixel difference of two figures, 0..255 scale (None if sizes or modes differ)."""
    x, y = _pixels(a), _pixels(b)
    if x.shape != y.shape:
        return None
    return float(np.sqrt(np.mean((x.astype(float) - y.astype(float)) ** 2)))


def _update_metrics_only(name: str, ref_path: Path, folder: Path, say) -> int:
    """Rewrite the metric values of a metrics-only reference, keeping its tolerances."""
    ref = json.loads(ref_path.read_text())
    try:
        res = json.loads((folder / "metrics.json").read_text())
    except (OSError, json.JSONDecodeError) as exc:
        say(f"error   {name}: {exc}; reference not written")
        return 1
    new = {k: res.get(k) for k in ref["tolerance"]}
    changes = [f"{k} {ref['metrics'].get(k)} -> {v}" for k, v in new.items() if ref["metrics"].get(k) != v]
    ref["metrics"] = new
    ref_path.write_text(json.dumps(ref, indent=2) + "\n")
    say(f"changed {name} (metrics only): {'; '.join(changes)}" if changes else f"same    {name} (metrics only)")
    return 0


def update(result_dir: str | Path, reference_dir: str | Path, *, command: str | None = None,
           out: Callable[[str], None] | None = print) -> int:
    """Rewrite the references from ``result_dir`` and print what changed.

    Every ``result_dir/<name>/result.csv`` becomes ``reference_dir/<name>/``
    (trace.csv and the figures); VERSIONS.json is rewritten. Reference
    scenarios without a result are kept as they are. Returns the number of
    scenarios that could not be written (0 on success).
    """
    say = out or (lambda _s: None)
    result_dir, reference_dir = Path(result_dir), Path(reference_dir)
    results = [p for p in _scenario_dirs(result_dir) if (p / "result.csv").exists()]
    if not results:
        say(f"update: no result folders (<name>/result.csv) in {result_dir}")
        return 1
    reference_dir.mkdir(parents=True, exist_ok=True)
    errors = 0
    for folder in results:
        name = folder.name
        target = reference_dir / name
        if (target / METRICS_ONLY_NAME).exists():
            errors += _update_metrics_only(name, target / METRICS_ONLY_NAME, folder, say)
            continue
        try:
            trace = make_trace(read_csv(folder / "result.csv"))
        except (KeyError, ValueError, OSError) as exc:
            say(f"error   {name}: {exc}; reference not written")
            errors += 1
            continue
        changes: list[str] = []
        old_path = target / TRACE_NAME
        is_new = not old_path.exists()
        if not is_new:
            old = read_csv(old_path)
            same_grid = (len(old.get("time", ())) == len(trace["time"])
                         and np.allclose(old["time"], trace["time"], rtol=0, atol=TIME_ATOL))
            if not same_grid:
                changes.append(f"time grid {len(old.get('time', ()))} -> {len(trace['time'])} samples")
            for sig in TRACE_SIGNALS[1:]:
                if sig not in old:
                    changes.append(f"{sig} new")
                    continue
                if not same_grid:
                    continue
                with np.errstate(invalid="ignore"):
                    d = np.abs(trace[sig] - old[sig])
                d = d[~(np.isnan(trace[sig]) & np.isnan(old[sig]))]
                dmax = float(np.nanmax(d)) if d.size and not np.isnan(d).all() else 0.0
                if np.isnan(d).any():
                    dmax = math.inf
                if dmax > 0:
                    u = tolerance_for(sig).unit
                    changes.append(f"{sig} max |dev| {dmax:.3g}{' ' + u if u else ''}")
        target.mkdir(parents=True, exist_ok=True)
        write_trace(target / TRACE_NAME, trace)
        for fig in FIGURES:
            src = folder / fig
            dst = target / fig
            if not src.exists():
                if dst.exists():
                    dst.unlink()
                    changes.append(f"{fig} removed (not in the result)")
                continue
            if dst.exists():
                rms = _image_rms(dst, src)
                if rms is None:
                    changes.append(f"{fig} size changed")
                elif rms > 0:
                    changes.append(f"{fig} RMS {rms:.3g}")
            _save_png(src, dst)
        stable = ""
        mpath = folder / "metrics.json"
        if mpath.exists():
            try:
                if not json.loads(mpath.read_text()).get("stable", True):
                    stable = " (note: this run was not stable)"
            except (OSError, json.JSONDecodeError):
                pass
        if is_new:
            say(f"new     {name}{stable}")
        elif changes:
            say(f"changed {name}: {'; '.join(changes)}{stable}")
        else:
            say(f"same    {name}{stable}")
    kept = sorted(p.name for p in _scenario_dirs(reference_dir)
                  if p.name not in {r.name for r in results})
    if kept:
        say(f"kept as they were (no result in {result_dir}): {', '.join(kept)}")
    (reference_dir / VERSIONS_NAME).write_text(json.dumps(versions(command), indent=2) + "\n")
    say(f"update: wrote {len(results) - errors} scenario(s) and {reference_dir / VERSIONS_NAME}")
    return errors
