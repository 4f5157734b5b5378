"""Compile the package's C helpers into cached shared libraries, on first use.

Three libraries are built from C sources inside the package (package data, never a build
output in the repository):

- ``fat_kernel``: the fast FAT controller's sample (``control/fast_kernel/``, see
  `fatcosim.control.fast`), pure C with libm;
- ``fat_engine``: the master's chunked closed loop (``engine/native/fat_loop.c``, see
  `fatcosim.engine.cloop`), built against the FMI headers that ship with fmpy
  (``fmpy/c-code``), as the plant is;
- ``fat_csv``: the result.csv formatter (``engine/native/csv_format.c``, see
  `fatcosim.engine.csvout`), pure C, for the recorder whatever the loop.

Each is compiled with the plant's compiler rule (``$CC``, else ``cc`` or ``gcc``) and strict
flags (``-Wall -Wextra -Wpedantic -Werror``, hidden symbols) plus ``-ffp-contract=off`` (no
fused multiply-add) and ``-fno-builtin`` (every libm function is the one Python calls), so
that the C code rounds like the Python it replaces.

The file is named by a hash of the sources, the flags and the compiler, in the cache folder
(``$FATCOSIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/fatcosim``, else ``~/.cache/fatcosim``): an
edited source gets a new file, and concurrent first uses (several runs, Dask workers) each
write a temporary file and rename it into place, so none ever loads a half-written library.

``python -m fatcosim.native [--force] [--out FOLDER] [NAME ...]`` builds them and prints the paths.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import platform
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .atomic import replacing

__all__ = ["NativeBuildError", "CLibrary", "LIBRARIES", "CFLAGS", "cache_dir", "find_compiler", "sha256",
           "fmi_headers_dir", "library", "fat_kernel"]

_HERE = Path(__file__).resolve().parent

#: Flags of every library (the plant's strictness, plus rounding like Python's).
CFLAGS = ("-Wall", "-Wextra", "-Wpedantic", "-Werror", "-std=c99", "-O2", "-fPIC",
          "-shared", "-fvisibility=hidden", "-ffp-contract=off", "-fno-builtin")


class NativeBuildError(RuntimeError):
    """A library could not be compiled or stored; ``stderr`` holds the compiler's output."""

    def __init__(self, message: str, stderr: str = "") -> None:
        super().__init__(message + (f"\n{stderr}" if stderr else ""))
        self.stderr = stderr


def sha256(data: bytes = b""):
    """A SHA-256 hash object (``update``, ``hexdigest``), from Python's own implementation
    where it has one: ``hashlib`` loads OpenSSL's libcrypto, about 3 MB of every process
    that imports it (the plant's child among them). The digests are the same.

    Parameters
    ----------
    data : bytes
        The first bytes to hash.
    """
    try:
        from _sha2 import sha256 as make  # Python 3.12 and later
    except ImportError:
        try:
            from _sha256 import sha256 as make  # Python 3.11
        except ImportError:  # pragma: no cover - a build without them
            from hashlib import sha256 as make
    return make(data)


def find_compiler(cc: str | None = None, error: Callable[[str], Exception] = NativeBuildError) -> list[str]:
    """The C compiler command: ``cc``, else ``$CC``, else ``cc`` or ``gcc`` on the PATH.

    Raises ``error(message)`` (default `NativeBuildError`) when there is none.
    """
    explicit = cc or os.environ.get("CC")
    if explicit:
        cmd = shlex.split(explicit)
        if not cmd or not shutil.which(cmd[0]):
            raise error(f"C compiler {explicit!r} not found")
        return cmd
    for name in ("cc", "gcc"):
        if shutil.which(name):
            return [name]
    raise error("no C compiler found (set $CC or install cc or gcc)")


def cache_dir() -> Path:
    """Where compiled libraries are kept: ``$FATCOSIM_CACHE_DIR``, ``$XDG_CACHE_HOME/fatcosim`` or ``~/.cache/fatcosim``."""
    if os.environ.get("FATCOSIM_CACHE_DIR"):
        return Path(os.environ["FATCOSIM_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "fatcosim"


def _suffix() -> str:
    return ".dylib" if sys.platform == "darwin" else ".so"


def fmi_headers_dir() -> Path:
    """The FMI headers shipped with fmpy (``fmpy/c-code``; never copied into the repository)."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def _fmi_headers() -> list[Path]:
    return [fmi_headers_dir()]


def _no_includes() -> list[Path]:
    """No include folders beyond the library's own (the default of ``CLibrary.includes``)."""
    return []


@dataclass
class CLibrary:
    """One shared library: its sources and headers (in or relative to ``folder``, all hashed), include folders and purpose.

    ``includes`` is called at build time (so that fmpy is imported only when needed); the
    folders it returns are searched for headers after ``folder`` itself.
    """

    name: str
    folder: Path
    sources: tuple[str, ...]
    headers: tuple[str, ...]
    what: str
    includes: Callable[[], list[Path]] = _no_includes
    cflags: tuple[str, ...] = CFLAGS

    def path(self, folder: str | os.PathLike | None = None, cc: str | None = None) -> Path:
        """The library file for the current sources, flags and compiler (it may not exist yet)."""
        digest = sha256()
        for name in (*self.sources, *self.headers):
            digest.update(name.encode() + b"\0" + (Path(self.folder) / name).read_bytes() + b"\0")
        digest.update(" ".join((*find_compiler(cc), *self.cflags, sys.platform,
                                platform.machine())).encode())
        folder = Path(folder) if folder is not None else cache_dir()
        return folder / f"{self.name}-{digest.hexdigest()[:16]}{_suffix()}"

    def build(self, out: str | os.PathLike, cc: str | None = None) -> Path:
        """Compile into ``out`` (replaced atomically) and return it.

        Raises
        ------
        NativeBuildError
            The compiler failed or ``out``'s folder cannot be written.
        """
        out = Path(out)
        includes = [Path(self.folder), *self.includes()]
        command = [*find_compiler(cc), *self.cflags, *(a for d in includes for a in ("-I", str(d))),
                   *(str(Path(self.folder) / f) for f in self.sources), "-lm"]
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            with replacing(out, mode=0o755) as partial:
                proc = subprocess.run([*command, "-o", str(partial)], capture_output=True, text=True)
                if proc.returncode != 0:
                    raise NativeBuildError(
                        f"compiling the {self.what} failed (exit status {proc.returncode}): "
                        + " ".join(shlex.quote(c) for c in command), stderr=proc.stderr)
        except OSError as exc:
            raise NativeBuildError(f"cannot write the {self.what} to {out.parent}: "
                                   f"{exc.strerror or exc} (set FATCOSIM_CACHE_DIR to a writable "
                                   "folder)") from None
        return out

    def load(self, layout: str, checks: list[tuple[str, int]]) -> ctypes.PyDLL:
        """The library, built first if needed, loaded for calls that keep the GIL (``PyDLL``),
        after comparing its struct layout with the ctypes mirror that will use it.

        ``layout`` names the library's ``long f(const char *name)`` that returns the C offset
        of a field by name (or a size), ``checks`` the ``(name, value)`` pairs the mirror
        expects. Raises `NativeBuildError` for a failed build, a library that does not load,
        or any field whose offset differs (all of them named).
        """
        path = self.ensure()
        try:
            lib = ctypes.PyDLL(str(path))
        except OSError as exc:
            raise NativeBuildError(f"cannot load {path}: {exc}") from None
        f = getattr(lib, layout)
        f.argtypes, f.restype = [ctypes.c_char_p], ctypes.c_long
        bad = [f"{name} (C {f(name.encode())}, Python {value})" for name, value in checks
               if f(name.encode()) != value]
        if bad:
            raise NativeBuildError(f"{path}: struct layout differs from its ctypes mirror: {', '.join(bad)}")
        return lib

    def ensure(self, folder: str | os.PathLike | None = None, cc: str | None = None) -> Path:
        """The compiled library for the current sources, built first if it is not in the cache."""
        path = self.path(folder, cc)
        if not path.is_file():
            self.build(path, cc)
        return path


#: The package's libraries by name.
LIBRARIES = {
    "fat_kernel": CLibrary("fat_kernel", _HERE / "control" / "fast_kernel", ("fat_kernel.c",),
                           ("fat_kernel.h",), "controller kernel"),
    "fat_engine": CLibrary("fat_engine", _HERE / "engine" / "native", ("fat_loop.c",),
                           ("fat_loop.h", "../../control/fast_kernel/fat_kernel.h"),
                           "engine's C loop", includes=lambda: [
                               _HERE / "control" / "fast_kernel", *_fmi_headers()]),
    "fat_csv": CLibrary("fat_csv", _HERE / "engine" / "native", ("csv_format.c",),
                        ("csv_format.h",), "result.csv formatter"),
}


def library(name: str) -> CLibrary:
    """The library called ``name`` (a key of :data:`LIBRARIES`)."""
    return LIBRARIES[name]


_fat_step = None


def fat_kernel():
    """The fast controller's compiled sample ``fat_step`` (`fatcosim.control.fast`), built on
    first use and loaded once per process, its struct layout checked against the ctypes mirror
    (`fatcosim.control.fast.layout_checks`): the ``kernel`` of `fatcosim.control.fast.FastFATController`.

    Raises
    ------
    fatcosim.control.fast.KernelUnavailable
        No C compiler, a failed build, or a library whose struct layout differs from ours.
    """
    global _fat_step
    if _fat_step is None:
        from .control import fast
        try:
            lib = library("fat_kernel").load("fat_layout", fast.layout_checks())
        except NativeBuildError as exc:
            raise fast.KernelUnavailable(f"the fast controller's C kernel is unavailable: {exc}") from None
        _fat_step = fast.bind_kernel(lib)
    return _fat_step


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fatcosim.native",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"libraries to build (default: all of {', '.join(LIBRARIES)})")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"folder for the libraries (default: {cache_dir()}, named by a source hash)")
    parser.add_argument("--force", action="store_true", help="build even if already cached")
    parser.add_argument("--cc", default=None, help="C compiler (default $CC, cc, gcc)")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in LIBRARIES]
    if unknown:
        parser.error(f"unknown library {', '.join(unknown)} (choose from {', '.join(LIBRARIES)})")
    status = 0
    for name in args.names or LIBRARIES:
        lib = LIBRARIES[name]
        try:
            path = (lib.build(lib.path(args.out, args.cc), cc=args.cc) if args.force
                    else lib.ensure(args.out, cc=args.cc))
        except NativeBuildError as exc:
            print(f"error: {name}: {exc}", file=sys.stderr)
            status = 1
            continue
        print(path)
    return status


if __name__ == "__main__":
    sys.exit(main())
