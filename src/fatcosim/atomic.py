"""Atomic file writes: a file is written under a temporary name beside it and renamed into place.

A reader (or a crash, a signal, a full disk) sees the old file or the new one whole, never a
half-written one: the rename (``os.replace``) is atomic on POSIX within one filesystem, and the
temporary file is removed when writing it fails. Every file fatcosim writes in one piece (a
metrics.json, an output folder's marker, a checkpoint, a built FMU or library) goes through
:func:`replacing`. Standard library only: every layer may use it.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator

__all__ = ["replacing", "write_atomic"]


@contextlib.contextmanager
def replacing(path: str | os.PathLike, tmp: str | os.PathLike | None = None, *, mode: int | None = None,
              fsync: bool = False) -> Iterator[Path]:
    """Context manager: the temporary path to write; renamed onto ``path`` when the block ends.

    Parameters
    ----------
    path : str or Path
        The file to replace (or create).
    tmp : str or Path, optional
        The temporary file's path, in ``path``'s folder (a name an output folder's marker
        claims, for example); default a fresh unique name ``.<name>.<random>.part`` there.
    mode : int, optional
        Permission bits given to the file before the rename (``0o755`` for a library).
    fsync : bool
        Flush the file to disk before the rename (a checkpoint that must survive a power cut).

    Yields
    ------
    Path
        The temporary path. On an exception in the block it is removed and the exception
        propagates (``path`` untouched).
    """
    path = Path(path)
    if tmp is None:
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
        os.close(fd)
        tmp = name
    tmp = Path(tmp)
    try:
        yield tmp
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        if mode is not None:
            os.chmod(tmp, mode)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_atomic(path: str | os.PathLike, data: str | bytes, tmp: str | os.PathLike | None = None, *,
                 fsync: bool = False) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` through :func:`replacing`; returns ``path``."""
    with replacing(path, tmp, fsync=fsync) as t:
        if isinstance(data, str):
            t.write_text(data, encoding="utf-8")
        else:
            t.write_bytes(data)
    return Path(path)
