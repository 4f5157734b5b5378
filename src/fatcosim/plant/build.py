"""Compile ``plant_src/`` into the FMI 2.0 FMU ``fmus/FingerPlant.fmu`` (co-simulation and Model
Exchange; and, with ``--fmi 3`` or ``--fmi both``, the FMI 3.0 co-simulation FMU
``fmus/FingerPlant3.fmu``), for this machine and, with ``--platform all``, win64 (mingw-w64).

``python -m fatcosim.plant.build [--out PATH] [--force] [--cc CC] [--fmi 2|3|both]
[--platform native|win64|all]`` builds the FMU;
``python -m fatcosim.plant.build --regen-reference`` rewrites the cross-check files
(input, reference result, ReadMe) in ``plant_src/FingerPlant/`` from a fresh build.
"""

from __future__ import annotations

import math
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from ..atomic import replacing
from ..data import fmu_dir, plant_src_dir

__all__ = [
    "pack_fmu",
    "BuildError",
    "build_fmu",
    "build_fmu3",
    "ensure_fmu",
    "ensure_fmu3",
    "ensure_fmu_or_report",
    "fmu_is_stale",
    "regenerate_reference",
    "fmi_headers_dir",
    "MODEL_IDENTIFIER",
    "PLANT_SRC",
    "MODEL_DIR",
    "DEFAULT_FMU",
    "DEFAULT_FMU3",
    "CFLAGS",
    "PLATFORMS",
    "MINGW_CC",
    "mingw_compiler",
    "PLANT_DOC",
]

MODEL_IDENTIFIER = "FingerPlant"
# plant_src/ of the checkout, or the copy an installed wheel carries; FMUs into the checkout's
# fmus/ or a user cache (fatcosim.data)
PLANT_SRC = plant_src_dir()
MODEL_DIR = PLANT_SRC / MODEL_IDENTIFIER
DEFAULT_FMU = fmu_dir() / f"{MODEL_IDENTIFIER}.fmu"

#: The FMI framework both FMUs (plant and controller) are built on (fmu_core.c, fmu_core.h).
COMMON_DIR = PLANT_SRC / "common"
COMMON_SOURCES = (str(COMMON_DIR / "fmu_core.c"),)
C_SOURCES = ("model.c", "fmu_common.c", "fmi2_glue.c", *COMMON_SOURCES)
#: The FMI 3.0 build: the same model and shared FMI framework (fmu_common.c) with its own
#: glue, model and build descriptions.
DEFAULT_FMU3 = DEFAULT_FMU.with_name(f"{MODEL_IDENTIFIER}3.fmu")
C_SOURCES3 = ("model.c", "fmu_common.c", "fmi3_glue.c", *COMMON_SOURCES)
#: The FMI 3.0 entry points shared with the controller FMU (plant_src/common).
FMI3_HEADERS = tuple(str(COMMON_DIR / h) for h in ("fmi3_entries.h", "fmi3_unprovided.h"))
MODEL_DESCRIPTION3 = "modelDescription3.xml"
BUILD_DESCRIPTION3 = "buildDescription3.xml"
HEADERS = ("config.h", "model.h", "fmu_common.h",
           *(str(COMMON_DIR / h) for h in ("fmu_core.h", "fmu_model.h", "fmu_entries.h")))
CROSS_CHECK_FILES = (
    f"{MODEL_IDENTIFIER}_in.csv",
    f"{MODEL_IDENTIFIER}_ref.csv",
    f"{MODEL_IDENTIFIER}_ref.opt",
    "ReadMe.md",
)
CFLAGS = (
    "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-std=c99",
    "-fPIC", "-shared", "-O2", "-fvisibility=hidden",
)
#: Output variables in the order of modelDescription.xml (and of the reference CSV).
OUTPUTS = ("q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e", "x_e", "k_e")


class BuildError(RuntimeError):
    """The FMU could not be built; ``stderr`` holds the compiler's error output."""

    def __init__(self, message: str, stderr: str = "", command: list[str] | None = None):
        super().__init__(message + (f"\n{stderr}" if stderr else ""))
        self.stderr = stderr
        self.command = command or []


def fmi_headers_dir() -> Path:
    """The FMI headers shipped with fmpy (never copied into the repository)."""
    from ..native import fmi_headers_dir as headers
    return headers()


def _platform() -> tuple[str, str]:
    """FMI 2.0 binary folder and shared library suffix of this machine."""
    if sys.platform.startswith("linux"):
        return "linux64", ".so"
    if sys.platform == "darwin":
        return "darwin64", ".dylib"
    raise BuildError(f"building the plant FMU is not supported on {sys.platform}")


def _compiler(cc: str | None) -> list[str]:
    from ..native import find_compiler
    return find_compiler(cc, error=BuildError)


def _compile(binary: Path, cc: str | None, sources: tuple[str, ...] = C_SOURCES,
             model_dir: Path | None = None, identifier: str = MODEL_IDENTIFIER,
             extra: tuple[str, ...] = ()) -> None:
    """Compile ``sources`` (relative to ``model_dir``, default `MODEL_DIR` as it is at the
    call, or absolute) with ``extra`` flags (include folders, defines) into ``binary``."""
    model_dir = MODEL_DIR if model_dir is None else model_dir
    command = [
        *_compiler(cc), *CFLAGS, *extra,
        "-I", str(fmi_headers_dir()), "-I", str(model_dir), "-I", str(COMMON_DIR),
        *(str(model_dir / f) for f in sources),
        "-o", str(binary), "-lm",
    ]
    proc = subprocess.run(command, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(
            f"compiling {identifier} failed (exit status {proc.returncode}): "
            + " ".join(shlex.quote(c) for c in command),
            stderr=proc.stderr,
            command=command,
        )


def _source_files() -> list[Path]:
    """Every file the FMU is made from: plant_src/, this module and docs/plant.md."""
    files = [
        p for p in PLANT_SRC.rglob("*")
        if p.is_file() and not any(part.startswith(".") or part == "__pycache__"
                                   for part in p.relative_to(PLANT_SRC).parts)
    ]
    return files + [Path(__file__).resolve()] + ([PLANT_DOC] if PLANT_DOC.is_file() else [])


def fmu_is_stale(path: str | os.PathLike | None = None) -> bool:
    """True if the FMU at ``path`` (default ``fmus/FingerPlant.fmu``) is missing or
    older than any file in ``plant_src/`` (or this build module)."""
    path = Path(path) if path is not None else DEFAULT_FMU
    if not path.is_file():
        return True
    built = path.stat().st_mtime_ns
    return any(f.stat().st_mtime_ns > built for f in _source_files())


def build_fmu(out_path: str | os.PathLike | None = None, *, force: bool = False,
              cc: str | None = None, platform: str = "native") -> Path:
    """Compile ``plant_src/FingerPlant`` and pack the FMU.

    Parameters
    ----------
    out_path : path, optional
        Where to write the FMU; default ``<repo>/fmus/FingerPlant.fmu``.
    force : bool
        Build even if the FMU is up to date (see `fmu_is_stale`).
    cc : str, optional
        C compiler command; default ``$CC``, else ``cc`` or ``gcc``.
    platform : {"native", "win64", "all"}
        The binaries to pack: this machine's (``binaries/linux64``), a win64 DLL cross-compiled
        with mingw-w64 (``binaries/win64``, see `mingw_compiler`), or both.

    Returns
    -------
    Path
        The FMU. It is replaced atomically, so a concurrent reader never sees a
        half-written file.

    Raises
    ------
    BuildError
        The compiler failed (its stderr is in the message and in ``.stderr``).
    """
    out = Path(out_path) if out_path is not None else DEFAULT_FMU
    binary_dir, suffix = _platform()
    members = [(MODEL_DIR / "modelDescription.xml", "modelDescription.xml")]
    members += [(MODEL_DIR / f, f"sources/{Path(f).name}")
                for f in (*C_SOURCES, *HEADERS, "buildDescription.xml")]
    members += [(MODEL_DIR / f, f"documentation/{f}") for f in CROSS_CHECK_FILES if (MODEL_DIR / f).is_file()]
    return _build(out, force, cc, C_SOURCES, binary_dir, suffix, members, platform, fmi=2)


def _build(out: Path, force: bool, cc: str | None, sources: tuple[str, ...], binary_dir: str,
           suffix: str, members: list[tuple[Path, str]], platform: str = "native",
           fmi: int = 2) -> Path:
    """Compile ``sources`` and pack the FMU ``out``: the binary under ``binaries/<binary_dir>/``
    (and the cross-compiled ones of ``platform``, `_cross_binaries`), each (local file, name in
    the FMU) of ``members`` (the model description stamped, `_stamp_model_description`), and the
    documentation and licenses (`_tool_user_members`). Skipped when ``out`` is up to date
    unless ``force``; the FMU is replaced atomically."""
    if platform not in PLATFORMS:
        raise BuildError(f"unknown platform {platform!r} (one of {', '.join(PLATFORMS)})")
    if not force and not fmu_is_stale(out):
        return out
    return pack_fmu(out, sources, members, platform=platform, cc=cc, fmi=fmi,
                    binary_dir=binary_dir, suffix=suffix,
                    extra_members=lambda tmp, members: _tool_user_members(tmp, members, fmi))


def pack_fmu(out: Path, sources: tuple[str, ...], members: list[tuple[Path, str]], *,
             platform: str = "native", cc: str | None = None, fmi: int = 2,
             model_dir: Path | None = None, identifier: str = MODEL_IDENTIFIER,
             extra: tuple[str, ...] = (), extra_members=None, binary_dir: str | None = None,
             suffix: str | None = None) -> Path:
    """Compile ``sources`` of ``model_dir`` (this machine's binary and those of ``platform``,
    with the plant's flags plus ``extra``) and pack them with ``members`` (local file, name in
    the FMU) into the FMU ``out``, replaced atomically. ``extra_members(tmp, members)``, if
    given, returns the members to pack instead (files it writes go into the folder ``tmp``).
    The plant's build and the controller FMU's (`fatcosim.export.controller`) both use it;
    ``binary_dir`` and ``suffix`` default to this machine's for FMI ``fmi``, ``model_dir`` to
    `MODEL_DIR` as it is at the call.

    Raises
    ------
    BuildError
        The compiler failed.
    """
    if binary_dir is None or suffix is None:
        binary_dir, suffix = _platform() if fmi == 2 else _platform3()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fatcosim-build-") as tmp:
        binaries = []
        if platform in ("native", "all"):
            binary = Path(tmp) / f"{identifier}{suffix}"
            _compile(binary, cc, sources, model_dir, identifier, extra)
            binaries.append((binary, f"binaries/{binary_dir}/{identifier}{suffix}"))
        binaries += _cross_binaries(platform, Path(tmp), sources, fmi, model_dir, identifier, extra)
        if extra_members is not None:
            members = extra_members(Path(tmp), members)
        with replacing(out, mode=0o644) as partial:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
                for local, arcname in binaries + members:
                    zf.write(local, arcname)
    return out


# ---------------------------------------------------------------- what a tool user picks up
# Binaries for more platforms, the stamped model description, documentation/index.html and
# licenses/ (issue 11, item 6).

#: ``platform`` values of `build_fmu` and `build_fmu3`.
PLATFORMS = ("native", "win64", "all")
#: The mingw-w64 cross compiler (Debian package gcc-mingw-w64-x86-64); ``$FATCOSIM_MINGW_CC``
#: overrides it.
MINGW_CC = "x86_64-w64-mingw32-gcc"
#: Flags of the win64 build: the native warnings, no -fPIC (meaningless for a DLL, and a warning),
#: libgcc linked in so that the DLL needs nothing beyond the Windows C runtime.
CFLAGS_WIN64 = ("-Wall", "-Wextra", "-Wpedantic", "-Werror", "-std=c99", "-shared", "-O2",
                "-static-libgcc")
#: The page documentation/index.html is made from.
PLANT_DOC = PLANT_SRC.parent / "docs" / "plant.md"
LICENSES_DIR = MODEL_DIR / "licenses"
#: The win64 binary folder of each FMI version.
_WIN64_DIR = {2: "win64", 3: "x86_64-windows"}


def mingw_compiler() -> str | None:
    """The mingw-w64 C compiler for win64 DLLs, or None if it is not installed."""
    explicit = os.environ.get("FATCOSIM_MINGW_CC")
    if explicit:
        return shutil.which(explicit)
    return shutil.which(MINGW_CC)


def _cross_binaries(platform: str, tmp: Path, sources: tuple[str, ...], fmi: int,
                    model_dir: Path | None = None, identifier: str = MODEL_IDENTIFIER,
                    extra: tuple[str, ...] = ()) -> list[tuple[Path, str]]:
    """The cross-compiled binaries ``platform`` asks for, as (local file, name in the FMU)."""
    model_dir = MODEL_DIR if model_dir is None else model_dir
    if platform not in ("win64", "all"):
        return []
    cc = mingw_compiler()
    if cc is None:
        raise BuildError(f"--platform {platform} needs the mingw-w64 cross compiler {MINGW_CC} "
                         "(Debian/Ubuntu: apt-get install gcc-mingw-w64-x86-64; or set "
                         "$FATCOSIM_MINGW_CC)")
    dll = tmp / f"{identifier}.dll"
    command = [cc, *CFLAGS_WIN64, *extra, "-I", str(fmi_headers_dir()), "-I", str(model_dir),
               "-I", str(COMMON_DIR), *(str(model_dir / f) for f in sources), "-o", str(dll)]
    proc = subprocess.run(command, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"cross-compiling {identifier} for win64 failed (exit status "
                         f"{proc.returncode}): " + " ".join(shlex.quote(c) for c in command),
                         stderr=proc.stderr, command=command)
    return [(dll, f"binaries/{_WIN64_DIR[fmi]}/{identifier}.dll")]


def _generation_time() -> str:
    """Now in UTC as xs:dateTime, or $SOURCE_DATE_EPOCH for a reproducible build."""
    import datetime as dt

    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = (dt.datetime.fromtimestamp(int(epoch), dt.timezone.utc) if epoch and epoch.isdigit()
            else dt.datetime.now(dt.timezone.utc))
    return when.replace(microsecond=0).strftime("%Y-%m-%dT%H:%M:%SZ")


def _stamp_model_description(xml: str) -> str:
    """The model description with ``version`` (fatcosim's) and ``generationDateAndTime`` (the
    build's) set on fmiModelDescription."""
    import re

    from .. import __version__

    m = re.search(r"<fmiModelDescription\b[^>]*>", xml)
    if m is None or 'generationTool="' not in m.group(0):
        raise BuildError("the model description has no fmiModelDescription element with a "
                         "generationTool attribute to stamp after")
    tag = m.group(0)
    for attr in ("version", "generationDateAndTime"):
        tag = re.sub(rf'\s{attr}="[^"]*"', "", tag)
    stamp = f'\n  version="{__version__}"\n  generationDateAndTime="{_generation_time()}"'
    tag = re.sub(r'(generationTool="[^"]*")', lambda g: g.group(1) + stamp, tag, count=1)
    return xml[:m.start()] + tag + xml[m.end():]


def _variables_table(xml: str, fmi: int) -> str:
    """An HTML table of every variable of the model description (name, value reference,
    causality, variability, type, unit, start, min, max, description)."""
    import html
    import xml.etree.ElementTree as ET

    rows = []
    for v in ET.fromstring(xml).find("ModelVariables"):
        if fmi == 2:
            t = next(iter(v))
            kind, attrs = t.tag, {**v.attrib, **t.attrib}
        else:
            kind, attrs = v.tag, v.attrib
        cells = [attrs.get("name"), attrs.get("valueReference"),
                 attrs.get("causality", "local"), attrs.get("variability", "continuous"), kind,
                 attrs.get("unit", ""), attrs.get("start", ""), attrs.get("min", ""),
                 attrs.get("max", ""), attrs.get("description", "")]
        rows.append("<tr>" + "".join(f"<td>{html.escape(c or '')}</td>" for c in cells) + "</tr>")
    head = "".join(f"<th>{h}</th>" for h in ("name", "value reference", "causality",
                                               "variability", "type", "unit", "start", "min",
                                               "max", "description"))
    return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n" + "\n".join(rows) + \
        "\n</tbody>\n</table>"


_HTML = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>FingerPlant (FMI {fmi_version}) - fatcosim plant FMU</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; line-height: 1.4; }}
table {{ border-collapse: collapse; font-size: 90%; }}
th, td {{ border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }}
pre, code {{ background: #f4f4f4; }}
pre {{ padding: 0.5em; overflow-x: auto; }}
</style>
</head>
<body>
<p><em>FingerPlant {version}, FMI {fmi_version} ({interfaces}), generated by fatcosim on
{date} from docs/plant.md and the model description. License: MIT, see
licenses/license.txt.</em></p>
{body}
<h2>Variables of this FMU</h2>
<p>Generated from this FMU's modelDescription.xml. <code>min</code>/<code>max</code> are the bounds
the FMU enforces when it leaves initialization mode (a strict bound such as
<code>l1 &gt; 0</code> is given as <code>min="0"</code>, and 0 itself is refused).</p>
{variables}
</body>
</html>
"""


def _documentation_html(xml: str, fmi: int) -> str:
    """documentation/index.html: docs/plant.md rendered (Python-Markdown, with tables and fenced
    code), and a table of the FMU's variables from its model description."""
    import re

    import markdown

    from .. import __version__

    if PLANT_DOC.is_file():
        body = markdown.markdown(PLANT_DOC.read_text(encoding="utf-8"),
                                 extensions=["tables", "fenced_code"])
    else:  # an install without docs/: the generated part is still true
        body = "<h1>The plant FMU: FingerPlant</h1>\n<p>(docs/plant.md was not available to the build.)</p>"
    interfaces = " and ".join(k for k, tag in (("co-simulation", "CoSimulation"),
                                               ("Model Exchange", "ModelExchange"))
                              if re.search(rf"<{tag}\b", xml))
    date = re.search(r'generationDateAndTime="([^"]*)"', xml)
    return _HTML.format(fmi_version="2.0" if fmi == 2 else "3.0", version=__version__,
                        interfaces=interfaces, date=date.group(1) if date else "?", body=body,
                        variables=_variables_table(xml, fmi))


def _tool_user_members(tmp: Path, members: list[tuple[Path, str]],
                       fmi: int) -> list[tuple[Path, str]]:
    """``members`` with the model description stamped, plus documentation/index.html and
    licenses/ (every file of plant_src/FingerPlant/licenses)."""
    out = []
    xml = None
    for local, arcname in members:
        if arcname == "modelDescription.xml":
            xml = _stamp_model_description(local.read_text(encoding="utf-8"))
            local = tmp / "modelDescription.xml"
            local.write_text(xml, encoding="utf-8")
        out.append((local, arcname))
    if xml is not None:
        page = tmp / "index.html"
        page.write_text(_documentation_html(xml, fmi), encoding="utf-8")
        out.append((page, "documentation/index.html"))
    out += [(p, f"licenses/{p.name}") for p in sorted(LICENSES_DIR.glob("*")) if p.is_file()]
    return out


def ensure_fmu(path: str | os.PathLike | None = None) -> Path:
    """Return the FMU at ``path`` (default ``fmus/FingerPlant.fmu``), building it first if
    it is missing or stale."""
    return build_fmu(path, force=False)


def ensure_fmu_or_report(stream) -> Path | None:
    """:func:`ensure_fmu` for the commands (run, report, sweep, tune): the default FMU, or None
    after printing ``error: building the plant FMU failed: ...`` on ``stream`` (the caller then
    exits with status 3)."""
    try:
        return ensure_fmu()
    except BuildError as exc:
        print(f"error: building the plant FMU failed: {exc}", file=stream)
        return None


def _platform3() -> tuple[str, str]:
    """FMI 3.0 platform tuple (binaries/<tuple>/) and shared library suffix of this machine."""
    from fmpy import platform_tuple

    return platform_tuple, _platform()[1]


def build_fmu3(out_path: str | os.PathLike | None = None, *, force: bool = False,
               cc: str | None = None, platform: str = "native") -> Path:
    """Compile ``plant_src/FingerPlant`` with ``fmi3_glue.c`` and pack the FMI 3.0
    co-simulation FMU (default ``<repo>/fmus/FingerPlant3.fmu``).

    Same model source, compiler flags, staleness rule and atomic replacement as
    `build_fmu`; the FMU holds ``modelDescription3.xml`` as its ``modelDescription.xml``,
    the binary under ``binaries/<platform tuple>/`` and ``sources/`` with
    ``buildDescription3.xml`` as ``buildDescription.xml``; ``platform`` as in `build_fmu` (the win64
    binary goes to ``binaries/x86_64-windows/``).

    Raises
    ------
    BuildError
        The compiler failed.
    """
    out = Path(out_path) if out_path is not None else DEFAULT_FMU3
    binary_dir, suffix = _platform3()
    members = [(MODEL_DIR / MODEL_DESCRIPTION3, "modelDescription.xml")]
    members += [(MODEL_DIR / f, f"sources/{Path(f).name}")
                for f in (*C_SOURCES3, *HEADERS, *FMI3_HEADERS)]
    members.append((MODEL_DIR / BUILD_DESCRIPTION3, "sources/buildDescription.xml"))
    return _build(out, force, cc, C_SOURCES3, binary_dir, suffix, members, platform, fmi=3)


def ensure_fmu3(path: str | os.PathLike | None = None) -> Path:
    """Return the FMI 3.0 FMU at ``path`` (default ``fmus/FingerPlant3.fmu``), building it
    first if it is missing or stale."""
    return build_fmu3(path, force=False)


def read_opt(path: str | os.PathLike) -> dict[str, float]:
    """Read an FMI cross-check ``_ref.opt`` file (``Key, value`` lines) with
    ``fmpy.util.read_ref_opt_file``, which also checks that StartTime, StopTime, StepSize and
    RelTol are there and consistent (an ``Exception`` naming the problem otherwise)."""
    from fmpy.util import read_ref_opt_file

    return read_ref_opt_file(str(path))


def _hold_torques() -> tuple[float, float]:
    """G(q0) for the start posture and the parameter start values of modelDescription.xml:
    the torques that hold the finger still at its initial tip (x0, y0)."""
    from fmpy import read_model_description

    md = read_model_description(str(MODEL_DIR / "modelDescription.xml"))
    p = {v.name: float(v.start) for v in md.modelVariables
         if v.causality == "parameter" and v.type == "Real"}
    l1, l2, x0, y0 = p["l1"], p["l2"], p["x0"], p["y0"]
    c2 = (x0 * x0 + y0 * y0 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    q2 = -math.acos(c2)
    q1 = math.atan2(y0, x0) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    g2 = p["m2"] * p["lc2"] * p["g"] * math.cos(q1 + q2)
    g1 = (p["m1"] * p["lc1"] + p["m2"] * l1) * p["g"] * math.cos(q1) + g2
    return g1, g2


_README = """\
# FingerPlant cross-check files

2-link planar finger (fatcosim plant) against the time-varying wall of the
paper's (60), x_e = 0.004 sin(2 pi (t - 0.0833) / (2/3)) + 0.0375 m, k_e = 40000 N/m.

| | |
|---|---|
| Model | FingerPlant |
| FMI version | 2.0 |
| FMI type | Co-Simulation |
| Platform | {platform} |
| Compiler | {compiler} |
| Generating tool | fatcosim {version} (`fatcosim build`), FMI 2.0 headers of FMPy {fmpy} |
| Simulation tool of the reference | FMPy {fmpy} `simulate_fmu`, step 1 ms |

Input (`FingerPlant_in.csv`): the constant torques tau = G(q0) = ({tau1:.6g}, {tau2:.6g}) N.m
that hold the finger in its start posture (tip at (0.034, 0.025) m). The finger
stays still until the wall, which first moves away and then comes back, strikes
the tip at about 0.53 s and pushes it away. Open-loop pushes into the wall are not
used: without damping (the default d_e = 0, b = 0) they make the finger bounce
faster than the 1 ms samples resolve, and such a reference is fragile. This one
moves by less than 3e-8 m when h_int is cut from 1e-4 to 1e-5 s.

Regenerate all three files, in a source checkout, with
`python -m fatcosim.plant.build --regen-reference` (`fatcosim build` builds the FMU only).
"""


def regenerate_reference(cc: str | None = None) -> list[Path]:
    """Rewrite ``FingerPlant_in.csv``, ``FingerPlant_ref.csv`` and ``ReadMe.md`` in
    ``plant_src/FingerPlant`` from a fresh build simulated with fmpy; return their paths."""
    import fmpy
    from fmpy import simulate_fmu
    from fmpy.util import read_csv

    from .. import __version__

    tau1, tau2 = _hold_torques()
    opts = read_opt(MODEL_DIR / f"{MODEL_IDENTIFIER}_ref.opt")
    in_csv = MODEL_DIR / f"{MODEL_IDENTIFIER}_in.csv"
    ref_csv = MODEL_DIR / f"{MODEL_IDENTIFIER}_ref.csv"
    in_csv.write_text(
        "time,tau1,tau2\n"
        + "".join(f"{t!r},{tau1!r},{tau2!r}\n" for t in (opts["StartTime"], opts["StopTime"]))
    )
    with tempfile.TemporaryDirectory(prefix="fatcosim-ref-") as tmp:
        fmu = build_fmu(Path(tmp) / f"{MODEL_IDENTIFIER}.fmu", force=True, cc=cc)
        result = simulate_fmu(
            str(fmu), start_time=opts["StartTime"], stop_time=opts["StopTime"],
            output_interval=opts["StepSize"], input=read_csv(in_csv), output=list(OUTPUTS),
        )
    names = result.dtype.names
    with open(ref_csv, "w") as f:
        f.write(",".join(names) + "\n")
        for row in result:
            f.write(",".join(f"{float(v):.15g}" for v in row) + "\n")
    compiler = subprocess.run([*_compiler(cc), "--version"], capture_output=True, text=True)
    readme = MODEL_DIR / "ReadMe.md"
    readme.write_text(_README.format(
        platform=_platform()[0], compiler=compiler.stdout.splitlines()[0].strip(),
        version=__version__, fmpy=fmpy.__version__, tau1=tau1, tau2=tau2,
    ))
    return [in_csv, ref_csv, readme]


def main(argv: list[str] | None = None) -> int:
    """``python -m fatcosim.plant.build [...]``: the same command as ``fatcosim build [...]``, with
    its options and exit statuses (0 built, 2 bad arguments, 3 the build failed)."""
    from ..cli import main as cli_main

    return cli_main(["build", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
