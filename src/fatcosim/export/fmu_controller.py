"""``controller.implementation = "fmu"``: fatcosim steps the exported controller FMU
(`fatcosim.export.controller`) as its control law, through fmpy, in its Python loop.

The FMU is built for the scenario (its start values are the scenario's), loaded once, and driven
as a Gauss-Seidel master with the plant first would drive it: the sample at t_0 is the one
``fmi2ExitInitializationMode`` computes from the first measurement; each later sample t_n sets the
measurement the loop hands over (y(t_n) sequential, y(t_(n-1)) Jacobi) and steps the controller
from t_(n-1) to t_n. It must equal the built-in kernel to 1e-12 N (tests/test_export.py), which
checks that every parameter is carried.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import weakref
from pathlib import Path

from .controller import GENERATION_TOOL, INPUTS, MODEL_IDENTIFIER, OUTPUTS, build_controller_fmu

__all__ = ["FMUControllerLaw"]

_IN = [1 + k for k in range(len(INPUTS))]
_OUT = [10 + k for k in range(len(OUTPUTS))]
_NAMES = [n for n, _, _ in OUTPUTS]


def _callbacks(log: list):
    """FMI 2.0 callbacks of our own whose logger appends (status, message) to ``log``. Not
    fmpy's default ones: those forward to a process-wide logger proxy that another fmpy user in
    the process (the plant wrapper) may have pointed at a callback it has freed since; an FMU
    error message through them crashed a test process (tests/test_export.py)."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

    def logger(env, name, status, category, message):
        log.append((int(status), message.decode("utf-8", "replace")))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb


def _free(fmu) -> None:
    """Free the instance (terminated first when it was initialised)."""
    try:
        fmu.terminate()
    except Exception:  # noqa: BLE001 - fmi2Terminate is refused before initialization
        pass
    fmu.freeInstance()


def _remove_unpacked(folder: str) -> None:
    """Remove the FMU's unpacked folder now that its library is loaded and its instance made:
    the FMU reads nothing of it again, and a POSIX system keeps a loaded library mapped after
    its file is gone. Not left to exit: a plant child forked from its parent ends with
    ``os._exit``, which runs no ``atexit`` handler. Where the library's file cannot be removed
    while loaded (Windows), whatever is left goes at exit."""
    shutil.rmtree(folder, ignore_errors=True)
    if os.path.exists(folder):  # pragma: no cover - Windows
        atexit.register(shutil.rmtree, folder, True)


class _Weights:
    """The norms the FMU outputs, in the interface the master reads (`FastWeights`)."""

    def __init__(self, law: "FMUControllerLaw") -> None:
        self._law = law

    def norm(self) -> float:
        """Norm of all weights (0 before contact)."""
        return self._law.w_norm

    def stiffness_norm(self) -> float:
        """|W6| or ||W6v|| (0 before contact)."""
        return self._law.w6_norm


class FMUControllerLaw:
    """A control law whose samples are the controller FMU's.

    Parameters
    ----------
    scenario : Scenario
        Its controller, references and run.step define the FMU (built into a temporary folder,
        removed at exit).
    fmu : path-like, optional
        An FMU exported before (`build_controller_fmu`) to use instead (FMI 2.0 or 3.0, either
        variant: its model description says which).
    fmi : {2, 3}
        The FMI version of the FMU built when ``fmu`` is not given.
    feedthrough : bool
        Build the direct-feedthrough variant when ``fmu`` is not given.

    Attributes
    ----------
    tau1, tau2, f_d, x_d, y_d, e_f, xr_dot, yr_dot, z_x, z_y, omega_sum, w_norm, w6_norm : float
        The FMU's outputs of the last sample.
    contact : bool
    weights
        ``norm()`` and ``stiffness_norm()`` of the last sample.
    implementation : str
        ``"fmu"``.
    log : list of (int, str)
        The FMU's log messages (status, message).
    """

    implementation = "fmu"

    def __init__(self, scenario, fmu=None, *, fmi: int = 2, feedthrough: bool = False) -> None:
        from fmpy import extract, read_model_description

        self._tmp = None
        if fmu is None:
            self._tmp = tempfile.mkdtemp(prefix="fatcosim-fmuctl-")
            try:
                fmu = build_controller_fmu(scenario, Path(self._tmp) / f"{MODEL_IDENTIFIER}.fmu",
                                           fmi=fmi, feedthrough=feedthrough)
            except BaseException:
                shutil.rmtree(self._tmp, ignore_errors=True)
                raise
        md = read_model_description(str(fmu))
        if md.generationTool != GENERATION_TOOL:
            raise ValueError(f"{fmu}: not a fatcosim controller FMU (generationTool "
                             f"{md.generationTool!r})")
        self._fmi3 = md.fmiVersion.startswith("3")
        # the variant the FMU declares: outputs that depend on inputs
        self._feedthrough = any(u.dependencies for u in md.outputs)
        self._unzip = extract(str(fmu))
        if self._tmp is not None:  # the FMU built here is unpacked: its file is not needed again
            shutil.rmtree(self._tmp, ignore_errors=True)
        #: (status, message) of everything the FMU logged
        self.log: list[tuple[int, str]] = []
        if self._fmi3:
            from fmpy.fmi3 import FMU3Slave

            self._fmu = FMU3Slave(guid=md.guid, unzipDirectory=self._unzip,
                                  modelIdentifier=MODEL_IDENTIFIER, instanceName="FatController")
            log = self.log

            def log_message(env, status, category, message):
                log.append((int(status), message.decode("utf-8", "replace")))

            self._fmu.instantiate(logMessage=log_message)  # fmpy keeps the callback alive
            self._set, self._get = self._fmu.setFloat64, self._fmu.getFloat64
        else:
            from fmpy.fmi2 import FMU2Slave

            self._fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._unzip,
                                  modelIdentifier=MODEL_IDENTIFIER, instanceName="FatController")
            self._cb = _callbacks(self.log)  # kept: the FMU calls back into it
            self._fmu.instantiate(callbacks=self._cb)
            self._set, self._get = self._fmu.setReal, self._fmu.getReal
        weakref.finalize(self, _free, self._fmu)
        _remove_unpacked(self._unzip)
        self.h = scenario.run.step
        self._t0 = scenario.run.start_time
        self._n = -1
        self.weights = _Weights(self)
        self.contact = False
        self.config = scenario.controller
        for name in _NAMES:
            setattr(self, name, 0.0)

    def step(self, t: float, m) -> tuple[float, float]:
        """One sample at ``t`` from ``m`` (q1 q2 dq1 dq2 x y vx vy f_e; x..vy are recomputed by
        the FMU from q, dq)."""
        f = self._fmu
        u = [m[0], m[1], m[2], m[3], m[8]]
        if self._n < 0:
            if self._fmi3:
                f.enterInitializationMode(startTime=self._t0)
            else:
                f.setupExperiment(startTime=self._t0)
                f.enterInitializationMode()
            self._set(_IN, u)
            f.exitInitializationMode()
            self._n = 0
        elif self._feedthrough:
            # commit the sample of t_(n-1), then the sample of t_n from the inputs set at t_n
            t_prev = self._t0 + self._n * self.h
            f.doStep(t_prev, (self._t0 + (self._n + 1) * self.h) - t_prev)
            self._n += 1
            self._set(_IN, u)
        else:
            self._set(_IN, u)
            t_prev = self._t0 + self._n * self.h
            f.doStep(t_prev, (self._t0 + (self._n + 1) * self.h) - t_prev)
            self._n += 1
        for name, v in zip(_NAMES, self._get(_OUT)):
            setattr(self, name, v)
        self.contact = self.contact != 0.0
        return self.tau1, self.tau2
