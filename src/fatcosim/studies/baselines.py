"""``fatcosim baselines``: FAT against the baselines B0-B2 under a realistic force sensor.

The study of docs/baselines.md, run on the engine (:class:`fatcosim.engine.tasks.Engine`).
It is a list of *blocks* (:data:`STUDY`); each block is one sweep in the sense of
``fatcosim sweep``: base scenario files (``scenarios/baselines/<case>__<law>.toml``)
times a Cartesian grid of dotted-key overrides times replicate seeds. A block
therefore maps one to one onto a sweep specification (files, axes, seeds), and the study runs
on the sweep's driver (`fatcosim.studies.driver`: signals, the folder's lock and ownership, the
engine loop, progress, the summary written last); see docs/baselines.md.

Seeds. Every run with ``sensor.noise > 0`` gets the seed ``crc32("<case>|<noise>|<r>")``
of its case, noise level and replicate r, the same for every law and for the
quantised repeat: common random numbers, so that two laws are compared on the same
noise sample by sample. Each run's seed is in ``runs.csv``.

Outputs in OUT/ (written as the runs finish, so an interruption loses nothing):
``runs.csv`` (one row per run), ``summary.json`` (the aggregates; ``"complete": true``
only once everything is written), the figures ``noise_sweep.png``,
``noise_sweep_quantised.png``, ``b1_derivative.png``, ``delay_filter.png``, and
``baselines.md`` (the tables).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import time
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, TextIO

import numpy as np

from ..atomic import write_atomic
from ..control.control_law import jacobian
from .driver import Outcome, Study, StudyInputError

__all__ = ["Block", "Variant", "STUDY", "SIGMAS", "LAW_LABELS", "plan", "run_metrics", "aggregate",
           "run_study", "noise_figure", "delay_figure", "baseline_section", "fx_from_torques"]

#: Noise levels of the main sweep [N] (design note §10).
SIGMAS = (0.0, 0.01, 0.05, 0.1, 0.5)
#: The preset's resolution and range (ati_nano17_si50) for the quantised repeat.
QUANTUM, RANGE = 1.0 / 80.0, 70.0
LAWS = ("fat", "impedance", "adaptive_pid", "switched_stiffness")
LAW_LABELS = {"fat": "FAT", "impedance": "B0 impedance", "adaptive_pid": "B1 adaptive PID (reconstr.)",
              "switched_stiffness": "B2 switched stiffness (secondhand)"}
CASE_LABELS = {"4.1_ke40k": "4.1, k_e = 40 kN/m", "4.2.1_case1": "Case 1", "4.2.3_case3": "Case 3",
               "4.2.4_case4": "Case 4 (constant wall)"}
DEFAULT_DIR = Path("scenarios/baselines")


@dataclass(frozen=True)
class Variant:
    """One line of a figure: the base file's law plus overrides."""

    label: str
    law: str
    sets: tuple[str, ...] = ()


def _law_variants(laws=LAWS) -> tuple[Variant, ...]:
    return tuple(Variant(LAW_LABELS[law], law) for law in laws)


@dataclass(frozen=True)
class Block:
    """One sweep: ``cases`` x ``variants`` x the grid ``axes`` (dotted key -> values; None
    means the key is left out) x ``seeds`` replicates where the noise is on."""

    name: str
    title: str
    cases: tuple[str, ...]
    variants: tuple[Variant, ...]
    axes: tuple[tuple[str, tuple], ...]
    seeds: int = 1
    fixed: tuple[str, ...] = ()

    def grid(self) -> list[dict]:
        """Every point of the Cartesian grid of ``axes``, as {dotted key: value}."""
        keys = [k for k, _ in self.axes]
        return [dict(zip(keys, vals)) for vals in itertools.product(*(v for _, v in self.axes))]


_NOISE = (("sensor.noise", SIGMAS),)
_B1 = (Variant("B1 K_v adaptive (as reconstructed)", "adaptive_pid"),
       Variant("B1 K_v frozen at K_v(0) = 1e-5", "adaptive_pid", ("controller.adaptive_pid.beta1=0.0",)),
       Variant("B1 K_v clamped [0, 2e-5]", "adaptive_pid", ('controller.adaptive_pid.derivative="clamped"',)),
       Variant("B1 derivative off", "adaptive_pid", ('controller.adaptive_pid.derivative="off"',)),
       Variant("B1-model: eps_dot from k'_e x_dot", "adaptive_pid",
               ('controller.adaptive_pid.derivative_source="model"',)),
       Variant("B1-model, K_v frozen", "adaptive_pid",
               ('controller.adaptive_pid.derivative_source="model"', "controller.adaptive_pid.beta1=0.0")))

#: The study of docs/baselines.md (design note §10).
STUDY: tuple[Block, ...] = (
    Block("noise", "white sensor noise", ("4.1_ke40k", "4.2.1_case1"), _law_variants(), _NOISE, seeds=10),
    Block("noise_quantised", f"white noise, quantised at 1/80 N, range {RANGE:g} N (Nano17 SI-50)",
          ("4.1_ke40k", "4.2.1_case1"), _law_variants(), _NOISE, seeds=10,
          fixed=(f"sensor.quantum={QUANTUM!r}", f"sensor.range={RANGE!r}")),
    Block("preset", "the ati_nano17_si50 preset (1/80 N, 70 N, sigma = 1/80 N assumed)",
          ("4.1_ke40k", "4.2.1_case1"), _law_variants(), (("sensor.noise", (1.0 / 80.0,)),), seeds=10,
          fixed=('sensor.preset="ati_nano17_si50"',)),
    Block("b1_derivative", "B1 derivative: K_v adaptive, frozen, clamped, off, model-based", ("4.1_ke40k", "4.2.1_case1"),
          _B1, _NOISE, seeds=10),
    Block("delay", "sensor delay at sigma = 0", ("4.1_ke40k", "4.2.1_case1", "4.2.3_case3"), _law_variants(),
          (("sensor.delay_samples", (0, 1, 2)),)),
    Block("filter", "first-order sensor filter at sigma = 0", ("4.1_ke40k", "4.2.1_case1", "4.2.3_case3"),
          _law_variants(), (("sensor.cutoff_hz", (None, 300.0, 100.0)),)),
    Block("bias", "sensor bias 0.05 N at sigma = 0", ("4.1_ke40k", "4.2.1_case1"), _law_variants(),
          (("sensor.bias", (0.05,)),)),
    Block("constant_wall", "a constant wall (Case 4), where a model-based derivative is exact but for k'_e",
          ("4.2.4_case4",), _law_variants() + _B1[1:2] + _B1[-1:], (("sensor.noise", (0.0, 0.1)),), seeds=10),
    Block("stiff_wall", "an unexpectedly stiff wall (k'_e = 50 kN/m) at sigma = 0", ("4.1_ke40k",),
          _law_variants(), (("environment.k_e.offset", (40000.0, 60000.0, 100000.0, 150000.0)),)),
)


def seed_for(case: str, noise: float, replicate: int) -> int:
    """The common-random-numbers seed of (case, noise level, replicate)."""
    return zlib.crc32(f"{case}|{noise!r}|{replicate}".encode())


@dataclass(frozen=True)
class Point:
    """One run of the study."""

    block: str
    case: str
    variant: str
    law: str
    setting: tuple[tuple[str, object], ...]
    replicate: int
    seed: int | None
    sets: tuple[str, ...]

    @property
    def label(self) -> str:
        s = ",".join(f"{k}={v}" for k, v in self.setting)
        return f"{self.block}/{self.case}/{self.variant}/{s}/r{self.replicate}"


def plan(blocks: Iterable[Block] = STUDY, seeds: int | None = None) -> list[Point]:
    """Every run of ``blocks`` (``seeds`` replaces each block's replicate count)."""
    out = []
    for b in blocks:
        for case in b.cases:
            for v in b.variants:
                for g in b.grid():
                    noise = g.get("sensor.noise") or 0.0
                    reps = (seeds or b.seeds) if noise > 0 else 1
                    for r in range(reps):
                        sets = list(b.fixed) + list(v.sets)
                        sets += [f"{k}={val!r}" for k, val in g.items() if val is not None]
                        seed = seed_for(case, noise, r) if noise > 0 else None
                        if seed is not None:
                            sets.append(f"sensor.seed={seed}")
                        out.append(Point(b.name, case, v.label, v.law, tuple(g.items()), r, seed, tuple(sets)))
    return out


def fx_from_torques(columns: dict, l1: float, l2: float) -> np.ndarray:
    """The x actuator force F_in,x from the recorded torques: tau = J^T F_in, F_in = J^-T tau."""
    J11, J12, J21, J22 = jacobian(np.asarray(columns["q1"]), np.asarray(columns["q2"]), l1, l2, xp=np)
    t1, t2 = columns["tau1"], columns["tau2"]
    # J^T = [[J11, J21], [J12, J22]]; solve J^T F = tau for F_x
    det = J11 * J22 - J21 * J12
    return (J22 * t1 - J21 * t2) / det


def run_metrics(outcome, scenario) -> dict:
    """The study's figures of one run outcome (true force unless named 'measured')."""
    m = outcome.metrics
    row = {"status": outcome.status, "reason": m.get("reason") or "", "max_abs_ef": m.get("max_abs_ef"),
           "rms_ef": m.get("rms_ef"), "t_contact": m.get("t_contact"), "t_fail": m.get("t_fail"),
           "rms_ef_measured": None, "lost_contact": None, "chatter_fx": None, "noise_gain_fx": None,
           "kv_final": None, "switches": None, "false_latch": None}
    state = m.get("law_state") or {}
    row["kv_final"] = state.get("K_v")
    row["switches"] = state.get("switches")
    c = outcome.columns
    if c is not None and len(c["time"]):
        t = c["time"]
        con = c["contact"] > 0.5
        if con.any():
            # the latch fired on noise alone: the true force was not yet positive
            row["false_latch"] = bool(c["f_e"][int(np.argmax(con))] <= 0.0)
        win = (c["contact"] > 0.5) & (t >= scenario.run.t_eval - 5e-10)
        fin = win & np.isfinite(c["tau1"]) & np.isfinite(c["tau2"])
        if win.any():
            em = (c["f_m"] - c["f_d"])[win]
            row["rms_ef_measured"] = float(np.sqrt(np.mean(em * em)))
            row["lost_contact"] = float(np.mean(c["f_e"][win] <= 0.0))
        if fin.sum() > 2:
            k = scenario.controller.kinematics
            fx = fx_from_torques({n: c[n][fin] for n in ("q1", "q2", "tau1", "tau2")}, k.l1, k.l2)
            row["chatter_fx"] = float(np.sqrt(np.mean(np.diff(fx) ** 2)))
            # the instantaneous gain g from the sensor noise n(k) = f_m - f_e to F_in,x(k): n(k) is white
            # and F_x(k-1) depends on n(j < k) only, so cov(F_x(k) - F_x(k-1), n(k)) = g var(n); the
            # difference removes the slow deterministic part of F_x (the note's 0.74: the F_e of (57)
            # minus the proportional force feedback). Meaningful without filter or quantiser.
            n = (c["f_m"] - c["f_e"])[fin][1:]
            if np.var(n) > 0:
                row["noise_gain_fx"] = float(np.mean(np.diff(fx) * (n - n.mean())) / np.var(n))
    return row


FIELDS = ("block", "case", "variant", "law", "setting", "replicate", "seed", "status", "max_abs_ef", "rms_ef",
          "rms_ef_measured", "lost_contact", "chatter_fx", "noise_gain_fx", "kv_final", "switches", "false_latch",
          "t_contact", "t_fail", "reason")


def _stats(vals):
    vals = [v for v in vals if v is not None and math.isfinite(v)]
    if not vals:
        return None
    return {"mean": float(np.mean(vals)), "min": float(np.min(vals)), "max": float(np.max(vals))}


def aggregate(rows: list[dict]) -> list[dict]:
    """Per (block, case, variant, setting): mean/min/max over the seeds that ran to the end, and
    how many diverged."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["block"], r["case"], r["variant"], r["law"], r["setting"]), []).append(r)
    out = []
    for (block, case, variant, law, setting), rs in groups.items():
        ok = [r for r in rs if r["status"] == "complete"]
        agg = {"block": block, "case": case, "variant": variant, "law": law, "setting": setting,
               "n": len(rs), "n_diverged": sum(r["status"] == "diverged" for r in rs),
               "n_failed": sum(r["status"] not in ("complete", "diverged") for r in rs),
               "n_false_latch": sum(bool(r.get("false_latch")) for r in rs)}
        for key in ("max_abs_ef", "rms_ef", "rms_ef_measured", "lost_contact", "chatter_fx", "noise_gain_fx",
                    "kv_final"):
            agg[key] = _stats([r[key] for r in ok])
        agg["kv_final_all"] = _stats([r["kv_final"] for r in rs])
        out.append(agg)
    return out


# --------------------------------------------------------------------------- figures


def _value(setting: str, key: str):
    for part in setting.split(","):
        k, _, v = part.partition("=")
        if k == key:
            return None if v == "None" else float(v)
    return None


def _find(aggs, block, case=None):
    return [a for a in aggs if a["block"] == block and (case is None or a["case"] == case)]


def noise_figure(aggs: list[dict], block: str, path: str | Path, title: str = "") -> Path:
    """The note's §10 figure: rows = cases, columns = max |e_f| and RMS e_f against sigma, log-log,
    sigma = 0 at the left edge labelled "0", a min-max band per line, x at the top for diverged
    runs, dashed RMS = sigma (pure noise pass-through). Written to ``path``."""
    import matplotlib.pyplot as plt

    fig = noise_fig(aggs, block, title)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


#: Where sigma = 0 is drawn on the log axis of the noise figures.
SIGMA0_X = SIGMAS[1] / 4


def noise_fig(aggs: list[dict], block: str, title: str = ""):
    """The figure of :func:`noise_figure` as a matplotlib Figure (lines labelled by law)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [a for a in aggs if a["block"] == block]
    cases = list(dict.fromkeys(a["case"] for a in rows))
    variants = list(dict.fromkeys(a["variant"] for a in rows))
    fig, axes = plt.subplots(len(cases), 2, figsize=(11, 3.6 * len(cases)), squeeze=False)
    x0 = SIGMA0_X
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, case in enumerate(cases):
        for j, (key, name) in enumerate((("max_abs_ef", "max |e_f| [N]"), ("rms_ef", "RMS e_f [N]"))):
            ax = axes[i][j]
            top = 0.0
            for v_i, variant in enumerate(variants):
                pts = sorted((_value(a["setting"], "sensor.noise") or 0.0, a) for a in rows
                             if a["case"] == case and a["variant"] == variant)
                xs, mean, lo, hi, div = [], [], [], [], []
                for sigma, a in pts:
                    x = sigma if sigma > 0 else x0
                    if a[key] is not None:
                        xs.append(x); mean.append(a[key]["mean"]); lo.append(a[key]["min"]); hi.append(a[key]["max"])
                        top = max(top, a[key]["max"])
                    if a["n_diverged"] + a["n_failed"]:
                        div.append((x, a["n_diverged"] + a["n_failed"], a["n"]))
                col = colors[v_i % len(colors)]
                if xs:
                    ax.plot(xs, mean, "o-", color=col, label=variant, ms=4)
                    ax.fill_between(xs, lo, hi, color=col, alpha=0.18, lw=0)
                else:  # every run diverged: only the crosses, but a legend entry all the same
                    ax.plot([], [], "x", color=col, mew=2.5, label=f"{variant} (every run diverged)")
                for x, nd, n in div:
                    ax.plot([x], [1.0], marker="x", color=col, ms=10, mew=2.5, transform=ax.get_xaxis_transform(),
                            clip_on=False)
                    ax.annotate(f"{nd}/{n}", (x, 1.0), xycoords=("data", "axes fraction"), xytext=(4, -10 - 9 * v_i),
                                textcoords="offset points", color=col, fontsize=7)
            if key == "rms_ef":
                s = np.array(SIGMAS[1:])
                ax.plot(s, s, "k--", lw=1, label="RMS = sigma (noise passed through)")
            ax.set_xscale("log"); ax.set_yscale("log")
            ax.set_xticks([x0] + list(SIGMAS[1:]))
            ax.set_xticklabels(["0"] + [f"{s:g}" for s in SIGMAS[1:]])
            ax.set_xlim(x0 / 1.6, SIGMAS[-1] * 1.6)
            ax.set_xlabel("sensor noise sigma [N]")
            ax.set_ylabel(name)
            ax.set_title(f"{CASE_LABELS.get(case, case)}: {name.split(' [')[0]}")
            ax.grid(True, which="both", alpha=0.3)
    handles, labels = axes[0][1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle(title or f"{block}: force error on the true f_e, t >= 0.15 s; band = min-max over seeds; "
                 "x = runs diverged (count/seeds)", fontsize=10)
    fig.tight_layout(rect=(0, 0.07 if len(cases) < 3 else 0.05, 1, 1))
    return fig


def delay_figure(aggs: list[dict], path: str | Path) -> Path:
    """Save :func:`delay_fig` of ``aggs`` as ``path`` (PNG); returns the path."""
    import matplotlib.pyplot as plt

    fig = delay_fig(aggs)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def delay_fig(aggs: list[dict]):
    """max |e_f| against the sensor delay (left) and the filter cutoff (right), one row per case;
    a column only for a block that ran (``--only delay``: the delay column alone, no empty panel)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ran = {a["block"] for a in aggs}
    panels = [p for p in (
        ("delay", "sensor.delay_samples", (0.0, 1.0, 2.0), ("0", "1", "2"), "sensor delay [samples of 1 ms]"),
        ("filter", "sensor.cutoff_hz", (None, 300.0, 100.0), ("none", "300", "100"),
         "first-order filter cutoff [Hz]")) if p[0] in ran]
    cases = list(dict.fromkeys(a["case"] for a in aggs if a["block"] in ("delay", "filter")))
    fig, axes = plt.subplots(len(cases), len(panels), figsize=(5.5 * len(panels) + 0.5, 3.3 * len(cases)),
                             squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, case in enumerate(cases):
        for j, (block, key, ticks, labels, xlabel) in enumerate(panels):
            ax = axes[i][j]
            rows = _find(aggs, block, case)
            for v_i, variant in enumerate(dict.fromkeys(a["variant"] for a in rows)):
                col = colors[v_i % len(colors)]
                xs, ys = [], []
                for xi, tick in enumerate(ticks):
                    a = next((a for a in rows if a["variant"] == variant and _value(a["setting"], key) == tick), None)
                    if a is None:
                        continue
                    if a["n_diverged"] + a["n_failed"]:
                        ax.plot([xi + 0.04 * v_i], [1.0], marker="x", color=col, ms=10, mew=2.5,
                                transform=ax.get_xaxis_transform(), clip_on=False)
                    elif a["max_abs_ef"] is not None:
                        xs.append(xi + 0.04 * v_i); ys.append(a["max_abs_ef"]["mean"])
                        lost = a["lost_contact"]["mean"] if a["lost_contact"] else 0.0
                        if lost > 0:  # a bouncing limit cycle: a ring and the share of samples off the wall
                            ax.plot([xs[-1]], [ys[-1]], "o", ms=11, mfc="none", color=col)
                            ax.annotate(f"off {100 * lost:.0f}%", (xs[-1], ys[-1]), xytext=(-38, -4 - 8 * v_i),
                                        textcoords="offset points", color=col, fontsize=7)
                ax.plot(xs, ys, "o-", color=col, label=variant, ms=5)
            ax.axhline(0.1, color="k", ls=":", lw=1, label="0.1 N (the paper's claim)")
            ax.set_yscale("log")
            ax.set_xticks(range(len(ticks)))
            ax.set_xticklabels(labels)
            ax.set_xlabel(xlabel)
            ax.set_ylabel("max |e_f| [N]")
            ax.set_title(f"{CASE_LABELS.get(case, case)}")
            ax.grid(True, which="both", alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    what = " and ".join({"delay": "sensor delay", "filter": "filter"}[p[0]] for p in panels)
    fig.suptitle(f"sigma = 0: {what}; x at the top = diverged; ring = bouncing on the wall "
                 "(share of samples off the wall)", fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- tables


def _fmt(st, digits=3):
    return "-" if st is None else f"{st['mean']:.{digits}f}"


def _fmt_range(st, digits=3):
    if st is None:
        return "-"
    if st["min"] == st["max"]:
        return f"{st['mean']:.{digits}f}"
    return f"{st['mean']:.{digits}f} [{st['min']:.{digits}f}, {st['max']:.{digits}f}]"


def _cell(a, key="max_abs_ef", rng=False):
    if a is None:
        return "-"
    bad = a["n_diverged"] + a["n_failed"]
    if bad == a["n"]:
        return f"diverged {bad}/{a['n']}"
    text = (_fmt_range if rng else _fmt)(a[key])
    return text + (f" (div. {bad}/{a['n']})" if bad else "")


def tables_markdown(aggs: list[dict]) -> str:
    """The study's tables in Markdown (docs/baselines.md quotes them)."""
    L = []
    for block in ("noise", "noise_quantised", "preset", "b1_derivative", "constant_wall"):
        rows = _find(aggs, block)
        if not rows:
            continue
        b = next(x for x in STUDY if x.name == block)
        for case in dict.fromkeys(a["case"] for a in rows):
            L += [f"### {block}: {b.title}, {CASE_LABELS.get(case, case)}", "",
                  "max \\|e_f\\| / RMS e_f [N], mean [min, max] over seeds; chatter = per-sample RMS of "
                  "the change of F_in,x [N]; measured = RMS of f_m - f_d.", "",
                  "| law | sigma [N] | max \\|e_f\\| | RMS e_f | RMS measured | chatter F_x | dF_x/dn | final K_v |",
                  "|---|---|---|---|---|---|---|---|"]
            for a in sorted((a for a in rows if a["case"] == case),
                            key=lambda a: (a["variant"], _value(a["setting"], "sensor.noise") or 0.0)):
                kv = a["kv_final_all"]
                L.append(f"| {a['variant']} | {_value(a['setting'], 'sensor.noise') or 0:g} | "
                         f"{_cell(a, 'max_abs_ef', True)} | {_cell(a, 'rms_ef', True)} | {_cell(a, 'rms_ef_measured')} | "
                         f"{_cell(a, 'chatter_fx')} | {_cell(a, 'noise_gain_fx')} | "
                         f"{'-' if kv is None else format(kv['mean'], '.3g')} |")
            L.append("")
    for block, key, ticks in (("delay", "sensor.delay_samples", (0.0, 1.0, 2.0)),
                              ("filter", "sensor.cutoff_hz", (None, 300.0, 100.0)),
                              ("bias", "sensor.bias", (0.05,)),
                              ("stiff_wall", "environment.k_e.offset", (40000.0, 60000.0, 100000.0, 150000.0))):
        rows = _find(aggs, block)
        if not rows:
            continue
        b = next(x for x in STUDY if x.name == block)
        L += [f"### {block}: {b.title}", "", "max \\|e_f\\| / RMS e_f [N] on the true force; (lost x %): the share "
              "of the evaluated samples with the finger off the wall (f_e <= 0), a limit cycle of bouncing.", "",
              "| case | law | " + " | ".join(f"{key.split('.')[-1 if block != 'stiff_wall' else 1]} = "
                                         f"{'none' if t is None else f'{t:g}'}" for t in ticks)
              + " |", "|---|---|" + "---|" * len(ticks)]
        for case in dict.fromkeys(a["case"] for a in rows):
            for variant in dict.fromkeys(a["variant"] for a in rows if a["case"] == case):
                cells = []
                for t in ticks:
                    a = next((a for a in rows if a["case"] == case and a["variant"] == variant
                              and _value(a["setting"], key) == t), None)
                    if a is None:
                        cells.append("-")
                    elif a["max_abs_ef"] is None or a["n_diverged"]:
                        cells.append(_cell(a))
                    else:
                        lost = a["lost_contact"]["mean"] if a["lost_contact"] else 0.0
                        cells.append(f"{_fmt(a['max_abs_ef'])} / {_fmt(a['rms_ef'])}"
                                     + (f" (lost {100 * lost:.0f} %)" if lost > 0 else ""))
                L.append(f"| {CASE_LABELS.get(case, case)} | {variant} | " + " | ".join(cells) + " |")
        L.append("")
    return "\n".join(L)


# --------------------------------------------------------------------------- driver


def _load_base(directory: Path, case: str, law: str):
    from ..data import resolve_scenario_path
    from ..scenario.schema import load_scenario

    path = resolve_scenario_path(directory / f"{case}__{law}.toml")  # shipped ones from any folder
    if not path.is_file():
        raise FileNotFoundError(f"{path}: missing base scenario of case {case!r}, law {law!r}")
    return path, load_scenario(path)


def run_study(directory: str | Path = DEFAULT_DIR, out: str | Path = "baselines", *, blocks=None,
              seeds: int | None = None, jobs: int | None = None, scheduler: str | None = None,
              stream: TextIO | None = None) -> Outcome:
    """Run the study and write OUT/ on the study driver (`fatcosim.studies.driver.drive`);
    ``blocks``: names of :data:`STUDY` to run (default all); ``seeds`` replicates per setting.

    Returns the `Outcome`: ``failed`` the runs that failed or were lost (diverged runs are
    results, not failures), ``complete`` as ``summary.json`` says, ``signum`` after SIGINT /
    SIGTERM (`fatcosim.engine.interrupt.StopSignals`, recorded from the start: the runs in
    progress end ``interrupted``, what finished is written). Raises `StudyInputError` for bad
    input or an ``out`` fatcosim may not replace (it must be absent, empty or a baselines folder
    it wrote, every file listed in its marker), `WriteFailed` when writing failed (a full disk:
    one line, no summary.json).
    """
    from .driver import drive
    return drive(_BaselineStudy(Path(directory), Path(out), blocks, seeds), out, jobs=jobs,
                 scheduler=scheduler, stream=stream)


class _BaselineStudy(Study):
    """The baseline study as the driver runs it: the specs of :func:`plan`, ``runs.csv`` row by
    row, the figures, ``baselines.md`` and ``summary.json`` (last)."""

    kind, what, lost_suffix, not_written = ("baselines", "the study", "; the study is incomplete",
                                            "no summary.json written")

    def __init__(self, directory: Path, out: Path, blocks, seeds) -> None:
        self.directory, self.out, self.blocks, self.seeds = directory, out, blocks, seeds
        self.rows: list[dict] = []
        self._fh = None

    def check(self, stream) -> list:
        from ..engine.tasks import RunSpec
        from ..scenario.schema import ScenarioError, load_scenario

        blocks = self.blocks
        self.chosen = [b for b in STUDY if blocks is None or b.name in blocks]
        if blocks is not None:
            unknown = set(blocks) - {b.name for b in STUDY}
            if unknown:
                raise StudyInputError(f"unknown block(s) {', '.join(sorted(unknown))}; known: "
                                      f"{', '.join(b.name for b in STUDY)}")
        specs, self.by_label = [], {}
        try:
            for p in plan(self.chosen, self.seeds):
                path, _ = _load_base(self.directory, p.case, p.law)
                s = load_scenario(path, p.sets)
                specs.append(RunSpec(s, label=p.label, keep_samples=True))
                self.by_label[p.label] = (p, s)
        except (FileNotFoundError, ScenarioError) as exc:
            raise StudyInputError(str(exc)) from None
        self.n_specs = len(specs)
        return specs

    def begin(self, owned, stream) -> None:
        # every file the study writes, listed before any is written (a listed file not written is fine)
        owned.claim("runs.csv", "baselines.md", "summary.json", "summary.json.tmp", "noise_sweep.png",
                    "noise_sweep_quantised.png", "b1_derivative.png", "delay_filter.png")
        self.t0, self.stream = time.perf_counter(), stream
        print(f"fatcosim baselines: {self.n_specs} runs ({', '.join(b.name for b in self.chosen)}) -> {self.out}/",
              file=stream, flush=True)
        self._fh = open(self.out / "runs.csv", "w", newline="")

    def started(self, engine) -> None:
        self._writer = csv.DictWriter(self._fh, FIELDS)
        self._writer.writeheader()

    def progress(self, done: int, total: int) -> None:
        if done % 25 == 0 or done == total:
            el = time.perf_counter() - self.t0
            print(f"[{done}/{total}] {el:.0f} s elapsed, ~{el / done * (total - done):.0f} s left",
                  file=self.stream, flush=True)

    def record(self, outcome) -> None:
        p, s = self.by_label[outcome.label]
        row = {"block": p.block, "case": p.case, "variant": p.variant, "law": p.law,
               "setting": ",".join(f"{k}={v}" for k, v in p.setting), "replicate": p.replicate,
               "seed": p.seed, **run_metrics(outcome, s)}
        self.rows.append(row)
        self._writer.writerow(row)
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()

    def write_failed(self) -> None:
        (self.out / "summary.json.tmp").unlink(missing_ok=True)

    def finish(self, done, stream) -> Outcome:
        out, rows, stop, t0, info = self.out, self.rows, done.stop, self.t0, done.engine_info
        if done.interrupted:
            print(f"{stop.name}: writing what the {len(rows)} finished runs give", file=stream)
        aggs = aggregate(rows)
        figures = []
        names = {r["block"] for r in rows}
        for block, fname in (("noise", "noise_sweep.png"), ("noise_quantised", "noise_sweep_quantised.png"),
                             ("b1_derivative", "b1_derivative.png")):
            if block in names:
                figures.append(noise_figure(aggs, block, out / fname).name)
        if names & {"delay", "filter"}:
            figures.append(delay_figure(aggs, out / "delay_filter.png").name)
        n_failed = sum(r["status"] not in ("complete", "diverged") for r in rows)
        n_false = sum(bool(r.get("false_latch")) for r in rows)
        md = ["# Baseline study: tables", "",
              f"{len(rows)} runs in {time.perf_counter() - t0:.0f} s on {info.get('engine')}; scenarios from "
              f"`{self.directory}`. See docs/baselines.md for what the laws are and what the numbers say.", "",
              f"Contact latches fired on noise alone (true f_e <= 0 at the latch): {n_false} of {len(rows)} runs.", ""]
        md += [f"![{f}]({f})" for f in figures] + ["", tables_markdown(aggs)]
        (out / "baselines.md").write_text("\n".join(md) + "\n")
        summary = {"complete": not done.interrupted and not done.n_lost and len(rows) == self.n_specs,
                   "runs": len(rows), "planned": self.n_specs, "lost": done.n_lost, "interrupted_by": stop.name,
                   "failed": n_failed, "false_latches": n_false, "engine": info, "scenarios": str(self.directory),
                   "blocks": [b.name for b in self.chosen], "figures": figures, "aggregates": aggs,
                   "wall_s": time.perf_counter() - t0}
        # last: its "complete" flag says the folder is whole
        write_atomic(out / "summary.json", json.dumps(summary, indent=1, default=str) + "\n",
                     out / "summary.json.tmp")
        print(f"wrote {out}/baselines.md, {len(figures)} figures, runs.csv ({len(rows)} runs, {n_failed} failed)",
              file=stream)
        return Outcome(out, self.n_specs, len(rows), n_failed, done.n_lost, complete=summary["complete"])


# --------------------------------------------------------------------------- report section


def baseline_section(scenarios, results: dict) -> list[str]:
    """Markdown lines of a baseline comparison for ``fatcosim report``: one row per base case
    (the scenario name before ``__``), one column per law; [] when every scenario is plain FAT
    with the perfect sensor."""
    from ..control.laws import LAW_SOURCES

    if all(s.controller.law == "fat" and s.sensor.perfect for s in scenarios):
        return []
    table: dict[str, dict[str, str]] = {}
    laws = []
    for s in scenarios:
        case = s.name.split("__")[0]
        law = s.controller.law if s.sensor.perfect else f"{s.controller.law} (sensor)"
        if law not in laws:
            laws.append(law)
        m = results[s.name]["metrics"]
        if not m.get("stable"):
            cell = "diverged" if m.get("t_fail") is not None else "failed"
        elif m.get("max_abs_ef") is None:
            cell = "-"
        else:
            cell = f"{m['max_abs_ef']:.3f} / {m['rms_ef']:.3f}"
        table.setdefault(case, {})[law] = cell
    order = list(LAW_SOURCES)
    laws.sort(key=lambda x: (order.index(x.split(" ")[0]), x))
    L = ["## Baseline comparison", "",
         "max \\|e_f\\| / RMS e_f [N] over t >= t_eval, on the true f_e, same plant, references, 1 ms sampling "
         "and inner law (57)-(58) for every law (docs/baselines.md). The laws:", ""]
    L += [f"- `{law}`: {LAW_SOURCES[law]}" for law in LAW_SOURCES if any(x.split(' ')[0] == law for x in laws)]
    L += ["", "| case | " + " | ".join(laws) + " |", "|---|" + "---|" * len(laws)]
    for case, cells in table.items():
        L.append(f"| `{case}` | " + " | ".join(cells.get(law, "-") for law in laws) + " |")
    L.append("")
    return L
