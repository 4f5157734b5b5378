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
import json
import os
import re
import time
from pathlib import Path
from typing import TextIO

from .driver import BuildFailed, Outcome, Study, StudyInputError
from .figures import FIGURE_ROWS, STOPPED_FIGURE_ROWS, FigureSpec, _render_figures, make_figure, plan_figures
from .page import _versions, _write_report, markdown_to_html
from .verdicts import AGREE_TOL, _num, _regime, claim_bound, diffs, meant_to_diverge, verdict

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

#: Seconds after SIGINT/SIGTERM during which a report still draws figures; those left are left
#: out (counted in summary.json's ``figures_left_out``), so the command exits within seconds.
STOPPED_FIGURE_S = 5.0

DEFAULT_SCENARIOS = Path("scenarios/paper")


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


# --------------------------------------------------------------------------- driver

def _write_run(runs_root: Path, scenario, outcome, max_rows: int | None = None, plots: bool = True) -> dict:
    """One outcome's folder ``runs_root/<name>/`` (written here, on the client) and its entry; its
    figures from at most about ``max_rows`` samples (default :data:`FIGURE_ROWS`)."""
    from ..engine.outdir import StagedDir
    from ..engine.results import finish_run, thin_columns, write_csv
    from .plots import run_figures

    staged = StagedDir(runs_root, scenario.name, "run")
    cols = outcome.columns
    has_csv = cols is not None and len(cols["time"]) > 0
    try:
        if cols is not None:
            write_csv(staged.path / "result.csv", cols)  # decimated on the worker already
        finish_run(staged.path, scenario, outcome.metrics, outcome.log, plots=run_figures if has_csv and plots else None,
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


def _checked_inputs(paths, fmu, sets, force: bool, stream):
    """The report's scenarios, checked before anything runs: ``(files, scenarios, run_scenarios,
    default_fmu)``, ``run_scenarios`` on the default plant FMU (``fmu``, or the built one) where
    a scenario names none. Raises `StudyInputError` (exit status 2) or `BuildFailed` (3)."""
    import dataclasses

    try:
        files = collect_files(paths)
        scenarios = load_all(files, sets, force)
    except ReportError as exc:
        raise StudyInputError(str(exc)) from None
    default_fmu = None
    if fmu is not None:
        default_fmu = Path(fmu)
        if not default_fmu.is_file():
            raise StudyInputError(f"{fmu}: no such plant FMU")
    elif any(s.plant.fmu is None for s in scenarios):
        from ..plant.build import ensure_fmu_or_report
        default_fmu = ensure_fmu_or_report(stream)
        if default_fmu is None:
            raise BuildFailed()
        default_fmu = Path(default_fmu)
    # an explicit fmu replaces the default one only (a scenario's own plant.fmu is kept)
    run_scenarios = [dataclasses.replace(s, plant=dataclasses.replace(s.plant, fmu=default_fmu))
                     if s.plant.fmu is None else s for s in scenarios]
    from ..engine.batch import check_plants
    problem = check_plants(run_scenarios, [s.plant.fmu for s in run_scenarios])
    if problem:
        raise StudyInputError(problem)
    return files, scenarios, run_scenarios, default_fmu


def generate_report(paths=None, out: str | Path = "report", jobs: int | None = None, *,
                    fmu: str | Path | None = None, stream: TextIO | None = None, sets=(),
                    scheduler: str | None = None, force: bool = False) -> Outcome:
    """Run the scenarios of ``paths`` (files or directories; default ``scenarios/paper/``)
    on the execution engine and write the report in ``out``, on the study driver
    (`fatcosim.studies.driver.drive`, a staged study).

    The runs go to `fatcosim.engine.tasks.Engine`: a local Dask cluster of ``jobs`` worker
    processes (default ``os.cpu_count()``, at most one per scenario), or the existing cluster
    at ``scheduler`` (default ``$FATCOSIM_SCHEDULER``). Each run's plant runs in a child
    process of its worker: a plant that crashes, hangs or exits costs only its own run, which
    is reported with its status. The report folder is written under a temporary name and
    replaces ``out`` whole when done, only when ``out`` is absent, empty or a report folder
    fatcosim wrote with every file listed in its marker; a lock stops a second report into
    the same ``out``.

    ``force`` accepts scenarios of more than 10,000,000 steps (``--force``).
    ``fmu`` replaces the default plant FMU for scenarios without ``plant.fmu`` (default:
    ``fmus/FingerPlant.fmu``, built once here if missing or stale). Progress goes to
    ``stream`` (default stderr). ``sets`` are ``--set`` overrides (e.g. from ``--params``)
    applied to every scenario.

    Returns
    -------
    Outcome
        ``failed`` the runs that stopped early, crashed, timed out or failed (the report is
        still written; a run that stopped where ``expected_diverges = 1`` is not counted);
        ``signum`` after SIGINT / SIGTERM (a report of what finished, marked interrupted,
        ``complete`` False, as with lost runs).

    Raises
    ------
    StudyInputError
        Bad input or an output folder fatcosim may not replace (nothing run).
    BuildFailed
        Building the plant FMU failed.
    WriteFailed
        Writing failed (a full disk: one line, nothing of the new report kept).
    """
    from .driver import drive

    t_start = time.perf_counter()
    started = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    paths = list(paths) if paths else [DEFAULT_SCENARIOS]
    study = _ReportStudy(Path(out), paths, fmu, sets, force, started, t_start)
    return drive(study, out, jobs=jobs, scheduler=scheduler, stream=stream)


class _ReportStudy(Study):
    """A report as the driver runs it, in its staged folder: the scenarios checked, each run's
    folder written as it comes back, then the figures, ``report.md``, ``report.html`` and, last,
    ``summary.json`` (what lets the folder replace ``out``)."""

    kind, what, lost_suffix, staged = "report", "the report", "; the report is incomplete", True
    engine_stopped = "stopped while the engine started; no run started, no report written"
    late_signal = "came while the report was written; every run is in it"
    stopped_before = "stopped before any run started"  # as the command line says before the driver

    def __init__(self, out: Path, paths, fmu, sets, force: bool, started: str, t_start: float) -> None:
        self.out, self.paths, self.fmu, self.sets, self.force = out, paths, fmu, sets, force
        self.started, self.t_start = started, t_start
        self.results: dict[str, dict] = {}
        self.work = None

    @property
    def not_written(self) -> str:
        return "nothing of this report is kept" + ("; the earlier report there is untouched"
                                                   if self.out.is_dir() else "")

    def check(self, stream) -> list:
        from ..engine.tasks import RunSpec
        self.files, self.scenarios, run_scenarios, self.default_fmu = _checked_inputs(
            self.paths, self.fmu, self.sets, self.force, stream)
        return [RunSpec(s, s.name, keep_samples=True) for s in run_scenarios]

    def engine_jobs(self, jobs):
        return max(1, min(jobs or os.cpu_count() or 1, len(self.scenarios)))

    def begin(self, staged, stream) -> None:
        self.work, self.stream = staged.path, stream

    def whole(self) -> bool:
        return self.work is not None and (self.work / "summary.json").is_file()

    def run(self, engine, done) -> Outcome | None:
        work, files, scenarios, stream, stop = self.work, self.files, self.scenarios, self.stream, done.stop
        N = len(scenarios)
        engine.start()  # the local cluster at once, whatever the number of runs (an EngineError: the driver's)
        if stop.signum is not None:  # it came while the engine started (recorded, answered here)
            print(f"{stop.name}: {self.engine_stopped}", file=stream)
            return Outcome(planned=N, complete=False)
        runs_root = work / "runs"
        runs_root.mkdir(parents=True, exist_ok=True)
        by_name = {s.name: s for s in scenarios}
        file_of = {s.name: str(f) for f, s in zip(files, scenarios)}
        results = self.results
        done.engine_info = engine_info = engine.info
        where = (f"a local Dask cluster of {engine_info['workers']} worker(s)" if engine_info.get("local_cluster")
                 else f"the Dask scheduler at {engine_info['scheduler']} ({engine_info['workers']} worker(s))"
                 if engine_info["engine"] == "dask" else "a child process of this one")
        print(f"fatcosim report: {N} scenario(s) on {where} -> {Path(str(work)).parent / _final_name(work)}/",
              file=stream, flush=True)
        for outcome in engine.run_many(done.specs, stop=stop):
            if outcome.label in results:
                continue
            s = by_name[outcome.label]
            # after a signal the run folders get no figures of their own (under load one run's
            # pair took 17 s; the report's figures below keep their window)
            r = _write_run(runs_root, s, outcome, _max_rows(stop), plots=stop.signum is None)
            r["file"] = file_of[s.name]
            outcome.columns = None  # written: free the samples
            results[s.name] = r
            if outcome.status != "lost":  # the lost runs are one line together (the driver's)
                print(f"[{len(results)}/{N}] " + _progress_line(r), file=stream, flush=True)
            else:
                done.n_lost += 1
        return None

    def finish(self, done, stream) -> Outcome:
        """The report's figures and files from the outcomes in :attr:`results`."""
        work, stop, results, N = self.work, done.stop, self.results, len(self.scenarios)
        started, t_start, default_fmu, paths = self.started, self.t_start, self.default_fmu, self.paths
        engine_info, n_lost = done.engine_info, done.n_lost
        # a signal that came after every run was back (while the engine closed) interrupted nothing
        interrupted = stop.signum is not None and (len(results) < N or any(
            r["metrics"].get("status") == "interrupted" for r in results.values()))
        if interrupted:
            print(f"interrupted: writing the report of the {len(results)} finished scenario(s)", file=stream)
        # the report covers the scenarios that have an outcome
        scenarios = [s for s in self.scenarios if s.name in results]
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
        n_failed = 0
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
                n_failed += 1
        (work / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        n_bad = sum(1 for s in scenarios if not results[s.name]["metrics"].get("stable"))
        print(f"wrote {Path(str(work)).parent / _final_name(work) / 'report.md'} ({len(manifest)} figures; "
              f"{n_bad} of {len(scenarios)} stopped early) in {wall:.1f} s", file=stream)
        return Outcome(self.out, N, len(results), n_failed, n_lost, stop.signum if interrupted else None,
                       summary["complete"])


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
