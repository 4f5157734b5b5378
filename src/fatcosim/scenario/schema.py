"""TOML scenario files (docs/scenarios.md) -> validated, typed, frozen `Scenario` objects."""

from __future__ import annotations

import copy
import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, NamedTuple

from ..control.sensor import PRESETS as SENSOR_PRESETS
from ..control.sensor import SensorSpec
from .profiles import (INTERPOLATIONS, MAX_FILE_ROWS, MAX_SINES, MAX_TABLE_ROWS, Chirp, Profile,
                       PlantTable, Quintic, Sine, TableFileError, read_table_file)

__all__ = [
    "ScenarioError",
    "Scenario",
    "RunConfig",
    "PlantConfig",
    "PlantVariable",
    "PLANT_VARIABLE_NAMES",
    "EnvironmentConfig",
    "ReferenceConfig",
    "ControllerConfig",
    "AdaptationConfig",
    "RobustConfig",
    "Kinematics",
    "AdaptivePIDConfig",
    "SwitchedStiffnessConfig",
    "SensorSpec",
    "LAW_NAMES",
    "DEFAULT_FMU",
    "DEFAULT_L1",
    "DEFAULT_L2",
    "load_scenario",
    "scenario_from_dict",
    "apply_overrides",
    "scenario_to_dict",
    "dumps_toml",
]

#: The default plant FMU (built from plant_src/ when missing or stale); ``PlantConfig.fmu`` is
#: None when the scenario names no FMU or names exactly this path.
DEFAULT_FMU = Path("fmus/FingerPlant.fmu")
#: The plant's default link lengths [m] (docs/equations.md §2), used for ``controller.kinematics``
#: when neither it nor ``plant.parameters`` gives them.
DEFAULT_L1 = 0.045
DEFAULT_L2 = 0.035

_VARIANTS = ("constant_stiffness", "varying_stiffness")
_ROOTS = ("slow", "fast")
_ROBUST_FUNCTIONS = ("sgn", "continuous")
_IMPLEMENTATIONS = ("fast", "reference", "fmu")
#: The values of ``controller.law`` (fatcosim.control.laws, docs/baselines.md).
LAW_NAMES = ("fat", "impedance", "adaptive_pid", "switched_stiffness")
_DERIVATIVE_MODES = ("adaptive", "clamped", "off")
_PARAM_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?\Z")
_SCENARIO_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+\-]*\Z")
_EXPECTED_NAME = re.compile(r"expected_[A-Za-z0-9_]+\Z")
_MISSING = object()
#: Largest |time| a scenario may name [s] (profiles, run times): keeps 2 pi t / period finite.
MAX_TIME = 1e9
#: Shortest period or step a scenario may name [s] (below it, a typo; 2 pi / T must stay finite).
MIN_PERIOD = 1e-9
#: More communication steps than this need ``force=True`` (``--force``): hours of run time.
MAX_STEPS = 10_000_000
_ELEMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\[([0-9]+)\]\Z")


# --------------------------------------------------------------------------- errors


class ScenarioError(ValueError):
    """A scenario file that cannot be used; ``str()`` is one line ``"<file>: <key>: <problem>"``.

    Parameters
    ----------
    file : str
        The scenario file as given.
    key : str or None
        The dotted key at fault (``"controller.k_f"``), ``"--set"`` for a malformed
        override, or None for a file that cannot be read or parsed at all.
    message : str
        What is wrong.
    from_set : bool
        True when the offending value came from a ``--set`` override.
    """

    def __init__(self, file: str, key: str | None, message: str, from_set: bool = False):
        self.file = str(file)
        self.key = key
        self.message = message
        self.from_set = from_set
        text = message + (" (from --set)" if from_set else "")
        text = " ".join(text.split())  # exactly one line
        super().__init__(f"{self.file}: {key}: {text}" if key else f"{self.file}: {text}")


# --------------------------------------------------------------------------- dataclasses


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

    stop_time: float
    step: float
    start_time: float = 0.0
    t_eval: float = 0.15
    max_force: float = 1000.0
    max_torque: float = 100.0
    max_position_error: float = 0.05
    output_every: int = 1
    timeout: float | None = None
    strict: bool = False
    coupling: str = "sequential"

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
COUPLINGS = ("sequential", "jacobi")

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
    interface: str = "auto"
    rtol: float = 1e-8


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

    Q1: float = 0.0
    Q2: float = 0.0
    Q3: float = 0.0
    Q4: float = 0.0
    Q6: float = 0.0
    Q6v: float = 0.0
    Q7v: float = 0.0
    sigma: float = 0.0
    sigma6: float | None = None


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

    delta: float = 0.0
    function: str = "continuous"
    delta_ef: float = 0.04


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

    k_S: float | None = None
    b_S: float | None = None
    w_p: float = 1.0
    w_v: float = 1e-3
    delta1: float = 2.0
    delta2: float = 0.0
    Kp0: float = 0.0
    alpha1: float = 0.1
    alpha2: float = 0.0
    Kv0: float = 1e-5
    beta1: float = 1e-6
    beta2: float = 0.0
    derivative: str = "adaptive"
    Kv_max: float = 2e-5
    derivative_source: str = "measured"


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

    b_J: float | None = None
    eta: float = 0.2


@dataclass(frozen=True)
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
        for the scenario (`fatcosim.export.fmu_controller`), equal to ``"fast"`` to 1e-12 N.
    """

    variant: str
    k_e_guess: float
    x_e_guess: float
    K: tuple[float, float]
    K1: tuple[float, float]
    K2: tuple[float, float]
    K3: tuple[float, float]
    B_d: tuple[float, float]
    K_d: tuple[float, float]
    k_f: float
    dz: tuple[float, float]
    n_basis: int = 11
    basis_period: float = 2.0
    M_d: tuple[float, float] = (1.0, 1.0)
    free_space_root: tuple[str, str] = ("slow", "fast")
    adaptation: AdaptationConfig = AdaptationConfig()
    robust: RobustConfig = RobustConfig()
    kinematics: Kinematics = Kinematics(DEFAULT_L1, DEFAULT_L2)
    law: str = "fat"
    adaptive_pid: AdaptivePIDConfig = AdaptivePIDConfig()
    switched_stiffness: SwitchedStiffnessConfig = SwitchedStiffnessConfig()
    implementation: str = "fast"


@dataclass(frozen=True)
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

    name: str
    description: str
    paper_claim: str
    expected_max_abs_ef: float | None
    expected_rms_ef: float | None
    expected: dict[str, float]
    run: RunConfig
    plant: PlantConfig
    environment: EnvironmentConfig | None
    references: ReferenceConfig
    controller: ControllerConfig
    sensor: SensorSpec = SensorSpec()
    source: Path | None = field(default=None, compare=False)


# --------------------------------------------------------------------------- validation helpers


def _type_name(v: Any) -> str:
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, int):
        return "integer"
    if isinstance(v, float):
        return "float"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "array"
    if isinstance(v, dict):
        return "table"
    return "date/time"


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")


def _toml_inline(v: Any) -> str:
    """A value as one line of TOML (scalars written by `tomli_w`), for messages."""
    if isinstance(v, Mapping):
        keys = [str(k) if _BARE_KEY.match(str(k)) else _toml_inline(str(k)) for k in v]
        return "{" + ", ".join(f"{k} = {_toml_inline(x)}" for k, x in zip(keys, v.values())) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_inline(x) for x in v) + "]"
    import tomli_w

    return tomli_w.dumps({"v": v}).strip()[len("v = "):]


def _show(v: Any) -> str:
    """Short TOML-ish rendering of a value for messages."""
    try:
        text = _toml_inline(v)
    except TypeError:
        text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _got(v: Any) -> str:
    return f"got {_type_name(v)} {_show(v)}"


def _related(a: str, b: str) -> bool:
    """True if dotted key a is b, or one is a table (or element) prefix of the other."""
    if a == b:
        return True
    short, long_ = (a, b) if len(a) < len(b) else (b, a)
    return long_.startswith(short) and long_[len(short)] in ".["


class _Ctx:
    """The file name and the overridden keys, for error messages."""

    def __init__(self, file: str, overridden: Iterable[str] = (), base: Path | None = None,
                 force: bool = False):
        self.file = file
        self.overridden = tuple(overridden)
        #: the folder that relative table files are resolved against (the scenario's own)
        self.base = base if base is not None else Path.cwd()
        self.force = force

    def error(self, key: str, message: str) -> ScenarioError:
        from_set = any(_related(key, o) for o in self.overridden)
        return ScenarioError(self.file, key, message, from_set)


class _Table:
    """One TOML table being read: typed getters that raise `ScenarioError` naming the key."""

    def __init__(self, ctx: _Ctx, data: Any, key: str, allowed: Iterable[str],
                 extra: Callable[[str], bool] | None = None):
        self.ctx = ctx
        self.key = key
        if not isinstance(data, dict):
            raise ctx.error(key, f"expected a table, {_got(data)}")
        self.data = data
        allowed = tuple(allowed)
        for name in data:
            if name not in allowed and not (extra and extra(name)):
                allowed_text = ", ".join(allowed) + (", expected_*" if extra else "")
                raise ctx.error(self.path(name), f"unknown key; allowed: {allowed_text}")

    def path(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def error(self, name: str, message: str) -> ScenarioError:
        return self.ctx.error(self.path(name), message)

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        if name in self.data:
            return self.data[name]
        if default is _MISSING:
            raise self.error(name, "required key missing")
        return default

    def has(self, name: str) -> bool:
        return name in self.data

    def sub(self, name: str, allowed: Iterable[str], required: bool = True) -> _Table:
        """The sub-table ``name`` (an empty one when optional and absent)."""
        if name not in self.data:
            if required:
                raise self.error(name, "required table missing")
            return _Table(self.ctx, {}, self.path(name), allowed)
        return _Table(self.ctx, self.data[name], self.path(name), allowed)

    def number(self, name: str, default: Any = _MISSING, **bounds: float) -> float:
        v = self.raw(name, default)
        return _check_number(self.ctx, self.path(name), v, **bounds)

    def integer(self, name: str, default: Any = _MISSING, lo: int | None = None,
                hi: int | None = None) -> int:
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(name, f"expected an integer, {_got(v)}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise self.error(name, f"must be in {lo}..{hi}, got {v}")
        return v

    def string(self, name: str, default: Any = _MISSING,
               choices: tuple[str, ...] | None = None) -> str:
        v = self.raw(name, default)
        if not isinstance(v, str):
            raise self.error(name, f"expected a string, {_got(v)}")
        if choices is not None and v not in choices:
            raise self.error(name, f"must be one of {', '.join(map(repr, choices))}, got {v!r}")
        return v

    def pair(self, name: str, default: Any = _MISSING, **bounds: float) -> tuple[float, float]:
        v = self.raw(name, default)
        key = self.path(name)
        if isinstance(v, tuple):
            v = list(v)
        if not isinstance(v, list) or len(v) != 2:
            what = f"got array of {len(v)}" if isinstance(v, list) else _got(v)
            raise self.ctx.error(key, f"expected an array of 2 numbers [x, y], {what}")
        return tuple(_check_number(self.ctx, key, x, element=i, **bounds)
                     for i, x in enumerate(v))  # type: ignore[return-value]

    def string_pair(self, name: str, default: Any, choices: tuple[str, ...]) -> tuple[str, str]:
        v = self.raw(name, default)
        if isinstance(v, tuple):
            v = list(v)
        if (not isinstance(v, list) or len(v) != 2
                or not all(isinstance(x, str) and x in choices for x in v)):
            raise self.error(name, f"expected an array of 2 strings, each one of "
                                   f"{', '.join(map(repr, choices))}, got {_show(v)}")
        return (v[0], v[1])


def _check_number(ctx: _Ctx, key: str, v: Any, element: int | None = None,
                  gt: float | None = None, ge: float | None = None,
                  lt: float | None = None, le: float | None = None) -> float:
    where = "" if element is None else f"element {element} "
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ctx.error(key, f"{where}expected a number, {_got(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise ctx.error(key, f"{where}must be finite, got {_show(x)}")
    if x != 0.0 and abs(x) < 2.2250738585072014e-308:
        raise ctx.error(key, f"{where}is a denormal number ({_show(x)}); use 0 or a normal value")
    for op, lim, ok in (("> ", gt, lambda: x > gt), (">= ", ge, lambda: x >= ge),
                        ("< ", lt, lambda: x < lt), ("<= ", le, lambda: x <= le)):
        if lim is not None and not ok():
            bound = int(lim) if float(lim).is_integer() and abs(lim) < 1e15 else float(lim)
            raise ctx.error(key, f"{where}must be {op}{_show(bound)}, got {_show(x)}")
    return x


_PROFILE_KEYS = ("kind", "table", "table_file", "interpolation", "offset", "amplitude", "period",
                 "phase", "sines", "chirp", "start")
_QUINTIC_KEYS = ("kind", "v0", "v1", "t0", "t1")
_SINE_KEYS = ("amplitude", "period", "phase")
_CHIRP_KEYS = ("amplitude", "f0", "rate", "t0")


def _table_rows(t: _Table) -> tuple[tuple[tuple[float, float], ...], str | None]:
    """The rows of ``table`` or ``table_file`` (resolved against the scenario file's folder),
    and the file's path as given (None for an inline table)."""
    if t.has("table") and t.has("table_file"):
        raise t.error("table_file", "give either table or table_file, not both")
    if t.has("table_file"):
        fkey = t.path("table_file")
        name = t.string("table_file")
        if not name.strip():
            raise t.ctx.error(fkey, "expected a file name, got an empty string")
        path = Path(name)
        if not path.is_absolute():
            path = t.ctx.base / path
        try:
            return read_table_file(path), name
        except FileNotFoundError:
            raise t.ctx.error(fkey, f"no such file: {path}") from None
        except IsADirectoryError:
            raise t.ctx.error(fkey, f"is a folder, not a file: {path}") from None
        except UnicodeDecodeError:
            raise t.ctx.error(fkey, f"{path}: not UTF-8 text") from None
        except OSError as exc:
            raise t.ctx.error(fkey, f"cannot read {path}: {exc.strerror or exc}") from None
        except TableFileError as exc:
            where = f"row {exc.row} of {path}" if exc.row is not None else str(path)
            raise t.ctx.error(fkey, f"{where}: {exc.message}") from None
    rows = t.raw("table", [])
    tkey = t.path("table")
    if not isinstance(rows, list):
        raise t.ctx.error(tkey, f"expected an array of [t, v] rows, {_got(rows)}")
    if t.has("table") and not rows and not any(t.has(k) for k in ("offset", "amplitude", "sines", "chirp")):
        # nothing else makes the profile: it would be 0 throughout (a written scenario.toml has
        # table = [] beside its offset, which is fine)
        raise t.ctx.error(tkey, "is empty, and no offset, amplitude, sines or chirp is given: the "
                                "profile would be 0 throughout; give rows [t, v] or an offset")
    table: list[tuple[float, float]] = []
    for i, row in enumerate(rows):
        rkey = f"{tkey}[{i}]"
        if not isinstance(row, list) or len(row) != 2:
            raise t.ctx.error(rkey, f"expected a row [t, v] of 2 numbers, got {_show(row)}")
        tt, vv = (_check_number(t.ctx, rkey, x, element=j) for j, x in enumerate(row))
        if table and tt < table[-1][0]:
            raise t.ctx.error(rkey, f"times must not decrease, got t = {_show(tt)} after "
                                    f"{_show(table[-1][0])}")
        if len(table) >= 2 and tt == table[-1][0] == table[-2][0]:
            raise t.ctx.error(rkey, f"a third row at t = {_show(tt)} (two rows at one time "
                                    "make a jump; three are ambiguous)")
        table.append((tt, vv))
    return tuple(table), None


def _sines(t: _Table, environment: bool) -> tuple[Sine, ...]:
    raw = t.raw("sines", [])
    key = t.path("sines")
    if not isinstance(raw, list):
        raise t.ctx.error(key, f"expected an array of {{amplitude, period, phase}} tables, "
                               f"{_got(raw)}")
    if environment and len(raw) > MAX_SINES:
        raise t.ctx.error(key, f"at most {MAX_SINES} sinusoids for the environment (the "
                               f"plant's limit), got {len(raw)}")
    out = []
    for i, item in enumerate(raw):
        s = _Table(t.ctx, item, f"{key}[{i}]", _SINE_KEYS)
        period = s.number("period", gt=0.0)
        if period < MIN_PERIOD:
            raise s.error("period", f"must be >= {MIN_PERIOD:g} s, got {_show(period)}")
        out.append(Sine(s.number("amplitude"), period, s.number("phase", 0.0, ge=-MAX_TIME, le=MAX_TIME)))
    return tuple(out)


def _chirp(t: _Table) -> Chirp | None:
    if not t.has("chirp"):
        return None
    c = t.sub("chirp", _CHIRP_KEYS)
    return Chirp(c.number("amplitude"), c.number("f0", ge=0.0), c.number("rate"),
                 c.number("t0", 0.0, ge=-MAX_TIME, le=MAX_TIME))


def _profile(parent: _Table, name: str, environment: bool) -> Profile | Quintic:
    """Read a profile (or, for references, a quintic) table."""
    key = parent.path(name)
    data = parent.raw(name)
    if not isinstance(data, dict):
        raise parent.ctx.error(key, f"expected a table, {_got(data)}")
    kinds = ("profile",) if environment else ("profile", "quintic")
    kind = _Table(parent.ctx, data, key, data.keys()).string("kind", "profile", kinds)
    if kind == "quintic":
        t = _Table(parent.ctx, data, key, _QUINTIC_KEYS)
        t0 = t.number("t0", 0.0, ge=-MAX_TIME, le=MAX_TIME)
        return Quintic(v0=t.number("v0"), v1=t.number("v1"), t0=t0,
                       t1=t.number("t1", gt=t0, le=MAX_TIME))
    allowed = _PROFILE_KEYS[:-1] if environment else _PROFILE_KEYS
    if environment and "start" in data:
        raise parent.ctx.error(f"{key}.start", "not allowed for the environment (the plant's "
                               f"sinusoids are always on); allowed: {', '.join(allowed)}")
    t = _Table(parent.ctx, data, key, allowed)
    table, source = _table_rows(t)
    interpolation = t.string("interpolation", "linear", INTERPOLATIONS)
    if environment and len(table) > MAX_FILE_ROWS:
        raise t.error("table_file" if source else "table",
                      f"at most {MAX_FILE_ROWS} rows for the environment (the plant's limit), "
                      f"got {len(table)}")
    for i, (tt, _) in enumerate(table):
        if abs(tt) > MAX_TIME:
            raise t.error("table_file" if source else f"table[{i}]",
                          f"times must be within +-{MAX_TIME:g} s, got {_show(tt)}")
    period = t.number("period", 1.0, gt=0.0)
    if period < MIN_PERIOD:
        raise t.error("period", f"must be >= {MIN_PERIOD:g} s, got {_show(period)}")
    return Profile(
        table=table,
        offset=t.number("offset", 0.0),
        amplitude=t.number("amplitude", 0.0),
        period=period,
        phase=t.number("phase", 0.0, ge=-MAX_TIME, le=MAX_TIME),
        start=t.number("start", ge=-MAX_TIME, le=MAX_TIME) if t.has("start") else -math.inf,
        sines=_sines(t, environment),
        chirp=_chirp(t),
        interpolation=interpolation,
        source=source,
    )


def _check_stiffness_nonnegative(ctx: _Ctx, p: Profile) -> None:
    """The plant's check of k_e (docs/plant.md), at load: the lowest table value (linear and
    pchip never go below it) plus the offset minus every sinusoid's and the chirp's amplitude."""
    waves = abs(p.amplitude) + sum(abs(s.amplitude) for s in p.sines) + (
        abs(p.chirp.amplitude) if p.chirp is not None else 0.0)
    low = min((v for _, v in p.table), default=0.0)
    if low + p.offset - waves < 0.0:
        key = "environment.k_e" + (".table_file" if p.source else "")
        raise ctx.error(key, f"can become negative: the lowest table value {_show(low)} plus "
                             f"offset {_show(p.offset)} minus the sinusoid and chirp amplitudes "
                             f"{_show(waves)} is {_show(low + p.offset - waves)} N/m < 0 (the "
                             "plant refuses a wall that could pull)")


def _check_profiles_finite(ctx: _Ctx, run: RunConfig, profiles: dict[str, Any]) -> None:
    """A chirp's phase must stay finite over the run (math.sin(inf) would throw at run time)."""
    for key, p in profiles.items():
        if isinstance(p, Profile) and p.chirp is not None:
            try:
                vals = [x for t in (run.start_time, run.stop_time) for x in p.eval(t)]
            except (ValueError, OverflowError):
                vals = [math.inf]
            if not all(math.isfinite(x) for x in vals):
                raise ctx.error(f"{key}.chirp", "overflows within the run (f0 and rate too "
                                                "large for run.stop_time)")


def _run(t: _Table) -> RunConfig:
    stop = t.number("stop_time", gt=0.0, le=MAX_TIME)
    # a run starts at t = 0 or later: the references' and the wall's profiles, t_eval and the
    # paper's cases are times from 0, and the controller's adaptation starts with the run
    start = t.number("start_time", 0.0, lt=stop, ge=0.0)
    step = t.number("step", gt=0.0, le=stop)
    if step < MIN_PERIOD:
        raise t.error("step", f"must be >= {MIN_PERIOD:g} s, got {_show(step)}")
    n = (stop - start) / step
    if not math.isfinite(n):
        raise t.error("step", f"gives a step count that overflows ({_show(stop - start)} s / {_show(step)} s)")
    if round(n) < 1 or abs(n - round(n)) > 1e-9 * n:
        raise t.error("step", f"must divide stop_time - start_time = {_show(stop - start)} "
                              f"into a whole number of steps, got {_show(n)} steps")
    if round(n) > MAX_STEPS and not t.ctx.force:
        raise t.error("step", f"gives {round(n):,} steps, more than {MAX_STEPS:,} (hours of wall time); "
                              "use --force to run it anyway")
    if abs(start) + step > 0 and (start + step) - start == 0.0:  # pragma: no cover - bounded above
        raise t.error("step", "is below the time resolution at start_time")
    return RunConfig(
        stop_time=stop,
        step=step,
        start_time=start,
        t_eval=t.number("t_eval", 0.15, ge=-MAX_TIME, le=MAX_TIME),
        max_force=t.number("max_force", 1000.0, gt=0.0),
        max_torque=t.number("max_torque", 100.0, gt=0.0),
        max_position_error=t.number("max_position_error", 0.05, gt=0.0),
        output_every=t.integer("output_every", 1, lo=1),
        timeout=t.number("timeout", gt=0.0) if t.has("timeout") else None,
        strict=_boolean(t, "strict", False),
        coupling=t.string("coupling", "sequential", COUPLINGS),
    )


def _boolean(t: _Table, name: str, default: bool) -> bool:
    value = t.raw(name, default)
    if not isinstance(value, bool):
        raise t.error(name, f"must be true or false, got {_show(value)}")
    return value


def _plant(t: _Table, source: Path | None) -> PlantConfig:
    fmu = t.raw("fmu", None)
    if fmu is not None:
        if not isinstance(fmu, str) or not fmu:
            raise t.error("fmu", f"expected a non-empty string (a path), {_got(fmu)}")
        fmu = Path(fmu).expanduser()
        if fmu == DEFAULT_FMU:
            fmu = None
        else:
            # a path in the file is the file's; one from --set (or without a file) the shell's
            from_set = any(_related(t.path("fmu"), o) for o in t.ctx.overridden)
            base = source.parent if source is not None and not from_set else Path.cwd()
            fmu = Path(os.path.abspath(base / fmu))
    raw = t.raw("parameters", {})
    pkey = t.path("parameters")
    if not isinstance(raw, dict):
        raise t.ctx.error(pkey, f"expected a table, {_got(raw)}")
    params: dict[str, float | int | bool] = {}
    for name, v in raw.items():
        key = f"{pkey}.{name}"
        if not _PARAM_NAME.match(name):
            raise t.ctx.error(key, "not an FMU parameter name (an identifier, optionally "
                                   "with [index])")
        if name.startswith(("xe_", "ke_")):
            raise t.ctx.error(key, "the environment parameters are set from [environment], "
                                   "not here")
        if isinstance(v, float) and not math.isfinite(v):
            raise t.ctx.error(key, f"must be finite, got {_show(v)}")
        if not isinstance(v, (bool, int, float)):
            raise t.ctx.error(key, f"expected a number or boolean, {_got(v)}")
        params[name] = v
    return PlantConfig(fmu=fmu, parameters=params, variables=_plant_variables(t),
                       parameter_names=_plant_parameter_names(t),
                       interface=t.string("interface", "auto", choices=("auto", "cs", "me")),
                       rtol=t.number("rtol", 1e-8, ge=1e-14, le=1e-2))


def _fmu_name(ctx: _Ctx, key: str, v: Any) -> str:
    if not isinstance(v, str) or not v.strip():
        raise ctx.error(key, f"expected the FMU's variable name (a non-empty string), {_got(v)}")
    return v


def _plant_variables(t: _Table) -> dict[str, PlantVariable]:
    raw = t.raw("variables", {})
    vkey = t.path("variables")
    if not isinstance(raw, dict):
        raise t.ctx.error(vkey, f"expected a table, {_got(raw)}")
    out: dict[str, PlantVariable] = {}
    targets: dict[str, str] = {}
    for name, v in raw.items():
        key = f"{vkey}.{name}"
        if name not in PLANT_VARIABLE_NAMES:
            raise t.ctx.error(key, "not a plant contract variable; allowed: "
                                   + ", ".join(PLANT_VARIABLE_NAMES))
        if isinstance(v, dict):
            m = _Table(t.ctx, v, key, ("name", "factor", "offset"))
            target = _fmu_name(t.ctx, m.path("name"), m.raw("name"))
            factor = m.number("factor", 1.0)
            if factor == 0.0:
                raise m.error("factor", "must not be 0")
            var = PlantVariable(target, factor, m.number("offset", 0.0))
        else:
            var = PlantVariable(_fmu_name(t.ctx, key, v))
        if var.name in targets:
            raise t.ctx.error(key, f"FMU variable {var.name!r} is already mapped to "
                                   f"{targets[var.name]}")
        targets[var.name] = name
        out[name] = var
    return out


def _plant_parameter_names(t: _Table) -> dict[str, str]:
    raw = t.raw("parameter_names", {})
    pkey = t.path("parameter_names")
    if not isinstance(raw, dict):
        raise t.ctx.error(pkey, f"expected a table, {_got(raw)}")
    out: dict[str, str] = {}
    for name, v in raw.items():
        key = f"{pkey}.{name}"
        if not _PARAM_NAME.match(name):
            raise t.ctx.error(key, "not a parameter name (an identifier, optionally with [index])")
        out[name] = _fmu_name(t.ctx, key, v)
    return out


_CONTROLLER_KEYS = ("variant", "n_basis", "basis_period", "k_e_guess", "x_e_guess", "K", "K1",
                    "K2", "K3", "B_d", "K_d", "M_d", "k_f", "dz", "free_space_root",
                    "adaptation", "robust", "kinematics", "law", "adaptive_pid",
                    "switched_stiffness", "implementation")
_ADAPTATION_KEYS = ("Q1", "Q2", "Q3", "Q4", "Q6", "Q6v", "Q7v", "sigma")


def _controller(t: _Table, plant: PlantConfig, plant_key: str) -> ControllerConfig:
    variant = t.string("variant", choices=_VARIANTS)
    n_basis = t.integer("n_basis", 11, lo=1, hi=101)
    basis_period = t.number("basis_period", 2.0, gt=0.0)
    if basis_period < MIN_PERIOD:
        raise t.error("basis_period", f"must be >= {MIN_PERIOD:g} s, got {_show(basis_period)}")
    k_e_guess = t.number("k_e_guess", gt=0.0)
    x_e_guess = t.number("x_e_guess")
    gains = {k: t.pair(k, ge=0.0) for k in ("K", "K1", "K2", "K3")}
    B_d = t.pair("B_d", gt=0.0)
    K_d = t.pair("K_d", gt=0.0)
    M_d = t.pair("M_d", [1.0, 1.0], gt=0.0)
    k_f = t.number("k_f", ge=0.0)
    dz = t.pair("dz", gt=0.0)
    root = t.string_pair("free_space_root", ["slow", "fast"], _ROOTS)
    for i, axis in enumerate("xy"):
        # (56): alpha, eta are the roots of M_d s^2 - B_d s + K_d; they must be real
        if B_d[i] * B_d[i] < 4.0 * M_d[i] * K_d[i]:
            raise t.error("B_d", f"element {i} ({axis}): the free-space impedance M_d s^2 - B_d s + K_d has "
                                 f"complex roots with M_d = {M_d[i]:g}, K_d = {K_d[i]:g}; (56) needs "
                                 f"B_d >= 2 sqrt(M_d K_d) = {2.0 * math.sqrt(M_d[i] * K_d[i]):.6g}, got {B_d[i]:g}")

    a = t.sub("adaptation", _ADAPTATION_KEYS + ("sigma6",), required=False)
    adaptation = AdaptationConfig(**{k: a.number(k, 0.0, ge=0.0) for k in _ADAPTATION_KEYS},
                                  sigma6=a.number("sigma6", ge=0.0) if a.has("sigma6") else None)

    r = t.sub("robust", ("delta", "function", "delta_ef"), required=False)
    robust = RobustConfig(delta=r.number("delta", 0.0, ge=0.0),
                          function=r.string("function", "continuous", _ROBUST_FUNCTIONS),
                          delta_ef=r.number("delta_ef", 0.04, gt=0.0))

    k = t.sub("kinematics", ("l1", "l2"), required=False)
    lengths = []
    for name, default in (("l1", DEFAULT_L1), ("l2", DEFAULT_L2)):
        if not k.has(name) and name in plant.parameters:
            default = _check_number(t.ctx, f"{plant_key}.parameters.{name}",
                                    plant.parameters[name], gt=0.0)
        lengths.append(k.number(name, default, gt=0.0))

    law = t.string("law", "fat", LAW_NAMES)
    adaptive_pid, switched = _baselines(t, law, k_f)

    return ControllerConfig(
        variant=variant, k_e_guess=k_e_guess, x_e_guess=x_e_guess, **gains, B_d=B_d, K_d=K_d,
        k_f=k_f, dz=dz, n_basis=n_basis, basis_period=basis_period, M_d=M_d,
        free_space_root=root, adaptation=adaptation, robust=robust,
        kinematics=Kinematics(*lengths), law=law, adaptive_pid=adaptive_pid,
        switched_stiffness=switched, implementation=_implementation(t, law))


def _implementation(t: _Table, law: str) -> str:
    """``controller.implementation``; ``"fmu"`` (the exported controller FMU, docs/export.md)
    carries the laws with a C kernel only."""
    impl = t.string("implementation", "fast", _IMPLEMENTATIONS)
    if impl == "fmu" and law not in ("fat", "impedance"):
        raise t.error("implementation", f"'fmu' runs the controller FMU, which carries the laws "
                                        f"'fat' and 'impedance' only, not controller.law {law!r}")
    return impl


_PID_KEYS = ("k_S", "b_S", "w_p", "w_v", "delta1", "delta2", "Kp0", "alpha1", "alpha2", "Kv0",
             "beta1", "beta2", "derivative", "Kv_max", "derivative_source")


def _baselines(t: _Table, law: str, k_f: float) -> tuple[AdaptivePIDConfig, SwitchedStiffnessConfig]:
    """``[controller.adaptive_pid]`` and ``[controller.switched_stiffness]`` (B1, B2)."""
    p = t.sub("adaptive_pid", _PID_KEYS, required=False)
    d = AdaptivePIDConfig()
    kw: dict[str, Any] = {}
    for name in ("k_S", "b_S"):
        if p.has(name):
            kw[name] = p.number(name, gt=0.0)
        elif law == "adaptive_pid" and k_f == 0.0:
            raise p.error(name, "required when controller.k_f = 0 (the default is K_d/k_f, B_d/k_f)")
    for name in ("w_p", "w_v", "delta1", "delta2", "Kp0", "alpha1", "alpha2", "Kv0", "beta1",
                 "beta2"):
        kw[name] = p.number(name, getattr(d, name), ge=0.0)
    kw["derivative"] = p.string("derivative", d.derivative, _DERIVATIVE_MODES)
    kw["Kv_max"] = p.number("Kv_max", d.Kv_max, gt=0.0)
    kw["derivative_source"] = p.string("derivative_source", d.derivative_source, ("measured", "model"))
    pid = AdaptivePIDConfig(**kw)

    j = t.sub("switched_stiffness", ("b_J", "eta"), required=False)
    if j.has("b_J"):
        b_J = j.number("b_J", gt=0.0)
    else:
        b_J = None
        if law == "switched_stiffness" and k_f == 0.0:
            raise j.error("b_J", "required when controller.k_f = 0 (the default is B_d/k_f)")
    switched = SwitchedStiffnessConfig(b_J=b_J, eta=j.number("eta", 0.2, gt=0.0, lt=1.0))
    return pid, switched


_SENSOR_KEYS = ("preset", "noise", "bias", "quantum", "range", "cutoff_hz", "delay_samples",
                "seed", "contact_threshold")


def _sensor(t: _Table, run: RunConfig) -> SensorSpec:
    """The ``[sensor]`` table: a preset's figures, then the keys given over them."""
    preset = t.string("preset", None, tuple(SENSOR_PRESETS)) if t.has("preset") else None
    base = dict(SENSOR_PRESETS[preset]["figures"]) if preset else {}
    kw: dict[str, Any] = {"preset": preset}
    kw["noise"] = t.number("noise", base.get("noise", 0.0), ge=0.0)
    kw["bias"] = t.number("bias", base.get("bias", 0.0))
    kw["quantum"] = t.number("quantum", base.get("quantum", 0.0), ge=0.0)
    rng = t.number("range", gt=0.0) if t.has("range") else base.get("range")
    kw["range"] = rng
    kw["cutoff_hz"] = (t.number("cutoff_hz", gt=0.0) if t.has("cutoff_hz")
                       else base.get("cutoff_hz"))
    kw["delay_samples"] = t.integer("delay_samples", base.get("delay_samples", 0), lo=0,
                                    hi=run.n_steps)
    kw["seed"] = t.integer("seed", 0, lo=0, hi=2**63 - 1)
    kw["contact_threshold"] = (t.number("contact_threshold", ge=0.0)
                               if t.has("contact_threshold") else None)
    return SensorSpec(**kw)


_TOP_KEYS = ("name", "description", "paper_claim", "expected_max_abs_ef", "expected_rms_ef",
             "run", "plant", "environment", "references", "controller", "sensor")


def _build(data: Mapping[str, Any], ctx: _Ctx, source: Path | None) -> Scenario:
    top = _Table(ctx, dict(data), "", _TOP_KEYS, extra=lambda k: bool(_EXPECTED_NAME.match(k)))
    name = top.string("name")
    if not _SCENARIO_NAME.match(name) or name in (".", ".."):
        raise top.error("name", f"must be usable as a folder name (letters, digits, "
                                f"'_', '-', '.', '+'), got {name!r}")
    description = top.string("description", "")
    paper_claim = top.string("paper_claim", "")
    exp_max = top.number("expected_max_abs_ef", None, ge=0.0) if top.has(
        "expected_max_abs_ef") else None
    exp_rms = top.number("expected_rms_ef", None, ge=0.0) if top.has("expected_rms_ef") else None
    expected = {k: top.number(k) for k in top.data
                if _EXPECTED_NAME.match(k) and k not in _TOP_KEYS}

    run = _run(top.sub("run", ("stop_time", "step", "start_time", "t_eval", "max_force",
                                "max_torque", "max_position_error", "output_every", "timeout",
                                "strict", "coupling")))
    plant = _plant(top.sub("plant", ("fmu", "parameters", "variables", "parameter_names",
                                     "interface", "rtol"),
                           required=False), source)
    environment = None  # optional: a plant may bring its own wall (checked against the FMU)
    if top.has("environment"):
        env = top.sub("environment", ("x_e", "k_e"))
        environment = EnvironmentConfig(x_e=_profile(env, "x_e", True),
                                        k_e=_profile(env, "k_e", True))
        _check_stiffness_nonnegative(ctx, environment.k_e)
    ref = top.sub("references", ("x_d", "y_d", "f_d"))
    references = ReferenceConfig(x_d=_profile(ref, "x_d", False),
                                 y_d=_profile(ref, "y_d", False),
                                 f_d=_profile(ref, "f_d", False))
    controller = _controller(top.sub("controller", _CONTROLLER_KEYS), plant, "plant")
    sensor = _sensor(top.sub("sensor", _SENSOR_KEYS, required=False), run)
    walls = ({} if environment is None else {"environment.x_e": environment.x_e,
                                             "environment.k_e": environment.k_e})
    _check_profiles_finite(ctx, run, {**walls,
                                      "references.x_d": references.x_d,
                                      "references.y_d": references.y_d,
                                      "references.f_d": references.f_d})
    return Scenario(name=name, description=description, paper_claim=paper_claim,
                    expected_max_abs_ef=exp_max, expected_rms_ef=exp_rms, expected=expected,
                    run=run, plant=plant, environment=environment, references=references,
                    controller=controller, sensor=sensor, source=source)


# --------------------------------------------------------------------------- public API


def _parse_override_value(text: str) -> Any:
    try:
        parsed = tomllib.loads(f"v = {text}")
    except tomllib.TOMLDecodeError:
        return text
    return parsed["v"] if list(parsed) == ["v"] else text


def apply_overrides(data: dict[str, Any], overrides: Iterable[str],
                    file: str = "<scenario>") -> list[str]:
    """Apply ``--set`` overrides to a raw scenario dict in place.

    Parameters
    ----------
    data : dict
        The raw TOML dict (modified in place; intermediate tables are created).
    overrides : iterable of str
        ``"dotted.key=value"``; the value is read as a TOML value, or taken as a plain
        string when it is not valid TOML. ``"controller.K[0]=5"`` sets one element of
        an array the file gives (``[plant.parameters]`` names like ``xe_t[1]`` stay names).
    file : str
        The file name for error messages.

    Returns
    -------
    list of str
        The dotted keys that were set.

    Raises
    ------
    ScenarioError
        A malformed override (no ``=`` or an empty key), or a path through a non-table.
    """
    keys = []
    for item in overrides:
        key, eq, text = item.partition("=")
        key = key.strip()
        parts = key.split(".")
        if not eq or not key or not all(p.strip() for p in parts):
            raise ScenarioError(file, "--set", f"expected dotted.key=value, got {item!r}")
        parts = [p.strip() for p in parts]
        node = data
        for i, part in enumerate(parts[:-1]):
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                where = ".".join(parts[: i + 1])
                raise ScenarioError(file, where, f"is a {_type_name(nxt)}, not a table; cannot "
                                                 f"set {'.'.join(parts)}", from_set=True)
            node = nxt
        value = _parse_override_value(text.strip())
        m = _ELEMENT.match(parts[-1])
        if m and isinstance(node.get(m.group(1)), list):
            # "controller.K[0]=5": one element of an array the file gives (docs/scenarios.md)
            name, i = m.group(1), int(m.group(2))
            if i >= len(node[name]):
                raise ScenarioError(file, ".".join(parts), f"index {i} out of range: "
                                    f"{'.'.join(parts[:-1] + [name])} has {len(node[name])} "
                                    "elements", from_set=True)
            node[name] = list(node[name])
            node[name][i] = value
        elif m and node is not data and parts[-2] != "parameters":
            raise ScenarioError(file, ".".join(parts), f"cannot set one element: "
                                f"{'.'.join(parts[:-1] + [m.group(1)])} is not an array in the "
                                "file (set the whole array)", from_set=True)
        else:
            node[parts[-1]] = value
        keys.append(".".join(parts))
    return keys


def scenario_from_dict(data: Mapping[str, Any], source: str | Path | None = None,
                       overrides: Iterable[str] = (), *, force: bool = False) -> Scenario:
    """Validate a raw scenario dict (as `tomllib` gives it) into a `Scenario`.

    Parameters
    ----------
    data : mapping
        The raw dict; not modified.
    source : str or Path, optional
        The file name used in error messages and kept as ``Scenario.source``.
    overrides : iterable of str
        ``--set`` overrides, as in `load_scenario`.
    force : bool
        As in `load_scenario`.

    Raises
    ------
    ScenarioError
        The first problem found, as one line naming the file and the dotted key.
    """
    file = str(source) if source is not None else "<scenario>"
    data = copy.deepcopy(dict(data))
    keys = apply_overrides(data, overrides, file)
    base = Path(source).resolve().parent if source is not None else None
    return _build(data, _Ctx(file, keys, base, force), Path(source) if source is not None else None)


def read_toml(path: str | Path, missing: str = "no such file") -> dict[str, Any]:
    """A TOML file's table; every way of failing is a one-line :class:`ScenarioError` naming the file."""
    file = str(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ScenarioError(file, None, missing) from None
    except OSError as exc:
        raise ScenarioError(file, None, f"cannot read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(file, None, f"invalid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError(file, None, "invalid TOML: not UTF-8 text") from None


def load_scenario(path: str | Path, overrides: Iterable[str] = (), *, force: bool = False) -> Scenario:
    """Load and validate a scenario TOML file (docs/scenarios.md).

    Parameters
    ----------
    path : str or Path
        The scenario file: a path, or a path relative to the shipped ``scenarios/``
        (``paper/4.1_ke40k``), or a shipped scenario's bare name (``4.1_ke40k``), looked up
        by `fatcosim.data.resolve_scenario_path` as every command does.
    overrides : iterable of str
        ``"dotted.key=value"`` strings from ``--set``, applied to the raw TOML before
        validation (``controller.k_f=20``, ``run.step=1e-6``, ``plant.fmu=other.fmu``).
    force : bool
        Accept more than `MAX_STEPS` communication steps (``--force``).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        A missing or unreadable file, a TOML syntax error, a malformed override, an
        unknown key, a wrong type, a missing required key or a value out of range: the
        first one found, as one line ``"<file>: <dotted.key>: <what is wrong>"``.
    """
    from ..data import resolve_scenario_path
    path = resolve_scenario_path(path)
    file = str(path)
    data = read_toml(path)
    keys = apply_overrides(data, overrides, file)
    return _build(data, _Ctx(file, keys, Path(path).resolve().parent, force), Path(path))


def _profile_dict(p: Profile | Quintic) -> dict[str, Any]:
    if isinstance(p, Quintic):
        return {"kind": "quintic", "v0": p.v0, "v1": p.v1, "t0": p.t0, "t1": p.t1}
    # a table from a file is written inline, so the dict (and scenario.toml) stands alone
    d: dict[str, Any] = {"kind": "profile", "table": [[t, v] for t, v in p.table],
                         "interpolation": p.interpolation,
                         "offset": p.offset, "amplitude": p.amplitude, "period": p.period,
                         "phase": p.phase}
    if p.sines:
        d["sines"] = [{"amplitude": s.amplitude, "period": s.period, "phase": s.phase}
                      for s in p.sines]
    if p.chirp is not None:
        d["chirp"] = dict(p.chirp._asdict())
    if p.start != -math.inf:
        d["start"] = p.start
    return d


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    """A plain TOML-compatible dict of a scenario, in the file's layout, every default explicit.

    ``scenario_from_dict(scenario_to_dict(s)) == s``; write it with `dumps_toml`.
    """
    d: dict[str, Any] = {"name": s.name, "description": s.description,
                         "paper_claim": s.paper_claim}
    if s.expected_max_abs_ef is not None:
        d["expected_max_abs_ef"] = s.expected_max_abs_ef
    if s.expected_rms_ef is not None:
        d["expected_rms_ef"] = s.expected_rms_ef
    d.update(s.expected)
    r = s.run
    d["run"] = {"stop_time": r.stop_time, "step": r.step, "start_time": r.start_time,
                "t_eval": r.t_eval, "max_force": r.max_force, "max_torque": r.max_torque,
                "max_position_error": r.max_position_error, "output_every": r.output_every}
    if r.timeout is not None:
        d["run"]["timeout"] = r.timeout
    if r.strict:
        d["run"]["strict"] = True
    if r.coupling != "sequential":
        d["run"]["coupling"] = r.coupling
    plant: dict[str, Any] = {}
    if s.plant.fmu is not None:
        plant["fmu"] = str(s.plant.fmu)
    plant["parameters"] = dict(s.plant.parameters)
    if s.plant.variables:
        plant["variables"] = {k: {"name": v.name, "factor": v.factor, "offset": v.offset}
                              for k, v in s.plant.variables.items()}
    if s.plant.parameter_names:
        plant["parameter_names"] = dict(s.plant.parameter_names)
    if s.plant.interface != "auto":
        plant["interface"] = s.plant.interface
    if s.plant.rtol != 1e-8:
        plant["rtol"] = s.plant.rtol
    d["plant"] = plant
    if s.environment is not None:
        d["environment"] = {"x_e": _profile_dict(s.environment.x_e),
                            "k_e": _profile_dict(s.environment.k_e)}
    d["references"] = {"x_d": _profile_dict(s.references.x_d),
                       "y_d": _profile_dict(s.references.y_d),
                       "f_d": _profile_dict(s.references.f_d)}
    c = s.controller
    d["controller"] = {
        "variant": c.variant, "n_basis": c.n_basis, "basis_period": c.basis_period,
        "k_e_guess": c.k_e_guess, "x_e_guess": c.x_e_guess,
        "K": list(c.K), "K1": list(c.K1), "K2": list(c.K2), "K3": list(c.K3),
        "B_d": list(c.B_d), "K_d": list(c.K_d), "M_d": list(c.M_d), "k_f": c.k_f,
        "dz": list(c.dz), "free_space_root": list(c.free_space_root),
        "adaptation": {k: getattr(c.adaptation, k) for k in _ADAPTATION_KEYS}
                      | ({} if c.adaptation.sigma6 is None else {"sigma6": c.adaptation.sigma6}),
        "robust": {"delta": c.robust.delta, "function": c.robust.function,
                   "delta_ef": c.robust.delta_ef},
        "kinematics": {"l1": c.kinematics.l1, "l2": c.kinematics.l2},
        "law": c.law,
        "implementation": c.implementation,
    }
    if c.law == "adaptive_pid" or c.adaptive_pid != AdaptivePIDConfig():
        d["controller"]["adaptive_pid"] = {k: getattr(c.adaptive_pid, k) for k in _PID_KEYS
                                           if getattr(c.adaptive_pid, k) is not None}
    if c.law == "switched_stiffness" or c.switched_stiffness != SwitchedStiffnessConfig():
        d["controller"]["switched_stiffness"] = {
            k: getattr(c.switched_stiffness, k) for k in ("b_J", "eta")
            if getattr(c.switched_stiffness, k) is not None}
    if s.sensor != SensorSpec():
        d["sensor"] = {k: getattr(s.sensor, k) for k in _SENSOR_KEYS
                       if getattr(s.sensor, k) is not None}
    return d


def _plain(v: Any) -> Any:
    """``v`` with Paths as strings and tuples as lists (the types `tomli_w` writes)."""
    if isinstance(v, Path):
        return str(v)
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def dumps_toml(d: Mapping[str, Any]) -> str:
    """Write a plain dict as TOML with `tomli_w`: nested dicts as ``[a.b]`` tables.

    Parameters
    ----------
    d : mapping
        Values: bool, int, float, str, Path, lists/tuples of those, and dicts (tables).

    Returns
    -------
    str
        TOML text that `tomllib` reads back to an equal dict (Paths as strings).

    Raises
    ------
    TypeError
        For a value TOML cannot hold (e.g. None).
    """
    import tomli_w

    return tomli_w.dumps(_plain(d))
