"""``fatcosim export controller|ssp``: the command line of `fatcosim.export` (docs/export.md)."""

from __future__ import annotations

import argparse
import sys
import zipfile
from pathlib import Path

from ..exits import EXIT_BUILD, EXIT_INPUT, EXIT_OK

__all__ = ["add_parser"]


def _written_by_us(path: Path) -> bool:
    """True if ``path`` is an FMU or SSP that ``fatcosim export`` (or build) wrote: only those
    are replaced."""
    try:
        with zipfile.ZipFile(path) as zf:
            for member in ("modelDescription.xml", "SystemStructure.ssd"):
                if member in zf.namelist():
                    head = zf.read(member)[:4096].decode("utf-8", "replace")
                    return 'generationTool="fatcosim' in head
    except (OSError, zipfile.BadZipFile):
        return False
    return False


def _cmd(args) -> int:
    from ..data import resolve_scenario_path
    from ..plant.build import BuildError
    from ..scenario.schema import ScenarioError, load_scenario
    from . import ExportError

    try:
        scenario = load_scenario(resolve_scenario_path(args.scenario), args.set or ())
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    if args.what == "ssp" and (args.fmi != "2" or args.feedthrough):
        print("error: export ssp: --fmi 3 and --feedthrough are options of export controller (the "
              "SSP holds the FMI 2.0 controller without feedthrough)", file=sys.stderr)
        return EXIT_INPUT
    out = Path(args.out)
    if out.exists() and not (out.is_file() and _written_by_us(out)):
        print(f"error: --out {out}: exists and was not written by fatcosim export; remove it or "
              "choose another path", file=sys.stderr)
        return EXIT_INPUT
    try:
        if args.what == "controller":
            from .controller import build_controller_fmu
            path = build_controller_fmu(scenario, out, platform=args.platform, fmi=int(args.fmi),
                                        feedthrough=args.feedthrough)
        else:
            from .ssp import write_ssp
            path = write_ssp(scenario, out, platform=args.platform)
    except ExportError as exc:
        print(f"error: {args.scenario}: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except BuildError as exc:
        print(f"fatcosim export: {exc}", file=sys.stderr)
        return EXIT_BUILD
    print(f"wrote {path}")
    return EXIT_OK


def add_parser(sub) -> None:
    """Add ``export`` to the subcommands ``sub`` of the ``fatcosim`` parser."""
    e = sub.add_parser(
        "export", help="the controller as an FMU, or the closed loop as an SSP, for other tools",
        description=(
            "controller: the scenario's FAT controller as an FMI 2.0 (--fmi 3: 3.0) co-simulation "
            "FMU built from C (the kernel fatcosim runs), with --feedthrough the variant whose "
            "outputs at t_k follow from the inputs set at t_k, inputs q1 q2 dq1 dq2 f_e, outputs tau1 tau2 f_d x_d y_d "
            "e_f and the recorded controller state, every gain, adaptation gain, basis, k'_e, x'_e, "
            "law variant, robust and sigma term and reference profile a parameter whose start value "
            "is the scenario's. ssp: an SSP archive (SystemStructure.ssd) of the plant FMU and the "
            "controller FMU, connected, with the scenario's plant and environment parameters and "
            "the default experiment (start, stop, run.step), for libcosim and other SSP tools. "
            "A standard fixed-step master is Jacobi: the controller then sees the plant's outputs "
            "one sample late, as `fatcosim run --set run.coupling=jacobi`; see docs/export.md for "
            "what that costs and what to do about it."),
        epilog=("examples:\n"
                "  fatcosim export controller 4.1_ke40k --out FAT.fmu\n"
                "  fatcosim export controller 4.1_ke40k --fmi 3 --feedthrough --out FAT3ft.fmu\n"
                "  fatcosim export ssp 4.1_ke40k --out case41.ssp\n\n"
                "exit status: 0 written; 2 bad input (a scenario error, something the export cannot "
                "carry, an --out that fatcosim did not write); 3 the build failed."),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("what", choices=("controller", "ssp"), help="what to export")
    e.add_argument("scenario", metavar="SCENARIO.toml", help="the scenario (a path or a shipped name)")
    e.add_argument("--out", required=True, metavar="FILE", help="the .fmu or .ssp to write")
    e.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a scenario value (as fatcosim run --set)")
    e.add_argument("--fmi", choices=("2", "3"), default="2",
                   help="FMI version of the controller FMU (2.0 or 3.0; the SSP holds 2.0 FMUs)")
    e.add_argument("--feedthrough", action="store_true",
                   help="controller: the direct-feedthrough variant (the outputs at t_k from the "
                        "inputs set at t_k; docs/export.md)")
    e.add_argument("--platform", choices=("native", "win64", "all"), default="native",
                   help="binaries to pack: this machine's, win64 (mingw-w64), or both")
    e.set_defaults(func=_cmd)
