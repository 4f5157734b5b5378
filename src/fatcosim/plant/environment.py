"""The wall of a scenario as the plant FMU's parameters (``xe_*``, ``ke_*``; docs/plant.md).

The bottom of the plant layer: it reads a validated `fatcosim.scenario.schema.Scenario`'s
``environment`` (duck-typed, nothing of the scenario package is imported at run time), so the
plant wrapper, the engine and the exporters share one encoding of the environment profiles.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - annotations only
    from ..scenario.profiles import PlantTable
    from ..scenario.schema import Scenario

__all__ = ["env_parameters"]


def env_parameters(s: Scenario) -> dict[str, float | int | PlantTable]:
    """The plant FMU parameters encoding the environment profiles (docs/plant.md).

    Always ``xe_n`` (int), ``xe_offset``, ``xe_amplitude``, ``xe_period``, ``xe_phase``, and
    the same with ``ke_``. A linear table of at most `MAX_TABLE_ROWS` rows is sent as
    ``xe_t[i]``, ``xe_v[i]`` (i = 1..n); a longer or pchip one as ``xe_table_file``, whose
    value is a `PlantTable` that the plant wrapper writes to a file beside the extracted FMU
    (with ``xe_n = 0``). Only a profile with sines adds ``xe_sines_n`` and
    ``xe_sine_amplitude[i]``, ``xe_sine_period[i]``, ``xe_sine_phase[i]``; only one with a
    chirp adds ``xe_chirp_amplitude``, ``xe_chirp_f0``, ``xe_chirp_rate``, ``xe_chirp_t0``.
    So a plant from another tool that has just the classic set still takes a classic wall.

    Returns
    -------
    dict
        Empty when the scenario has no ``[environment]`` (`fatcosim.plant.fmu.FMUPlant`
        then refuses a plant that has these parameters).
    """
    out: dict[str, float | int | PlantTable] = {}
    if s.environment is None:
        return out
    for prefix, p in (("xe", s.environment.x_e), ("ke", s.environment.k_e)):
        if p.needs_table_file:
            out[f"{prefix}_n"] = 0
            out[f"{prefix}_table_file"] = p.plant_table()
        else:
            out[f"{prefix}_n"] = len(p.table)
            for i, (t, v) in enumerate(p.table, start=1):
                out[f"{prefix}_t[{i}]"] = t
                out[f"{prefix}_v[{i}]"] = v
        out[f"{prefix}_offset"] = p.offset
        out[f"{prefix}_amplitude"] = p.amplitude
        out[f"{prefix}_period"] = p.period
        out[f"{prefix}_phase"] = p.phase
        if p.sines:
            out[f"{prefix}_sines_n"] = len(p.sines)
            for i, sine in enumerate(p.sines, start=1):
                out[f"{prefix}_sine_amplitude[{i}]"] = sine.amplitude
                out[f"{prefix}_sine_period[{i}]"] = sine.period
                out[f"{prefix}_sine_phase[{i}]"] = sine.phase
        if p.chirp is not None:
            for k, v in p.chirp._asdict().items():
                out[f"{prefix}_chirp_{k}"] = v
    return out
