"""The plant: a co-simulation FMU driven through fmpy's low-level API."""

from __future__ import annotations

import ctypes
import math
import shutil
from pathlib import Path
from typing import Mapping

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real, fmi2ValueReference)

from .controller import MEASUREMENT_NAMES

__all__ = ["FMUPlant", "PlantError", "CONTRACT_INPUTS", "CONTRACT_OUTPUTS", "OPTIONAL_OUTPUTS"]

#: Inputs every plant must have: joint torques [N m].
CONTRACT_INPUTS = ("tau1", "tau2")
#: Outputs every plant must have, in the controller's measurement order.
CONTRACT_OUTPUTS = MEASUREMENT_NAMES
#: Outputs a plant may have: the true wall (plots and checks only, never fed to the controller).
OPTIONAL_OUTPUTS = ("x_e", "k_e")

_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


class PlantError(RuntimeError):
    """The plant FMU is missing, unusable, or a call into it failed.

    Attributes
    ----------
    path : Path
        The FMU file.
    function : str or None
        The FMI function that failed, if any.
    status : int or None
        Its FMI status (3 Error, 4 Fatal).
    """

    def __init__(self, path, message: str, function: str | None = None, status: int | None = None) -> None:
        super().__init__(f"{path}: {message}")
        self.path, self.function, self.status = Path(path), function, status


def _status_name(status: int) -> str:
    return _STATUS[status] if 0 <= status < len(_STATUS) else str(status)


class FMUPlant:
    """A finger plant FMU (FMI 2.0 co-simulation), stepped with zero-order-hold torques.

    The model description is checked against the plant contract on load
    (inputs :data:`CONTRACT_INPUTS`, outputs :data:`CONTRACT_OUTPUTS`); every
    problem is reported in one :class:`PlantError`. The per-step path uses
    fmpy's low-level functions with value-reference and value arrays built
    once, so no allocation happens per step.

    Use as a context manager, or call :meth:`close` in a ``finally``: the
    instance is freed and the extracted FMU removed whatever happened; after an
    ``fmi2Fatal`` no further call is made into the FMU.

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file.
    parameters : mapping
        Start values to set before initialisation, by FMU variable name.
    instance_name : str
        Instance name given to the FMU.
    """

    def __init__(self, path, parameters: Mapping[str, float | int | bool] | None = None,
                 instance_name: str = "plant") -> None:
        self.path = Path(path)
        self.parameters = dict(parameters or {})
        self.log: list[tuple[str, str, str]] = []  # (status, category, message)
        self._fmu = None
        self._unzip: str | None = None
        self._fatal = False
        self._instantiated = False
        self._initialized = False
        if not self.path.is_file():
            raise PlantError(self.path, "no such FMU file (run `fatcosim build` to make the default one)")
        try:
            md = read_model_description(str(self.path), validate=False)
        except Exception as exc:  # fmpy raises zipfile/XML errors of many kinds
            raise PlantError(self.path, f"not a readable FMU: {exc}") from exc
        self.model_description = md
        if md.fmiVersion != "2.0":
            raise PlantError(self.path, f"FMI {md.fmiVersion} is not supported by this plant wrapper (FMI 2.0 only)")
        if md.coSimulation is None:
            raise PlantError(self.path, "supports only Model Exchange; fatcosim needs a co-simulation FMU "
                                        "(Model Exchange support comes later)")
        self._vars = {v.name: v for v in md.modelVariables}
        self._check_contract()
        self.output_names = CONTRACT_OUTPUTS + tuple(n for n in OPTIONAL_OUTPUTS if n in self._vars)
        n_out = len(self.output_names)
        self._vr_in = (fmi2ValueReference * 2)(*(self._vars[n].valueReference for n in CONTRACT_INPUTS))
        self._u = (fmi2Real * 2)()
        self._vr_out = (fmi2ValueReference * n_out)(*(self._vars[n].valueReference for n in self.output_names))
        #: Latest outputs, in :attr:`output_names` order (a ctypes array, overwritten by every step).
        self.y = (fmi2Real * n_out)()
        self._n_out = n_out
        self._check_parameters()

    # -- load-time checks --------------------------------------------------------------------
    def _check_contract(self) -> None:
        problems = []
        for name, causality in [(n, "input") for n in CONTRACT_INPUTS] + [(n, "output") for n in CONTRACT_OUTPUTS]:
            v = self._vars.get(name)
            if v is None:
                problems.append(f"{name}: missing (expected a Real {causality})")
            elif v.type != "Real" or v.causality != causality:
                problems.append(f"{name}: expected a Real {causality}, the FMU has a {v.type} {v.causality}")
        for name in OPTIONAL_OUTPUTS:
            v = self._vars.get(name)
            if v is not None and (v.type != "Real" or v.causality != "output"):
                problems.append(f"{name}: expected a Real output, the FMU has a {v.type} {v.causality}")
        if problems:
            raise PlantError(self.path, "does not meet the plant contract: " + "; ".join(problems))

    def _check_parameters(self) -> None:
        problems = []
        for name, value in self.parameters.items():
            v = self._vars.get(name)
            if v is None:
                problems.append(f"{name}: no such variable")
            elif v.causality not in ("parameter", "input") or v.variability == "constant":
                problems.append(f"{name}: is a {v.variability} {v.causality}, not a parameter")
            elif v.type not in ("Real", "Integer", "Boolean"):
                problems.append(f"{name}: {v.type} parameters are not supported")
            elif not isinstance(value, (int, float)) or (v.type == "Real" and not math.isfinite(value)):
                problems.append(f"{name}: value {value!r} is not a finite number")
        if problems:
            raise PlantError(self.path, "bad plant parameters: " + "; ".join(problems))

    # -- lifecycle ------------------------------------------------------------------------------
    def _logger(self, component, instance_name, status, category, message) -> None:
        self.log.append((_status_name(status), (category or b"").decode("utf-8", "replace"),
                         (message or b"").decode("utf-8", "replace")))

    def _callbacks(self) -> fmi2CallbackFunctions:
        from fmpy import calloc, free
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self._logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:  # fmpy's C proxy formats the logger's printf-style varargs
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(ctypes.byref(cb))
        except Exception:  # pragma: no cover - only when fmpy's logging library is missing
            pass
        return cb

    def _fail(self, exc: FMICallException) -> PlantError:
        if exc.status >= 4:
            self._fatal = True
        last = "; ".join(m for s, _, m in self.log[-3:] if s in ("Error", "Fatal", "Warning", "Discard"))
        detail = f" ({last})" if last else ""
        return PlantError(self.path, f"{exc.function} returned {_status_name(exc.status)}{detail}",
                          function=exc.function, status=exc.status)

    def initialize(self, start_time: float, stop_time: float) -> ctypes.Array:
        """Instantiate, set the parameters, initialise at ``start_time``; return the first outputs."""
        md = self.model_description
        try:
            self._unzip = extract(str(self.path))
            self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._unzip,
                                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant")
            self._cb = self._callbacks()  # keep a reference: the FMU calls back into it
            self._fmu.instantiate(callbacks=self._cb, loggingOn=False)
            self._instantiated = True
            self._set_parameters()
            self._fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
            self._fmu.enterInitializationMode()
            self._fmu.exitInitializationMode()
            self._initialized = True
            f = self._fmu
            self._c = f.component
            # the per-step calls go straight to the C functions fmpy loaded and typed
            # (argtypes set by fmpy), skipping its per-call logging wrapper; the
            # status is checked here instead
            dll = f.dll
            self._set_real, self._do_step, self._get_real = dll.fmi2SetReal, dll.fmi2DoStep, dll.fmi2GetReal
            self._check(self._get_real(self._c, self._vr_out, self._n_out, self.y), "fmi2GetReal")
        except FMICallException as exc:
            raise self._fail(exc) from None
        except OSError as exc:
            raise PlantError(self.path, f"cannot load the FMU's binary for this platform: {exc}") from exc
        return self.y

    def _set_parameters(self) -> None:
        f = self._fmu
        for name, value in self.parameters.items():
            v = self._vars[name]
            if v.type == "Real":
                f.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                f.setInteger([v.valueReference], [int(value)])
            else:
                f.setBoolean([v.valueReference], [bool(value)])

    def step(self, t: float, h: float, tau1: float, tau2: float) -> ctypes.Array:
        """Hold (tau1, tau2) over [t, t + h] and return the outputs at t + h (the array :attr:`y`)."""
        u = self._u
        u[0] = tau1
        u[1] = tau2
        c = self._c
        status = self._set_real(c, self._vr_in, 2, u)
        if status > 1:
            self._check(status, "fmi2SetReal")
        status = self._do_step(c, t, h, 1)
        if status > 1:
            self._check(status, "fmi2DoStep")
        status = self._get_real(c, self._vr_out, self._n_out, self.y)
        if status > 1:
            self._check(status, "fmi2GetReal")
        return self.y

    def _check(self, status: int, function: str) -> None:
        """Raise :class:`PlantError` for a status worse than Warning (Discard, Error, Fatal)."""
        if status > 1:
            raise self._fail(FMICallException(function=function, status=status))

    def close(self) -> None:
        """Terminate and free the instance (no call after fmi2Fatal) and remove the extracted files."""
        f = self._fmu
        self._fmu = None
        try:
            if f is not None and not self._fatal:
                try:
                    if self._initialized:
                        f.terminate()
                except FMICallException:
                    pass
                if self._instantiated:
                    try:
                        f.freeInstance()
                    except FMICallException:
                        pass
        finally:
            if self._unzip is not None:
                shutil.rmtree(self._unzip, ignore_errors=True)
                self._unzip = None

    def __enter__(self) -> "FMUPlant":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
