"""The plant: a co-simulation FMU (FMI 2.0 or 3.0) driven through fmpy's low-level API.

The plant contract (docs/plant-interface.md, `fatcosim.plant.contract`) names the variables
the master needs. A plant from another tool may call them differently and use other
units or signs; ``variables`` maps each contract name to the FMU's variable
with ``value_contract = factor * value_fmu + offset`` (the checks: `fatcosim.plant.mapping`).
`fatcosim.plant.opening.open_plant` opens an FMU with the class its interface needs.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import shutil
from pathlib import Path
from typing import Any, Mapping

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

from .contract import (CONTRACT, CONTRACT_INPUTS, CONTRACT_OUTPUTS, ENVIRONMENT_PREFIXES,  # noqa: F401
                       OPTIONAL_OUTPUTS, _BY_NAME, ContractVariable, PlantError, inspect_hint)
from .opening import extract_for_run, interface_options, read_plant_description, select_interface  # noqa: F401
from .mapping import _FLOAT_TYPES, ContractMapping, _is_table, _mapping

__all__ = ["FMUPlant", "PlantError", "code_loaded", "select_interface", "interface_options", "ContractVariable", "CONTRACT", "CONTRACT_INPUTS",
           "CONTRACT_OUTPUTS", "OPTIONAL_OUTPUTS", "ENVIRONMENT_PREFIXES"]


_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

_CODE_LOADED = [False]


def code_loaded() -> bool:
    """True once an FMU's binary has been loaded into this process (an FMU instantiated here):
    a plant child is then never forked from it (`fatcosim.engine.child.can_fork`), so that no
    child starts with a foreign FMU's code or state in its memory."""
    return _CODE_LOADED[0]



def _status_name(status: int) -> str:
    return _STATUS[status] if 0 <= status < len(_STATUS) else str(status)


class FMUPlant(ContractMapping):
    """A finger plant FMU (FMI 2.0 or 3.0 co-simulation), stepped with zero-order-hold torques.

    The model description is checked against the plant contract (:data:`CONTRACT`,
    through ``variables``) on load; every missing or mismatched variable and every
    bad parameter is reported in one :class:`PlantError`. The per-step path calls
    the FMU's C functions (fmpy loaded and typed them) with value-reference and
    value arrays built once, so no array is allocated per step; factors and
    offsets are applied only to the variables that have them.

    Use as a context manager, or call :meth:`close` in a ``finally``: the
    instance is freed and the extracted FMU removed whatever happened; after a
    Fatal status no further call is made into the FMU.

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file.
    parameters : mapping
        Start values to set before initialisation, by our parameter name (renamed
        through ``parameter_names``).
    instance_name : str
        Instance name given to the FMU.
    variables : mapping, optional
        Contract name -> FMU variable: a name, or ``(name, factor, offset)`` (a
        `fatcosim.scenario.schema.PlantVariable`), ``value_contract = factor * value_fmu + offset``;
        the torques are sent as ``(tau - offset) / factor``. Unmapped names map to themselves.
    parameter_names : mapping, optional
        Our parameter name -> the FMU's. A table's base name (``"xe_t"``) renames all its
        rows (``xe_t[3]`` -> ``<name>[3]``). Unmapped names are used as they are.
    environment : mapping, optional
        The environment parameters (`fatcosim.plant.environment.env_parameters`); a table
        value (an object with ``write(path)``, for ``xe_table_file``) is written into the
        folder the FMU is extracted to, by the process that instantiates it, and the FMU's
        String parameter gets the file's absolute path. Sent when the
        FMU has every one of them; when it has none, they are not sent, the wall is the
        plant's own, :attr:`environment_sent` is False and :attr:`notes` says so; when
        it has only some, that is a :class:`PlantError`. An empty mapping means the scenario
        has no ``[environment]``: a :class:`PlantError` if the FMU has environment
        parameters. None (the default) sends nothing and checks nothing.

    Attributes
    ----------
    fmi_version : int
        2 or 3.
    output_names : tuple of str
        Contract names of :attr:`y`: :data:`CONTRACT_OUTPUTS`, then those of
        :data:`OPTIONAL_OUTPUTS` the FMU has.
    environment_sent : bool
    notes : list of str
        Things the user should know (wall not sent, kinematics differing, ...).
    """

    #: The FMI interface this class drives: "cs" (co-simulation); `fatcosim.plant.me.MEPlant`: "me"
    #: (`fatcosim.plant.opening.open_plant` picks the class an FMU needs).
    interface = "cs"
    _interface_attr = "coSimulation"

    def __init__(self, path, parameters: Mapping[str, float | int | bool] | None = None,
                 instance_name: str = "plant", *, variables: Mapping[str, Any] | None = None,
                 parameter_names: Mapping[str, str] | None = None,
                 environment: Mapping[str, float | int] | None = None) -> None:
        self.path = Path(path)
        self.instance_name = instance_name
        self.log: list[tuple[str, str, str]] = []  # (status, category, message)
        self.notes: list[str] = []
        self._fmu = None
        self._unzip: str | None = None
        self._fatal = False
        self._instantiated = False
        self._initialized = False
        self._last_reset_check = None  # (key, params, problems, environment_sent, notes) of `_reset_check`
        md = read_plant_description(self.path)
        self.model_description = md
        self.fmi_version = 2 if md.fmiVersion == "2.0" else 3  # read_plant_description refused others
        if getattr(md, self._interface_attr) is None:
            offered = [k for k, a in (("co-simulation", "coSimulation"), ("Model Exchange", "modelExchange"),
                                      ("Scheduled Execution", "scheduledExecution"))
                       if getattr(md, a, None) is not None]
            want = "co-simulation" if self.interface == "cs" else "Model Exchange"
            raise PlantError(self.path, f"has no {want} interface (it offers "
                                        f"{' and '.join(offered) or 'none'}); fatcosim runs FMI 2.0/3.0 "
                                        "co-simulation and FMI 2.0 Model Exchange FMUs")
        self._vars = {v.name: v for v in md.modelVariables}
        self._units = {u.name: u for u in (md.unitDefinitions or [])}
        self._map = {c.name: (c.name, 1.0, 0.0) for c in CONTRACT}
        for name, v in (variables or {}).items():
            if name not in _BY_NAME:
                raise PlantError(self.path, f"variables: {name!r} is not a plant contract variable "
                                            f"(those are {', '.join(_BY_NAME)})")
            self._map[name] = _mapping(v)
        self._mapped = set(variables or ())
        self.parameter_names = dict(parameter_names or {})
        problems = self._check_contract()
        self.output_names = CONTRACT_OUTPUTS + tuple(
            n for n in OPTIONAL_OUTPUTS if self._map[n][0] in self._vars)
        self.parameters, param_problems = self._check_parameters(dict(parameters or {}),
                                                                 None if environment is None else dict(environment))
        problems += param_problems
        if problems:
            raise PlantError(self.path, f"does not meet the plant contract (docs/plant-interface.md; "
                             f"{inspect_hint(self.path)})", problems=problems)
        self._check_binary()
        self._build_arrays()

    # -- load-time checks --------------------------------------------------------------------
    def _check_binary(self) -> None:
        """A one-line :class:`PlantError` when the FMU has no binary for this platform."""
        import zipfile
        from fmpy import platform, platform_tuple, sharedLibraryExtension
        plat = platform if self.fmi_version == 2 else platform_tuple
        kind = getattr(self.model_description, getattr(self, "_interface_attr", "coSimulation"), None)
        if kind is None:
            return  # no such interface: refused elsewhere, with its own message
        mi = kind.modelIdentifier
        want = f"binaries/{plat}/{mi}{sharedLibraryExtension}"
        try:
            with zipfile.ZipFile(self.path) as zf:
                names = zf.namelist()
        except (OSError, zipfile.BadZipFile) as exc:
            raise PlantError(self.path, f"not a readable FMU: {exc}") from None
        if want not in names:
            have = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2
                           and n.split("/")[1]})
            raise PlantError(self.path, f"no usable binary for this platform: the FMU has no {want} "
                                        f"(binaries for: {', '.join(have) or 'none'})")

    def _build_arrays(self) -> None:
        c_vr, c_real = ctypes.c_uint32, ctypes.c_double  # fmi2ValueReference / fmi3ValueReference
        n_out = len(self.output_names)
        self._vr_in = (c_vr * 2)(*(self._vars[self._map[n][0]].valueReference for n in CONTRACT_INPUTS))
        self._u = (c_real * 2)()
        self._vr_out = (c_vr * n_out)(*(self._vars[self._map[n][0]].valueReference
                                         for n in self.output_names))
        #: Latest outputs, in :attr:`output_names` order (a ctypes array, overwritten by every step).
        self.y = (c_real * n_out)()
        self._n_out = n_out
        # conversions, only where they are not the identity
        self._out_scale = tuple((i, self._map[n][1], self._map[n][2])
                                for i, n in enumerate(self.output_names)
                                if self._map[n][1:] != (1.0, 0.0))
        (_, f1, o1), (_, f2, o2) = self._map["tau1"], self._map["tau2"]
        self._in_scale = (f1, o1, f2, o2) if (f1, o1, f2, o2) != (1.0, 0.0, 1.0, 0.0) else None
        if self.fmi_version == 3:
            # fmi3DoStep's out-arguments: eventHandlingNeeded, terminateSimulation, earlyReturn,
            # lastSuccessfulTime, as pointers made once
            self._event, self._term, self._early = (ctypes.c_bool(False) for _ in range(3))
            self._last_time = ctypes.c_double(0.0)
            self._step_args = (ctypes.pointer(self._event), ctypes.pointer(self._term),
                               ctypes.pointer(self._early), ctypes.pointer(self._last_time))

    # -- lifecycle ------------------------------------------------------------------------------
    def _logger(self, component, instance_name, status, category, message) -> None:
        self.log.append((_status_name(status), (category or b"").decode("utf-8", "replace"),
                         (message or b"").decode("utf-8", "replace")))

    def _logger3(self, environment, status, category, message) -> None:
        self._logger(None, None, status, category, message)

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
        with self._initialization_errors():
            if self._instantiated and self._fmu is not None:
                self._enter_initialization(start_time, stop_time)  # again, after reset(): no new instance
            else:
                self._unzip = extract_for_run(self.path)  # sources/, documentation/ stay zipped
                if self.fmi_version == 2:
                    self._init2(start_time, stop_time)
                else:
                    self._init3(start_time, stop_time)
            self._initialized = True
            self._c = self._fmu.component
            self._get_outputs()
        return self.y

    @contextlib.contextmanager
    def _initialization_errors(self):
        """What goes wrong while instantiating and initialising, as a :class:`PlantError`: a failed
        FMI call (with the last logged messages), a binary that does not load, a refused
        instantiation; anything else passes unchanged. Shared by the Model Exchange plant.

        The working directory is restored afterwards: fmpy changes into the binary's folder
        to load it and stays there when the load fails, and that folder goes with close()."""
        cwd = os.getcwd()
        _CODE_LOADED[0] = True
        try:
            yield
        except FMICallException as exc:
            raise self._fail(exc) from None
        except OSError as exc:
            raise PlantError(self.path, f"cannot load the FMU's binary for this platform: {exc}") from exc
        except Exception as exc:
            if not self._instantiated and "instantiate" in str(exc).lower():
                last = "; ".join(m for _, _, m in self.log[-3:])
                raise PlantError(self.path, f"instantiation failed{f' ({last})' if last else ''}",
                                 function="Instantiate") from exc
            if self._fmu is None and "shared library" in str(exc):  # fmpy: cannot find / load it
                raise PlantError(self.path, "no usable binary for this platform: "
                                 + " ".join(str(exc).split())) from None
            raise
        finally:
            try:
                here = os.getcwd()
            except OSError:  # the folder is already gone
                here = None
            if here != cwd:
                os.chdir(cwd)

    def _instantiate2(self, fmu_class) -> None:
        """A new FMI 2.0 instance: ``fmu_class`` is fmpy's FMU2Slave (co-simulation) or FMU2Model
        (Model Exchange), for the interface named by ``_interface_attr``."""
        md = self.model_description
        self._fmu = fmu_class(guid=md.guid, unzipDirectory=self._unzip,
                              modelIdentifier=getattr(md, self._interface_attr).modelIdentifier,
                              instanceName=self.instance_name)
        self._cb = self._callbacks()  # keep a reference: the FMU calls back into it
        self._fmu.instantiate(callbacks=self._cb, loggingOn=False)
        self._instantiated = True

    def _enter_initialization(self, start_time: float, stop_time: float,
                              tolerance: float | None = None) -> None:
        """Set the parameters, then through initialisation mode (FMI 2.0: after setupExperiment);
        ``tolerance`` None leaves the FMU's own (toleranceDefined false)."""
        self._set_parameters()
        if self.fmi_version == 2:
            self._fmu.setupExperiment(tolerance=tolerance, startTime=start_time, stopTime=stop_time)
            self._fmu.enterInitializationMode()
        else:
            self._fmu.enterInitializationMode(tolerance=tolerance, startTime=start_time, stopTime=stop_time)
        self._fmu.exitInitializationMode()

    def finish(self) -> None:
        """End a run but keep the instance for another one (:meth:`reset`): terminate only."""
        if self._fmu is not None and self._initialized and not self._fatal:
            try:
                self._fmu.terminate()
            except FMICallException:
                pass
        self._initialized = False

    @property
    def reusable(self) -> bool:
        """True when the instance can serve another run after :meth:`reset` (not freed, no Fatal;
        co-simulation only: a Model Exchange plant's integrator is made afresh with its instance)."""
        return self.interface == "cs" and self._fmu is not None and self._instantiated and not self._fatal

    def reset(self, parameters: Mapping[str, float | int | bool] | None = None,
              environment: Mapping[str, float | int] | None = None) -> None:
        """Back to the instantiated state (fmi2Reset / fmi3Reset, every variable at its start
        value) with new parameter values for the next :meth:`initialize`; the log and notes
        start afresh. Raises :class:`PlantError` for bad parameters or a failed reset."""
        self.log.clear()
        self.notes = []
        params, problems = self._reset_check(dict(parameters or {}), dict(environment or {}))
        if problems:
            raise PlantError(self.path, "does not meet the plant contract (docs/plant-interface.md): "
                             + "; ".join(problems), problems=problems)
        if not self.reusable:
            raise PlantError(self.path, "reset of a freed or failed instance", function="Reset")
        try:
            self._fmu.reset()
        except FMICallException as exc:
            raise self._fail(exc) from None
        self.parameters = params
        self._initialized = False

    def _reset_check(self, parameters: dict, environment: dict) -> tuple[dict, list[str]]:
        """`_check_parameters` for :meth:`reset`, its outcome (and its notes and
        ``environment_sent``) kept for the next reset with the same values of the same types:
        a tune's runs differ in the controller only (issue 24)."""
        items = [(k, v) for d in (parameters, environment) for k, v in d.items()]
        if not all(type(v) in (bool, int, float, str) for _, v in items):  # a table value: checked every time
            return self._check_parameters(parameters, environment)
        key = (len(parameters), tuple((k, type(v), repr(v)) for k, v in items))  # repr: -0.0 is not 0.0
        last = self._last_reset_check
        if last is None or last[0] != key:
            params, problems = self._check_parameters(parameters, environment)
            last = self._last_reset_check = (key, params, problems, self.environment_sent, list(self.notes))
        self.environment_sent = last[3]
        self.notes = list(last[4])
        return dict(last[1]), list(last[2])

    def _init2(self, start_time: float, stop_time: float) -> None:
        self._instantiate2(FMU2Slave)
        self._enter_initialization(start_time, stop_time)
        # the per-step calls go straight to the C functions fmpy loaded and typed
        # (argtypes set by fmpy), skipping its per-call logging wrapper; the
        # status is checked here instead
        dll = self._fmu.dll
        self._set_real, self._do_step, self._get_real = dll.fmi2SetReal, dll.fmi2DoStep, dll.fmi2GetReal
        self._names = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")
        self.step = self._step2

    def _init3(self, start_time: float, stop_time: float) -> None:
        from fmpy.fmi3 import FMU3Slave
        md = self.model_description
        self._fmu = FMU3Slave(guid=md.guid, unzipDirectory=self._unzip,
                              modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=self.instance_name)
        self._fmu.instantiate(loggingOn=False, logMessage=self._logger3)  # fmpy keeps the callback
        self._instantiated = True
        self._enter_initialization(start_time, stop_time)
        dll = self._fmu.dll  # the C functions fmpy loaded and typed, without its per-call wrapper
        self._set_real, self._do_step, self._get_real = (dll.fmi3SetFloat64, dll.fmi3DoStep,
                                                         dll.fmi3GetFloat64)
        self._names = ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64")
        self.step = self._step3

    def _set_parameters(self) -> None:
        f = self._fmu
        real = _FLOAT_TYPES[self.fmi_version]
        for name, value in self.parameters.items():
            v = self._vars[name]
            vr = [v.valueReference]
            if _is_table(value):
                # written here, by the process that instantiates the FMU, beside the extracted
                # FMU (removed by close()); the plant reads it at initialisation by absolute path
                folder = Path(self._unzip) / "fatcosim-tables"
                folder.mkdir(exist_ok=True)
                path = value.write(folder / f"{re.sub(r'[^A-Za-z0-9_.-]', '_', name)}.csv")
                f.setString(vr, [str(path.resolve())])
            elif v.type == "Boolean":
                f.setBoolean(vr, [bool(value)])
            elif v.type in real:
                getattr(f, "setReal" if self.fmi_version == 2 else f"set{v.type}")(vr, [float(value)])
            else:
                getattr(f, "setInteger" if self.fmi_version == 2 else f"set{v.type}")(vr, [int(value)])

    def _get_outputs(self) -> None:
        if self.fmi_version == 2:
            status = self._get_real(self._c, self._vr_out, self._n_out, self.y)
        else:
            status = self._get_real(self._c, self._vr_out, self._n_out, self.y, self._n_out)
        self._check(status, self._names[2])
        y = self.y
        for i, f, o in self._out_scale:
            y[i] = f * y[i] + o

    def step(self, t: float, h: float, tau1: float, tau2: float) -> ctypes.Array:
        """Hold (tau1, tau2) over [t, t + h] and return the outputs at t + h (the array :attr:`y`)."""
        raise PlantError(self.path, "step() before initialize()")

    def _inputs(self, tau1: float, tau2: float) -> None:
        u = self._u
        s = self._in_scale
        if s is None:
            u[0] = tau1
            u[1] = tau2
        else:
            u[0] = (tau1 - s[1]) / s[0]
            u[1] = (tau2 - s[3]) / s[2]

    def _step2(self, t: float, h: float, tau1: float, tau2: float) -> ctypes.Array:
        self._inputs(tau1, tau2)
        c = self._c
        status = self._set_real(c, self._vr_in, 2, self._u)
        if status > 1:
            self._check(status, "fmi2SetReal")
        status = self._do_step(c, t, h, 1)
        if status > 1:
            self._check(status, "fmi2DoStep")
        y = self.y
        status = self._get_real(c, self._vr_out, self._n_out, y)
        if status > 1:
            self._check(status, "fmi2GetReal")
        for i, f, o in self._out_scale:
            y[i] = f * y[i] + o
        return y

    def _step3(self, t: float, h: float, tau1: float, tau2: float) -> ctypes.Array:
        self._inputs(tau1, tau2)
        c = self._c
        status = self._set_real(c, self._vr_in, 2, self._u, 2)
        if status > 1:
            self._check(status, "fmi3SetFloat64")
        status = self._do_step(c, t, h, True, *self._step_args)
        if status > 1:
            self._check(status, "fmi3DoStep")
        if self._term.value or self._early.value:
            self._stopped(t, h)
        y = self.y
        n = self._n_out
        status = self._get_real(c, self._vr_out, n, y, n)
        if status > 1:
            self._check(status, "fmi3GetFloat64")
        for i, f, o in self._out_scale:
            y[i] = f * y[i] + o
        return y

    def _stopped(self, t: float, h: float) -> None:
        what = ("asked to terminate the simulation" if self._term.value
                else f"returned early at t = {self._last_time.value!r} instead of {t + h!r}")
        raise PlantError(self.path, f"fmi3DoStep from t = {t!r}: the FMU {what}", function="fmi3DoStep")

    def _check(self, status: int, function: str) -> None:
        """Raise :class:`PlantError` for a status worse than Warning (Discard, Error, Fatal)."""
        if status > 1:
            raise self._fail(FMICallException(function=function, status=status))

    def close(self) -> None:
        """Terminate and free the instance (no call after a Fatal status) and remove the extracted files."""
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
