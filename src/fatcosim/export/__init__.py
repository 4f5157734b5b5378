"""Exports of a scenario for other tools: the controller as an FMU (`fatcosim.export.controller`),
the closed loop as an SSP (`fatcosim.export.ssp`), and the exported FMU as fatcosim's own
controller (`fatcosim.export.fmu_controller`). See docs/export.md."""

__all__ = ["ExportError"]


class ExportError(ValueError):
    """A scenario holds something an export cannot carry (one line, naming the field)."""
