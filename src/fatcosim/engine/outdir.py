"""Output folders that never look complete when they are not: temporary names, locks, checks.

- :class:`StagedDir`: a folder written under a temporary name (``.<name>.part-<pid>``)
  beside its final place and renamed into place when done; a folder already there is
  replaced whole (no stale file of an earlier run survives). Until the rename, a crash
  or ``kill -9`` leaves only the temporary folder, which no reader takes for a result.
- :class:`OutputLock`: an exclusive lock (``flock``) on a lock file, so that a second
  ``fatcosim`` writing into the same output folder stops with a clear error.
- :func:`check_output_root`: before any run starts, the output root can be made and
  written, and every run folder's name is valid there.
- Ownership: every folder fatcosim makes for output holds a marker, :data:`MARKER`, that
  names the kind of folder and every file fatcosim wrote there (relative paths).
  :func:`check_replaceable` allows replacing a folder only when it is absent, empty, or
  marked with every file in it listed; :class:`OwnedFolder` keeps the marker of a folder
  written as it goes (sweep, tune, baselines) one step ahead of the files. See
  docs/execution.md, "Output folders: what fatcosim replaces".
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import stat
import uuid
from pathlib import Path, PurePosixPath

from ..atomic import write_atomic

__all__ = ["OutputError", "OutputLock", "StagedDir", "OwnedFolder", "check_output_root", "check_replaceable", "run_locked",
           "clear_owned", "read_marker", "write_marker", "write_failure", "remove_stale", "PART", "MARKER", "KINDS"]

#: Marker in the temporary names of folders being written.
PART = ".part-"
_NAME_MAX = 255


class OutputError(ValueError):
    """An output location that cannot be used (one line; exit status 2)."""


def _part_name(name: str) -> str:
    return f".{name}{PART}{os.getpid()}-{uuid.uuid4().hex[:6]}"


#: The marker file of a folder fatcosim made: ``{"written_by": "fatcosim", "kind", "version", "files"}``.
MARKER = ".fatcosim-owner.json"
#: The kinds of folder a marker names (the command, or the report's run folders: "run").
KINDS = ("run", "report", "sweep", "tune", "baselines")
#: How many of the files in the way an error names before "and N more".
_SHOWN = 5


def _version() -> str:
    from .. import __version__
    return __version__


def _listed_paths(folder: Path, files) -> set[str]:
    """The marker's list as a set, refusing what fatcosim never writes (absolute paths, ``..``)."""
    out = set()
    if not isinstance(files, list):
        raise OutputError(f"{folder / MARKER}: not a valid fatcosim marker (\"files\" is not a list); "
                          f"not replacing {folder}")
    for f in files:
        p = PurePosixPath(f) if isinstance(f, str) else None
        if p is None or not f or "\0" in f or p.is_absolute() or ".." in p.parts or str(p) != f:
            raise OutputError(f"{folder / MARKER}: not a valid fatcosim marker (it lists {f!r}, which is not a "
                              f"plain path inside the folder); not replacing {folder}")
        out.add(f)
    return out


def read_marker(folder: str | Path) -> dict | None:
    """The marker of ``folder`` (kind, version, files as a set), or None when it has none.

    Raises
    ------
    OutputError
        A marker that is not valid JSON, not of fatcosim, or lists a path outside the folder.
    """
    folder = Path(folder)
    path = folder / MARKER
    if not path.exists() and not path.is_symlink():
        return None
    bad = f"{path}: not a valid fatcosim marker"
    if path.is_symlink() or not path.is_file():
        raise OutputError(f"{bad} (not a plain file); not replacing {folder}")
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise OutputError(f"{bad} ({type(exc).__name__}); not replacing {folder}") from None
    if not isinstance(data, dict) or data.get("written_by") != "fatcosim" or data.get("kind") not in KINDS:
        raise OutputError(f"{bad} (no \"written_by\": \"fatcosim\" with a known \"kind\"); not replacing {folder}")
    return {"kind": data["kind"], "version": data.get("version"), "files": _listed_paths(folder, data.get("files"))}


def write_marker(folder: str | Path, kind: str, files) -> None:
    """Write ``folder``'s marker listing ``files`` (relative paths), atomically (a temporary file
    renamed; the temporary name is the marker's own and never counts as a file in the way)."""
    folder = Path(folder)
    data = {"written_by": "fatcosim", "kind": kind, "version": _version(), "files": sorted(set(files))}
    write_atomic(folder / MARKER, json.dumps(data, indent=1) + "\n", folder / (MARKER + ".tmp"))


def _walk_files(folder: Path) -> list[str]:
    """Every entry of ``folder`` that is not a folder (files, links, devices), as relative paths,
    without following links; the marker and its temporary file left out."""
    def fail(exc: OSError):  # a subfolder that cannot be read is never taken for an empty one
        raise exc

    out = []
    for dirpath, dirnames, filenames in os.walk(folder, onerror=fail, followlinks=False):
        rel = Path(dirpath).relative_to(folder)
        for d in list(dirnames):
            if os.path.islink(os.path.join(dirpath, d)):  # a link to a folder counts as a file
                dirnames.remove(d)
                filenames.append(d)
        for f in filenames:
            r = (rel / f).as_posix()
            if r not in (MARKER, MARKER + ".tmp"):
                out.append(r)
    return sorted(out)


def _not_ours(folder: Path, listed: set[str]) -> list[str]:
    """The entries of ``folder`` fatcosim cannot prove it wrote: not listed, or not a plain file."""
    out = []
    for r in _walk_files(folder):
        if r not in listed or not stat.S_ISREG(os.lstat(folder / r).st_mode):
            out.append(r)
    return out


def _few(names: list[str]) -> str:
    shown = ", ".join(names[:_SHOWN])
    return shown + (f" and {len(names) - _SHOWN} more" if len(names) > _SHOWN else "")


def check_replaceable(folder: str | Path, kind: str) -> dict | None:
    """Check that fatcosim may replace (or empty) ``folder`` with a folder of ``kind``.

    Allowed: an absent folder, an empty one, or one whose marker is of ``kind`` and lists
    every file in it (a listed file that is gone is fine). Returns the marker (None for an
    absent or empty folder).

    Raises
    ------
    OutputError
        One line naming the folder and the files in the way (a few, then "and N more"):
        a file or a link where the folder goes, a folder without a marker, an invalid
        marker, a marker of another kind, or files the marker does not list.
    """
    folder = Path(folder)
    try:
        return _check_replaceable(folder, kind)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot read what is in it ({exc.strerror or exc}); not replacing it") from None


def _check_replaceable(folder: Path, kind: str) -> dict | None:
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise OutputError(f"{folder}: exists and is not a folder; fatcosim replaces only folders it wrote")
    if not folder.exists() or not any(folder.iterdir()):
        return None
    marker = read_marker(folder)
    advice = "move them away or choose another --out"
    if marker is None:
        raise OutputError(f"{folder}: not a folder fatcosim wrote (no {MARKER}); not replacing it, it holds "
                          f"{_few(_walk_files(folder)) or 'empty folders'} ({advice})")
    if marker["kind"] != kind:
        raise OutputError(f"{folder}: a fatcosim {marker['kind']} folder, not a {kind} folder; not replacing it "
                          "(remove it yourself or choose another --out)")
    foreign = _not_ours(folder, marker["files"])
    if foreign:
        raise OutputError(f"{folder}: holds {len(foreign)} file(s) fatcosim did not write: {_few(foreign)}; "
                          f"not replacing it ({advice})")
    return marker


def clear_owned(folder: str | Path, kind: str) -> None:
    """Empty ``folder`` of what fatcosim wrote there, after :func:`check_replaceable` passes:
    each file found (all listed) is removed, then the empty subfolders, then the marker."""
    folder = Path(folder)
    if check_replaceable(folder, kind) is None:
        return
    for r in _walk_files(folder):
        (folder / r).unlink()
    for dirpath, dirnames, _ in os.walk(folder, topdown=False):
        for d in dirnames:
            os.rmdir(os.path.join(dirpath, d))
    (folder / (MARKER + ".tmp")).unlink(missing_ok=True)
    (folder / MARKER).unlink(missing_ok=True)


class OwnedFolder:
    """A folder written as it goes (a sweep, a tune, the baselines study) and its marker.

    :meth:`claim` lists files in the marker before they are created, so a crash never
    leaves a file fatcosim wrote that the marker omits. ``resume=True`` keeps the files
    of a marked folder of ``kind`` (``tune --resume``); otherwise the folder is emptied
    (:func:`clear_owned`) and a new marker written.

    Raises
    ------
    OutputError
        From :func:`check_replaceable` (or, with ``resume``, a folder without a valid marker
        of ``kind``).
    """

    def __init__(self, folder: str | Path, kind: str, *, resume: bool = False) -> None:
        self.folder, self.kind = Path(folder), kind
        if resume:
            marker = read_marker(self.folder) if self.folder.is_dir() else None
            if marker is None or marker["kind"] != kind:
                what = "no marker" if marker is None else f"a {marker['kind']} folder"
                raise OutputError(f"{self.folder}: not a {kind} folder fatcosim wrote ({what}, {MARKER}); "
                                  "nothing to resume")
            self.files = set(marker["files"])
        else:
            check_replaceable(self.folder, kind)
            self.folder.mkdir(parents=True, exist_ok=True)
            clear_owned(self.folder, kind)
            self.files = set()
        write_marker(self.folder, kind, self.files)

    def claim(self, *names: str) -> None:
        """List ``names`` (relative paths, ``/``-separated) in the marker, rewriting it if any is new."""
        new = set(names) - self.files
        if new:
            _listed_paths(self.folder, sorted(new))
            self.files |= new
            write_marker(self.folder, self.kind, self.files)

    def path(self, name: str, *tmp_suffixes: str) -> Path:
        """Claim ``name`` (and ``name + suffix`` for each temporary name it is written through)
        and return its path."""
        self.claim(name, *(name + t for t in tmp_suffixes))
        return self.folder / name


def write_failure(what: str, exc: OSError, kept: str) -> str:
    """The one line of a write that failed (a full disk, a folder removed under us):
    ``error: WHAT: writing failed (REASON: FILE); KEPT``."""
    where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
    return f"error: {what}: writing failed ({exc.strerror or exc}{where}); {kept}"


def check_output_root(root: str | Path, names=(), kind: str | None = "run") -> Path:
    """Make ``root`` if needed and check it is a writable folder and that each of ``names``
    (and its temporary name) is a valid entry in it that may be written: one
    :func:`check_replaceable` allows for ``kind`` (None: only that it is not a file or a
    link). Returns ``root``.

    Raises
    ------
    OutputError
        Naming ``root`` (or the name) and what is wrong.
    """
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise OutputError(f"{root}: the output location exists and is not a folder")
    for name in names:
        if "/" in name or name in ("", ".", ".."):
            raise OutputError(f"{root}: {name!r} is not a valid folder name")
        n = len(_part_name(name).encode())
        if n > _NAME_MAX:
            raise OutputError(f"{root}: the run folder name {name[:40]!r}... is {len(name.encode())} bytes long; "
                              f"at most {_NAME_MAX - (n - len(name.encode()))} are possible here")
        target = root / name
        if (target.exists() or target.is_symlink()) and (target.is_symlink() or not target.is_dir()):
            raise OutputError(f"{target}: exists and is not a folder; fatcosim replaces only folders it wrote")
        if kind is not None:
            check_replaceable(target, kind)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{root}: cannot create the output folder: {exc.strerror or exc}") from None
    probe = root / _part_name("write-test")
    try:
        probe.mkdir()
        probe.rmdir()
    except OSError as exc:
        raise OutputError(f"{root}: the output folder is not writable: {exc.strerror or exc}") from None
    return root


def _writer_alive(name: str) -> bool:
    """Whether the process that made the temporary folder ``name`` still runs."""
    try:
        pid = int(name.rsplit(PART, 1)[1].split("-", 1)[0])
    except (IndexError, ValueError):
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def remove_stale(root: str | Path, prefix: str = "") -> list[Path]:
    """Remove the temporary folders (``.<prefix>...part-<pid>-...``) that killed earlier writers
    left in ``root``; folders of a process still running are left alone."""
    removed = []
    root = Path(root)
    if not root.is_dir():
        return removed
    for p in root.iterdir():
        if (p.name.startswith("." + prefix) and PART in p.name and p.is_dir()
                and not _writer_alive(p.name)):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


class OutputLock:
    """An exclusive, non-blocking lock on ``path`` (a lock file, created if needed).

    Raises :class:`OutputError` on entry when another process holds it. The lock goes
    with the process (also on ``kill -9``); the lock file itself stays.
    """

    def __init__(self, path: str | Path, what: str) -> None:
        self.path, self.what = Path(path), what
        self._fd: int | None = None

    def __enter__(self) -> "OutputLock":
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(f"{self.path}: cannot create the lock file: {exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            other = ""
            try:
                other = os.pread(fd, 32, 0).decode().strip()
            except OSError:
                pass
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                who = f" (pid {other})" if other.isdigit() else ""
                raise OutputError(f"{self.what}: another fatcosim{who} is writing there; wait for it to "
                                  "finish or choose another --out") from None
            raise OutputError(f"{self.path}: cannot lock: {exc.strerror or exc}") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class StagedDir:
    """A folder ``parent/name`` of ``kind`` written under a temporary name and renamed into place.

    Use :attr:`path` while writing; :meth:`commit` writes the marker (every file written,
    :data:`MARKER`) and renames the folder to :attr:`final`, replacing an earlier one whole
    only when :func:`check_replaceable` allows it; :meth:`discard` removes it.
    """

    def __init__(self, parent: str | Path, name: str, kind: str) -> None:
        self.parent = Path(parent)
        self.kind = kind
        self.final = self.parent / name
        self.path = self.parent / _part_name(name)
        self.path.mkdir(parents=True)
        self.done = False

    def commit(self) -> Path:
        """Mark, rename into place (an earlier folder of that name is removed) and return the final path.

        Raises
        ------
        OutputError
            The folder in the way is not one fatcosim may replace (it changed since the check
            before the run); it is left as it is.
        """
        write_marker(self.path, self.kind, _walk_files(self.path))
        old = None
        if self.final.exists() or self.final.is_symlink():
            check_replaceable(self.final, self.kind)  # never replace a file, a link or what is not ours
            old = self.parent / _part_name(self.final.name + ".old")
            os.rename(self.final, old)
        os.rename(self.path, self.final)
        self.done = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return self.final

    def discard(self) -> None:
        """Remove the temporary folder (nothing happens after :meth:`commit`)."""
        if not self.done:
            shutil.rmtree(self.path, ignore_errors=True)
            self.done = True


def run_locked(out: str | Path, body):
    """``body()``'s result, got while this process holds the lock of the study folder ``out``
    (``.NAME.lock`` beside it, as a report's): a second sweep, tune or baselines into the same
    folder is refused with :class:`OutputError` (one line), before anything is checked or run.
    The lock goes when ``body`` returns or raises (or with the process, also on ``kill -9``);
    the lock file stays."""
    out = Path(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out.parent}: cannot make the folder: {exc.strerror or exc}") from None
    lock = OutputLock(out.parent / f".{out.name}.lock", str(out)).__enter__()
    try:
        return body()
    finally:
        lock.__exit__(None, None, None)
