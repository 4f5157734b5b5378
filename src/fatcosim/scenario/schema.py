"""TOML scenario files (docs/scenarios.md) -> validated, typed, frozen `Scenario` objects, and back.

The tables and their keys are declared once in `fatcosim.scenario.config`; their allowed keys,
defaults, bounds, reading and writing come from there (`fatcosim.scenario.fields`). What is
written here is what a declaration cannot say: checks across keys and tables (the step dividing
the run, (56)'s real roots, a baseline's gains required when k_f = 0), the profiles, the plant's
name maps, and the sensor preset's figures under the keys given.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import re
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..control.sensor import PRESETS as SENSOR_PRESETS
from ..control.sensor import SensorSpec
from .config import (COUPLINGS, DEFAULT_FMU, DEFAULT_L1, DEFAULT_L2, LAW_NAMES,  # noqa: F401
                     MAX_STEPS, MAX_TIME, PLANT_VARIABLE_NAMES, AdaptationConfig, AdaptivePIDConfig,
                     ControllerConfig, EnvironmentConfig, Kinematics, PlantConfig, PlantVariable,
                     ReferenceConfig, RobustConfig, RunConfig, Scenario, SwitchedStiffnessConfig)
from .fields import MIN_PERIOD, keys, read_fields, write_fields
from .profiles import (INTERPOLATIONS, MAX_FILE_ROWS, MAX_SINES, Chirp, Profile,
                       PlantTable, Quintic, Sine, TableFileError, read_table_file)
from .reading import (ScenarioError, _check_number, _Ctx, _got, _parse_override_value,  # noqa: F401
                      _related, _show, _Table, _toml_inline, _type_name, apply_overrides, read_toml)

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

_PARAM_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?\Z")
_SCENARIO_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+\-]*\Z")
_EXPECTED_NAME = re.compile(r"expected_[A-Za-z0-9_]+\Z")


# --------------------------------------------------------------------------- validation helpers


_PROFILE_KEYS = ("kind", "table", "table_file", "interpolation", "offset", "amplitude", "period",
                 "phase", "sines", "chirp", "start")
def _field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


_QUINTIC_KEYS = ("kind",) + _field_names(Quintic)
_SINE_KEYS = Sine._fields
_CHIRP_KEYS = Chirp._fields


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


def _frozen(v: Any) -> Any:
    """A hashable image of a raw TOML value that tells apart what reads differently (each
    scalar with its type: 1, 1.0 and true are three values here)."""
    if isinstance(v, dict):
        return ("{",) + tuple((k, _frozen(x)) for k, x in v.items())
    if isinstance(v, list):
        return ("[",) + tuple(_frozen(x) for x in v)
    return (type(v), v)


#: Profiles read from inline tables, by (environment, the table's frozen image): a tune's
#: candidates and a plant child's runs rebuild the same five profiles for every run (issue 24).
#: Only what was read without error is kept, and nothing that names a file.
_PROFILES: dict = {}


def _profile(parent: _Table, name: str, environment: bool) -> Profile | Quintic:
    """Read a profile (or, for references, a quintic) table."""
    key = parent.path(name)
    data = parent.raw(name)
    if not isinstance(data, dict):
        raise parent.ctx.error(key, f"expected a table, {_got(data)}")
    memo = None
    if "table_file" not in data:
        try:
            memo = (environment, _frozen(data))
            hit = _PROFILES.get(memo)
        except TypeError:  # pragma: no cover - a value TOML does not make
            memo = hit = None
        if hit is not None:
            return hit
    made = _read_profile(parent, name, environment, key, data)
    if memo is not None:
        if len(_PROFILES) > 256:
            _PROFILES.clear()
        _PROFILES[memo] = made
    return made


def _read_profile(parent: _Table, name: str, environment: bool, key: str, data: dict) -> Profile | Quintic:
    """:func:`_profile` itself: the table read and checked (``key`` its dotted name)."""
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
    v = read_fields(t, RunConfig)
    stop, start, step = v["stop_time"], v["start_time"], v["step"]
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
    return RunConfig(**v)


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
                       parameter_names=_plant_parameter_names(t), **read_fields(t, PlantConfig))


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


def _controller(t: _Table, plant: PlantConfig, plant_key: str) -> ControllerConfig:
    scalars = keys(ControllerConfig)
    v = read_fields(t, ControllerConfig, scalars[:scalars.index("adaptation")])
    B_d, K_d, M_d = v["B_d"], v["K_d"], v["M_d"]
    for i, axis in enumerate("xy"):
        # (56): alpha, eta are the roots of M_d s^2 - B_d s + K_d; they must be real
        if B_d[i] * B_d[i] < 4.0 * M_d[i] * K_d[i]:
            raise t.error("B_d", f"element {i} ({axis}): the free-space impedance M_d s^2 - B_d s + K_d has "
                                 f"complex roots with M_d = {M_d[i]:g}, K_d = {K_d[i]:g}; (56) needs "
                                 f"B_d >= 2 sqrt(M_d K_d) = {2.0 * math.sqrt(M_d[i] * K_d[i]):.6g}, got {B_d[i]:g}")
    a = t.sub("adaptation", keys(AdaptationConfig), required=False)
    v["adaptation"] = AdaptationConfig(**read_fields(a, AdaptationConfig))
    r = t.sub("robust", keys(RobustConfig), required=False)
    v["robust"] = RobustConfig(**read_fields(r, RobustConfig))

    k = t.sub("kinematics", Kinematics._fields, required=False)
    lengths = []
    for name, default in Kinematics(DEFAULT_L1, DEFAULT_L2)._asdict().items():
        if not k.has(name) and name in plant.parameters:
            default = _check_number(t.ctx, f"{plant_key}.parameters.{name}",
                                    plant.parameters[name], gt=0.0)
        lengths.append(k.number(name, default, gt=0.0))
    v["kinematics"] = Kinematics(*lengths)
    law = v["law"] = read_fields(t, ControllerConfig, ("law",))["law"]
    v["adaptive_pid"], v["switched_stiffness"] = _baselines(t, law, v["k_f"])
    v["implementation"] = _implementation(t, law)
    return ControllerConfig(**v)


def _implementation(t: _Table, law: str) -> str:
    """``controller.implementation``; ``"fmu"`` (the exported controller FMU, docs/export.md)
    carries the laws with a C kernel only."""
    impl = read_fields(t, ControllerConfig, ("implementation",))["implementation"]
    if impl.startswith("fmu") and law not in ("fat", "impedance"):
        raise t.error("implementation", f"{impl!r} runs the controller FMU, which carries the laws "
                                        f"'fat' and 'impedance' only, not controller.law {law!r}")
    return impl


def _baselines(t: _Table, law: str, k_f: float) -> tuple[AdaptivePIDConfig, SwitchedStiffnessConfig]:
    """``[controller.adaptive_pid]`` and ``[controller.switched_stiffness]`` (B1, B2)."""
    p = t.sub("adaptive_pid", keys(AdaptivePIDConfig), required=False)
    for name in ("k_S", "b_S"):
        if not p.has(name) and law == "adaptive_pid" and k_f == 0.0:
            raise p.error(name, "required when controller.k_f = 0 (the default is K_d/k_f, B_d/k_f)")
        if p.has(name):
            read_fields(p, AdaptivePIDConfig, (name,))
    pid = AdaptivePIDConfig(**read_fields(p, AdaptivePIDConfig))
    j = t.sub("switched_stiffness", keys(SwitchedStiffnessConfig), required=False)
    if not j.has("b_J") and law == "switched_stiffness" and k_f == 0.0:
        raise j.error("b_J", "required when controller.k_f = 0 (the default is B_d/k_f)")
    return pid, SwitchedStiffnessConfig(**read_fields(j, SwitchedStiffnessConfig))


#: ``[sensor]``'s keys: `SensorSpec`'s fields (the control layer's), the preset first
_SENSOR_KEYS = ("preset",) + tuple(k for k in _field_names(SensorSpec) if k != "preset")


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


def _build(data: Mapping[str, Any], ctx: _Ctx, source: Path | None) -> Scenario:
    top_keys = keys(Scenario)
    top = _Table(ctx, dict(data), "", top_keys, extra=lambda k: bool(_EXPECTED_NAME.match(k)))
    name = read_fields(top, Scenario, ("name",))["name"]
    if not _SCENARIO_NAME.match(name) or name in (".", ".."):
        raise top.error("name", f"must be usable as a folder name (letters, digits, "
                                f"'_', '-', '.', '+'), got {name!r}")
    v = read_fields(top, Scenario)
    v["expected"] = {k: top.number(k) for k in top.data
                     if _EXPECTED_NAME.match(k) and k not in top_keys}

    run = _run(top.sub("run", keys(RunConfig)))
    plant = _plant(top.sub("plant", _field_names(PlantConfig), required=False), source)
    environment = None  # optional: a plant may bring its own wall (checked against the FMU)
    if top.has("environment"):
        env = top.sub("environment", _field_names(EnvironmentConfig))
        environment = EnvironmentConfig(x_e=_profile(env, "x_e", True),
                                        k_e=_profile(env, "k_e", True))
        _check_stiffness_nonnegative(ctx, environment.k_e)
    ref = top.sub("references", _field_names(ReferenceConfig))
    references = ReferenceConfig(x_d=_profile(ref, "x_d", False),
                                 y_d=_profile(ref, "y_d", False),
                                 f_d=_profile(ref, "f_d", False))
    controller = _controller(top.sub("controller", keys(ControllerConfig)), plant, "plant")
    sensor = _sensor(top.sub("sensor", _SENSOR_KEYS, required=False), run)
    walls = ({} if environment is None else {"environment.x_e": environment.x_e,
                                             "environment.k_e": environment.k_e})
    _check_profiles_finite(ctx, run, {**walls,
                                      "references.x_d": references.x_d,
                                      "references.y_d": references.y_d,
                                      "references.f_d": references.f_d})
    return Scenario(**v, run=run, plant=plant, environment=environment, references=references,
                    controller=controller, sensor=sensor, source=source)


# --------------------------------------------------------------------------- public API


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
    return _from_own_dict(copy.deepcopy(dict(data)), source, overrides, force=force)


def _from_own_dict(data: dict, source: str | Path | None = None, overrides: Iterable[str] = (), *,
                   force: bool = False) -> Scenario:
    """:func:`scenario_from_dict` of a dict the caller gives away (``--set`` overrides are applied
    to it in place): no copy first. A plant child's job, fresh from its JSON, is one."""
    file = str(source) if source is not None else "<scenario>"
    keys = apply_overrides(data, overrides, file)
    base = Path(source).resolve().parent if source is not None else None
    return _build(data, _Ctx(file, keys, base, force), Path(source) if source is not None else None)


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
        return {"kind": "quintic", **{k: getattr(p, k) for k in _QUINTIC_KEYS[1:]}}
    # a table from a file is written inline, so the dict (and scenario.toml) stands alone
    d: dict[str, Any] = {"kind": "profile", "table": [[t, v] for t, v in p.table],
                         "interpolation": p.interpolation,
                         "offset": p.offset, "amplitude": p.amplitude, "period": p.period,
                         "phase": p.phase}
    if p.sines:
        d["sines"] = [s._asdict() for s in p.sines]
    if p.chirp is not None:
        d["chirp"] = dict(p.chirp._asdict())
    if p.start != -math.inf:
        d["start"] = p.start
    return d


def scenario_to_dict(s: Scenario) -> dict[str, Any]:
    """A plain TOML-compatible dict of a scenario, in the file's layout, every default explicit.

    ``scenario_from_dict(scenario_to_dict(s)) == s``; write it with `dumps_toml`.
    """
    d = write_fields(s)
    d.update(s.expected)
    d["run"] = write_fields(s.run)
    plant: dict[str, Any] = {}
    if s.plant.fmu is not None:
        plant["fmu"] = str(s.plant.fmu)
    plant["parameters"] = dict(s.plant.parameters)
    if s.plant.variables:
        plant["variables"] = {k: {"name": v.name, "factor": v.factor, "offset": v.offset}
                              for k, v in s.plant.variables.items()}
    if s.plant.parameter_names:
        plant["parameter_names"] = dict(s.plant.parameter_names)
    plant.update(write_fields(s.plant))
    d["plant"] = plant
    if s.environment is not None:
        d["environment"] = {"x_e": _profile_dict(s.environment.x_e),
                            "k_e": _profile_dict(s.environment.k_e)}
    d["references"] = {"x_d": _profile_dict(s.references.x_d),
                       "y_d": _profile_dict(s.references.y_d),
                       "f_d": _profile_dict(s.references.f_d)}
    c = s.controller
    d["controller"] = write_fields(c)
    d["controller"]["adaptation"] = write_fields(c.adaptation)
    d["controller"]["robust"] = write_fields(c.robust)
    d["controller"]["kinematics"] = c.kinematics._asdict()
    # the baselines' tables only where they matter (tomli_w writes tables after the scalars)
    if c.law == "adaptive_pid" or c.adaptive_pid != AdaptivePIDConfig():
        d["controller"]["adaptive_pid"] = write_fields(c.adaptive_pid)
    if c.law == "switched_stiffness" or c.switched_stiffness != SwitchedStiffnessConfig():
        d["controller"]["switched_stiffness"] = write_fields(c.switched_stiffness)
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
