"""The closed loop as an SSP archive (System Structure and Parameterization 1.0), docs/export.md.

``CASE.ssp`` is a zip holding ``SystemStructure.ssd`` (two components, ``plant`` and
``controller``, and the connections q1 q2 dq1 dq2 f_e -> controller, tau1 tau2 -> plant),
``resources/FingerPlant.fmu`` (or the scenario's plant FMU, when it follows the plant contract's
names), ``resources/FatController.fmu`` (`fatcosim.export.controller`), one parameter set per
component, both named :data:`PARAMETER_SET` (``resources/plant.ssv``: the scenario's plant and
environment parameters; ``resources/controller.ssv``: every controller parameter), and the default experiment: start,
stop and the fixed step ``run.step`` (the OSP annotation libcosim reads as its base step).

A fixed-step SSP master such as libcosim is Jacobi: the run equals
``fatcosim run SCENARIO --set run.coupling=jacobi`` (tests/test_ssp.py).
"""

from __future__ import annotations

import math
import tempfile
import xml.sax.saxutils as su
import zipfile
from pathlib import Path

from ..plant.environment import env_parameters
from ..scenario.schema import PlantTable, Scenario
from . import ExportError
from .controller import INPUTS, INTEGERS, MODEL_IDENTIFIER, OUTPUTS, REALS, build_controller_fmu, start_values

__all__ = ["write_ssp", "plant_parameters", "system_structure", "CONNECTIONS", "PARAMETER_SET"]

#: The name of both components' parameter sets: libcosim applies a component's first set
#: whatever its name; ecos applies the set named in ``init(parameter_set=...)`` to every
#: component, so one name gives both the scenario's values.
PARAMETER_SET = "scenario"

#: (plant output, controller input) and (controller output, plant input).
CONNECTIONS = ([("plant", n, "controller", n) for n, _, _ in INPUTS]
               + [("controller", n, "plant", n) for n in ("tau1", "tau2")])
_PLANT_OUT = ("q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e")
_SSD_NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
           'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
           'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
           'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"')


def plant_parameters(scenario: Scenario) -> dict[str, float | int | bool]:
    """The plant FMU's parameter values of ``scenario``: ``plant.parameters`` and the
    environment's (`fatcosim.plant.environment.env_parameters`), by the FMU's names.

    Raises
    ------
    ExportError
        For what the SSP cannot carry: a plant mapped by ``[plant.variables]`` or
        ``[plant.parameter_names]`` (factors, offsets and other names), a Model Exchange plant,
        or an environment table too long for the plant's inline rows (a table file).
    """
    pc = scenario.plant
    if pc.variables:
        raise ExportError("plant.variables: a plant whose variables are mapped (other names, "
                          "factors, offsets) cannot be carried by the SSP export; it connects "
                          "the plant contract's names as they are (docs/plant-interface.md)")
    if pc.parameter_names:
        raise ExportError("plant.parameter_names: a plant whose parameters have other names "
                          "cannot be carried by the SSP export")
    if pc.interface == "me":
        raise ExportError("plant.interface: a Model Exchange plant cannot be carried by the "
                          "SSP export (its components are co-simulation FMUs)")
    out: dict[str, float | int | bool] = dict(pc.parameters)
    for name, value in env_parameters(scenario).items():
        if isinstance(value, PlantTable):
            raise ExportError(f"environment: a profile sent as a table file ({name}) cannot be "
                              "carried by the SSP export (at most the plant's inline rows)")
        out[name] = value
    return out


def _ssv_value(value) -> str | None:
    if isinstance(value, bool):
        return f'<ssv:Boolean value="{str(value).lower()}"/>'
    if isinstance(value, int):
        return f'<ssv:Integer value="{value}"/>'
    if not math.isfinite(value):
        return None  # an FMU's own start value stands (a profile's start = -inf: always on)
    return f'<ssv:Real value="{float(value)!r}"/>'


def _ssv(name: str, values: dict) -> str:
    rows = []
    for key, value in values.items():
        body = _ssv_value(value)
        if body is not None:
            rows.append(f"    <ssv:Parameter name={su.quoteattr(key)}>{body}</ssv:Parameter>")
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet '
            f'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
            f'version="1.0" name={su.quoteattr(name)}>\n  <ssv:Parameters>\n'
            + "\n".join(rows) + "\n  </ssv:Parameters>\n</ssv:ParameterSet>\n")


def _connectors(names_kinds) -> str:
    return "\n".join(f'          <ssd:Connector name="{n}" kind="{k}"><ssc:Real/></ssd:Connector>'
                     for n, k in names_kinds)


def system_structure(scenario: Scenario, plant_file: str) -> str:
    """``SystemStructure.ssd`` of ``scenario`` with the plant FMU at ``resources/<plant_file>``."""
    r = scenario.run
    plant = _connectors([("tau1", "input"), ("tau2", "input")]
                        + [(n, "output") for n in _PLANT_OUT])
    ctl = _connectors([(n, "input") for n, _, _ in INPUTS] + [(n, "output") for n, _, _ in OUTPUTS])
    conns = "\n".join(f'      <ssd:Connection startElement="{a}" startConnector="{b}" '
                      f'endElement="{c}" endConnector="{d}"/>' for a, b, c, d in CONNECTIONS)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {_SSD_NS}
  version="1.0" name={su.quoteattr(scenario.name)} generationTool="fatcosim export ssp">
  <ssd:System name="closed_loop" description={su.quoteattr(scenario.description or scenario.name)}>
    <ssd:Elements>
      <ssd:Component name="plant" type="application/x-fmu-sharedlibrary" source="resources/{plant_file}">
        <ssd:Connectors>
{plant}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/plant.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="controller" type="application/x-fmu-sharedlibrary" source="resources/{MODEL_IDENTIFIER}.fmu">
        <ssd:Connectors>
{ctl}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/controller.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
{conns}
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="{r.start_time!r}" stopTime="{r.stop_time!r}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm>
          <osp:FixedStepAlgorithm baseStepSize="{r.step!r}"/>
        </osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def write_ssp(scenario: Scenario, out: str | Path, *, platform: str = "native") -> Path:
    """Write the SSP archive of ``scenario`` at ``out`` (replaced atomically).

    Parameters
    ----------
    scenario : Scenario
    out : path-like
    platform : {"native", "win64", "all"}
        The controller FMU's binaries (the plant FMU is packed as it was built).

    Returns
    -------
    Path

    Raises
    ------
    ExportError
        What the SSP or the controller FMU cannot carry (`plant_parameters`,
        `fatcosim.export.controller.start_values`).
    fatcosim.plant.build.BuildError
        A build failed.
    """
    from ..atomic import replacing
    from ..engine.master import resolve_fmu

    plant_values = plant_parameters(scenario)
    reals, ints = start_values(scenario)
    out = Path(out)
    plant_fmu = Path(resolve_fmu(scenario))
    with tempfile.TemporaryDirectory(prefix="fatcosim-ssp-") as tmp:
        ctl = build_controller_fmu(scenario, Path(tmp) / f"{MODEL_IDENTIFIER}.fmu", platform=platform)
        members = {
            "SystemStructure.ssd": system_structure(scenario, plant_fmu.name).encode(),
            "resources/plant.ssv": _ssv(PARAMETER_SET, plant_values).encode(),
            "resources/controller.ssv": _ssv(PARAMETER_SET, {**{n: reals[n] for n in REALS},
                                                            **{n: ints[n] for n in INTEGERS}}).encode(),
        }
        out.parent.mkdir(parents=True, exist_ok=True)
        with replacing(out, mode=0o644) as partial:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
                for arcname, data in members.items():
                    zf.writestr(arcname, data)
                zf.write(plant_fmu, f"resources/{plant_fmu.name}")
                zf.write(ctl, f"resources/{MODEL_IDENTIFIER}.fmu")
    return out
