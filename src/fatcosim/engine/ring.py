"""Recorded samples in shared memory: the plant's process writes each row, its parent reads them.

A :class:`SampleRing` is a ring of :data:`ROWS` rows of :data:`fatcosim.engine.derived.MEASURED`
float64 values behind a small header, in one shared mapping. The writer (the co-simulation
loop in the plant's child process, `fatcosim.engine.child`; in C, ``native/fat_loop.c``)
stores a row, then publishes the count of rows written (``head``). The reader (the parent,
`fatcosim.engine.child.ChildRunner`) copies the rows between what it took last (``tail``)
and ``head``, then publishes ``tail``. A writer that gets :data:`ROWS` rows ahead waits for
the reader. The mapping is the parent's: when the child dies (a crash, ``_exit``, a kill
after a hang) every row it published is still there, so a run loses at most the step in
progress. Only plain numbers cross: nothing the child writes is ever executed or unpickled.

Header (int64, native byte order): ``head`` at byte 0, ``capacity`` (rows) at byte 8, ``tail``
at byte 64 (its own cache line: the writer stores ``head`` after every row). The C loop
publishes with release stores and reads ``tail`` with acquire loads; the Python writer
(:meth:`SampleRing.put`, the Python loop) and reader rely on the stores of one process being
seen in order by the other, which x86-64 guarantees (a weakly ordered CPU would need fences
there).

In one process (`fatcosim.engine.master.run_stream` with a ``sink``) the C loop writes into
a private ring of one chunk, which the loop itself empties into the sink.
"""

from __future__ import annotations

import mmap
import os
import struct
import time

import numpy as np

from .derived import MEASURED

__all__ = ["SampleRing", "RingError", "ROWS", "WIDTH"]

#: Values a row holds (MEASURED).
WIDTH = len(MEASURED)
#: Rows a ring holds by default (0.75 MB: what the child may run ahead of its parent).
ROWS = 4096
_HEADER = 128
_ROW = struct.Struct(f"={WIDTH}d")
_I64 = struct.Struct("=q")
#: How long a writer whose ring is full sleeps before it looks again [s].
FULL_WAIT_S = 0.0005


class RingError(ValueError):
    """The ring's counts are not what a writer of ours leaves (the reader stops reading it)."""


def _shared_file(size: int) -> int:
    """A file descriptor of ``size`` zero bytes that lives in memory only (memfd), or an
    unlinked temporary file where memfd does not exist."""
    try:
        fd = os.memfd_create("fatcosim-ring")
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        import tempfile
        fd, name = tempfile.mkstemp(prefix="fatcosim-ring-")
        os.unlink(name)
    os.ftruncate(fd, size)
    return fd


class SampleRing:
    """A ring of recorded rows in shared memory (see the module docstring).

    Parameters
    ----------
    rows : int
        Rows it holds (when it is created here).
    fd : int, optional
        The file descriptor of an existing ring to map (the child's side); default: a new
        ring in memory that a child can map through :attr:`fd`.
    shared : bool
        ``False``: private memory of this process, no file (the in-process chunk buffer).

    Attributes
    ----------
    fd : int or None
        The descriptor to hand to a child process (None for a private ring).
    capacity : int
        Rows it holds.
    """

    def __init__(self, rows: int = ROWS, fd: int | None = None, shared: bool = True) -> None:
        self._own_fd = False
        if fd is not None:
            head = mmap.mmap(fd, _HEADER)
            rows = _I64.unpack_from(head, 8)[0]
            head.close()
            if not 0 < rows < 1 << 32:
                raise RingError(f"not a sample ring (capacity {rows})")
        elif shared:
            fd = _shared_file(_HEADER + rows * WIDTH * 8)
            self._own_fd = True
        self.fd = fd
        self.capacity = int(rows)
        size = _HEADER + self.capacity * WIDTH * 8
        self._map = mmap.mmap(-1 if fd is None else fd, size)
        self._index = np.frombuffer(self._map, dtype=np.int64, count=_HEADER // 8)
        self.data = np.frombuffer(self._map, dtype=np.float64, offset=_HEADER).reshape(self.capacity, WIDTH)
        if self._own_fd or fd is None:
            _I64.pack_into(self._map, 8, self.capacity)
        self._written = int(self._index[0])  # the writer's count (it is the only writer)
        self._taken = int(self._index[8])  # the reader's count

    # addresses for the C loop
    @property
    def head_address(self) -> int:
        """Address of ``head`` (rows published)."""
        return self._index.ctypes.data

    @property
    def tail_address(self) -> int:
        """Address of ``tail`` (rows taken)."""
        return self._index.ctypes.data + 64

    @property
    def rows_address(self) -> int:
        """Address of the first row."""
        return self.data.ctypes.data

    @property
    def written(self) -> int:
        """Rows published so far."""
        return int(self._index[0])

    @property
    def waiting(self) -> int:
        """Rows published and not yet taken."""
        return int(self._index[0]) - int(self._index[8])

    def reset(self) -> None:
        """Empty the ring (before a run, while no one writes)."""
        self._index[0] = self._index[8] = 0
        self._written = self._taken = 0

    def start(self) -> None:
        """The writer's side: take up the counts as they are (call before writing a run)."""
        self._written, self._taken = int(self._index[0]), int(self._index[8])

    def synced(self, written: int) -> None:
        """The writer's side: ``written`` rows were published by C (keep the count)."""
        self._written = int(written)

    def put(self, row) -> None:
        """Write one row (a sequence of :data:`WIDTH` floats) and publish it; waits while the
        ring is full."""
        n = self._written
        if n - int(self._index[8]) >= self.capacity:
            while n - int(self._index[8]) >= self.capacity:
                time.sleep(FULL_WAIT_S)
        _ROW.pack_into(self._map, _HEADER + (n % self.capacity) * _ROW.size, *row)
        self._written = n + 1
        _I64.pack_into(self._map, 0, n + 1)

    def take(self) -> np.ndarray | None:
        """The reader's side: a copy of the rows published since the last take (None if none),
        and room for as many new ones."""
        head = int(self._index[0])
        t = self._taken
        if head <= t:
            return None
        if head - t > self.capacity:  # only a writer that broke the protocol gets here
            raise RingError(f"sample ring overrun ({head - t} rows waiting in {self.capacity})")
        i, j = t % self.capacity, head % self.capacity
        if i < j:
            rows = self.data[i:j].copy()
        else:
            rows = np.concatenate([self.data[i:], self.data[:j]])
        self._taken = head
        self._index[8] = head
        return rows

    def close(self) -> None:
        """Unmap the ring (and close its descriptor if it was made here)."""
        self._index = self.data = None
        try:
            self._map.close()
        except BufferError:  # pragma: no cover - a view still alive; freed with it
            pass
        if self._own_fd and self.fd is not None:
            os.close(self.fd)
            self.fd = None
