"""Why a run stopped: the stop codes of the C loop (one table) and the one formatter of the
``reason`` that both loops (`fatcosim.engine.master`'s Python loop, `fatcosim.engine.cloop`)
write into metrics.json.

:data:`STOP_CODES` lists the names of ``FatLoop.stop`` (``engine/native/fat_loop.h``, ``FL_*``) in
the order of their values; tests/test_stops.py reads the header and checks that they agree.
"""

from __future__ import annotations

__all__ = ["STOP_CODES", "stop_reason", "RUNNING", "END", "OUTPUT_NONFINITE", "FORCE", "TORQUE_NONFINITE",
           "TORQUE", "POSITION", "FMI", "FMI3_STOPPED"]

#: ``FatLoop.stop``'s codes (fat_loop.h's ``FL_<NAME>``), the value of each being its index.
STOP_CODES = ("RUNNING", "END", "OUTPUT_NONFINITE", "FORCE", "TORQUE_NONFINITE", "TORQUE", "POSITION",
              "FMI", "FMI3_STOPPED")
RUNNING, END, OUTPUT_NONFINITE, FORCE, TORQUE_NONFINITE, TORQUE, POSITION, FMI, FMI3_STOPPED = range(len(STOP_CODES))


def stop_reason(code: int, *, bad_outputs=(), f_e: float = 0.0, tau=(0.0, 0.0), max_force: float = 0.0,
                max_torque: float = 0.0, max_position_error: float = 0.0) -> str:
    """The ``reason`` of a run stopped by a limit or a non-finite value (the run's limits are
    ``[run]``'s ``max_force`` [N], ``max_torque`` [N m], ``max_position_error`` [m]).

    Parameters
    ----------
    code : int
        One of :data:`OUTPUT_NONFINITE` (``bad_outputs``: the names of the non-finite plant
        outputs), :data:`FORCE` (``f_e`` [N]), :data:`TORQUE_NONFINITE`, :data:`TORQUE` (``tau``,
        the two commands [N m]) or :data:`POSITION`.

    Raises
    ------
    ValueError
        Another code (the end of a run, or a plant failure, which the plant's `PlantError` reports).
    """
    if code == OUTPUT_NONFINITE:
        return f"non-finite plant output {', '.join(bad_outputs)}"
    if code == FORCE:
        return f"|f_e| = {abs(f_e):.4g} N exceeds run.max_force = {max_force:g} N"
    if code == TORQUE_NONFINITE:
        return "non-finite torque command"
    if code == TORQUE:
        return f"torque command ({tau[0]:.4g}, {tau[1]:.4g}) N m exceeds run.max_torque = {max_torque:g} N m"
    if code == POSITION:
        return f"position error exceeds run.max_position_error = {max_position_error:g} m"
    raise ValueError(f"stop code {code} ({STOP_CODES[code] if 0 <= code < len(STOP_CODES) else '?'}) has no reason text")
