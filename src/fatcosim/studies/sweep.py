"""``fatcosim sweep``: one scenario set over a grid or a sample of parameter values.

Points come from a full factorial of ``--grid KEY=V1,V2,...`` axes (``--with``
ties a further key to the preceding axis, value for value), or from ``--samples
N`` seeded uniform-random or Latin-hypercube draws over ``--random
KEY=LO:HI[:log]`` ranges. Every point is run for every scenario given, as tasks
on the engine (:mod:`fatcosim.engine.tasks`). Output, in ``DIR``:

- ``sweep.csv``: one row per (point, scenario): the point index, the swept keys,
  the scenario, its status and every scalar metric;
- ``sweep.json``: the command, the points, the engine, ``complete``; written last;
- ``sweep.png``: the metrics against the swept key (a line per scenario), a heat
  map per scenario for two grid axes, or a panel per key for samples;
- ``traces_<scenario>.png`` (``--keep-traces``, one axis): e_f of every point, as the
  paper's Fig. 4;
- ``runs/<point>/<scenario>/`` only with ``--keep-traces`` (result.csv, metrics.json)
  or ``--member-plots`` (also force.png, position.png).

Each file is listed in ``DIR/.fatcosim-owner.json`` before it is written; a new sweep
empties only a sweep folder fatcosim wrote (`fatcosim.engine.outdir.OwnedFolder`). A crash,
SIGINT / SIGTERM or a lost scheduler leaves ``sweep.partial.csv`` and no ``sweep.json``, a full
disk no ``sweep.json``: never a folder that looks complete. See ``docs/tuning.md``.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import time
from pathlib import Path
from typing import Any, Sequence, TextIO

import numpy as np

from ..atomic import replacing
from .driver import BuildFailed, Outcome, Study, StudyInputError
from .space import SpaceError, count_values, parse_grid, parse_range, unit_samples

__all__ = ["SweepError", "MAX_POINTS", "count_points", "plan_points", "load_specs", "metric_row", "run_sweep", "scalar_metrics"]



class SweepError(ValueError):
    """Bad input for a sweep or a tune (one line, exit status 2)."""


#: The most points a sweep plans unless asked for more (``--max-points N``): each point is a
#: scenario load and a run per file, so 100,000 points are hours of runs and about 1 GB of plan.
MAX_POINTS = 100_000


def count_points(axis_sizes: Sequence[int], samples: int | None = None) -> int:
    """The number of points of a sweep: the product of the grid axes' sizes, times ``samples``
    when given (every sample at every grid point); counted, never built."""
    return math.prod(axis_sizes) * (int(samples) if samples else 1)


def plan_points(grids: Sequence[str] = (), withs: Sequence[tuple[int, str]] = (),
                randoms: Sequence[str] = (), samples: int | None = None, seed: int = 0,
                method: str = "lhs", max_points: int | None = None
                ) -> tuple[list[dict[str, Any]], list[list[str]]]:
    """The sweep's points and its axes.

    Parameters
    ----------
    grids : sequence of str
        ``KEY=V1,V2,...`` axes; the points are their full factorial.
    withs : sequence of (int, str)
        ``(axis, "KEY=V1,V2,...")``: a key that varies together with grid axis ``axis``
        (same number of values).
    randoms : sequence of str
        ``KEY=LO:HI[:log]`` ranges, sampled ``samples`` times with ``seed``.
    method : str
        ``"lhs"`` (Latin hypercube, default) or ``"random"``.
    max_points : int or None
        More points than this (default `MAX_POINTS`), counted from the arguments before any
        value is parsed or any point built, is a `SweepError`.

    Returns
    -------
    points : list of dict
        Dotted key -> value, one dict per point.
    axes : list of list of str
        The keys of each axis (a grid axis with its ``--with`` keys; each random key alone).
    """
    max_points = MAX_POINTS if max_points is None else int(max_points)
    if samples is not None and int(samples) < 1:
        raise SweepError(f"--samples must be >= 1, got {samples}")
    sizes = [count_values(g) for g in grids]
    n = count_points(sizes, samples if randoms else None)
    if n > max_points:
        made = " x ".join([f"{g.partition('=')[0].strip()} ({k:,} values)" for g, k in zip(grids, sizes)]
                          + ([f"{int(samples):,} samples"] if randoms and samples else []))
        raise SweepError(f"{n:,} points ({made}), more than the limit of {max_points:,} (hours of runs, "
                         "and every point is held in memory); give --max-points N to plan them anyway")
    try:
        axes_vals = [parse_grid(g) for g in grids]
        linked: dict[int, list[tuple[str, list]]] = {}
        for axis, text in withs:
            key, vals = parse_grid(text, "--with")
            if axis < 0 or axis >= len(axes_vals):
                raise SpaceError(f"--with {text!r}: must follow a --grid")
            if len(vals) != len(axes_vals[axis][1]):
                raise SpaceError(f"--with {text!r}: {len(vals)} values, but the --grid of "
                                 f"{axes_vals[axis][0]} has {len(axes_vals[axis][1])}")
            linked.setdefault(axis, []).append((key, vals))
        ranges = [parse_range(r, "--random") for r in randoms]
    except SpaceError as exc:
        raise SweepError(str(exc)) from None
    keys = [k for k, _ in axes_vals] + [k for v in linked.values() for k, _ in v] + [r.key for r in ranges]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise SweepError(f"key swept twice: {', '.join(sorted(dup))}")
    if ranges and not samples:
        raise SweepError("--random needs --samples N")
    if samples and not ranges:
        raise SweepError("--samples needs at least one --random KEY=LO:HI[:log]")
    if not axes_vals and not ranges:
        raise SweepError("nothing to sweep: give --grid KEY=V1,V2,... or --random KEY=LO:HI with --samples N")
    grid_points: list[dict[str, Any]] = [{}]
    if axes_vals:
        grid_points = []
        for combo in itertools.product(*(range(len(v)) for _, v in axes_vals)):
            p = {}
            for axis, i in enumerate(combo):
                p[axes_vals[axis][0]] = axes_vals[axis][1][i]
                for key, vals in linked.get(axis, ()):
                    p[key] = vals[i]
            grid_points.append(p)
    points = grid_points
    if ranges:
        try:
            u = unit_samples(int(samples), len(ranges), seed, method)
        except SpaceError as exc:
            raise SweepError(str(exc)) from None
        points = [dict(g, **{r.key: r.value(x) for r, x in zip(ranges, row)})
                  for g in grid_points for row in u]
    axes = [[k] + [kk for kk, _ in linked.get(i, ())] for i, (k, _) in enumerate(axes_vals)]
    axes += [[r.key] for r in ranges]
    return points, axes


def load_specs(files: Sequence[str | Path], base_sets: Sequence[str], points: Sequence[dict[str, Any]],
               keep_samples: bool, fmu: str | Path | None = None):
    """Every (point, scenario) as a RunSpec, all validated before anything runs.

    Labels are ``"<point index>/<scenario name>"``. Raises SweepError with the
    loader's one-line message for the first bad file or point.
    """
    from ..engine.tasks import RunSpec
    from ..scenario.overlay import format_set
    from ..scenario.schema import ScenarioError, load_scenario

    specs, names = [], {}
    extra = [f"plant.fmu={fmu}"] if fmu else []
    for f in files:
        try:
            s = load_scenario(f, list(base_sets) + extra)
        except ScenarioError as exc:
            raise SweepError(str(exc)) from None
        if s.name in names:
            raise SweepError(f"{f}: scenario name {s.name!r} is also the name in {names[s.name]}; names must differ")
        names[s.name] = f
    for i, p in enumerate(points):
        sets = [format_set(k, v) for k, v in p.items()]
        for f in files:
            try:
                s = load_scenario(f, list(base_sets) + extra + sets)
            except ScenarioError as exc:
                raise SweepError(f"point {i} ({', '.join(sets)}): {exc}") from None
            specs.append(RunSpec(s, f"{i}/{s.name}", keep_samples))
    return specs


def scalar_metrics(metrics: dict) -> dict[str, Any]:
    """The metrics that fit a CSV cell (numbers, strings, booleans, None)."""
    return {k: v for k, v in metrics.items() if v is None or isinstance(v, (int, float, str, bool))}


def metric_row(metrics: dict, names: Sequence[str]) -> list[Any]:
    """The CSV cells of ``names`` (empty for None, repr for floats so they read back exactly)."""
    out = []
    for n in names:
        v = metrics.get(n)
        out.append("" if v is None else (repr(v) if isinstance(v, float) else v))
    return out


def _replace_with(path: Path, write) -> None:
    """``write(tmp)`` into ``path``'s temporary name (``.tmp``), then rename it into place; on an
    error the temporary file is removed (a full disk leaves no half-written file behind)."""
    with replacing(path, path.with_name(path.name + ".tmp")) as tmp:
        write(tmp)


def _write_csv(path: Path, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    def write(tmp):
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)
    _replace_with(path, write)


def _write_json(path: Path, data: dict) -> None:
    from ..engine.results import _jsonable
    _replace_with(path, lambda tmp: tmp.write_text(json.dumps(_jsonable(data), indent=2) + "\n"))


def _numeric(v) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def _text_colour(im, value: float) -> str:
    """Black or white, whichever stands out on the heat map's cell colour of ``value`` (its
    relative luminance, sRGB weights, against 0.5)."""
    r, g, b, _ = im.cmap(im.norm(value))
    return "k" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.5 else "w"


def sweep_figure(rows: list[dict], axes: list[list[str]], scenarios: list[str], metric: str = "max_abs_ef",
                 sampled: bool = False):
    """The sweep's figure: lines against one axis, heat maps for two grid axes, panels otherwise
    (``sampled``: the points are random samples, never a heat map)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    from .plots import place_axes

    label = {"max_abs_ef": "max |e_f| [N]", "rms_ef": "RMS e_f [N]"}
    ok = [r for r in rows if r["status"] == "complete" and _numeric(r.get(metric)) is not None]
    if len(axes) == 1 and all(_numeric(r["point"][axes[0][0]]) is not None for r in rows):
        key = axes[0][0]
        fig = Figure(figsize=(8, 6.5))  # margins computed by plots.place_axes below (one render)
        FigureCanvasAgg(fig)
        panels = fig.subplots(2, 1, sharex=True)
        xs = [float(r["point"][key]) for r in rows]
        logx = min(xs) > 0 and max(xs) / min(xs) > 20
        for ax, m in zip(panels, ("max_abs_ef", "rms_ef")):
            for i, name in enumerate(scenarios):
                mine = sorted((float(r["point"][key]), r) for r in rows if r["scenario"] == name)
                good = [(x, r[m]) for x, r in mine if r["status"] == "complete" and _numeric(r.get(m)) is not None]
                bad = [x for x, r in mine if r["status"] != "complete"]
                if good:
                    ax.plot(*zip(*good), "o-", color=f"C{i % 10}", label=name)
                if bad:
                    ax.plot(bad, [1.0] * len(bad), "x", color=f"C{i % 10}", markersize=9,
                            transform=ax.get_xaxis_transform(),
                            label=f"{name}: {len(bad)} failed (top edge)")
            ax.set_ylabel(label[m])
            vals = [r[m] for r in ok if _numeric(r.get(m)) and r[m] > 0]
            if vals and max(vals) / min(vals) > 30:
                ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.4)
            if logx:
                ax.set_xscale("log")
        if panels[0].get_legend_handles_labels()[0]:  # no point of any scenario came back: no legend
            panels[0].legend(fontsize="small", loc="best")
        panels[-1].set_xlabel(" = ".join(axes[0]) if len(axes[0]) == 1 else f"{key} (with {', '.join(axes[0][1:])})")
        place_axes(fig)
        return fig
    if len(axes) == 2 and not sampled and all(_numeric(r["point"][a[0]]) is not None for r in rows for a in axes):
        kx, ky = axes[0][0], axes[1][0]
        xv = sorted({float(r["point"][kx]) for r in rows})
        yv = sorted({float(r["point"][ky]) for r in rows})
        n = len(scenarios)
        fig = Figure(figsize=(6.5 * min(n, 3), 5 * math.ceil(n / 3)), layout="constrained")
        FigureCanvasAgg(fig)
        grid = fig.subplots(math.ceil(n / 3), min(n, 3), squeeze=False)
        vals = [r[metric] for r in ok if r[metric] > 0]
        norm = LogNorm(min(vals), max(vals)) if vals and max(vals) / min(vals) > 10 else None
        for ax in grid.flat[n:]:
            ax.set_visible(False)
        for ax, name in zip(grid.flat, scenarios):
            z = np.full((len(yv), len(xv)), np.nan)
            cells = []
            for r in rows:
                if r["scenario"] != name:
                    continue
                j, i = xv.index(float(r["point"][kx])), yv.index(float(r["point"][ky]))
                v = _numeric(r.get(metric)) if r["status"] == "complete" else None
                z[i, j] = v if v is not None else np.nan
                cells.append((j, i, v, r["status"]))
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis", norm=norm,
                           vmin=None if norm else (min(vals) if vals else None),
                           vmax=None if norm else (max(vals) if vals else None))
            for j, i, v, status in cells:  # dark text on light cells, light on dark (failed: red on blank)
                ax.text(j, i, f"{v:.3g}" if v is not None else status, ha="center", va="center",
                        fontsize="x-small", color=_text_colour(im, v) if v is not None else "r")
            ax.set_xticks(range(len(xv)), [f"{v:g}" for v in xv], rotation=45, fontsize="small")
            ax.set_yticks(range(len(yv)), [f"{v:g}" for v in yv], fontsize="small")
            ax.set_xlabel(kx)
            ax.set_ylabel(ky)
            ax.set_title(name, fontsize="small")
            fig.colorbar(im, ax=ax, label=label.get(metric, metric) + " (blank: failed)")
        return fig
    keys = [a[0] for a in axes]
    fig = Figure(figsize=(4.2 * min(len(keys), 3), 3.6 * math.ceil(len(keys) / 3)), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(math.ceil(len(keys) / 3), min(len(keys), 3), squeeze=False)
    for ax in grid.flat[len(keys):]:
        ax.set_visible(False)
    for ax, key in zip(grid.flat, keys):
        for i, name in enumerate(scenarios):
            pts = [(r["point"][key], r[metric]) for r in ok if r["scenario"] == name
                   and _numeric(r["point"][key]) is not None]
            if pts:
                ax.plot(*zip(*pts), "o", color=f"C{i % 10}", markersize=3, label=name)
            bad = [r["point"][key] for r in rows if r["scenario"] == name and r["status"] != "complete"
                   and _numeric(r["point"][key]) is not None]
            if bad:
                ax.plot(bad, [1.0] * len(bad), "x", color=f"C{i % 10}", transform=ax.get_xaxis_transform())
        xs = [_numeric(r["point"][key]) for r in rows]
        if all(x is not None and x > 0 for x in xs) and max(xs) / min(xs) > 20:
            from matplotlib.ticker import NullFormatter
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())  # no crowded minor labels
        if ok and max(r[metric] for r in ok) / max(1e-12, min(r[metric] for r in ok)) > 30:
            ax.set_yscale("log")
        ax.set_xlabel(key, fontsize="small")
        ax.set_ylabel(label.get(metric, metric))
        ax.grid(True, alpha=0.4)
    grid.flat[0].legend(fontsize="x-small")
    return fig


def run_sweep(files: Sequence[str | Path], out: str | Path, *, grids: Sequence[str] = (),
              withs: Sequence[tuple[int, str]] = (), randoms: Sequence[str] = (),
              samples: int | None = None, seed: int = 0, method: str = "lhs", sets: Sequence[str] = (),
              jobs: int | None = None, scheduler: str | None = None, keep_traces: bool = False,
              member_plots: bool = False, fmu: str | Path | None = None, command: str = "",
              stream: TextIO | None = None, max_points: int | None = None) -> Outcome:
    """Run a sweep and write its folder (see the module docstring), on the study driver
    (`fatcosim.studies.driver.drive`); more than ``max_points`` points (counted before any is
    built) is bad input.

    SIGINT and SIGTERM are recorded from the start, never fatal
    (`fatcosim.engine.interrupt.StopSignals`): the runs in progress end ``interrupted`` with
    their samples, no further run starts, what finished is written, and the outcome carries
    the signal however late it came.

    Returns
    -------
    Outcome
        ``failed`` the members that did not complete (diverged, failed; all rows are written);
        after SIGINT / SIGTERM (``signum``) or runs the engine lost (``lost``) ``complete`` is
        False: ``sweep.partial.csv`` holds the rows done (the runs in progress
        ``interrupted``), no ``sweep.json``.

    Raises
    ------
    StudyInputError
        Bad input (nothing run); an ``out`` that is not absent, empty or a sweep folder
        fatcosim wrote (every file listed in its marker).
    BuildFailed
        The plant FMU could not be built.
    WriteFailed
        Writing failed (a full disk): one line, no sweep.json.
    """
    from .driver import drive
    study = _SweepStudy(files, Path(out), dict(grids=grids, withs=withs, randoms=randoms, samples=samples,
                                               seed=seed, method=method, sets=sets, keep_traces=keep_traces,
                                               member_plots=member_plots, fmu=fmu, command=command,
                                               max_points=max_points))
    return drive(study, out, jobs=jobs, scheduler=scheduler, stream=stream)


class _SweepStudy(Study):
    """A sweep as the driver runs it: the specs of every (point, file), a row per outcome (and
    a member folder with ``--keep-traces`` / ``--member-plots``), then ``sweep.csv``, the
    figures and ``sweep.json`` (last), or ``sweep.partial.csv`` alone after a signal or lost runs."""

    kind, what, not_written = "sweep", "the sweep", "no sweep.json written"

    def __init__(self, files, out: Path, options: dict) -> None:
        self.files, self.out, self.o = files, out, options
        self.rows: list[dict] = []
        self.metric_names: list[str] = []
        self._last = 0.0

    def check(self, stream) -> list:
        o = self.o
        self.t0, self.stream = time.perf_counter(), stream
        try:
            if not self.files:
                raise SweepError("no scenario files given")
            points, self.axes = plan_points(o["grids"], o["withs"], o["randoms"], o["samples"], o["seed"],
                                            o["method"], o["max_points"])
            if len(points) > 1000:  # loading them takes a while: say so
                print(f"fatcosim sweep: {len(points):,} points x {len(self.files)} file(s); loading them",
                      file=stream, flush=True)
            specs = load_specs(self.files, o["sets"], points, keep_samples=o["keep_traces"] or o["member_plots"],
                               fmu=o["fmu"])
        except SweepError as exc:
            raise StudyInputError(str(exc)) from None
        default_fmu = None
        if any(s.scenario.plant.fmu is None for s in specs):
            from ..plant.build import ensure_fmu_or_report
            default_fmu = ensure_fmu_or_report(stream)
            if default_fmu is None:
                raise BuildFailed()
        # each distinct plant set-up against its FMU (contract, parameters within the FMU's declared
        # min/max) before anything runs, as `fatcosim run` does
        from ..engine.batch import check_plants
        problem = check_plants([s.scenario for s in specs], [s.scenario.plant.fmu or default_fmu for s in specs])
        if problem:
            raise StudyInputError(problem)
        self.points, self.specs = points, specs
        self.by_label = {s.key: (i, s) for i, s in enumerate(specs)}
        return specs

    def begin(self, owned, stream) -> None:
        self.owned = owned
        self.scen_names = list(dict.fromkeys(s.scenario.name for s in self.specs))
        print(f"fatcosim sweep: {len(self.points)} point(s) x {len(self.scen_names)} scenario(s) = "
              f"{len(self.specs)} run(s) -> {self.out}/", file=stream, flush=True)

    def progress(self, done: int, n: int) -> None:
        now = time.perf_counter()
        if done == n or now - self._last > 2.0:
            self._last = now
            el = now - self.t0
            print(f"[{done}/{n}] {el:.1f} s, {done / el:.1f} runs/s", file=self.stream, flush=True)

    def record(self, o) -> None:
        i, spec = self.by_label[o.label]
        point_index = int(o.label.split("/", 1)[0])
        m = scalar_metrics(o.metrics)
        for k in m:
            if k not in self.metric_names and k not in ("scenario", "status"):
                self.metric_names.append(k)
        self.rows.append({"index": point_index, "point": self.points[point_index], "scenario": spec.scenario.name,
                          "status": o.status, **m, "_order": i})
        if (self.o["keep_traces"] or self.o["member_plots"]) and o.columns is not None:
            _save_member(o, spec, self.owned, f"runs/{point_index}", self.o["member_plots"])

    def finish(self, done, stream) -> Outcome:
        o, owned, out, rows, stop = self.o, self.owned, self.out, self.rows, done.stop
        keys, total, metric_names = list(self.points[0]), len(self.specs), self.metric_names
        rows.sort(key=lambda r: r["_order"])
        header = ["point", *keys, "scenario", "status", *metric_names]

        def cells(r):
            from ..scenario.overlay import toml_value
            pv = [(repr(v) if isinstance(v, float) else (toml_value(v) if isinstance(v, list) else v))
                  for v in (r["point"][k] for k in keys)]
            return [r["index"], *pv, r["scenario"], r["status"], *metric_row(r, metric_names)]

        if done.interrupted or done.n_lost:
            _write_csv(owned.path("sweep.partial.csv", ".tmp"), header, [cells(r) for r in rows])
            print(f"{stop.name + ': ' if done.interrupted else ''}{len(rows) - done.n_lost} of {total} run(s) "
                  f"finished, in {out / 'sweep.partial.csv'}; no sweep.json written", file=stream)
            return Outcome(out, total, len(rows), sum(r["status"] != "complete" for r in rows), done.n_lost,
                           complete=False)
        _write_csv(owned.path("sweep.csv", ".tmp"), header, [cells(r) for r in rows])
        figures = []
        try:
            from .plots import save
            save(sweep_figure(rows, self.axes, self.scen_names, sampled=bool(o["randoms"])), owned.path("sweep.png"))
            figures.append("sweep.png")
            if o["keep_traces"] or o["member_plots"]:
                figures += _trace_figures(owned, rows, self.axes, self.scen_names, self.specs)
        except Exception as exc:  # a figure must not cost the sweep
            print(f"warning: sweep figure left out: {type(exc).__name__}: {exc}", file=stream)
        n_bad = sum(1 for r in rows if r["status"] != "complete")
        wall = time.perf_counter() - self.t0
        randoms = o["randoms"]
        _write_json(owned.path("sweep.json", ".tmp"), {
            "command": o["command"], "files": [str(f) for f in self.files], "sets": list(o["sets"]),
            "axes": self.axes, "grids": list(o["grids"]), "with": [t for _, t in o["withs"]],
            "random": list(randoms), "samples": o["samples"], "seed": o["seed"],
            "method": o["method"] if randoms else None, "points": self.points, "runs": total,
            "failed": n_bad, "wall_s": wall, "runs_per_s": total / wall if wall > 0 else None,
            "engine": done.engine_info, "figures": figures, "complete": True})
        print(f"wrote {out / 'sweep.csv'} ({total} runs, {n_bad} not complete) in {wall:.1f} s", file=stream)
        return Outcome(out, total, len(rows), n_bad, done.n_lost)


def _save_member(outcome, spec, owned, root: str, plots: bool) -> None:
    """A member's folder ``root/<name>/`` in the sweep folder, each file claimed in its marker first
    (the sweep folder is complete only with sweep.json, so the member folder is not staged)."""
    from ..engine.results import finish_run, run_files, write_csv
    rel = f"{root}/{spec.scenario.name}"
    owned.claim(*(f"{rel}/{f}" for f in run_files()))
    folder = owned.folder / rel
    folder.mkdir(parents=True, exist_ok=True)
    write_csv(folder / "result.csv", outcome.columns, every=spec.scenario.run.output_every)
    from .plots import run_figures
    finish_run(folder, spec.scenario, outcome.metrics, outcome.log, columns=outcome.columns,
               plots=run_figures if plots else None)


def _trace_figures(owned, rows, axes, scen_names, specs) -> list[str]:
    """With kept traces and one axis: e_f of every point per scenario (like the paper's Fig. 4)."""
    if len(axes) != 1:
        return []
    from ..engine.results import read_csv
    from .plots import overlay_figure, save

    out = owned.folder
    key = axes[0][0]
    t_eval = {s.scenario.name: s.scenario.run.t_eval for s in specs}
    names = []
    for name in scen_names:
        runs = []
        for r in sorted((r for r in rows if r["scenario"] == name), key=lambda r: r["index"]):
            csv_path = out / "runs" / str(r["index"]) / name / "result.csv"
            if csv_path.is_file():
                cols = read_csv(csv_path)
                if len(cols.get("time", ())):
                    v = r["point"][key]
                    runs.append((f"{key.rsplit('.', 1)[-1]} = {v:g}" if _numeric(v) is not None else f"{key} = {v}",
                                 cols))
        if runs:
            fig = overlay_figure(runs, signal="e_f", t_eval=t_eval[name], title=f"{name}: e_f over the sweep of {key}")
            fname = f"traces_{name}.png"
            save(fig, owned.path(fname))
            names.append(fname)
    return names
