"""fmpy's container FMU (``fmpy.container_fmu``, fmpy 0.3.32) of the plant and the controller FMU,
run with ``fmpy.simulate_fmu`` and compared with ``fatcosim run`` under both couplings
(docs/export.md, "fmpy's container FMU").

    python scripts/fmucontainer_trial.py [SCENARIO] [--parallel]

The scenario's environment (``env_parameters``: the wall profiles) is handed to the plant as
container parameters with the scenario's values as start values; the plant must be the built
FingerPlant. Prints max |f_e(container) - f_e(fatcosim)| per coupling.
fmpy 0.3.32 writes an FMI 2.0 connector's type as "Real" in container.json (fmpy's bug: it maps
"Real" to "Float64" for the container's own variables but not for connections), which the
container binary refuses ("unknown variant `Real`"); the configuration is rewritten with
"Float64" (the one change made to fmpy's output here).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))


def build_container(plant: Path, controller: Path, out: Path, step: float, stop: float,
                    parallel: bool, plant_parameters: dict | None = None) -> Path:
    """The container FMU ``out`` of ``plant`` and ``controller``, connected as the SSP is.

    ``plant_parameters`` (name -> value) become container parameters mapped to the plant's
    parameters of that name, with the value as start value (the container sets them)."""
    import fmpy.container_fmu.cli as ccli
    from fmpy import read_model_description
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import (CoSimulation, DefaultExperiment, ModelDescription,
                                        ModelVariable)

    mp, mc = read_model_description(str(plant)), read_model_description(str(controller))
    p = Component(name="plant", filename=plant, modelDescription=mp)
    c = Component(name="controller", filename=controller, modelDescription=mc)
    vp = {v.name: v for v in mp.modelVariables}
    vc = {v.name: v for v in mc.modelVariables}
    md = ModelDescription()
    md.fmiVersion, md.modelName = "3.0", "Loop"
    md.instantiationToken = "{6c6f6f70-0000-0000-0000-000000000000}"
    md.coSimulation = CoSimulation()
    md.coSimulation.modelIdentifier = "container_fmu"
    md.coSimulation.fixedInternalStepSize = step
    md.defaultExperiment = DefaultExperiment()
    md.defaultExperiment.startTime, md.defaultExperiment.stopTime = "0", repr(stop)
    md.defaultExperiment.stepSize = repr(step)
    md.modelVariables.append(ModelVariable(name="time", valueReference=0, type="Float64",
                                           causality="independent", variability="continuous"))
    mappings = {}
    for name, comp, var in (("f_e", p, vp["f_e"]), ("tau1", c, vc["tau1"])):
        v = ModelVariable(name=name, valueReference=len(md.modelVariables), type="Float64",
                          causality="output", variability="continuous")
        md.modelVariables.append(v)
        mappings[v] = [(comp, var)]
    for name, value in (plant_parameters or {}).items():
        isint = vp[name].type == "Integer"
        v = ModelVariable(name=name, valueReference=len(md.modelVariables),
                          type="Int32" if isint else "Float64", causality="parameter",
                          variability="tunable")
        v.start = str(value)
        md.modelVariables.append(v)
        mappings[v] = [(p, vp[name])]
    conns = [Connection(p, [vp[n]], c, [vc[n]]) for n in ("q1", "q2", "dq1", "dq2", "f_e")]
    conns += [Connection(c, [vc[n]], p, [vp[n]]) for n in ("tau1", "tau2")]
    config = Configuration(parallelDoStep=parallel, modelDescription=md, components=[p, c],
                           connections=conns, variableMappings=mappings)
    write = ccli.write_configuration

    def write_fixed(cfg, filename):
        write(cfg, filename)
        data = json.loads(Path(filename).read_text())
        for conn in data["connections"]:
            conn["variableType"] = {"Real": "Float64"}.get(conn["variableType"], conn["variableType"])
        Path(filename).write_text(json.dumps(data, indent=1))

    ccli.write_configuration = write_fixed
    try:  # create_container_fmu empties and refills the folder it is given: a fresh one of ours
        with tempfile.TemporaryDirectory(prefix="container-", dir=out.parent) as build:
            ccli.create_container_fmu(config, Path(build), out)
    finally:
        ccli.write_configuration = write
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios/paper/4.1_ke40k.toml"))
    ap.add_argument("--parallel", action="store_true", help="parallelDoStep = true")
    args = ap.parse_args()
    from fmpy import simulate_fmu

    from fatcosim.engine.master import run_scenario
    from fatcosim.export.controller import build_controller_fmu
    from fatcosim.plant.build import ensure_fmu
    from fatcosim.plant.environment import env_parameters
    from fatcosim.scenario.schema import load_scenario

    s = load_scenario(args.scenario)
    tmp = Path(tempfile.mkdtemp(prefix="fmucontainer-"))
    ctl = build_controller_fmu(s, tmp / "FatController.fmu")
    plant = ensure_fmu()
    loop = build_container(plant, ctl, tmp / "Loop.fmu", s.run.step, s.run.stop_time, args.parallel,
                           env_parameters(s))
    r = simulate_fmu(str(loop), stop_time=s.run.stop_time, output_interval=s.run.step,
                     output=["f_e", "tau1"])
    for coupling in ("sequential", "jacobi"):
        a = run_scenario(load_scenario(args.scenario, [f"run.coupling={coupling}",
                                                       f"plant.fmu={plant}"]))
        fe = np.asarray(a.columns["f_e"])
        n = min(len(fe), len(r))
        print(f"{coupling}: max |f_e(container) - f_e(fatcosim)| = "
              f"{np.max(np.abs(r['f_e'][:n] - fe[:n])):.4g} N over {n} samples")
    return 0


if __name__ == "__main__":
    sys.exit(main())
