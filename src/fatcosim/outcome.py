"""What a command's library function returns, and the typed errors it raises (no exit status).

The studies (`fatcosim.studies.driver.drive` and the functions on it) and ``fatcosim run``
(`fatcosim.engine.batch.run_batch`) return an :class:`Outcome` or raise one of the errors
below; ``cli.py`` alone turns them into the process's exit status (`fatcosim.exits`). A
bottom-layer module: it imports nothing of fatcosim.
"""

from __future__ import annotations

import signal
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Outcome", "CommandError", "InputError", "BuildFailed", "WriteFailed"]


class CommandError(Exception):
    """A command that could not do its work (one line, ``str(exc)``).

    Attributes
    ----------
    signum : int or None
        The SIGINT / SIGTERM that came before the error (set by the driver), else None.
    """

    signum: int | None = None


class InputError(CommandError, ValueError):
    """Bad input (a file, a key, a value, a plant, an output folder fatcosim may not write):
    nothing was run."""


class BuildFailed(CommandError):
    """The default plant FMU could not be built (its one line already written)."""


class WriteFailed(CommandError):
    """Writing the results failed (a full disk, a folder removed under us); ``str(exc)`` is the
    whole line (``error: ...: writing failed (...); ...``), and nothing that looks complete is kept."""


@dataclass
class Outcome:
    """What a command did: what it planned, what came back, what failed or was lost, where.

    ``failed`` counts the runs the command does not accept (diverged where they should not,
    tripped a limit, crashed, timed out, lost), ``lost`` those of them the engine lost;
    ``signum`` is the SIGINT / SIGTERM that stopped it (what finished is written);
    ``complete`` is False when the command stopped before its whole result was written (after
    a signal, lost runs or a batch that cannot count).
    """

    #: The folder written (None when there was nothing to do and no folder was made).
    folder: Path | None = None
    #: The runs planned.
    planned: int = 0
    #: The runs that came back (with any status).
    finished: int = 0
    #: The runs not accepted (see above).
    failed: int = 0
    #: The runs the engine lost (status ``lost``).
    lost: int = 0
    #: SIGINT / SIGTERM after it came, else None.
    signum: int | None = None
    #: The whole result was written.
    complete: bool = True

    @property
    def ok(self) -> bool:
        """Whether everything ran as it should: complete, nothing failed or lost, no signal."""
        return self.complete and not self.failed and not self.lost and self.signum is None

    @property
    def signal_name(self) -> str | None:
        """``"SIGINT"`` / ``"SIGTERM"`` after a signal, else None."""
        return None if self.signum is None else signal.Signals(self.signum).name
