"""The scenario's typed tables, each key declared once (`fatcosim.scenario.fields.key`: kind,
default, bounds, choices, how it is written); `fatcosim.scenario.schema` reads and writes them
from these declarations (docs/scenarios.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from ..control.sensor import SensorSpec
from .fields import key
from .profiles import Profile, Quintic

__all__ = ["RunConfig", "PlantConfig", "PlantVariable", "PLANT_VARIABLE_NAMES", "EnvironmentConfig",
           "ReferenceConfig", "ControllerConfig", "AdaptationConfig", "RobustConfig", "Kinematics",
           "AdaptivePIDConfig", "SwitchedStiffnessConfig", "Scenario", "LAW_NAMES", "COUPLINGS",
           "DEFAULT_FMU", "DEFAULT_L1", "DEFAULT_L2", "MAX_TIME", "MAX_STEPS"]

#: The default plant FMU (built from plant_src/ when missing or stale); ``PlantConfig.fmu`` is
#: None when the scenario names no FMU or names exactly this path.
DEFAULT_FMU = Path("fmus/FingerPlant.fmu")
#: The plant's default link lengths [m] (docs/equations.md §2), used for ``controller.kinematics``
#: when neither it nor ``plant.parameters`` gives them.
DEFAULT_L1 = 0.045
DEFAULT_L2 = 0.035

#: The values of ``controller.law`` (fatcosim.control.laws, docs/baselines.md).
LAW_NAMES = ("fat", "impedance", "adaptive_pid", "switched_stiffness")
#: Largest |time| a scenario may name [s] (profiles, run times): keeps 2 pi t / period finite.
MAX_TIME = 1e9
#: More communication steps than this need ``force=True`` (``--force``): hours of run time.
MAX_STEPS = 10_000_000


@dataclass(frozen=True)
class RunConfig:
    """The ``[run]`` table: time grid and the instability limits.

    Parameters
    ----------
    stop_time : float
        End of the run [s], > start_time.
    step : float
        Communication step = control period [s], 0 < step <= stop_time, dividing
        ``stop_time - start_time``.
    start_time : float
        Start of the run [s].
    t_eval : float
        Metrics are taken over ``t >= t_eval`` [s].
    max_force, max_torque, max_position_error : float
        ``|f_e|`` [N], ``|tau|`` [N.m], ``|X - X_d|`` [m] above which a run is unstable.
    output_every : int
        ``result.csv`` keeps every ``output_every``-th sample (and the last); metrics
        always use every sample. For fine-step runs (1 us: 600,000 samples).
    timeout : float or None
        Wall-clock budget of the run [s]; None: :attr:`timeout_s`'s default.
    strict : bool
        Any sanity warning makes the run ``failed`` with the warning as its reason
        (``--strict``; docs/execution.md, "What stable means").
    coupling : str
        ``"sequential"`` (the default): the controller at t_n sees the plant's outputs at
        t_n. ``"jacobi"``: it sees those of the previous communication point t_(n-1), and at
        t_0 the plant's initial outputs, as in a fixed-step Jacobi master (docs/export.md).
    """

    # a run starts at t = 0 or later: the references' and the wall's profiles, t_eval and the
    # paper's cases are times from 0, and the controller's adaptation starts with the run
    stop_time: float = key("number", gt=0.0, le=MAX_TIME)
    step: float = key("number", gt=0.0, le="stop_time", min_period=True)
    start_time: float = key("number", 0.0, lt="stop_time", ge=0.0)
    t_eval: float = key("number", 0.15, ge=-MAX_TIME, le=MAX_TIME)
    max_force: float = key("number", 1000.0, gt=0.0)
    max_torque: float = key("number", 100.0, gt=0.0)
    max_position_error: float = key("number", 0.05, gt=0.0)
    output_every: int = key("integer", 1, lo=1)
    timeout: float | None = key("number", None, gt=0.0, write="given")
    strict: bool = key("boolean", False, write="changed")
    coupling: str = key("string", "sequential", choices=("sequential", "jacobi"), write="changed")

    @property
    def n_steps(self) -> int:
        """Number of communication steps, ``round((stop_time - start_time) / step)``."""
        return round((self.stop_time - self.start_time) / self.step)

    @property
    def timeout_s(self) -> float:
        """The run's wall-clock budget [s]: ``timeout``, by default 60 s plus 1 ms per step
        (some 30 times what a healthy plant and controller take)."""
        return self.timeout if self.timeout is not None else 60.0 + 1e-3 * self.n_steps


#: ``run.coupling``: what the controller sees at t_n (`RunConfig`).
COUPLINGS = RunConfig.__dataclass_fields__["coupling"].metadata["scenario"].choices

#: The plant contract's variable names (docs/plant-interface.md): inputs, required outputs,
#: optional outputs; the keys allowed in ``[plant.variables]``.
PLANT_VARIABLE_NAMES = ("tau1", "tau2", "q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e",
                        "x_e", "k_e")


class PlantVariable(NamedTuple):
    """Where a contract variable lives in the FMU: ``value_contract = factor * value_fmu + offset``
    (for the inputs tau1, tau2 the plant is sent ``(value_contract - offset) / factor``)."""

    name: str
    factor: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class PlantConfig:
    """The ``[plant]`` table.

    Parameters
    ----------
    fmu : Path or None
        The plant FMU, absolute; None means the default built FMU (`DEFAULT_FMU`). A relative
        ``plant.fmu`` in a file is taken from the file's folder, one given with ``--set``
        from the current directory.
    parameters : dict of str to float, int or bool
        FMU parameter name (``"h_int"``, ``"xe_t[1]"``) -> start value. The environment
        parameters ``xe_*`` / ``ke_*`` are not allowed here: see `fatcosim.plant.environment.env_parameters`.
    variables : dict of str to PlantVariable
        ``[plant.variables]``: contract name (one of `PLANT_VARIABLE_NAMES`) -> the FMU's
        variable, with factor and offset. Contract names not given map to themselves.
    parameter_names : dict of str to str
        ``[plant.parameter_names]``: our parameter name (``"l1"``, ``"xe_offset"``, or a
        table's base name ``"xe_t"`` for all its rows) -> the FMU's parameter name.
    interface : {"auto", "cs", "me"}
        The FMI interface to run the FMU through: co-simulation when it has one ("auto"),
        or the one named (docs/plant-interface.md, "Model Exchange plants").
    rtol : float
        Model Exchange only: the integrator's relative tolerance.
    """

    fmu: Path | None = None
    parameters: dict[str, float | int | bool] = field(default_factory=dict)
    variables: dict[str, PlantVariable] = field(default_factory=dict)
    parameter_names: dict[str, str] = field(default_factory=dict)
    interface: str = key("string", "auto", choices=("auto", "cs", "me"), write="changed")
    rtol: float = key("number", 1e-8, ge=1e-14, le=1e-2, write="changed")


@dataclass(frozen=True)
class EnvironmentConfig:
    """The wall: location ``x_e`` [m] and stiffness ``k_e`` [N/m] (docs/equations.md §2)."""

    x_e: Profile
    k_e: Profile


@dataclass(frozen=True)
class ReferenceConfig:
    """Desired tip position ``x_d``, ``y_d`` [m] and desired force ``f_d`` [N] (docs/equations.md §3)."""

    x_d: Profile | Quintic
    y_d: Profile | Quintic
    f_d: Profile | Quintic


@dataclass(frozen=True)
class AdaptationConfig:
    """``[controller.adaptation]``: each law's Q^-1 as a scalar (docs/equations.md §4), all >= 0.

    ``sigma`` is the sigma-modification (32) of every law; 0 turns it off.
    ``sigma6`` is the stiffness law's own constant (the paper's sigma_k of (32)),
    None meaning the same as ``sigma``.
    """

    Q1: float = key("number", 0.0, ge=0.0)
    Q2: float = key("number", 0.0, ge=0.0)
    Q3: float = key("number", 0.0, ge=0.0)
    Q4: float = key("number", 0.0, ge=0.0)
    Q6: float = key("number", 0.0, ge=0.0)
    Q6v: float = key("number", 0.0, ge=0.0)
    Q7v: float = key("number", 0.0, ge=0.0)
    sigma: float = key("number", 0.0, ge=0.0)
    sigma6: float | None = key("number", None, ge=0.0, write="given")


@dataclass(frozen=True)
class RobustConfig:
    """``[controller.robust]``: the robust term (26)-(27), (46)-(47).

    Parameters
    ----------
    delta : float
        delta_robust >= 0; 0 turns the term off.
    function : str
        ``"sgn"`` or ``"continuous"`` (``e_f / (delta_ef + |e_f|)``).
    delta_ef : float
        Boundary-layer width of the continuous function [N], > 0.
    """

    delta: float = key("number", 0.0, ge=0.0)
    function: str = key("string", "continuous", choices=("sgn", "continuous"))
    delta_ef: float = key("number", 0.04, gt=0.0)


class Kinematics(NamedTuple):
    """Link lengths the controller uses [m] (a plain ``(l1, l2)`` tuple with names)."""

    l1: float
    l2: float


@dataclass(frozen=True)
class AdaptivePIDConfig:
    """``[controller.adaptive_pid]``: baseline B1 (docs/baselines.md; a reconstruction in the
    style of Seraji & Colbaugh 1997, design note (N6)-(N12)).

    Parameters
    ----------
    k_S, b_S : float or None
        Stiffness [N/m] and damping [N s/m] of the impedance around the reference r;
        None: K_d[0]/k_f and B_d[0]/k_f (FAT's target divided by k_f).
    w_p, w_v : float
        Weights of q = w_p eps + w_v eps_dot [1], [s].
    delta1, delta2 : float
        Integral [m/(N s)] and proportional [m/N] gains of the adaptive offset d.
    Kp0, alpha1, alpha2 : float
        K_p(0) [m/N] and its integral [m/(N^3 s)] and proportional [m/N^3] adaptation.
    Kv0, beta1, beta2 : float
        K_v(0) [m s/N] and its integral [m s/N^3] and proportional adaptation.
    derivative : str
        ``"adaptive"`` (as above, K_v adapted by (N10)), ``"clamped"`` (K_v kept in [0, Kv_max]) or ``"off"``
        (w_v = Kv0 = beta1 = beta2 = 0).
    Kv_max : float
        The clamp of ``"clamped"`` [m s/N].
    derivative_source : str
        ``"measured"``: eps_dot from the backward difference of f_m; ``"model"``: from
        k'_e x_dot, as the FAT paper says [17] does (the note's B1-model).
    """

    k_S: float | None = key("number", None, gt=0.0, write="given")
    b_S: float | None = key("number", None, gt=0.0, write="given")
    w_p: float = key("number", 1.0, ge=0.0)
    w_v: float = key("number", 1e-3, ge=0.0)
    delta1: float = key("number", 2.0, ge=0.0)
    delta2: float = key("number", 0.0, ge=0.0)
    Kp0: float = key("number", 0.0, ge=0.0)
    alpha1: float = key("number", 0.1, ge=0.0)
    alpha2: float = key("number", 0.0, ge=0.0)
    Kv0: float = key("number", 1e-5, ge=0.0)
    beta1: float = key("number", 1e-6, ge=0.0)
    beta2: float = key("number", 0.0, ge=0.0)
    derivative: str = key("string", "adaptive", choices=("adaptive", "clamped", "off"))
    Kv_max: float = key("number", 2e-5, gt=0.0)
    derivative_source: str = key("string", "measured", choices=("measured", "model"))


@dataclass(frozen=True)
class SwitchedStiffnessConfig:
    """``[controller.switched_stiffness]``: baseline B2 (docs/baselines.md; in the style of
    Jung, Hsia & Bonitz 2004, update law secondhand, design note (N13)-(N15)).

    Parameters
    ----------
    b_J : float or None
        Damping of the contact impedance [N s/m]; None: B_d[0]/k_f.
    eta : float
        Update rate of Phi, 0 < eta < 1 (Jury bound of the ideal loop).
    """

    b_J: float | None = key("number", None, gt=0.0, write="given")
    eta: float = key("number", 0.2, gt=0.0, lt=1.0)


#: ``controller.implementation``: the C kernel, the pure-Python laws, or the exported controller
#: FMU (FMI 2.0 or 3.0, with or without direct feedthrough; `fmu_variant`).
IMPLEMENTATIONS = ("fast", "reference", "fmu", "fmu3", "fmu-feedthrough", "fmu3-feedthrough")


def fmu_variant(implementation: str) -> tuple[int, bool]:
    """The FMI version and the feedthrough flag of an ``"fmu*"`` implementation.

    Parameters
    ----------
    implementation : str
        One of the ``"fmu"`` entries of `IMPLEMENTATIONS`.

    Returns
    -------
    tuple of (int, bool)
        ``(2, False)`` for ``"fmu"``, ``(3, True)`` for ``"fmu3-feedthrough"``, and so on.
    """
    if not implementation.startswith("fmu"):
        raise ValueError(f"not a controller-FMU implementation: {implementation!r}")
    return (3 if implementation.startswith("fmu3") else 2), implementation.endswith("-feedthrough")


@dataclass(frozen=True, kw_only=True)
class ControllerConfig:
    """The ``[controller]`` table: the FAT adaptive impedance controller's gains.

    Parameters
    ----------
    variant : str
        ``"constant_stiffness"`` (8)-(10) or ``"varying_stiffness"`` (34)-(36).
    n_basis : int
        Number of Fourier terms, 1..101.
    basis_period : float
        T_F [s], > 0.
    k_e_guess, x_e_guess : float
        k'_e [N/m] (> 0) and x'_e [m].
    K, K1, K2, K3 : (float, float)
        Control-law gains (57) per axis [x, y], >= 0.
    B_d, K_d, M_d : (float, float)
        Target impedance per axis, > 0 (M_d is the free-space inertia).
    k_f : float
        Force error factor (x only), >= 0.
    dz : (float, float)
        Smoothing of Z / (|Z| + dz) in (57), > 0.
    free_space_root : (str, str)
        Per axis, which root of ``m s^2 - b s + k`` is alpha: ``"slow"`` or ``"fast"``.
    adaptation : AdaptationConfig
    robust : RobustConfig
    kinematics : Kinematics
    law : str
        The control law, one of `LAW_NAMES` (``"fat"``: the paper's; docs/baselines.md).
    adaptive_pid : AdaptivePIDConfig
        B1's parameters (used when ``law = "adaptive_pid"``).
    switched_stiffness : SwitchedStiffnessConfig
        B2's parameters (used when ``law = "switched_stiffness"``).
    implementation : str
        ``"fast"`` (the C kernel, `fatcosim.control.fast`) or ``"reference"`` (the pure-Python
        `FATController`); the same numbers to rounding. ``"fmu"``: the controller FMU exported
        for the scenario (`fatcosim.export.fmu_controller`), equal to ``"fast"`` to 1e-12 N;
        ``"fmu3"`` its FMI 3.0 build, ``"fmu-feedthrough"`` / ``"fmu3-feedthrough"`` the
        direct-feedthrough variant (docs/export.md).
    """

    variant: str = key("string", choices=("constant_stiffness", "varying_stiffness"))
    n_basis: int = key("integer", 11, lo=1, hi=101)
    basis_period: float = key("number", 2.0, gt=0.0, min_period=True)
    k_e_guess: float = key("number", gt=0.0)
    x_e_guess: float = key("number")
    K: tuple[float, float] = key("pair", ge=0.0)
    K1: tuple[float, float] = key("pair", ge=0.0)
    K2: tuple[float, float] = key("pair", ge=0.0)
    K3: tuple[float, float] = key("pair", ge=0.0)
    B_d: tuple[float, float] = key("pair", gt=0.0)
    K_d: tuple[float, float] = key("pair", gt=0.0)
    M_d: tuple[float, float] = key("pair", (1.0, 1.0), gt=0.0)
    k_f: float = key("number", ge=0.0)
    dz: tuple[float, float] = key("pair", gt=0.0)
    free_space_root: tuple[str, str] = key("string_pair", ("slow", "fast"), choices=("slow", "fast"))
    adaptation: AdaptationConfig = key("table", AdaptationConfig())
    robust: RobustConfig = key("table", RobustConfig())
    kinematics: Kinematics = key("table", Kinematics(DEFAULT_L1, DEFAULT_L2))
    law: str = key("string", "fat", choices=LAW_NAMES)
    adaptive_pid: AdaptivePIDConfig = key("table", AdaptivePIDConfig())
    switched_stiffness: SwitchedStiffnessConfig = key("table", SwitchedStiffnessConfig())
    implementation: str = key("string", "fast", choices=IMPLEMENTATIONS)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One scenario file, validated.

    Parameters
    ----------
    name : str
        The output folder name.
    description, paper_claim : str
        Free text ("" when absent).
    expected_max_abs_ef, expected_rms_ef : float or None
        The independent figures (docs/equations.md §7) [N].
    expected : dict of str to float
        Any other top-level ``expected_*`` numbers, keyed by their full name.
    run, plant, environment, references, controller
        The tables of the file. ``environment`` is None when the file has no
        ``[environment]`` (allowed for a plant that brings its own wall: `fatcosim.plant.environment.env_parameters`).
    sensor : SensorSpec
        The ``[sensor]`` table (default: the perfect sensor, f_m = f_e).
    source : Path or None
        The file it was loaded from (not compared).
    """

    name: str = key("string")
    description: str = key("string", "")
    paper_claim: str = key("string", "")
    expected_max_abs_ef: float | None = key("number", None, ge=0.0, write="given")
    expected_rms_ef: float | None = key("number", None, ge=0.0, write="given")
    expected: dict[str, float]  # the other expected_* keys (not declared: any name)
    run: RunConfig = key("table")
    plant: PlantConfig = key("table")
    environment: EnvironmentConfig | None = key("table")
    references: ReferenceConfig = key("table")
    controller: ControllerConfig = key("table")
    sensor: SensorSpec = key("table", SensorSpec())
    source: Path | None = field(default=None, compare=False)
