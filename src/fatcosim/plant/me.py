"""A Model Exchange plant: an FMI 2.0 ME FMU integrated by fmpy's CVode between communication points.

`MEPlant` has the interface of `fatcosim.plant.fmu.FMUPlant` (``initialize``, ``step``, ``close``,
``output_names``, ``y``, ``log``, ``notes``, the contract and parameter checks) and is what
``open_plant(path)`` (`fatcosim.plant.opening`) returns for an FMU that offers Model Exchange
only (or for any FMU with ``interface="me"``). The master does not see the difference.

Integrator: fmpy's CVode (SUNDIALS, BDF with a dense direct solver and root finding), the
solver fmpy's own ``simulate_fmu`` uses for Model Exchange. It is chosen over scipy because it
is compiled code with root finding on the event indicators, variable order for the stiff contact
(k_e up to 1e5 N/m against a few grams), it comes with fmpy (which fatcosim needs anyway; scipy, a
runtime dependency too for the pchip profiles and the tuner's sampling, is not used here), and our results then agree with what a user gets from
``fmpy.simulate_fmu(..., fmi_type="ModelExchange")``. Tolerances: relative ``rtol`` and absolute
``rtol * nominal`` per state (fmpy's rule; our plant's nominals are 1 rad and 1 rad/s).

Event handling follows FMI 2.0 (section 3.2.2, the ME master loop):

- the torques are held over [t, t + h] (zero-order hold). They jump at every communication
  point, so the integrator is restarted there (``CVodeReInit``) after ``fmi2SetReal``;
- **time events**: the integration stops at ``nextEventTime`` from ``fmi2NewDiscreteStates``;
- **state events**: a sign change of an event indicator (our plant: contact, f_e > 0) is located
  by CVode's root finding and the integration stops there;
- **step events**: ``fmi2CompletedIntegratorStep`` is called after every return of the
  integrator (as fmpy's ``simulate_fmu`` does, not after each internal CVode step) unless the FMU
  says ``completedIntegratorStepNotNeeded``; it may ask for event mode or for termination;
- at an event: ``fmi2EnterEventMode``, ``fmi2NewDiscreteStates`` until no new discrete states are
  needed, ``fmi2EnterContinuousTimeMode``, and the integrator is restarted from the FMU's states.
  ``terminateSimulation`` raises a `PlantError` that names the time.
"""

from __future__ import annotations

import ctypes
import math
import shutil

from fmpy.fmi1 import FMICallException

from .fmu import FMUPlant, PlantError
from .opening import extract_for_run

__all__ = ["MEPlant", "DEFAULT_RTOL", "MAX_EVENT_ITERATIONS", "MAX_EVENTS_PER_STEP"]

#: Default relative tolerance of CVode (absolute: rtol * nominal of each state).
DEFAULT_RTOL = 1e-8
#: An event iteration that needs more rounds than this is an FMU bug.
MAX_EVENT_ITERATIONS = 100
#: More events than this within one communication step is chattering (an event indicator that
#: keeps crossing zero): the step is refused rather than ground through.
MAX_EVENTS_PER_STEP = 1000


class _HeldInputs:
    """What fmpy's CVode solver calls to apply inputs: ours are set once per step (zero-order hold)."""

    def apply(self, time, continuous=True, discrete=True, after_event=False):
        return None


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


class MEPlant(FMUPlant):
    """An FMI 2.0 Model Exchange plant FMU driven by fmpy's CVode; see the module docstring.

    Parameters are those of :class:`~fatcosim.plant.fmu.FMUPlant`, plus

    rtol : float
        CVode's relative tolerance (default :data:`DEFAULT_RTOL`); the absolute tolerance of each
        state is ``rtol`` times its nominal value.
    max_solver_steps : int
        Internal CVode steps allowed per integrator call (between two events or communication
        points).

    Attributes
    ----------
    events : dict
        Counts of ``"time"``, ``"state"`` and ``"step"`` events handled so far.
    interface : str
        ``"me"``.
    """

    interface = "me"
    _interface_attr = "modelExchange"

    def __init__(self, path, parameters=None, instance_name: str = "plant", *, rtol: float = DEFAULT_RTOL,
                 max_solver_steps: int = 100_000, **kwargs) -> None:
        if not (rtol > 0.0 and math.isfinite(rtol)):
            raise ValueError(f"rtol must be a positive finite number, not {rtol!r}")
        self.rtol = float(rtol)
        self.max_solver_steps = int(max_solver_steps)
        self.events = {"time": 0, "state": 0, "step": 0}
        self._solver = None
        super().__init__(path, parameters, instance_name, **kwargs)
        if self.fmi_version != 2:
            raise PlantError(self.path, "offers Model Exchange only, in FMI "
                                        f"{self.model_description.fmiVersion}; fatcosim runs FMI 2.0 "
                                        "Model Exchange FMUs and FMI 2.0/3.0 co-simulation FMUs")

    # -- lifecycle ------------------------------------------------------------------------------
    def initialize(self, start_time: float, stop_time: float) -> ctypes.Array:
        """Instantiate (Model Exchange), set the parameters, initialise at ``start_time``, settle the
        initial event iteration and start the integrator; return the first outputs. An instance
        that exists already (brought back to the instantiated state by fmi2Reset) is reused."""
        from fmpy.fmi2 import FMU2Model

        md = self.model_description
        self._nx = md.numberOfContinuousStates
        self._nz = md.numberOfEventIndicators
        self._needs_step_call = md.modelExchange.needsCompletedIntegratorStep
        with self._initialization_errors():
            if not (self._instantiated and self._fmu is not None):  # else: again, after a reset
                self._unzip = extract_for_run(self.path)  # sources/, documentation/ stay zipped
                self._instantiate2(FMU2Model)
            self._enter_initialization(start_time, stop_time, tolerance=self.rtol)
            self._initialized = True
            self.events = {"time": 0, "state": 0, "step": 0}
            self._time = start_time
            self._next_event = None
            self._event_iteration(start_time)
            self._fmu.enterContinuousTimeMode()
            self._start_solver(start_time)
            self._c = self._fmu.component
            dll = self._fmu.dll
            self._set_real, self._get_real = dll.fmi2SetReal, dll.fmi2GetReal
            self._names = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")
            self._get_outputs()
        self.step = self._step_me
        return self.y

    def _start_solver(self, time: float) -> None:
        from fmpy.sundials import CVodeSolver

        f = self._fmu
        self._solver = CVodeSolver(
            nx=self._nx, nz=self._nz, get_x=f.getContinuousStates, set_x=f.setContinuousStates,
            get_dx=f.getDerivatives, get_z=f.getEventIndicators,
            get_nominals=f.getNominalsOfContinuousStates, set_time=f.setTime, input=_HeldInputs(),
            startTime=time, relativeTolerance=self.rtol, maxNumSteps=self.max_solver_steps)

    def _event_iteration(self, time: float) -> None:
        """Event mode: fmi2NewDiscreteStates until it needs no more; record the next time event."""
        f = self._fmu
        for _ in range(MAX_EVENT_ITERATIONS):
            (needed, terminate, _nominals_changed, _values_changed, defined,
             next_time) = f.newDiscreteStates()
            if terminate:
                raise PlantError(self.path, f"the FMU asked to terminate the simulation at t = {time!r} "
                                            "(fmi2NewDiscreteStates)", function="fmi2NewDiscreteStates")
            if not needed:
                break
        else:
            raise PlantError(self.path, f"the event iteration at t = {time!r} did not settle in "
                                        f"{MAX_EVENT_ITERATIONS} rounds", function="fmi2NewDiscreteStates")
        self._next_event = next_time if defined and next_time > time and not _close(next_time, time) else None

    def _handle_event(self, time: float) -> None:
        self._fmu.enterEventMode()
        self._event_iteration(time)
        self._fmu.enterContinuousTimeMode()
        self._solver.reset(time)  # the states may have jumped, the derivatives did

    def step(self, t: float, h: float, tau1: float, tau2: float) -> ctypes.Array:  # noqa: D401
        """Hold (tau1, tau2) over [t, t + h], integrate to t + h and return the outputs there."""
        raise PlantError(self.path, "step() before initialize()")

    def _step_me(self, t: float, h: float, tau1: float, tau2: float) -> ctypes.Array:
        if not (h > 0.0 and math.isfinite(h)):
            raise PlantError(self.path, f"communication step size must be > 0, not {h!r}")
        if not _close(t, self._time):
            raise PlantError(self.path, f"step from t = {t!r}, but the plant is at t = {self._time!r}")
        self._inputs(tau1, tau2)
        status = self._set_real(self._c, self._vr_in, 2, self._u)
        if status > 1:
            self._check(status, "fmi2SetReal")
        t_end = t + h
        try:
            self._solver.reset(t)  # the torques jumped at t
            time = t
            n_events = 0
            while time < t_end and not _close(time, t_end):
                target = t_end
                ev = self._next_event
                time_event = ev is not None and (ev < t_end or _close(ev, t_end))
                if time_event and not _close(ev, t_end):
                    target = ev
                try:
                    state_event, _roots, reached = self._solver.step(time, target)
                except RuntimeError as exc:  # CVode's own error (too much work, error test failures)
                    raise PlantError(self.path, f"the integrator failed between t = {time!r} and "
                                                f"{target!r}: {exc}", function="CVode") from None
                if not state_event:
                    reached = target  # CVode returns tout itself; no rounding creeps in
                time_event = time_event and not state_event and _close(reached, ev)
                time = reached
                self._fmu.setTime(time)
                step_event = False
                if self._needs_step_call:
                    step_event, terminate = self._fmu.completedIntegratorStep()
                    if terminate:
                        raise PlantError(self.path, "the FMU asked to terminate the simulation at "
                                                    f"t = {time!r} (fmi2CompletedIntegratorStep)",
                                         function="fmi2CompletedIntegratorStep")
                if state_event or time_event or step_event:
                    n_events += 1
                    if n_events > MAX_EVENTS_PER_STEP:
                        raise PlantError(self.path, f"more than {MAX_EVENTS_PER_STEP} events in the "
                                                    f"step from t = {t!r} (last at {time!r}): the "
                                                    "event indicators chatter", function="CVode")
                    for kind, happened in (("state", state_event), ("time", time_event),
                                           ("step", step_event)):
                        self.events[kind] += happened
                    self._handle_event(time)
        except FMICallException as exc:
            raise self._fail(exc) from None
        self._time = t_end
        self._fmu.setTime(t_end)
        y = self.y
        status = self._get_real(self._c, self._vr_out, self._n_out, y)
        if status > 1:
            self._check(status, "fmi2GetReal")
        for i, f, o in self._out_scale:
            y[i] = f * y[i] + o
        return y

    def close(self) -> None:
        """Free the integrator, terminate and free the instance, remove the extracted files."""
        self._solver = None  # CVodeSolver frees its memory when collected
        super().close()
