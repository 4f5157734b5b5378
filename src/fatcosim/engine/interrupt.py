"""SIGINT and SIGTERM as a clean stop: the first one asks the runs to end, never a traceback.

:class:`StopSignals` replaces the handlers of SIGINT and SIGTERM while a command runs.
The first signal is recorded (:attr:`signum`), calls ``on_stop`` (e.g. forward the
interruption to the plant's child process) and, while :attr:`StopSignals.armed`, raises
:class:`Stopped` in the main thread to leave a blocking wait (the Dask client's). Later
signals are only recorded: the cleanup that saves the partial results is not cut short.
The exit status after a stop is ``128 + signum`` (130 for SIGINT, 143 for SIGTERM).
"""

from __future__ import annotations

import signal
import threading
import time
from typing import Callable

__all__ = ["StopSignals", "Stopped", "exit_status", "STOP_SIGNALS"]

#: The signals that stop a command.
STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})


class Stopped(BaseException):
    """Raised by :class:`StopSignals` (``raise_first=True``) on the first SIGINT/SIGTERM."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def exit_status(signum: int) -> int:
    """The conventional exit status after a signal: 128 + its number."""
    return 128 + int(signum)


class StopSignals:
    """Context manager: SIGINT/SIGTERM recorded as a stop request (see the module docstring)."""

    def __init__(self, on_stop: Callable[[int], None] | None = None, raise_first: bool = False) -> None:
        self.on_stop = on_stop
        #: Raise :class:`Stopped` on the first signal (set it only around a blocking wait).
        self.armed = raise_first
        self.signum: int | None = None
        #: ``time.monotonic()`` of the first signal (None before).
        self.at: float | None = None
        self._raised = False
        self._old: dict = {}

    @property
    def name(self) -> str | None:
        """``"SIGINT"`` or ``"SIGTERM"`` once stopped."""
        return None if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int | None:
        """130 / 143 once stopped by SIGINT / SIGTERM, else None."""
        return None if self.signum is None else exit_status(self.signum)

    def _handler(self, signum, frame) -> None:
        first = self.signum is None
        if first:
            self.signum, self.at = signum, time.monotonic()
        if self.on_stop is not None:
            self.on_stop(signum)
        if self.armed and not self._raised:
            self._raised = True
            raise Stopped(signum)

    def __enter__(self) -> "StopSignals":
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()
