"""A Jacobi loop written out over fmpy, for the tests that compare other masters with
fatcosim's ``run.coupling = "jacobi"``: the plant FMU through fmpy's FMU2Slave, the scenario's
controller (the built-in kernel) at t_n from the plant's outputs of t_(n-1), and the plant's
communication times given by the caller (the one thing those experiments change)."""

from __future__ import annotations

import shutil

import numpy as np

from fatcosim.engine.master import make_controller, resolve_fmu
from fatcosim.plant.environment import env_parameters


def fmpy_jacobi(s, times, taus: list | None = None) -> np.ndarray:
    """f_e of a Jacobi loop over fmpy (the plant) and the built-in kernel, the plant stepped from
    ``times(n) = (t_n, h_n)``; the controller's torques at t_0 .. t_N appended to ``taus`` if given."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = str(resolve_fmu(s))
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(path)
    try:
        return _loop(s, times, taus, md, vr, FMU2Slave(
            guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="p"))
    finally:
        shutil.rmtree(unzip, ignore_errors=True)


def _loop(s, times, taus, md, vr, f) -> np.ndarray:
    f.instantiate()
    N, h = s.run.n_steps, s.run.step
    f.setupExperiment(startTime=0.0, stopTime=N * h)
    f.enterInitializationMode()
    for name, value in env_parameters(s).items():
        (f.setInteger if isinstance(value, int) else f.setReal)([vr[name]], [value])
    f.exitInitializationMode()
    ctl = make_controller(s)
    out = [vr[n] for n in ("q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e")]
    y = f.getReal(out)
    prev, f_e = list(y), [y[8]]
    for n in range(N):
        tau = ctl.step(n * h, prev)  # Jacobi: the previous communication point's outputs
        if taus is not None:
            taus.append(tau)
        prev = list(y)
        f.setReal([vr["tau1"], vr["tau2"]], list(tau))
        f.doStep(*times(n))
        y = f.getReal(out)
        f_e.append(y[8])
    if taus is not None:
        taus.append(ctl.step(N * h, prev))
    f.terminate()
    f.freeInstance()
    return np.array(f_e)
