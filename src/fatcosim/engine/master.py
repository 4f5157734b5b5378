"""The co-simulation master: controller and plant FMU on a counted time grid."""

from __future__ import annotations

import functools
import math
from array import array
import time as _time
from pathlib import Path
from typing import Callable

import numpy as np

from .. import __version__
from ..control.laws import LAWS
from ..control.sensed import SensedController
from ..control.sensor import ForceSensor
from ..control.fast import FAST_LAWS
from ..plant.fmu import FMUPlant, PlantError
from ..plant.opening import interface_options, open_plant as open_fmu
from .derived import MEASURED
from .results import RunResult
from .stops import FORCE, OUTPUT_NONFINITE, POSITION, TORQUE, TORQUE_NONFINITE, stop_reason
from ..plant.environment import env_parameters
from ..scenario.schema import Scenario

__all__ = ["run_scenario", "run_stream", "run_metrics", "implausible", "resolve_fmu", "make_controller", "CHUNK"]

Progress = Callable[[int, int], None]
Sink = Callable[[np.ndarray], None]

#: Samples per chunk handed to the sink of an in-process run (45 kB of rows). The runs in a
#: plant's child process publish every row as it is made instead (`fatcosim.engine.ring`).
CHUNK = 256


def resolve_fmu(scenario: Scenario, default: Path | None = None) -> Path:
    """The scenario's plant FMU; the default one is (re)built from plant_src/ when missing or
    stale, or is ``default`` when the caller has just checked (or built) it."""
    if scenario.plant.fmu is not None:
        return Path(scenario.plant.fmu)
    if default is not None:
        return Path(default)
    from ..plant.build import ensure_fmu
    return Path(ensure_fmu())


def make_controller(scenario: Scenario) -> SensedController:
    """The scenario's control law (``controller.law``) behind its force sensor (``[sensor]``),
    sampled at its communication step. ``controller.implementation = "fast"`` (the default)
    runs the laws that have a C kernel (FAT and B0, `fatcosim.control.fast.FAST_LAWS`) on it;
    ``"reference"`` runs the pure-Python laws; ``"fmu"`` steps the controller FMU exported
    for the scenario (`fatcosim.export.fmu_controller`), ``"fmu3"`` its FMI 3.0 build and the
    ``"-feedthrough"`` forms its direct-feedthrough variant."""
    r, c, h = scenario.references, scenario.controller, scenario.run.step
    sensor = ForceSensor(scenario.sensor, h)
    make = LAWS[c.law]
    if c.implementation == "fast" and c.law in FAST_LAWS:
        from ..native import fat_kernel  # the kernel is compiled and loaded here, not in control/
        make = functools.partial(FAST_LAWS[c.law], kernel=fat_kernel)
    if c.implementation.startswith("fmu"):  # the exported controller FMU (docs/export.md)
        from ..export.fmu_controller import FMUControllerLaw
        from ..scenario.config import fmu_variant
        fmi, feedthrough = fmu_variant(c.implementation)
        law = FMUControllerLaw(scenario, fmi=fmi, feedthrough=feedthrough)
    else:
        law = make(c, r.x_d, r.y_d, r.f_d, h, sensor.threshold)
    return SensedController(law, sensor, c.law)


def run_scenario(scenario: Scenario, *, fmu: str | Path | None = None,
                 progress: Progress | None = None, loop: str = "auto") -> RunResult:
    """Run one scenario in this process and return everything it recorded (every sample).

    The master samples the plant's outputs at t_n = t0 + n h, calls the
    controller, and holds its torques over [t_n, t_n + h] (zero-order hold).
    The run stops early, keeping what was recorded, when a measurement or a
    torque is not finite, when |f_e|, |tau| or the position error exceed the
    scenario's limits (reported as ``stable: false`` with the time and the
    reason), when the plant returns an error, or on Ctrl-C. The FMU is always freed.
    This is :func:`run_stream` with the chunks collected in memory; the isolated,
    streamed runs of the command line go through `fatcosim.engine.child`.

    Parameters
    ----------
    scenario : Scenario
    fmu : path-like, optional
        Plant FMU to use instead of the scenario's.
    progress : callable, optional
        Called as ``progress(n, n_steps)`` about every 1 % of the run.
    loop : {"auto", "python"}
        As :func:`run_stream`: ``"python"`` runs the Python loop even where the C loop could.

    Raises
    ------
    PlantError
        If the FMU is missing, unusable or fails to initialise (nothing was run).
    """
    from .stream import Recorder

    rec = Recorder(scenario, keep=True, every=1)
    info = run_stream(scenario, rec.add, fmu=fmu, progress=progress, loop=loop)
    rec.finish()
    return RunResult(scenario.name, rec.columns(),
                     run_metrics(scenario, info, rec.metrics.result(), rec.sanity.warnings(info["notes"])),
                     list(info["log"]))


def run_status(reason: str | None, interrupted: bool) -> str:
    """The ``status`` of a run that ended in the loop (see `fatcosim.engine.tasks.STATUSES`)."""
    if interrupted:
        return "interrupted"
    if reason is None:
        return "complete"
    return "failed" if reason.startswith(("plant failed", "run failed")) else "diverged"


def run_metrics(scenario: Scenario, info: dict, figures: dict, warnings: list | None = None) -> dict:
    """``metrics.json`` of a run: the tracking ``figures`` (`fatcosim.engine.stream.MetricsAccumulator`),
    what :func:`run_stream` returned about the run, and the sanity ``warnings``
    (`fatcosim.engine.sanity.SanityAccumulator`, the Recorder's ``sanity``)."""
    run = scenario.run
    metrics = {"scenario": scenario.name}
    metrics.update(figures)
    reason, interrupted = info["reason"], info["interrupted"]
    n_done = info["n_done"]
    metrics.update({
        "status": info.get("status") or run_status(reason, interrupted),
        "stable": reason is None,
        "reason": reason,
        "interrupted": interrupted,
        "t_fail": info["t_fail"],
        "t_reached": info.get("t_reached"),
        "steps": n_done - 1 if n_done else 0,
        "planned_steps": run.n_steps,
        "step": run.step,
        "wall_s": info["wall"],
        "us_per_step": 1e6 * info["loop"] / max(1, n_done),
        "plant_truth_outputs": info["has_truth"],
        "fmu": info["fmu"],
        "plant_fmi_version": info["fmi_version"],
        "plant_environment": "scenario" if info["environment_sent"] else "plant's own",
        "plant_notes": list(info["notes"]),
        "plant_interface": info.get("interface"),
        "warnings": list(warnings or []),
        "fatcosim_version": __version__,
    })
    metrics.update(info.get("run_info") or {})  # law, its source, sensor figures and seed
    for key in ("expected_max_abs_ef", "expected_rms_ef"):
        metrics[key] = getattr(scenario, key)
    metrics.update(scenario.expected)
    if metrics["stable"]:  # reached its end: is it also plausible?
        if run.strict and metrics["warnings"]:
            why = f"--strict: {metrics['warnings'][0]}"
            metrics["status"] = "failed"
        else:
            why = implausible(metrics)
        if why is not None:
            metrics["stable"], metrics["reason"] = False, why
    return metrics


def implausible(metrics: dict) -> str | None:
    """Why a run that reached its stop time is still not ``stable`` (None: it is).

    ``stable`` means bounded and plausible (docs/execution.md): no limit tripped, nothing
    non-finite, and a force error that says the loop tracks. Over the evaluation window
    (t >= t_eval) with a desired force (``max_abs_fd`` > 0, the largest |f_d| there):

    - there is contact (a run whose references.f_d asks for force and that never touches the
      wall, or not in the window, measured nothing: a wrong sign of f_e, a plant with another
      wall, a finger not under control; the sanity check's no-contact warning says which);
    - ``max_abs_ef < max_abs_fd - FORCE_EPS``: an error as large as the force asked for (no
      measurable force at that instant, `fatcosim.engine.sanity.FORCE_EPS`, or twice the force)
      is no tracking, whatever ran: a plant that is not a finger (a
      first-order lag with the contract's names: 25 N against 25 N), a wrong sign or scale of
      f_e, or gains that do not hold (k_f = 10 on 4.1: 139 N against 25 N).

    Where f_d is 0 over the whole window (a free-space or zero-force study) no bound applies.
    """
    from .sanity import FORCE_EPS, NO_CONTACT

    ef, fd, t_eval = metrics.get("max_abs_ef"), metrics.get("max_abs_fd"), metrics.get("t_eval")
    if any(w.startswith(NO_CONTACT) for w in metrics.get("warnings") or ()):
        return "implausible: no contact in the whole run, although references.f_d asks for force (see the warning)"
    if not fd:  # f_d follows its schedule only from the first contact on: 0 before
        return None
    if ef is None:
        return (f"implausible: no contact at t >= {t_eval:g} s, although f_d asks for up to {fd:.4g} N "
                "there: nothing was measured (check the sign of f_e, the wall and x_d)")
    if ef < fd - FORCE_EPS:
        return None
    return (f"implausible: max |e_f| = {ef:.4g} N over t >= {t_eval:g} s is as large as the "
            f"largest desired force there ({fd:.4g} N): the loop does not track (check the sign and "
            "scale of f_e, that the plant is a finger, and the gains)")


def open_plant(scenario: Scenario, path: Path) -> FMUPlant:
    """The scenario's plant FMU object (loaded and checked, not yet instantiated): an `FMUPlant`,
    or an `MEPlant` for the Model Exchange interface (`fatcosim.plant.opening.open_plant`)."""
    pc = scenario.plant
    return open_fmu(path, pc.parameters, variables=pc.variables,
                    parameter_names=pc.parameter_names, environment=env_parameters(scenario),
                    **interface_options(path, pc.interface, pc.rtol))


def run_stream(scenario: Scenario, sink: Sink | None, *, fmu: str | Path | None = None,
               progress: Progress | None = None, plant: FMUPlant | None = None,
               chunk: int = CHUNK, loop: str = "auto", ring=None) -> dict:
    """The co-simulation loop: run one scenario, handing the samples to ``sink`` in chunks
    (or each one to a shared ``ring`` as it is made).

    Each sample is one row of :data:`fatcosim.engine.derived.MEASURED` (what is measured
    or cannot be recomputed); ``sink`` gets a 2-D array of up to ``chunk`` rows as the run
    goes, and the rest when it ends (however it ends). The derived columns and the
    metrics are computed from the chunks (`fatcosim.engine.stream.Recorder`).

    The loop runs in C (`fatcosim.engine.cloop`, the same rows to the last bit) when the
    law has a C kernel, the sensor is perfect and the plant is a co-simulation FMU; else in
    Python (:func:`_python_loop`, the definition). ``metrics.json`` says which (``loop``).

    Parameters
    ----------
    scenario : Scenario
    sink : callable
        ``sink(rows)``, rows a float array of shape (n, len(MEASURED)).
    fmu : path-like, optional
        Plant FMU to use instead of the scenario's.
    progress : callable, optional
        ``progress(n, n_steps)`` about every 1 % of the run (every chunk at the most).
    plant : FMUPlant, optional
        A plant already loaded for this scenario (`open_plant`), to be reused: it is
        (re)initialised here and only terminated at the end, not freed (the caller
        closes it). Default: one is made and freed here.
    loop : {"auto", "python"}
        ``"python"`` runs the Python loop whatever the law (for comparisons and benchmarks).
    ring : SampleRing, optional
        Write every row into this ring (`fatcosim.engine.ring`) and publish it at once,
        instead of calling ``sink`` (which is then unused): what the plant's child process
        does, so that its parent has every row but the one in progress whatever happens.

    Returns
    -------
    dict
        ``reason`` (None when the run reached its end), ``t_fail``, ``interrupted``,
        ``n_done`` (samples), ``t_reached`` (time of the last sample), ``wall``,
        ``loop`` (seconds in the loop), ``has_truth``, ``fmu``, ``fmi_version``,
        ``environment_sent``, ``notes``, ``log``, ``run_info`` (with ``loop``: ``"c"`` or
        ``"python"``, and ``loop_python_why`` when Python ran it).

    Raises
    ------
    PlantError
        If the FMU is missing, unusable or fails to initialise (nothing was run).
    """
    if loop not in ("auto", "python"):
        raise ValueError(f"loop must be 'auto' or 'python', not {loop!r}")
    run = scenario.run
    h, t0, N = run.step, run.start_time, run.n_steps
    path = Path(fmu) if fmu is not None else resolve_fmu(scenario)
    ctl = make_controller(scenario)
    own_plant = plant is None
    if own_plant:
        plant = open_plant(scenario, path)
    for name, value in zip(("l1", "l2"), scenario.controller.kinematics):
        fmu_value = plant.start_value(name) if name not in scenario.plant.parameters else None
        if fmu_value is not None and fmu_value != value:
            plant.notes.append(f"controller.kinematics.{name} = {value:g} m, but the plant's "
                               f"{plant.fmu_parameter_name(name)} is {fmu_value:g}")
    has_truth = len(plant.output_names) > 9
    limits = (run.max_force, run.max_torque, run.max_position_error)
    state = {"reason": None, "t_fail": None, "n_done": 0, "interrupted": False}
    why = "loop = 'python' was asked for" if loop == "python" else None
    wall0 = loop0 = _time.perf_counter()
    try:
        y = plant.initialize(t0, t0 + N * h)
        if why is None:
            from .cloop import why_not
            why = why_not(ctl, plant)
        loop0 = _time.perf_counter()
        jacobi = run.coupling == "jacobi"
        if why is None:
            _c_loop(ctl, plant, t0, h, N, limits, sink, progress, chunk, state, ring, jacobi)
        else:
            _python_loop(ctl, plant, y, t0, h, N, limits, sink, progress, chunk, state, ring, jacobi)
    except PlantError as exc:
        if state["n_done"] == 0:
            raise
        state["reason"], state["t_fail"] = f"plant failed: {exc}", t0 + state["n_done"] * h
    except KeyboardInterrupt:
        state.update(reason="interrupted by the user", t_fail=t0 + state["n_done"] * h, interrupted=True)
    finally:
        try:
            if own_plant:
                plant.close()
            else:
                plant.finish()
        finally:
            if state.get("flush") is not None:
                state["flush"]()  # the rest of the samples, however the loop ended
    wall_end = _time.perf_counter()
    reason, n_done = state["reason"], state["n_done"]
    if progress is not None and reason is None:
        progress(N, N)
    run_info = ctl.run_info()  # law, its source, sensor figures and seed
    run_info["loop"] = "python" if why is not None else "c"
    if why is not None:
        run_info["loop_python_why"] = why
    return {"reason": reason, "t_fail": state["t_fail"], "interrupted": state["interrupted"],
            "n_done": n_done, "t_reached": t0 + (n_done - 1) * h if n_done else None,
            "wall": wall_end - wall0, "loop": wall_end - loop0, "has_truth": has_truth,
            "fmu": str(path), "fmi_version": plant.fmi_version,
            "environment_sent": plant.environment_sent, "notes": list(plant.notes),
            "interface": plant.interface, "log": list(plant.log), "run_info": run_info}


def _c_loop(ctl, plant, t0, h, N, limits, sink, progress, chunk, state, ring=None, jacobi=False):
    """The loop in C (`fatcosim.engine.cloop`): samples until its ring is full or 20 ms have
    passed per call; the sink (or, with a shared ``ring``, waiting for its reader), progress
    and signals between calls. Fills ``state`` as :func:`_python_loop` does."""
    from .cloop import CLoop, RUNNING
    from .ring import FULL_WAIT_S

    loop = CLoop(ctl, plant, t0, h, N, limits, chunk, ring=ring, jacobi=jacobi)

    def flush():
        if loop.filled:
            sink(loop.take())
    if ring is None:
        state["flush"] = flush
    stride = max(1, N // 100)
    next_progress = 0
    try:
        while True:
            stop = loop.run()  # returns at least every 20 ms: signals are seen in time
            state["n_done"] = n_done = loop.n_done
            if ring is not None:  # the parent takes the rows; a full ring waits for it
                if stop == RUNNING and loop.full:
                    _time.sleep(FULL_WAIT_S)
            elif loop.full or stop != RUNNING:
                flush()
            if stop != RUNNING:
                reason = loop.after_stop(stop)  # raises PlantError for a failed plant call
                if reason is not None:
                    state["reason"], state["t_fail"] = reason, t0 + (n_done - 1) * h
                return
            if progress is not None and n_done - 1 >= next_progress:
                progress(n_done - 1, N)
                next_progress = ((n_done - 1) // stride + 1) * stride
    finally:
        state["n_done"] = loop.n_done
        # the wrapper's record of the last measurement, as after the Python loop
        ctl.f_true = ctl.f_m = loop.state.f_m


def _python_loop(ctl, plant, y, t0, h, N, limits, sink, progress, chunk, state, ring=None,
                 jacobi=False):
    """The loop in Python, one sample at a time: the definition the C loop repeats.

    The master samples the plant's outputs at t_n = t0 + n h, calls the controller, and
    holds its torques over [t_n, t_n + h] (zero-order hold). The run stops, keeping the
    sample, when a measurement or a torque is not finite or exceeds its limit, or when the
    position error does. ``y`` holds the plant's first outputs. Samples go to ``sink`` every
    ``chunk`` rows; ``state["flush"]`` hands over the rest (with a ``ring``: each row into
    it as it is made). ``state`` gets ``n_done`` as the loop goes, and ``reason`` and
    ``t_fail`` when it stops early. With ``jacobi`` (``run.coupling = "jacobi"``) the
    controller at t_n gets the outputs of t_(n-1) (at t_0 the first ones); the checks and the
    row keep the outputs at t_n.
    """
    max_f, max_tau, max_pos = limits
    # one flat buffer of C doubles, a row per sample, handed to the sink every `chunk` rows:
    # cheaper per sample than a numpy row assignment, and bounded in size
    width = len(MEASURED)
    buf = [array("d")]

    def flush():
        if len(buf[0]):
            rows, buf[0] = buf[0], array("d")
            sink(np.frombuffer(rows, dtype=float).reshape(-1, width))
    if ring is None:
        state["flush"] = flush
        append_row = buf[0].extend
        last_in_chunk = chunk - 1
    else:
        ring.start()
        append_row = ring.put
        chunk, last_in_chunk = N + 2, -1  # never a chunk: every row is published by put
    names = plant.output_names
    ix_e = names.index("x_e") if "x_e" in names else None
    ik_e = names.index("k_e") if "k_e" in names else None
    stride = max(1, N // 100)
    # the law's own attributes: reading them through the sensor layer costs more
    law = getattr(ctl, "law", ctl)
    weights = law.weights
    isfinite, nan = math.isfinite, math.nan
    seen = y[:]  # what the controller sees with jacobi: y(t_(n-1)), y(t_0) at n = 0
    for n in range(N + 1):
        t = t0 + n * h
        m = y[:]
        reason = None
        if not isfinite(sum(m)):  # nan and inf propagate through the sum (and a sum can overflow)
            bad = [name for name, v in zip(names, m) if not isfinite(v)]
            if bad:
                reason = stop_reason(OUTPUT_NONFINITE, bad_outputs=bad)
        if reason is None and not -max_f <= m[8] <= max_f:
            reason = stop_reason(FORCE, f_e=m[8], max_force=max_f)
        tau1 = tau2 = nan
        if reason is None:
            # run.coupling: sequential, tau(t_n) from y(t_n); jacobi, from y(t_(n-1))
            tau1, tau2 = ctl.step(t, seen if jacobi else m)
            if not (-max_tau <= tau1 <= max_tau and -max_tau <= tau2 <= max_tau):
                reason = (stop_reason(TORQUE, tau=(tau1, tau2), max_torque=max_tau)
                          if isfinite(tau1) and isfinite(tau2) else stop_reason(TORQUE_NONFINITE))
            elif abs(m[5] - law.y_d) > max_pos or (not law.contact and abs(m[4] - law.x_d) > max_pos):
                reason = stop_reason(POSITION, max_position_error=max_pos)
        x_e = m[ix_e] if ix_e is not None else nan
        k_e = m[ik_e] if ik_e is not None else nan
        contact = law.contact
        # the weights are zero until contact and integrate only in contact
        w_norm, w6_norm = (weights.norm(), weights.stiffness_norm()) if contact else (0.0, 0.0)
        append_row((t, m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], x_e, k_e,
                    law.xr_dot, law.yr_dot, law.z_x, law.z_y, law.omega_sum, w_norm, w6_norm,
                    tau1, tau2, float(contact), ctl.f_m))
        state["n_done"] = n + 1
        if reason is not None:
            state["reason"], state["t_fail"] = reason, t
            return
        if n % chunk == last_in_chunk:
            flush()
            append_row = buf[0].extend
        if progress is not None and n % stride == 0:
            progress(n, N)
        if n == N:
            return
        seen = m
        # the step ends exactly on the grid (t_n + (t_{n+1} - t_n) == t_{n+1}, Sterbenz), so
        # the plant's output time is the controller's sample time, bit for bit: a profile
        # jump at a sample is right-hand on both sides (t_n + h can be 1 ulp short)
        y = plant.step(t, (t0 + (n + 1) * h) - t, tau1, tau2)
