"""The ``fatcosim`` command line: build the plant FMU, run scenarios."""

from __future__ import annotations

import argparse
import errno
import os
import sys
import time
from pathlib import Path

from .cli_parser import HELP_WIDTH, _wrap_all  # noqa: F401  (HELP_WIDTH: for the tests)
from .exits import EXIT_BUILD, EXIT_FAILED, EXIT_INPUT, EXIT_OK
from .outcome import BuildFailed, CommandError, Outcome, WriteFailed

__all__ = ["main"]

#: Errors of a write that no command input could avoid (a full disk or quota, a too large file).
_WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)
#: The BLAS / OpenMP thread counts `main` sets to 1 unless the environment names them: numpy's
#: import otherwise starts OpenBLAS's thread pool, which fatcosim's small arrays never use
#: (docs/performance.md, issue 24; the plant children always had them at 1).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class ProgressPrinter:
    """Progress of one run on stderr: a live line on a terminal, a line every 25 % otherwise.

    The time left is extrapolated from the steps since the first report (the run's start-up before
    it, loading the FMU and the first chunk, is not a rate). On a terminal the line is rewritten in
    place and cleared to its end (no characters of a longer earlier line stay behind); on a pipe or
    a file the lines are plain text, without control characters.
    """

    #: Erase from the cursor to the end of the line (ANSI; terminals only).
    CLEAR_TO_END = "\x1b[K"

    def __init__(self, name: str, stream=None) -> None:
        self.name, self.stream = name, stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self._origin: tuple[float, int] | None = None  # (time, step) of the first report
        self._last_quarter = -1

    def __call__(self, n: int, total: int) -> None:
        if self._origin is None:
            self._origin = (time.perf_counter(), n)
        frac = n / total if total else 1.0
        elapsed = time.perf_counter() - self.t0
        text = f"[{self.name}] {100 * frac:5.1f}%  step {n}/{total}  {elapsed:6.1f} s elapsed, {self.eta(n, total)}"
        if self.tty:
            self.stream.write("\r" + text + self.CLEAR_TO_END + ("\n" if n >= total else ""))
            self.stream.flush()
        elif int(4 * frac) > self._last_quarter:
            self._last_quarter = int(4 * frac)
            self.stream.write(text + "\n")

    def eta(self, n: int, total: int) -> str:
        """``"~12.3 s left"`` from the rate since the first report; ``"time left unknown"`` until a
        step has been made after it (nothing to extrapolate)."""
        if total and n >= total:
            return "done"
        if self._origin is None or not total:
            return "time left unknown"
        t_first, n_first = self._origin
        elapsed = time.perf_counter() - t_first
        if n <= n_first or elapsed <= 0:
            return "time left unknown"
        return f"~{elapsed * (total - n) / (n - n_first):5.1f} s left"


def _fmt(v, unit: str = "", scale: float = 1.0, digits: int = 4) -> str:
    if v is None:
        return "-"
    return f"{v * scale:.{digits}f}{unit}"


def summary_lines(metrics: dict, folder: Path | None = None) -> list[str]:
    """The summary table printed after a run."""
    m = metrics
    t_fail = m.get("t_fail")
    at = f" at t = {t_fail:.6g} s" if t_fail is not None else ""
    rows = [("scenario", m["scenario"]),
            ("status", m.get("status") or ("complete" if m["stable"] else "stopped")),
            ("stable", "yes" if m["stable"] else f"NO{at}: {m['reason']}"),
            ("t_contact", _fmt(m["t_contact"], " s", digits=3))]
    if m.get("controller_law", "fat") != "fat":
        note = " (the file's expected figures are for FAT)" if m.get("expected_max_abs_ef") is not None else ""
        rows.append(("law", f"{m['controller_law']}{note}"))
    sensor = m.get("sensor") or {}
    if sensor and not sensor.get("perfect"):
        rows.append(("sensor", ", ".join(f"{k} {sensor[k]:g}" for k in ("noise", "bias", "quantum", "range", "cutoff_hz",
                                                                            "delay_samples", "seed", "contact_threshold")
                                         if sensor.get(k) not in (None, 0, 0.0))))
    exp_max, exp_rms = m.get("expected_max_abs_ef"), m.get("expected_rms_ef")
    max_ef, rms_ef = m["max_abs_ef"], m["rms_ef"]
    cmp_max = f"  (expected {exp_max:g} N, diff {max_ef - exp_max:+.4f})" if exp_max is not None and max_ef is not None else ""
    cmp_rms = f"  (expected {exp_rms:g} N, diff {rms_ef - exp_rms:+.4f})" if exp_rms is not None and rms_ef is not None else ""
    rows += [(f"max |e_f|, t >= {m['t_eval']:g} s", _fmt(max_ef, " N") + cmp_max),
             (f"RMS e_f, t >= {m['t_eval']:g} s", _fmt(rms_ef, " N") + cmp_rms),
             ("max |e_f|, whole contact", _fmt(m["max_abs_ef_contact"], " N")),
             ("max |y - y_d|", _fmt(m["max_abs_ey"], " mm", 1e3, 3)),
             ("steps", f"{m['steps']} of {m['planned_steps']} at h = {m['step']:g} s"),
             ("wall time", f"{m['wall_s']:.2f} s ({m['us_per_step']:.1f} us per step)")]
    if m.get("t_reached") is not None and not m["stable"]:
        rows.append(("time reached", f"{m['t_reached']:.6g} s"))
    rows += [("plant note", note) for note in m.get("plant_notes") or ()]
    rows += [("WARNING", w) for w in m.get("warnings") or ()]
    if folder is not None:
        rows.append(("results", str(folder)))
    width = max(len(k) for k, _ in rows)
    return [f"  {k:<{width}}  {v}" for k, v in rows]


def quiet_line(metrics: dict, folder: Path | None = None) -> str:
    """The one line ``--quiet`` keeps per scenario: its name, max and RMS e_f (or where it stopped), its folder."""
    m = metrics
    if m["stable"]:
        head = (f"{m['scenario']}: max |e_f| = {_fmt(m['max_abs_ef'], ' N')}, "
                f"RMS e_f = {_fmt(m['rms_ef'], ' N')} (t >= {m['t_eval']:g} s)")
    else:
        t = "?" if m.get("t_fail") is None else f"{m['t_fail']:.6g}"
        head = f"{m['scenario']}: {m.get('status') or 'stopped'}, stable NO at t = {t} s: {m['reason']}"
    n_warn = len(m.get("warnings") or ())
    head += f" [{n_warn} WARNING{'S' if n_warn > 1 else ''}: see metrics.json]" if n_warn else ""
    return head + (f" -> {folder}" if folder is not None else "")


def _cmd_build(args) -> int:
    from .plant.build import BuildError, build_fmu, build_fmu3, regenerate_reference
    try:
        if args.regen_reference:
            for path in regenerate_reference(cc=args.cc):
                print(f"wrote {path}")
        paths = []
        if args.fmi in ("2", "both"):
            paths.append(build_fmu(args.output, force=True, cc=args.cc, platform=args.platform))
        if args.fmi in ("3", "both"):
            paths.append(build_fmu3(args.output if args.fmi == "3" else None, force=True, cc=args.cc,
                                    platform=args.platform))
    except BuildError as exc:
        print(f"fatcosim build: {exc}", file=sys.stderr)
        return EXIT_BUILD
    for path in paths:
        print(f"built {path}")
    return EXIT_OK


def _cmd_run(args) -> int:
    from .engine.batch import check_plants, duplicate_names, run_batch
    from .engine.master import resolve_fmu
    from .plant.build import DEFAULT_FMU, ensure_fmu_or_report, fmu_is_stale
    from .scenario.schema import ScenarioError, load_scenario

    from .data import resolve_scenario_path

    # every file, name, plant and the output location are checked before anything runs
    scenarios = []
    sets = _param_sets(args)
    for file in args.scenario:
        try:
            scenarios.append(load_scenario(resolve_scenario_path(file), sets, force=args.force))
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_INPUT
    dup = duplicate_names(scenarios, args.scenario)
    if dup:
        print(f"error: {dup}", file=sys.stderr)
        return EXIT_INPUT
    for s, file in zip(scenarios, args.scenario):
        if s.plant.fmu is not None and not Path(s.plant.fmu).is_file():
            print(f"error: {s.plant.fmu}: no such FMU file (plant.fmu of {file}; a relative path in a "
                  "scenario file is taken from the scenario file's folder, one given with --set from "
                  "the current directory)", file=sys.stderr)
            return EXIT_INPUT
    default = DEFAULT_FMU  # checked fresh here once, not again per scenario (issue 24)
    if any(s.plant.fmu is None for s in scenarios) and fmu_is_stale():
        print("building the plant FMU from plant_src/ ...", file=sys.stderr)
        default = ensure_fmu_or_report(sys.stderr)
        if default is None:
            return EXIT_BUILD
        print(f"built {default}", file=sys.stderr)
    fmus = [resolve_fmu(s, default) for s in scenarios]
    problem = check_plants(scenarios, fmus)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_INPUT

    def report(metrics, folder):
        print(quiet_line(metrics, folder) if args.quiet else "\n".join(summary_lines(metrics, folder)), flush=True)

    run_figures = None
    if not args.no_plots:  # matplotlib's import (about 1 s of CPU) only for a run with figures
        from .studies.plots import run_figures
    return _status(run_batch(scenarios, fmus, args.out, plots=run_figures,
                             progress=None if args.quiet else ProgressPrinter, report=report))


def _cmd_inspect(args) -> int:
    from .data import resolve_scenario_path
    from .plant.build import BuildError
    from .plant.environment import env_parameters
    from .plant.fmu import PlantError
    from .plant.inspect import PlantSetup, inspect_fmu
    from .scenario.schema import ScenarioError, load_scenario

    setup, fmu = None, args.fmu
    if args.scenario is not None:
        try:
            s = load_scenario(resolve_scenario_path(args.scenario), args.set or ())
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_INPUT
        setup = PlantSetup(s.plant.parameters, s.plant.variables, s.plant.parameter_names,
                           env_parameters(s), tuple(s.controller.kinematics), str(args.scenario),
                           s.plant.interface, s.plant.rtol)
        if fmu is None:  # the scenario's plant (the default one is built when missing or stale)
            from .engine.master import resolve_fmu
            try:
                fmu = resolve_fmu(s)
            except BuildError as exc:
                print(f"error: building the plant FMU failed: {exc}", file=sys.stderr)
                return EXIT_BUILD
    if fmu is None:
        print("error: give an FMU, or --scenario FILE to inspect its plant", file=sys.stderr)
        return EXIT_INPUT
    try:
        ins = inspect_fmu(fmu, setup, probe=args.probe)
    except PlantError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    if args.draft:  # the TOML alone on stdout, to redirect into a file; the verdict beside it
        print(ins.draft(), end="")
        print(f"verdict: {ins.verdict.text}", file=sys.stderr)
    else:
        print("\n".join(ins.lines()))
    return EXIT_OK if ins.verdict.serves else EXIT_FAILED


def _cmd_scenarios_list(args) -> int:
    from .scenario.catalog import CatalogError, entries
    try:
        found = entries(args.only)
    except CatalogError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    width = max((len(e.ref) for e in found), default=0)
    for e in found:
        expected = f"{e.expected:g} N" if e.expected is not None else "-"
        print(f"{e.ref:<{width}}  {expected:>9}  {e.description}")
    return EXIT_OK


def _cmd_scenarios_copy(args) -> int:
    from .data import resolve_scenario_path
    from .scenario.catalog import CatalogError, copy_scenario
    source = resolve_scenario_path(args.name)
    if not source.is_file():
        print(f"error: {args.name}: no such scenario (a path, set/name or a bare name; "
              "`fatcosim scenarios list` shows them)", file=sys.stderr)
        return EXIT_INPUT
    try:
        written = copy_scenario(source, args.dir)
    except CatalogError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    print(f"copied {source} to {written[0]}" + (f" (with {', '.join(p.name for p in written[1:])})"
                                                if written[1:] else ""))
    return EXIT_OK


class _BadInput(Exception):
    """A command's input refused before anything runs: ``main`` prints ``error: <message>`` and
    returns EXIT_INPUT."""


def _status(outcome: Outcome) -> int:
    """The exit status of a command's outcome: 128 + the signal's number after SIGINT / SIGTERM
    (130 / 143); 1 when a run failed or was lost or the result is incomplete; else 0."""
    if outcome.signum is not None:
        from .engine.interrupt import exit_status
        return exit_status(outcome.signum)
    return EXIT_OK if outcome.ok else EXIT_FAILED


def _error_status(exc: CommandError) -> int:
    """The exit status of a command's typed error, its one line written first (a failed build's
    is written already): 2 bad input, 3 build failed, 1 a failed write; 130 / 143 when a signal
    came before it."""
    if isinstance(exc, WriteFailed):
        print(exc, file=sys.stderr)
    elif not isinstance(exc, BuildFailed):
        print(f"error: {exc}", file=sys.stderr)
    if exc.signum is not None:
        from .engine.interrupt import exit_status
        return exit_status(exc.signum)
    return EXIT_BUILD if isinstance(exc, BuildFailed) else EXIT_FAILED if isinstance(exc, WriteFailed) else EXIT_INPUT


def _param_sets(args) -> list[str]:
    """The overrides of ``--params FILE.toml`` (first) and ``--set`` (after, so they win);
    :class:`_BadInput` for an overlay file that cannot be read."""
    from .scenario.overlay import overlay_sets
    from .scenario.schema import ScenarioError
    sets: list[str] = []
    try:
        for f in getattr(args, "params", None) or ():
            sets += overlay_sets(f)
    except ScenarioError as exc:
        raise _BadInput(exc) from None
    sets += list(getattr(args, "set", None) or ())
    if getattr(args, "strict", False):
        sets.append("run.strict=true")  # last, so that the flag wins over a file's run.strict
    return sets


def _cmd_report(args) -> int:
    from .studies.report import generate_report
    sets = _param_sets(args)
    return _status(generate_report(args.scenario, args.out, args.jobs, sets=sets, scheduler=args.scheduler,
                                   force=args.force))


def _cmd_sweep(args) -> int:
    from .studies.sweep import run_sweep
    sets = _param_sets(args)
    grids, withs = [], []
    for kind, text in getattr(args, "axis_items", None) or ():
        if kind == "grid":
            grids.append(text)
        else:
            if not grids:
                print(f"error: --with {text!r}: must follow a --grid", file=sys.stderr)
                return EXIT_INPUT
            withs.append((len(grids) - 1, text))
    return _status(run_sweep(args.scenario, args.out, grids=grids, withs=withs, randoms=args.random or (),
                             samples=args.samples, seed=args.seed, method=args.method, sets=sets, jobs=args.jobs,
                             scheduler=args.scheduler, keep_traces=args.keep_traces, member_plots=args.member_plots,
                             command=" ".join(["fatcosim"] + sys.argv[1:]), max_points=args.max_points))


def _cmd_tune(args) -> int:
    from .studies.tune import run_tune, run_verify
    if args.verify is not None:
        return _status(run_verify(args.verify, hold=args.hold, perturb=args.perturb, jobs=args.jobs,
                                  scheduler=args.scheduler))
    sets = _param_sets(args)
    return _status(run_tune(args.scenario, args.out, params=args.param or (), objective=args.objective,
                            ey_weight=args.ey_weight, budget=args.budget, seed=args.seed, popsize=args.popsize,
                            sigma0=args.sigma0, sets=sets, jobs=args.jobs, scheduler=args.scheduler,
                            resume=args.resume, command=" ".join(["fatcosim"] + sys.argv[1:]), hold=args.hold,
                            perturb=args.perturb))


def _cmd_baselines(args) -> int:
    from .studies.baselines import run_study
    return _status(run_study(args.directory, args.out, blocks=args.only, seeds=args.seeds, jobs=args.jobs,
                             scheduler=args.scheduler))


def _cmd_compare(args) -> int:
    from .studies.compare import compare, update

    if args.update:
        command = f"fatcosim compare {args.result_dir} {args.reference_dir} --update"
        return EXIT_FAILED if update(args.result_dir, args.reference_dir, command=command) else EXIT_OK
    if not args.reference_dir.is_dir():
        print(f"error: reference folder {args.reference_dir} does not exist", file=sys.stderr)
        return EXIT_INPUT
    report = compare(args.result_dir, args.reference_dir, diff_dir=args.diff_dir, image_tol=args.image_tol,
                     require_all=args.all)
    return EXIT_OK if report.ok else EXIT_FAILED


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``fatcosim`` argument parser (`fatcosim.cli_parser.build_parser` with this module's
    command functions); ``command`` as there.

    Parameters
    ----------
    command : str, optional
        The subcommand about to be parsed (its help texts only; None: every text, wrapped).

    Returns
    -------
    argparse.ArgumentParser
        The parser; each subcommand's ``func`` is its ``_cmd_*`` function.
    """
    from .cli_parser import build_parser as build
    return build({"baselines": _cmd_baselines, "build": _cmd_build, "compare": _cmd_compare, "inspect": _cmd_inspect, "report": _cmd_report, "run": _cmd_run, "scenarios_copy": _cmd_scenarios_copy, "scenarios_list": _cmd_scenarios_list, "sweep": _cmd_sweep, "tune": _cmd_tune}, command)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``fatcosim`` command; returns the exit status (see ``fatcosim --help``)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    for var in BLAS_THREADS:  # before numpy's import: fatcosim's arrays are small (issue 24)
        os.environ.setdefault(var, "1")
    parser = build_parser(next((a for a in argv if not a.startswith("-")), ""))
    if any(a in ("-h", "--help") for a in argv):
        _wrap_all(parser)
    args = parser.parse_args(argv)
    if args.command is None:
        _wrap_all(parser)
        parser.print_help()
        return EXIT_INPUT
    if getattr(args, "jobs", None) is not None and args.jobs < 1:  # every command with --jobs
        print(f"error: --jobs must be >= 1, got {args.jobs}", file=sys.stderr)
        return EXIT_INPUT
    from .engine.interrupt import StopSignals, Stopped, exit_status

    try:
        # SIGINT and SIGTERM before (and after) a command's own handling of them: the same exit
        # status, 130 / 143, one line and no traceback, whatever the command was doing
        with StopSignals(raise_first=True):
            return args.func(args)
    except _BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except CommandError as exc:  # a study's or a run's typed error (fatcosim.outcome)
        return _error_status(exc)
    except Stopped as exc:
        print(f"{exc}: stopped before any run started", file=sys.stderr)
        return exit_status(exc.signum)
    except KeyboardInterrupt:  # a Ctrl-C before the handling above is in place
        print("SIGINT: stopped before any run started", file=sys.stderr)
        return 130
    except OSError as exc:  # a full disk where a command did not catch it itself: one line, no traceback
        if exc.errno not in _WRITE_ERRNOS:
            raise
        from .engine.outdir import write_failure
        print(write_failure(f"fatcosim {args.command}", exc, "what was being written is incomplete"),
              file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
