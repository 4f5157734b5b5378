"""result.csv's rows as text, formatted in C: what ``np.savetxt(fmt="%.17g", delimiter=",")`` writes.

Every value of result.csv is written as Python's ``'%.17g' % v``, comma-separated, a
line per row: 17 significant digits, so that every value reads back as the same double
(the run's metrics can be recomputed from the file exactly). ``np.savetxt`` does that one
Python ``%`` per row: 15 times the C formatter's cost for a row of 28 columns, more than
a co-simulation step. `format_rows` does the same in C (``native/csv_format.c``, library
``fat_csv`` of `fatcosim.native`, built on first use and cached): a digit generator proved
to round correctly, with ``snprintf`` for the rare values it cannot decide (see the C
file), so the text is byte-for-byte the same (``tests/test_csv_format.py``).
``benchmarks/bench_csv.py`` measures them side by side (docs/performance.md).

Without a C compiler (or when the build fails) the same text comes from Python's ``%``
(`format_rows_python`), after one RuntimeWarning per process.

`write_rows` takes a text file or a binary one. To a binary file the C formatter's bytes go
as they are, straight from its buffer: no ``bytes``, no ``str``, no encoding (a text file's
route costs about 0.3-0.5 us a row more, most of it decoding and re-encoding ~400 bytes a
row, measured once beside the text route). `open_csv` opens result.csv in binary mode where
that writes the same bytes as text mode (``os.linesep`` is ``"\n"``), else as text.
"""

from __future__ import annotations

import ctypes
import io
import os
import threading
import warnings

import numpy as np

__all__ = ["CSV_FORMAT", "FormatterUnavailable", "format_rows", "format_rows_python",
           "load_formatter", "open_csv", "write_rows", "write_text"]

#: Number format of result.csv (the C formatter writes exactly this).
CSV_FORMAT = "%.17g"

#: Rows formatted per foreign call by `write_rows` (a buffer of 32 bytes a value).
BLOCK = 4096
#: Rows per ``str`` when `write_rows` writes to a text file: a str of 4096 rows (1.6 MB) costs
#: more to make and encode than 16 of 256 rows (measured 1.6 against 1.2 us a row).
TEXT_BLOCK = 256


class FormatterUnavailable(RuntimeError):
    """The C formatter cannot be built or loaded on this machine (the Python one still works)."""


_lock = threading.Lock()
_state: dict = {}  # "fn": the loaded fc_format_rows, or "error": why it is unavailable
_local = threading.local()  # each thread's output buffer (the call releases the GIL)


def load_formatter():
    """The compiled ``fc_format_rows`` (built on first use; loaded once per process).

    Raises
    ------
    FormatterUnavailable
        No C compiler or a failed build; raised again on every call (the build is not retried).
    """
    with _lock:
        if "fn" not in _state and "error" not in _state:
            from ..native import NativeBuildError, library
            try:
                lib = ctypes.CDLL(str(library("fat_csv").ensure()))
            except (NativeBuildError, OSError) as exc:
                _state["error"] = f"the C result.csv formatter is unavailable: {exc}"
            else:
                fn = lib.fc_format_rows
                fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p,
                               ctypes.c_long]
                fn.restype = ctypes.c_long
                _state["fn"] = fn
        if "error" in _state:
            raise FormatterUnavailable(_state["error"])
        return _state["fn"]


def _as_table(table) -> np.ndarray:
    """``table`` as a C-contiguous 2-D float64 array; a 1-D one is a column (as np.savetxt)."""
    table = np.asarray(table, dtype=np.float64)
    if table.ndim == 1:
        table = table[:, None]
    if table.ndim != 2:
        raise ValueError(f"expected a 1-D or 2-D array, got {table.ndim}-D")
    return np.ascontiguousarray(table)


def format_rows_python(table) -> str:
    """The rows as text by Python's ``%`` (np.savetxt's way, and the fallback)."""
    table = _as_table(table)
    row = ",".join([CSV_FORMAT] * table.shape[1]) + "\n"
    return "".join([row % tuple(r) for r in table.tolist()])


def _format_into(fn, table: np.ndarray) -> memoryview:
    """The rows' text as a view of this thread's buffer (valid until the thread's next call)."""
    nrows, ncols = table.shape
    if not nrows:
        return memoryview(b"")
    buf = getattr(_local, "buf", None)
    cap = len(buf) if buf is not None else 0
    n = fn(table.ctypes.data, nrows, ncols, ctypes.addressof(buf) if buf is not None else None, cap)
    if n < 0:  # the buffer is too small: -n bytes are needed
        buf = _local.buf = ctypes.create_string_buffer(max(-n, 2 * cap))
        _local.view = memoryview(buf).cast("B")
        n = fn(table.ctypes.data, nrows, ncols, ctypes.addressof(buf), len(buf))
    return _local.view[:n]


def _format_native(fn, table: np.ndarray) -> str:
    if not len(table):
        return ""
    return str(_format_into(fn, table), "ascii")


def format_rows(table, native: bool | None = None) -> str:
    """The rows of ``table`` (2-D, or 1-D as one column) as result.csv's lines, ``\\n``-ended.

    Each value is ``'%.17g' % v`` (``nan`` for any NaN, ``-0`` for negative zero, ``inf``),
    joined by ``,``: the text ``np.savetxt(f, table, delimiter=",", fmt="%.17g")`` writes.

    ``native``: True to require the C formatter (`FormatterUnavailable` if it is not there),
    False for Python's, None (default) for C when available, else Python after one
    RuntimeWarning per process.
    """
    table = _as_table(table)
    if native is False:
        return format_rows_python(table)
    try:
        fn = load_formatter()
    except FormatterUnavailable as exc:
        if native:
            raise
        if not _state.get("warned"):
            _state["warned"] = True
            warnings.warn(f"{exc}; writing result.csv with Python's formatting (same text, about "
                          "10x slower)", RuntimeWarning, stacklevel=2)
        return format_rows_python(table)
    return _format_native(fn, table)


def _is_binary(f) -> bool:
    return isinstance(f, (io.RawIOBase, io.BufferedIOBase))


def write_rows(f, table, block: int = BLOCK) -> None:
    """Write the rows of ``table`` to ``f`` as `format_rows` gives them, ``block`` rows at a time.

    ``f`` is a text file, or a binary one (`io.RawIOBase` or `io.BufferedIOBase`), which gets the
    ASCII bytes of the same text (``\n``-ended lines, untranslated) straight from the C
    formatter's buffer. A text file gets ``str`` pieces of at most :data:`TEXT_BLOCK` rows.
    """
    table = _as_table(table)
    if not len(table):
        return
    if _is_binary(f):
        try:
            fn = load_formatter()
        except FormatterUnavailable:
            fn = None
        if fn is not None:
            for i in range(0, len(table), block):
                f.write(_format_into(fn, table[i:i + block]))
            return
        for i in range(0, len(table), block):  # the fallback (it warns once)
            f.write(format_rows(table[i:i + block]).encode("ascii"))
        return
    block = min(block, TEXT_BLOCK)
    for i in range(0, len(table), block):
        f.write(format_rows(table[i:i + block]))


def write_text(f, text: str) -> None:
    """Write ``text`` (a header line) to a text or binary file (as UTF-8), beside `write_rows`."""
    f.write(text.encode("utf-8") if _is_binary(f) else text)


def open_csv(path):
    """Open ``path`` to write result.csv: binary (`write_rows`'s fast way) where the text written
    in text mode would be the same bytes, i.e. where ``os.linesep`` is ``"\n"``; else text mode
    (``"w"``, lines ended by ``os.linesep`` as np.savetxt's). Use `write_text` and `write_rows`."""
    return open(path, "wb") if os.linesep == "\n" else open(path, "w")
