"""fatcosim: FAT adaptive force-tracking impedance control as an FMI co-simulation.

The front door (docs/api.md)::

    import fatcosim
    r = fatcosim.simulate("4.1_ke40k", set=["controller.k_f=20"])
    r.metrics["max_abs_ef"], r.data["time"], r.data["f_e"], r.data.units["f_e"]

The names below are imported on first use (module ``__getattr__``), so that ``import fatcosim``
costs next to nothing (the command line imports only what a command needs).
"""

__version__ = "0.1.0"

#: public name -> (module, attribute), imported on first access
_LAZY = {
    "simulate": ("fatcosim.api", "simulate"),
    "SimulationResult": ("fatcosim.api", "SimulationResult"),
    "SimulationError": ("fatcosim.api", "SimulationError"),
    "Trace": ("fatcosim.api", "Trace"),
    "load_scenario": ("fatcosim.scenario.schema", "load_scenario"),
    "Scenario": ("fatcosim.scenario.schema", "Scenario"),
    "ScenarioError": ("fatcosim.scenario.schema", "ScenarioError"),
    "PlantError": ("fatcosim.plant.fmu", "PlantError"),
    "BuildError": ("fatcosim.plant.build", "BuildError"),
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str):
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'fatcosim' has no attribute {name!r}") from None
    import importlib

    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value  # later accesses skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
