"""The ``fatcosim`` command line's grammar: every subcommand's arguments and help texts, and the
help's layout (prose wrapped to `HELP_WIDTH`). What each command does is in `fatcosim.cli`,
which builds this parser with its command functions and maps their outcomes to exit statuses."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import __version__

__all__ = ["build_parser", "HELP_WIDTH"]

_EPILOG = """\
exit status: 0 success; 1 a run diverged, tripped a limit, crashed, timed out, failed or was lost
(results up to then are kept), or writing the results failed (a full disk: one line,
nothing half-written kept); 2 bad input (scenario file, --set, FMU, an output folder
fatcosim did not write, or a second writer on it); 3 the FMU build failed; 130 / 143
stopped by SIGINT / SIGTERM (partial results saved and marked interrupted).
output folders: fatcosim replaces only a folder it wrote (its .fatcosim-owner.json marker
lists every file in it); any other folder in the way is refused, naming its files.
docs: README.md, docs/scenarios.md (scenario format), docs/plant.md (the plant FMU)."""


#: Width of the help texts' prose (argparse's raw formatter keeps what it is given).
HELP_WIDTH = 92


def _paragraphs(text: str, width: int = HELP_WIDTH) -> str:
    """``text`` wrapped paragraph by paragraph (for the raw-formatted help descriptions)."""
    import textwrap
    return "\n\n".join(textwrap.fill(p, width) for p in text.split("\n\n"))


def _wrap_prose(text: str | None) -> str | None:
    """A help description or epilog wrapped to :data:`HELP_WIDTH`: each run of plain lines is
    filled as one paragraph (a line that starts with ``word:``, such as ``exit status:`` or
    ``docs:``, starts a new one); an indented line (a list item) too long for the width continues
    on lines indented four more; command examples (``  fatcosim ...``) are kept as written."""
    import re
    import textwrap
    if not text:
        return text
    out: list[str] = []
    block: list[str] = []

    def flush() -> None:
        if block:
            joined = " ".join(line.strip() for line in block)
            out.extend(textwrap.wrap(joined, HELP_WIDTH) if len(block) > 1 or len(joined) > HELP_WIDTH
                       else [joined])
            block.clear()

    for line in text.split("\n"):
        indent = line[:len(line) - len(line.lstrip())]
        if not line.strip():
            flush()
            out.append("")
        elif indent:
            flush()
            body = line.strip()
            if len(line) <= HELP_WIDTH or re.match(r"(nice )?fatcosim\b", body):
                out.append(line)
            else:
                out.extend(textwrap.wrap(body, HELP_WIDTH, initial_indent=indent,
                                         subsequent_indent=indent + "    "))
        else:
            if re.match(r"[a-z][a-z ]*: ", line):
                flush()
            block.append(line)
    flush()
    return "\n".join(out)


def _wrap_all(parser: argparse.ArgumentParser) -> None:
    """Wrap the prose of ``parser`` and of every subcommand's parser (issue 23: seven commands
    printed their description as one line of 500+ characters)."""
    parser.description, parser.epilog = _wrap_prose(parser.description), _wrap_prose(parser.epilog)
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _wrap_all(sub)


class _AxisAction(argparse.Action):
    """--grid and --with in command-line order (a --with belongs to the --grid before it)."""

    def __call__(self, parser, namespace, values, option_string=None):
        items = list(getattr(namespace, "axis_items", None) or [])
        items.append((self.dest, values))
        namespace.axis_items = items


def _engine_options(p, jobs_help: str = "runs at once on the local engine (default: the number of cores)",
                    scheduler_help: str = "address of an existing Dask scheduler to run on "
                                          "(see docs/tuning.md)") -> None:
    """--jobs N and --scheduler ADDRESS: where the runs go (the engine's local workers or Dask)."""
    p.add_argument("--jobs", type=int, default=None, metavar="N", help=jobs_help)
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help=scheduler_help)


def _out_option(p, default: str, what: str) -> None:
    """--out DIR, by default ``default/`` below the current directory."""
    p.add_argument("--out", type=Path, default=Path(default), metavar="DIR",
                   help=f"output {what} (default: {default}/)")


def _override_options(p, set_help: str | None = "override for every run (as in `run`)",
                      params_help: str | None = "parameter overlay for every run") -> None:
    """--set KEY=VALUE and --params FILE.toml (read by :func:`_param_sets`); None leaves one out."""
    if set_help is not None:
        p.add_argument("--set", action="append", metavar="KEY=VALUE", help=set_help)
    if params_help is not None:
        p.add_argument("--params", action="append", metavar="FILE.toml", help=params_help)


def _strict_option(p) -> None:
    p.add_argument("--strict", action="store_true",
                   help="any sanity warning (f_e negative, no contact, degrees, kinematics) makes the run "
                        "failed, with the warning as its reason (exit status 1); the same as "
                        "--set run.strict=true. See docs/execution.md, 'What stable means'")


def _force_option(p) -> None:
    p.add_argument("--force", action="store_true",
                   help="run scenarios with more than 10,000,000 steps (refused by default: hours of wall "
                        "time); it has no other meaning: no flag lets fatcosim replace an output folder it did "
                        "not write (docs/execution.md)")


def build_parser(commands: dict, command: str | None = None) -> argparse.ArgumentParser:
    """The ``fatcosim`` argument parser.

    Parameters
    ----------
    commands : dict
        Each subcommand's name (``"build"``, ``"scenarios_list"``, ...) -> the function that runs it
        (``fatcosim.cli``'s), set as the parsed arguments' ``func``.
    command : str, optional
        The subcommand about to be parsed (`main` passes it): the help texts that need the
        numerical modules (``compare``'s rules, ``baselines``' laws and blocks, which import
        numpy) are built only for that subcommand, so that ``fatcosim run`` does not import
        them to parse its options (issue 24), and the prose is left unwrapped (`main` wraps it
        when a help text is printed). None (the default) builds and wraps every text.

    Returns
    -------
    argparse.ArgumentParser
    """
    full = command is None
    parser = argparse.ArgumentParser(
        prog="fatcosim",
        description="FAT adaptive force-tracking impedance control (Azlan, Yamaura, Suwarno) "
                    "as an FMI co-simulation: a Python controller master stepping a finger plant FMU.",
        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"fatcosim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    b = sub.add_parser("build", help="compile plant_src/ into the plant FMU",
                       description="Compile the C plant in plant_src/ with the system C compiler and the FMI "
                                   "headers shipped with fmpy into an FMI 2.0 FMU with co-simulation and Model "
                                   "Exchange (binaries/linux64, sources/, documentation/index.html and licenses/ "
                                   "inside; --platform all adds binaries/win64). `fatcosim run` does this by "
                                   "itself when the default FMU is missing or older than plant_src/.",
                       epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("-o", "--output", "--out", type=Path, default=None, metavar="FMU",
                   help="where to write the FMU (default: fmus/FingerPlant.fmu in a source checkout, "
                        "else the user cache ~/.cache/fatcosim/<version>/fmus/ or $FATCOSIM_FMU_DIR; "
                        "with --fmi 3 FingerPlant3.fmu there; with --fmi both it names the FMI 2.0 one)")
    b.add_argument("--fmi", choices=("2", "3", "both"), default="2",
                   help="FMI version of the plant FMU: 2 (default; what `fatcosim run` uses), 3 (an FMI 3.0 "
                        "co-simulation FMU from the same model source, docs/plant-interface.md) or both")
    b.add_argument("--platform", choices=("native", "win64", "all"), default="native",
                   help="binaries to pack: this machine's (default), a win64 DLL cross-compiled with "
                        "mingw-w64 (x86_64-w64-mingw32-gcc; Debian package gcc-mingw-w64-x86-64), or "
                        "all: both, side by side in one FMU")
    b.add_argument("--cc", default=None, help="the C compiler (default $CC, cc, gcc)")
    b.add_argument("--regen-reference", action="store_true",
                   help="first rewrite the FMI cross-check input, reference result and ReadMe of plant_src/")
    b.add_argument("--force", action="store_true",
                   help="accepted for `python -m fatcosim.plant.build --force`; `fatcosim build` always builds")
    b.set_defaults(func=commands["build"])

    r = sub.add_parser("run", help="run scenario files and write results and plots",
                       description=_paragraphs("Run one or more scenario files (TOML, see docs/scenarios.md). For each, "
                                   "writes OUT/<name>/: result.csv (every sample, time first), metrics.json "
                                   "(max and RMS force error over the contact phase from run.t_eval, y error, "
                                   "contact time, stability; its \"units\" map gives each figure's unit), "
                                   "result.csv.units.json (the unit of every column), scenario.toml (as run), "
                                   "force.png and position.png (like the paper's Figs. 2-3), plant.log if the FMU "
                                   "logged. Prints progress and a summary table (with --quiet: one line per scenario). "
                                   "Each plant runs in a child process (a crash, exit() or hang beyond run.timeout "
                                   "costs only its run, reported by metrics.json's status); samples stream into "
                                   "result.csv as the run goes; a folder appears under its name only when complete, "
                                   "replacing an earlier one only when fatcosim wrote every file in it. Ctrl-C or "
                                   "SIGTERM saves the run in progress as "
                                   "interrupted. See docs/execution.md.\n\n"
                                   "metric grid: max |e_f| and RMS e_f are taken on the control samples "
                                   "t_n = t0 + n*run.step in contact with t_n >= run.t_eval, every sample (also when "
                                   "run.output_every decimates result.csv), not on the plant's internal RK4 grid: "
                                   "a peak between two control samples is not seen, as a controller sampling at "
                                   "1/run.step does not see it either.\n\n"
                                   "controller.law selects the control law (fat, the paper's, by default; or a "
                                   "baseline: impedance, adaptive_pid, switched_stiffness, see `fatcosim baselines "
                                   "--help` for their sources) and [sensor] the force sensor between the plant's "
                                   "f_e and the controller (docs/scenarios.md, docs/baselines.md)."),
                       epilog="examples:\n"
                              "  fatcosim run scenarios/paper/4.1_ke40k.toml\n"
                              "  fatcosim run scenarios/paper/4.1_ke40k.toml --set controller.k_f=20 --out /tmp/r\n"
                              "  fatcosim run my.toml --set plant.fmu=other.fmu --set run.step=5e-4\n"
                              "  fatcosim run scenarios/paper/4.1_ke40k.toml --set controller.law=switched_stiffness "
                              "--set sensor.noise=0.05 --set sensor.seed=3\n\n" + _EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("scenario", nargs="+", metavar="SCENARIO.toml", help="scenario file(s)")
    _out_option(r, "results", "root")
    _override_options(r, set_help="override a scenario key by its dotted name, e.g. controller.k_f=20 "
                                  "(value read as TOML; repeatable; applies to every scenario given)",
                      params_help="apply a parameter overlay of dotted keys (as `fatcosim tune` writes in "
                                  "best.toml): the same as the --set's it holds; --set given as well wins")
    r.add_argument("--quiet", action="store_true",
                   help="no progress and no summary table: one line per scenario on stdout (name, max |e_f| "
                        "and RMS e_f, or where it stopped; the results folder); errors still go to stderr")
    r.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    _force_option(r)
    _strict_option(r)
    r.set_defaults(func=commands["run"])

    i = sub.add_parser("inspect", help="list a plant FMU's variables and draft its [plant.variables] mapping",
                       description="Read a plant FMU's model description and print every variable (name, "
                                   "causality, variability, type, unit, start, description); then, for each "
                                   "variable of the plant contract (docs/plant-interface.md), the FMU variable "
                                   "it is or could be mapped to, guessed from names, units and causality, with "
                                   "what is uncertain marked CHECK (a guessed name, the sign of f_e, degrees); "
                                   "then a draft of [plant.variables] and [plant.parameter_names] to paste into "
                                   "a scenario file. With --scenario, also check that scenario's mapping as a "
                                   "run would on load, without running. The last line is the verdict: usable "
                                   "as a finger plant with this mapping, needs a mapping (what to write and "
                                   "what to check), or not a finger plant (the reasons). Inputs and outputs a "
                                   "run cannot map (arrays, clocks) are flagged, never mapped. Nothing of the "
                                   "FMU's code runs unless --probe is given.",
                       epilog="examples:\n"
                              "  fatcosim inspect fmus/FingerPlantPy.fmu\n"
                              "  fatcosim inspect fmus/FingerPlantPy.fmu --probe --draft > mapping.toml\n"
                              "  fatcosim inspect --scenario scenarios/examples/4.1_ke40k_pythonfmu.toml\n\n"
                              "exit status: 0 a complete mapping was found (usable, or needs the mapping the "
                              "verdict names; with --scenario: that mapping passes); 1 the FMU cannot serve\n"
                              "as a finger plant, or the scenario's mapping would be refused (every problem "
                              "listed); 2 bad input (no such FMU,\nnot an FMU, FMI 1.0, bad scenario file).\n"
                              "docs: docs/plant-interface.md.",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    i.add_argument("fmu", nargs="?", type=Path, default=None, metavar="FMU",
                   help="the plant FMU (default with --scenario: the scenario's plant.fmu)")
    i.add_argument("--scenario", type=Path, default=None, metavar="FILE",
                   help="check this scenario's [plant] mapping against the FMU (nothing is run)")
    _override_options(i, set_help="override a key of the --scenario file, as for `fatcosim run`",
                      params_help=None)
    i.add_argument("--probe", action="store_true",
                   help="also initialise the FMU (in a child process) and read its outputs at the start "
                        "time: the forward kinematics of that posture tell radians from degrees")
    i.add_argument("--draft", action="store_true",
                   help="print only the draft TOML tables (to redirect into a file)")
    i.set_defaults(func=commands["inspect"])

    sc = sub.add_parser("scenarios", help="list the shipped scenarios, or copy one to edit",
                        description=_paragraphs(
                            "The scenarios shipped with fatcosim, in sets (paper: the 1 ms gain set; "
                            "paper-gains, paper-gains-TF1: the paper's own gains at 1 us; tuned; examples; "
                            "baselines). Every command and fatcosim.load_scenario take a scenario as a path, "
                            "as a path relative to the shipped scenarios/ (paper/4.1_ke40k, "
                            "scenarios/paper/4.1_ke40k.toml), or as a bare name (4.1_ke40k: the first set "
                            "that has it, in the order paper, examples, tuned, baselines, paper-gains, "
                            "paper-gains-TF1), from any folder.\n\n"
                            "list: each scenario as set/name with its description and the max |e_f| its "
                            "file expects. copy: an editable copy of one scenario (and the table files it "
                            "reads) in DIR, which runs as it is; nothing is overwritten."),
                        epilog="examples:\n"
                               "  fatcosim scenarios list --set paper\n"
                               "  fatcosim scenarios copy 4.1_ke40k my-cases/\n"
                               "  fatcosim run my-cases/4.1_ke40k.toml --set controller.k_f=20\n\n"
                               "exit status: 0 done; 2 bad input (no such set or scenario, a file of the copy "
                               "already there).",
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    sc_sub = sc.add_subparsers(dest="action", metavar="ACTION", required=True)
    sl = sc_sub.add_parser("list", help="the shipped scenarios: set/name, description, expected max |e_f|",
                           description="List the shipped scenarios (set/name, description, expected max "
                                       "|e_f| in N where the file states one).")
    sl.add_argument("--set", dest="only", default=None, metavar="SET",
                    help="only this set (paper, paper-gains, paper-gains-TF1, tuned, examples, baselines, "
                         "or a sub-set such as tuned/robust_all)")
    sl.set_defaults(func=commands["scenarios_list"])
    scp = sc_sub.add_parser("copy", help="write an editable copy of a shipped scenario",
                            description="Copy a scenario (set/name, a bare name or a path) and the table "
                                        "files it reads into DIR (default: the current folder); a relative "
                                        "plant.fmu is made absolute, so that the copy runs as it is. Files "
                                        "already in DIR are never overwritten (exit 2, naming them).")
    scp.add_argument("name", metavar="NAME", help="the scenario: set/name, a bare name, or a path")
    scp.add_argument("dir", nargs="?", type=Path, default=Path("."), metavar="DIR",
                     help="where to write the copy (made if needed; default: .)")
    scp.set_defaults(func=commands["scenarios_copy"])

    if full or command == "compare":
        from .studies.compare import IMAGE_TOL, RULES_TEXT
    else:  # not shown: another command is being parsed
        IMAGE_TOL, RULES_TEXT = None, ""
    c = sub.add_parser("compare", help="compare results with reference traces and figures",
                       description="For each scenario folder in REFERENCE_DIR (trace.csv, force.png, "
                                   "position.png) that has a result folder RESULT_DIR/<name>/, compare its "
                                   "result.csv and figures; references without a result folder are listed "
                                   "as not run and do not fail (--all: they do). "
                                   "Prints every mismatch (scenario, signal, worst deviation, its time) and "
                                   "writes the evidence (expected/actual/diff figures, overlay plots of "
                                   "mismatching signals) into --diff-dir. " + RULES_TEXT,
                       epilog="examples:\n"
                              "  fatcosim run scenarios/paper/*.toml --out results-ci --quiet\n"
                              "  fatcosim compare results-ci tests/reference\n"
                              "  fatcosim compare results-ci tests/reference --update   # accept the new results\n"
                              "  fatcosim compare results-ci tests/reference --all      # every reference must have a result\n\n"
                              "exit status: 0 everything that was run matches (or --update succeeded); 1 a "
                              "mismatch, nothing compared, a reference not run under --all (or a result "
                              "--update could not use); 2 REFERENCE_DIR does not exist.\n"
                              "docs: docs/compare.md.",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("result_dir", type=Path, metavar="RESULT_DIR", help="output root of `fatcosim run`")
    c.add_argument("reference_dir", type=Path, metavar="REFERENCE_DIR", help="references, e.g. tests/reference")
    c.add_argument("--update", action="store_true",
                   help="rewrite the references from RESULT_DIR (and VERSIONS.json) instead of comparing; "
                        "prints which changed and by how much")
    c.add_argument("--all", action="store_true",
                   help="require a result for every reference: one not run is a mismatch (CI: .ci/compare.sh)")
    c.add_argument("--diff-dir", type=Path, default=None, metavar="DIR",
                   help="where to write the evidence of mismatches (default: RESULT_DIR/_compare)")
    c.add_argument("--image-tol", type=float, default=IMAGE_TOL, metavar="T",
                   help="RMS tolerance of the figure comparison, 0..255 colour scale (default: %(default)s)")
    c.set_defaults(func=commands["compare"])

    p = sub.add_parser("report", help="run scenarios in parallel and write a report like the paper's Sec. 4",
                       description="Run scenario files (or every *.toml of the directories given; default "
                                   "scenarios/paper/) in parallel on Dask (a local cluster, one worker process per core, or "
                                   "--scheduler), each plant in a child process of its worker, and write "
                                   "OUT/report.md and OUT/report.html: the equivalents of the paper's Figs. 2-13 "
                                   "for the scenarios run, a table of max and RMS force error against the "
                                   "paper's claims and the independent figures of docs/equations.md §7, notes on the "
                                   "differences, and the typo resolutions of docs/paper-cases.md. Also "
                                   "OUT/summary.json (all metrics), OUT/figures/ (PNGs and figures.json) and "
                                   "OUT/runs/<name>/ (as `fatcosim run` writes). A run that diverges is "
                                   "reported, not fatal; it sets exit status 1 unless its file says "
                                   "expected_diverges = 1. See docs/report.md.",
                       epilog="examples:\n"
                              "  fatcosim report\n"
                              "  fatcosim report scenarios/paper-gains --jobs 2 --out report-paper-gains\n"
                              "  fatcosim report scenarios/paper/4.1_ke40k.toml my.toml --out /tmp/rep\n"
                              "  fatcosim report scenarios/paper --scheduler tcp://10.0.0.5:8786   # an existing cluster\n\n"
                              + _EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario", nargs="*", metavar="SCENARIO_OR_DIR",
                   help="scenario file(s) or directories of them (default: scenarios/paper/)")
    _out_option(p, "report", "directory")
    _engine_options(p, jobs_help="worker processes of the local Dask cluster (default: the number of cores)",
                    scheduler_help="run on an existing Dask cluster: the address `dask scheduler` prints, e.g. "
                                   "tcp://10.0.0.5:8786 (default: $FATCOSIM_SCHEDULER, else a local cluster); "
                                   "the workers need fatcosim installed, not the client's files "
                                   "(docs/execution.md)")
    _force_option(p)
    _strict_option(p)
    _override_options(p, set_help=None, params_help="apply a parameter overlay of dotted keys (best.toml of "
                                                    "`fatcosim tune`) to every scenario")
    p.set_defaults(func=commands["report"])

    if full or command == "baselines":
        from .control.laws import LAW_SOURCES
        from .studies.baselines import STUDY
    else:  # not shown: another command is being parsed
        LAW_SOURCES, STUDY = {}, ()
    bl = sub.add_parser(
        "baselines", help="FAT against baseline laws under a realistic force sensor (docs/baselines.md)",
        description="Run the baseline study of docs/baselines.md on the engine: FAT and three baseline "
                    "laws on the same plant, references, 1 ms sampling and inner law (57)-(58), under "
                    "sensor noise (10 seeds, common random numbers across laws), quantisation, delay, "
                    "filter and bias. The laws (controller.law):\n"
                    + "".join(f"  {k}: {v}\n" for k, v in LAW_SOURCES.items())
                    + "Neither B1 nor B2 is the cited authors' exact method. The study's blocks "
                      "(each one sweep: base files x overrides x seeds):\n"
                    + "".join(f"  {b.name}: {b.title}\n" for b in STUDY)
                    + "Writes OUT/runs.csv (one row per run, with its seed, as the runs finish), "
                      "OUT/summary.json (aggregates; \"complete\": true once all is written), "
                      "OUT/baselines.md (tables) and the figures noise_sweep.png, noise_sweep_quantised.png, "
                      "b1_derivative.png, delay_filter.png.",
        epilog="examples:\n"
               "  nice fatcosim baselines --out baselines-study          # everything (~900 runs)\n"
               "  fatcosim baselines --only delay filter --out /tmp/d\n"
               "  fatcosim baselines --only noise --seeds 3 --out /tmp/n\n"
               "  fatcosim run scenarios/baselines/4.1_ke40k__adaptive_pid.toml --set sensor.noise=0.1\n\n"
               "exit status: 0 every run came back (diverged runs are results); 1 some run failed or was "
               "lost (what finished is written) or writing failed (a full disk); 2 bad input or an OUT "
               "fatcosim did not write (docs/execution.md); 130 / 143 SIGINT / SIGTERM (what finished is "
               "written, the runs in progress interrupted).\n"
               "docs: docs/baselines.md.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    bl.add_argument("directory", nargs="?", type=Path, default=Path("scenarios/baselines"), metavar="DIR",
                    help="the base scenarios <case>__<law>.toml (default: scenarios/baselines)")
    _out_option(bl, "baselines", "directory")
    bl.add_argument("--only", nargs="+", metavar="BLOCK", default=None,
                    help="run only these blocks: " + ", ".join(b.name for b in STUDY))
    bl.add_argument("--seeds", type=int, default=None, metavar="N",
                    help="replicates per noise level (default: each block's, 10)")
    _engine_options(bl, jobs_help="runs at once (default: the number of cores)",
                    scheduler_help="an existing Dask scheduler to run on (default: the engine's local workers)")
    bl.set_defaults(func=commands["baselines"])

    sw = sub.add_parser("sweep", help="run scenarios over a grid or a sample of parameter values",
                        description="Run every scenario given at every point of a parameter sweep, on the "
                                    "engine (local, or --scheduler): a full factorial of the --grid axes, or "
                                    "--samples seeded random / Latin-hypercube draws over --random ranges "
                                    "(both: every sample at every grid point). Writes DIR/sweep.csv (one row "
                                    "per point and scenario: the swept keys, scenario, status, every metric), "
                                    "DIR/sweep.png (lines for one axis, heat maps for two, panels otherwise) and "
                                    "DIR/sweep.json (written last). Keys are dotted scenario keys as for --set; "
                                    "KEY[0] / KEY[1] is the x / y element of a pair. See docs/tuning.md.",
                        epilog="examples:\n"
                               "  fatcosim sweep scenarios/paper/4.1_ke10k.toml --grid controller.k_f=10,30,100,300\n"
                               "  fatcosim sweep scenarios/paper/4.1_ke40k.toml --grid controller.k_f=10,30,100 "
                               "--grid 'controller.K[0]=2,4.2,8' --out sw2\n"
                               "  fatcosim sweep scenarios/paper/4.2.1_case1.toml --random controller.k_f=10:300:log "
                               "--random controller.adaptation.Q1=1:100:log --samples 40 --seed 1\n"
                               "  # the paper's Fig. 4 (k'_e; the Q's scale with it): docs/tuning.md\n\n"
                               "exit status: 0 every run complete; 1 some run diverged or failed (all rows "
                               "written), the engine lost runs (DIR/sweep.partial.csv) or writing failed (a full "
                               "disk; no sweep.json); 2 bad input or a DIR fatcosim did not write "
                               "(docs/execution.md); 3 the FMU build failed; 130 / 143 SIGINT / SIGTERM "
                               "(DIR/sweep.partial.csv holds the runs done, those in progress interrupted).",
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    sw.add_argument("scenario", nargs="+", metavar="SCENARIO.toml", help="scenario file(s)")
    sw.add_argument("--grid", action=_AxisAction, metavar="KEY=V1,V2,...",
                    help="a grid axis (values read as TOML, e.g. [4.2, 0.5] for a whole pair); repeatable, "
                         "the points are the full factorial")
    sw.add_argument("--with", action=_AxisAction, metavar="KEY=V1,V2,...",
                    help="a key that varies together with the preceding --grid (same number of values)")
    sw.add_argument("--random", action="append", metavar="KEY=LO:HI[:log]",
                    help="a sampled range (uniform, or log-uniform with :log); needs --samples")
    sw.add_argument("--samples", type=int, default=None, metavar="N", help="number of sampled points")
    sw.add_argument("--max-points", type=int, default=None, metavar="N",
                    help="refuse a sweep of more points than N, counted before any is built (the product "
                         "of the --grid sizes, times --samples; default 100000)")
    sw.add_argument("--method", choices=("lhs", "random"), default="lhs",
                    help="sampling: Latin hypercube (default) or independent uniform draws")
    sw.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the sampling (default 0)")
    _out_option(sw, "sweep", "folder")
    _override_options(sw)
    _strict_option(sw)
    sw.add_argument("--keep-traces", action="store_true",
                    help="keep every member's samples in DIR/runs/<point>/<name>/ (and, for one axis, draw "
                         "e_f of all points per scenario, like the paper's Fig. 4)")
    sw.add_argument("--member-plots", action="store_true",
                    help="also write each member's force.png and position.png (implies --keep-traces)")
    _engine_options(sw)
    sw.set_defaults(func=commands["sweep"])

    tu = sub.add_parser("tune", help="tune gains with CMA-ES against the force error",
                        description="Search the --param ranges with CMA-ES (the `cma` package) for the values "
                                    "that minimise the objective over all scenarios given; each generation is "
                                    "one batch of runs on the engine. A member that diverges, crashes or times "
                                    "out scores a penalty (1000 N and more), never stops the tune. Writes "
                                    "DIR/history.csv (every evaluation), DIR/checkpoint.json (after every batch, "
                                    "plain data; --resume DIR replays and verifies it), and when done DIR/best.toml (an overlay "
                                    "of dotted keys for --params), DIR/convergence.png, DIR/<scenario>_force.png "
                                    "(before/after) and DIR/tune.json (written last). The same seed and budget "
                                    "give the same result. See docs/tuning.md.",
                        epilog="examples:\n"
                               "  fatcosim tune scenarios/paper/4.1_ke10k.toml --param controller.k_f=5:300:log "
                               "--param controller.adaptation.Q1=0.5:500:log --budget 200 --seed 1 --out t1\n"
                               "  fatcosim tune scenarios/paper/4.2.*.toml --param 'controller.K[0]=1:20:log' "
                               "--objective mean_rms_ef --out t2\n"
                               "  fatcosim tune scenarios/paper/4.2.1_case1.toml --param 'controller.K[0]=1:20:log' "
                               "--param controller.k_f=10:300:log --hold 3 --perturb environment.k_e=x0.8,x1.2 "
                               "--perturb sensor.delay_samples=1 --out t3\n"
                               "  fatcosim tune --verify t3          # rerun t3/best.toml over the hold and perturbations\n"
                               "  fatcosim tune --resume t2          # after Ctrl-C or a crash\n"
                               "  fatcosim run scenarios/paper/4.1_ke10k.toml --params t1/best.toml\n\n"
                               "exit status: 0 done; 1 the best point still has a failed member, or writing failed "
                               "(a full disk; resume later); 2 bad input or a DIR fatcosim did not write "
                               "(docs/execution.md); "
                               "3 the FMU build failed; 130 / 143 SIGINT / SIGTERM (resume with --resume DIR).",
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    tu.add_argument("scenario", nargs="*", metavar="SCENARIO.toml", help="scenario file(s) scored together")
    tu.add_argument("--param", action="append", metavar="KEY=LO:HI[:log]",
                    help="a searched key and its range; KEY[0]/KEY[1] for the x/y element of a pair; repeatable")
    tu.add_argument("--objective", choices=("worst_max_abs_ef", "mean_rms_ef"), default="worst_max_abs_ef",
                    help="worst_max_abs_ef: the largest max |e_f| over the scenarios (default); mean_rms_ef: "
                         "the mean of their RMS e_f")
    tu.add_argument("--ey-weight", type=float, default=0.0, metavar="W",
                    help="add W x the largest max |y - y_d| in mm to the objective (N per mm; default 0)")
    tu.add_argument("--budget", type=int, default=400, metavar="N",
                    help="evaluations (one evaluation = every scenario at one point), rounded down to whole "
                         "generations (default 400)")
    tu.add_argument("--popsize", type=int, default=None, metavar="N",
                    help="CMA-ES population = batch size (default: cma's 4 + 3 ln(dimension))")
    tu.add_argument("--sigma0", type=float, default=0.25, metavar="S",
                    help="initial step size in the unit cube of the ranges, at most 0.5 (default 0.25)")
    tu.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    tu.add_argument("--hold", type=float, default=None, metavar="T",
                    help="continue every run to t = T s with its own profiles and penalise growth of |e_f| and of "
                         "the adaptive weights over the hold (default: 5 times the run, or at least 5 scored "
                         "windows past it: 3 s for a 0.6 s file; 0: off, the scored window only)")
    tu.add_argument("--perturb", action="append", default=None, metavar="KEY=V1,V2",
                    help="also score every candidate with KEY at each value (TOML, or xF: F times the scenario's "
                         "own value; a whole profile such as environment.k_e is scaled); the objective is the "
                         "worst over scenarios x conditions; repeatable (one key at a time, not a product)")
    tu.add_argument("--verify", type=Path, default=None, metavar="DIR",
                    help="rerun DIR/best.toml over the hold horizon and the perturbations (the tune's own, or "
                         "--hold/--perturb), write the table into DIR/tune.json and print it")
    _out_option(tu, "tune", "folder")
    tu.add_argument("--resume", type=Path, default=None, metavar="DIR",
                    help="carry on an interrupted tune from DIR/checkpoint.json (its scenarios, ranges and "
                         "settings; only --jobs/--scheduler may change); a checkpoint that does not verify, "
                         "or an older checkpoint.pkl (never loaded), is refused (exit 2)")
    _override_options(tu)
    _strict_option(tu)
    _engine_options(tu)
    tu.set_defaults(func=commands["tune"])

    from .export.cli import add_parser as add_export  # docs/export.md
    add_export(sub)
    if full:  # else main wraps only when a help text is printed (textwrap over every command's prose)
        _wrap_all(parser)
    return parser
