"""The plant child's messages: length-prefixed JSON frames over a pipe, both ways.

Nothing read is ever executed: a frame is an 8-byte little-endian length, then JSON (a list
``[kind, ...]``; NaN and infinities included). A frame larger than :data:`MAX_MESSAGE` or not of
that shape ends the conversation (:class:`ProtocolError`). Used by `fatcosim.engine.child`
(the parent's side) and `fatcosim.engine.serve` (the child's).
"""

from __future__ import annotations

import json
import os
import select
import struct
import time
from pathlib import Path

__all__ = ["ProtocolError", "MAX_MESSAGE"]

_HEADER = struct.Struct("<Q")
#: The largest message either side accepts [bytes] (a run's end with its log is some kB).
MAX_MESSAGE = 64 << 20


def _plain(obj):
    """JSON for what json does not know: numpy scalars and arrays, paths."""
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not plain data")


def _write_frame(fd: int, obj) -> None:
    """One message: a length, then ``obj`` as JSON (NaN and infinities included)."""
    data = json.dumps(obj, default=_plain, separators=(",", ":")).encode()
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


class ProtocolError(EOFError):
    """The other side sent something that is not a message of ours (treated as its end)."""


class _FrameReader:
    """Reads length-prefixed JSON messages (lists ``[kind, ...]``) from a file descriptor,
    never blocking past a deadline. Only data comes out: nothing read is executed."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.buf = bytearray()

    def _take(self):
        if len(self.buf) < _HEADER.size:
            return None
        (n,) = _HEADER.unpack_from(self.buf)
        if n > MAX_MESSAGE:
            raise ProtocolError(f"a message of {n} bytes")
        if len(self.buf) < _HEADER.size + n:
            return None
        data = bytes(self.buf[_HEADER.size:_HEADER.size + n])
        del self.buf[:_HEADER.size + n]
        try:
            msg = json.loads(data)
        except ValueError:
            raise ProtocolError("a message that is not JSON") from None
        if not (isinstance(msg, list) and msg and isinstance(msg[0], str)):
            raise ProtocolError("a message without its kind")
        return msg

    def next(self, wait: float):
        """The next message, or None when nothing complete arrived within ``wait`` seconds.

        Raises EOFError when the other side closed the pipe (a partial frame is dropped).
        """
        msg = self._take()
        if msg is not None:
            return msg
        end = time.monotonic() + wait
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            ready, _, _ = select.select([self.fd], [], [], left)
            if not ready:
                return None
            data = os.read(self.fd, 1 << 20)
            if not data:
                raise EOFError
            self.buf += data
            msg = self._take()
            if msg is not None:
                return msg
