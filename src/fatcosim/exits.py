"""The exit statuses of every ``fatcosim`` command, written once (``fatcosim --help``).

0 ok; 1 a run failed (diverged where it should not, tripped a limit, crashed, timed out, was
lost) or writing the results failed; 2 bad input (nothing run); 3 the plant FMU build failed;
128 + the signal's number after SIGINT / SIGTERM (130 / 143,
`fatcosim.engine.interrupt.exit_status`). A bottom-layer module: the engine, the studies and
the command lines import it; only ``cli.py`` turns a command's outcome into the process's status.
"""

from __future__ import annotations

__all__ = ["EXIT_OK", "EXIT_FAILED", "EXIT_INPUT", "EXIT_BUILD"]

EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_BUILD = 0, 1, 2, 3
