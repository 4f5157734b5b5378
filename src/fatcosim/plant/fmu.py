"""The plant: a co-simulation FMU (FMI 2.0 or 3.0) driven through fmpy's low-level API.

The plant contract (docs/plant-interface.md) names the variables the master
needs. A plant from another tool may call them differently and use other
units or signs; ``variables`` maps each contract name to the FMU's variable
with ``value_contract = factor * value_fmu + offset``.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import re
import shutil
import zipfile
from xml.etree import ElementTree
from pathlib import Path
from typing import Any, Mapping, NamedTuple

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

from ..control.controller import MEASUREMENT_NAMES
from .units import same_unit, unit_of

__all__ = ["FMUPlant", "PlantError", "code_loaded", "select_interface", "interface_options", "ContractVariable", "CONTRACT", "CONTRACT_INPUTS",
           "CONTRACT_OUTPUTS", "OPTIONAL_OUTPUTS", "ENVIRONMENT_PREFIXES"]

#: Inputs every plant must have: joint torques [N m].
CONTRACT_INPUTS = ("tau1", "tau2")
#: Outputs every plant must have, in the controller's measurement order.
CONTRACT_OUTPUTS = MEASUREMENT_NAMES
#: Outputs a plant may have: the true wall (plots and checks only, never fed to the controller).
OPTIONAL_OUTPUTS = ("x_e", "k_e")
#: Our environment parameters start with these (xe_n, xe_t[i], ..., ke_phase).
ENVIRONMENT_PREFIXES = ("xe_", "ke_")


class ContractVariable(NamedTuple):
    """One variable of the plant contract."""

    name: str
    causality: str  # "input" or "output"
    unit: str
    meaning: str
    required: bool = True


#: The plant contract, in the order of docs/plant-interface.md.
CONTRACT = (
    ContractVariable("tau1", "input", "N.m", "joint 1 torque, held over a step"),
    ContractVariable("tau2", "input", "N.m", "joint 2 torque, held over a step"),
    ContractVariable("q1", "output", "rad", "joint 1 angle from +x"),
    ContractVariable("q2", "output", "rad", "joint 2 angle relative to link 1"),
    ContractVariable("dq1", "output", "rad/s", "joint 1 velocity"),
    ContractVariable("dq2", "output", "rad/s", "joint 2 velocity"),
    ContractVariable("x", "output", "m", "fingertip x (wall normal)"),
    ContractVariable("y", "output", "m", "fingertip y (along the wall)"),
    ContractVariable("vx", "output", "m/s", "fingertip x velocity"),
    ContractVariable("vy", "output", "m/s", "fingertip y velocity"),
    ContractVariable("f_e", "output", "N", "contact force the finger exerts on the wall, >= 0"),
    ContractVariable("x_e", "output", "m", "true wall location (plots only)", False),
    ContractVariable("k_e", "output", "N/m", "true wall stiffness (plots only)", False),
)
_BY_NAME = {c.name: c for c in CONTRACT}
assert tuple(c.name for c in CONTRACT if c.causality == "input") == CONTRACT_INPUTS
assert tuple(c.name for c in CONTRACT if c.causality == "output" and c.required) == CONTRACT_OUTPUTS

_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
#: The floating-point type of each FMI version, and the types our parameters may have.
_REAL = {2: "Real", 3: "Float64"}
_INT_TYPES = {2: ("Integer",), 3: ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
                                   "UInt64")}
_FLOAT_TYPES = {2: ("Real",), 3: ("Float64", "Float32")}
_INDEXED = re.compile(r"(.+)\[([0-9]+)\]\Z")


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
    problems : list of str
        For a contract or parameter check: every problem found, one line each; ``str()``
        is then ``"<path>: <message>: <problem>; <problem>; ..."`` and `lines` gives them one
        a line.
    """

    def __init__(self, path, message: str, function: str | None = None, status: int | None = None,
                 problems: list[str] | None = None) -> None:
        self.problems = list(problems or [])
        self.message = message
        super().__init__(f"{path}: {message}" + (": " + "; ".join(self.problems) if self.problems else ""))
        self.path, self.function, self.status = Path(path), function, status

    def lines(self) -> list[str]:
        """The error for a terminal: the message, then each problem on its own line."""
        if not self.problems:
            return [str(self)]
        return [f"{self.path}: {self.message}:"] + [f"  - {p}" for p in self.problems]


def inspect_hint(path) -> str:
    """The pointer to `fatcosim inspect` that the contract errors carry."""
    return (f"`fatcosim inspect {path}` lists the FMU's variables and drafts the "
            "[plant.variables] table")


def _missing_fmu_hint(path: Path) -> str:
    """What to do about a missing FMU file: build it if it is one of ours, else check the path."""
    from .build import DEFAULT_FMU, DEFAULT_FMU3  # the default FMUs fatcosim builds itself
    here = Path(os.path.abspath(path))
    if here in (Path(os.path.abspath(DEFAULT_FMU)), Path(os.path.abspath(DEFAULT_FMU3))):
        return "run `fatcosim build` to make it"
    return ("check plant.fmu: a relative path in a scenario file is taken from the scenario "
            "file's folder, one given with --set from the current directory")


def fmi_version_of(path) -> str | None:
    """The ``fmiVersion`` attribute of an FMU's modelDescription.xml (None when absent).

    Read with the standard library, so that an FMU of a version fmpy would misread (FMI 1.0)
    is still recognised.

    Raises
    ------
    PlantError
        Not a zip file, or no readable modelDescription.xml in it.
    """
    try:
        with zipfile.ZipFile(path) as zf, zf.open("modelDescription.xml") as fh:
            for _, elem in ElementTree.iterparse(fh, events=("start",)):
                return elem.get("fmiVersion")
    except KeyError:
        raise PlantError(path, "not an FMU: it has no modelDescription.xml") from None
    except (zipfile.BadZipFile, ElementTree.ParseError, OSError) as exc:
        raise PlantError(path, f"not a readable FMU: {exc}") from exc
    return None


_DESCRIPTIONS: dict = {}
_CODE_LOADED = [False]


def code_loaded() -> bool:
    """True once an FMU's binary has been loaded into this process (an FMU instantiated here):
    a plant child is then never forked from it (`fatcosim.engine.child.can_fork`), so that no
    child starts with a foreign FMU's code or state in its memory."""
    return _CODE_LOADED[0]



def _model_description(path):
    """fmpy's model description of the FMU at ``path``, read once per process and file version
    (keyed by the resolved path, size and modification time; issue 24: it was read up to three
    times a process)."""
    path = Path(path)
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    md = _DESCRIPTIONS.get(key)
    if md is None:
        md = read_model_description(str(path), validate=False)
        if len(_DESCRIPTIONS) > 32:
            _DESCRIPTIONS.clear()
        _DESCRIPTIONS[key] = md
    return md


def read_plant_description(path):
    """The fmpy model description of a plant FMU, after the checks that need no contract.

    Raises
    ------
    PlantError
        A missing file (with the hint that fits: build ours, or check a foreign path), a
        file that is not an FMU, FMI 1.0 or an unknown ``fmiVersion`` (only 2.0 and 3.x are
        supported).
    """
    path = Path(path)
    if not path.is_file():
        raise PlantError(path, f"no such FMU file ({_missing_fmu_hint(path)})")
    version = fmi_version_of(path)
    if version is None:
        raise PlantError(path, "the model description has no fmiVersion attribute: not an FMI "
                               "2.0 or 3.0 FMU")
    if version.startswith("1."):
        raise PlantError(path, f"FMI {version} is not supported: fatcosim runs FMI 2.0 and 3.0 "
                               "FMUs (co-simulation, or FMI 2.0 Model Exchange); export the plant "
                               "from its tool as FMI 2.0 (or 3.0)")
    if version != "2.0" and not version.startswith("3."):
        raise PlantError(path, f"fmiVersion {version!r} is not an FMI version fatcosim knows "
                               "(it runs FMI 2.0 and 3.0)")
    try:
        md = _model_description(path)
    except Exception as exc:  # fmpy raises zipfile/XML errors of many kinds
        raise PlantError(path, f"not a readable FMU: {exc}") from exc
    return md


def select_interface(path, interface: str | None = None) -> str:
    """The FMI interface to drive an FMU with: ``interface`` if given ("cs" or "me"), else "cs"
    when the FMU offers co-simulation and "me" when it offers Model Exchange only. An unreadable
    FMU gives "cs" (the co-simulation wrapper then reports what is wrong with it)."""
    if interface is not None:
        if interface not in ("cs", "me"):
            raise ValueError(f"interface must be 'cs' or 'me', not {interface!r}")
        return interface
    try:
        md = _model_description(path)
    except Exception:  # reported by FMUPlant.__init__ with the file's name
        return "cs"
    if md.coSimulation is None and md.modelExchange is not None:
        return "me"
    return "cs"


def interface_options(path, interface: str = "auto", rtol: float | None = None) -> dict:
    """The keyword arguments of `FMUPlant` for a scenario's ``[plant] interface`` ("auto", "cs"
    or "me") and ``rtol``: ``interface``, and ``rtol`` when the FMU will run as Model Exchange."""
    choice = None if interface == "auto" else interface
    options: dict = {"interface": choice}
    if rtol is not None and select_interface(path, choice) == "me":
        options["rtol"] = rtol
    return options


def _status_name(status: int) -> str:
    return _STATUS[status] if 0 <= status < len(_STATUS) else str(status)


def _a(word: str) -> str:
    return f"an {word}" if word[:1] in "AEIOUaeiou" else f"a {word}"


def _table_names(names: list[str]) -> list[str]:
    """``xe_t[1], xe_t[2]`` -> ``xe_t[1..2]``: parameter names with a table's rows folded."""
    rows: dict[str, list[int]] = {}
    out: list[str] = []
    for n in names:
        m = _INDEXED.match(n)
        if m:
            if m.group(1) not in rows:
                rows[m.group(1)] = []
                out.append(m.group(1))
            rows[m.group(1)].append(int(m.group(2)))
        else:
            out.append(n)
    return [f"{n}[{min(rows[n])}..{max(rows[n])}]" if n in rows and len(rows[n]) > 1
            else (f"{n}[{rows[n][0]}]" if n in rows else n) for n in out]


def _is_table(value: Any) -> bool:
    """A table for a String parameter: an object with ``write(path) -> Path`` (such as
    `fatcosim.scenario.profiles.PlantTable`); the plant gets the written file's absolute path."""
    return callable(getattr(value, "write", None))


def _mapping(v: Any) -> tuple[str, float, float]:
    """(name, factor, offset) of a ``variables`` entry: a name, a (name, factor[, offset])
    tuple (such as `fatcosim.scenario.schema.PlantVariable`) or a mapping with those keys."""
    if isinstance(v, str):
        return v, 1.0, 0.0
    if isinstance(v, Mapping):
        return str(v["name"]), float(v.get("factor", 1.0)), float(v.get("offset", 0.0))
    name, *rest = v
    factor = float(rest[0]) if rest else 1.0
    offset = float(rest[1]) if len(rest) > 1 else 0.0
    return str(name), factor, offset


class FMUPlant:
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

    #: The FMI interface this class drives: "cs" (co-simulation); `fatcosim.plant.me.MEPlant`: "me".
    interface = "cs"
    _interface_attr = "coSimulation"

    def __new__(cls, path=None, *args, interface: str | None = None, **kwargs):
        # FMUPlant(path) of an FMU that offers Model Exchange only (or interface="me") is an MEPlant
        if cls is FMUPlant and select_interface(path, interface) == "me":
            from .me import MEPlant
            cls = MEPlant
        return super().__new__(cls)

    def __init__(self, path, parameters: Mapping[str, float | int | bool] | None = None,
                 instance_name: str = "plant", *, variables: Mapping[str, Any] | None = None,
                 parameter_names: Mapping[str, str] | None = None,
                 environment: Mapping[str, float | int] | None = None,
                 interface: str | None = None) -> None:
        self.path = Path(path)
        self.instance_name = instance_name
        self.log: list[tuple[str, str, str]] = []  # (status, category, message)
        self.notes: list[str] = []
        self._fmu = None
        self._unzip: str | None = None
        self._fatal = False
        self._instantiated = False
        self._initialized = False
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

    def _describe(self, c: ContractVariable) -> str:
        name, factor, offset = self._map[c.name]
        if c.name not in self._mapped:
            return c.name
        conv = "" if (factor, offset) == (1.0, 0.0) else f" (factor {factor:g}, offset {offset:g})"
        return f"{c.name} -> {name!r}{conv}"

    def _check_contract(self) -> list[str]:
        real = _REAL[self.fmi_version]
        problems = []
        for c in CONTRACT:
            name, factor, offset = self._map[c.name]
            want = f"{_a(real)} {c.causality} [{c.unit}]"
            what = self._describe(c)
            v = self._vars.get(name)
            if v is None:
                if c.required or c.name in self._mapped:
                    guess = self._guess(c.name)
                    problems.append(f"{what}: missing (expected {want}, the FMU has no "
                                    f"variable {name!r}" + (f"; maybe {guess!r}?" if guess else "")
                                    + ")")
                continue
            have = f"{_a(v.type)} {v.causality}"
            unit = unit_of(v)
            if v.type != real or v.causality != c.causality:
                problems.append(f"{what}: expected {want}, the FMU has {have}"
                                + (f" [{unit}]" if unit else ""))
            elif v.variability not in ("continuous", "discrete"):
                problems.append(f"{what}: expected a continuous {c.causality}, the FMU's is "
                                f"{v.variability}")
            elif getattr(v, "dimensions", None):
                problems.append(f"{what}: expected a scalar, the FMU's is an array")
            elif (unit is not None and (factor, offset) == (1.0, 0.0)
                  and not same_unit(unit, c.unit, self._units)):
                problems.append(f"{what}: expected unit {c.unit}, the FMU's is {unit} (give a factor "
                                f"in [plant.variables] to convert)")
        return problems

    def _guess(self, contract_name: str) -> str | None:
        """The FMU variable `fatcosim inspect` would propose for a contract name, if any."""
        if not hasattr(self, "_proposals"):
            from .inspect import propose_mapping  # the same guesses as `fatcosim inspect`
            self._proposals = {p.contract.name: p.fmu_name
                               for p in propose_mapping(self.model_description)}
        guess = self._proposals.get(contract_name)
        return guess if guess != contract_name else None

    def fmu_parameter_name(self, name: str) -> str:
        """The FMU's name of our parameter ``name`` (through ``parameter_names``)."""
        if name in self.parameter_names:
            return self.parameter_names[name]
        m = _INDEXED.match(name)
        if m and m.group(1) in self.parameter_names:
            return f"{self.parameter_names[m.group(1)]}[{m.group(2)}]"
        return name

    def _parameter_problem(self, name: str, value) -> str | None:
        fname = self.fmu_parameter_name(name)
        shown = "parameter " + (name if fname == name else f"{name} -> {fname!r}")
        v = self._vars.get(fname)
        if v is None:
            return f"{shown}: no such variable"
        if v.causality not in ("parameter", "input") or v.variability == "constant":
            return f"{shown}: is a {v.variability} {v.causality}, not a parameter"
        if _is_table(value):  # a table the plant reads from a file
            if v.type != "String":
                return f"{shown}: expected a String parameter (a table file name), the FMU's is {v.type}"
            return None
        types = _FLOAT_TYPES[self.fmi_version] + _INT_TYPES[self.fmi_version] + ("Boolean",)
        if v.type not in types:
            return f"{shown}: {v.type} parameters are not supported"
        if not isinstance(value, (int, float)) or (isinstance(value, float) and not math.isfinite(value)):
            return f"{shown}: value {value!r} is not a finite number"
        if v.type in _INT_TYPES[self.fmi_version] and float(value) != int(value):
            return f"{shown}: value {value!r} is not an integer, the FMU's is {v.type}"
        return self._bounds_problem(shown, v, value)

    @staticmethod
    def _bounds_problem(shown: str, v, value) -> str | None:
        """``value`` against the min/max the FMU's model description declares for ``v`` (read
        once, with the rest of the description); None when inside or undeclared."""
        if v.type == "Boolean":
            return None
        try:
            lo = None if v.min is None else float(v.min)
            hi = None if v.max is None else float(v.max)
        except (TypeError, ValueError):  # a description with a malformed bound: nothing to check
            return None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            bounds = f"[{v.min if lo is not None else '-inf'}, {v.max if hi is not None else 'inf'}]"
            return (f"{shown} = {value!r} is outside the FMU's bounds {bounds} (min/max of its "
                    "modelDescription.xml)")
        return None

    def _check_parameters(self, parameters: dict, environment: dict) -> tuple[dict, list[str]]:
        """The parameters to send, by FMU name, and the problems found."""
        problems = [p for n, v in parameters.items() if (p := self._parameter_problem(n, v))]
        self.environment_sent = False
        if environment is None:
            return {self.fmu_parameter_name(n): v for n, v in parameters.items()}, problems
        if not environment:  # the scenario has no [environment]: fine if the plant has no wall
            ours = self.environment_parameters()
            if ours:
                problems.append(f"the FMU has environment parameters ({len(ours)}: "
                                f"{', '.join(ours[:3])}, ...) but the scenario has no "
                                "[environment]: add [environment] with x_e and k_e "
                                "(docs/scenarios.md)")
            else:
                self.notes.append("the scenario has no [environment] and the FMU none of the "
                                  "environment parameters (xe_*, ke_*): the wall is the plant's own")
        else:
            have = [n for n in environment if self.fmu_parameter_name(n) in self._vars]
            if len(have) == len(environment):
                problems += [p for n, v in environment.items() if (p := self._parameter_problem(n, v))]
                parameters = {**environment, **parameters}
                self.environment_sent = True
            elif have:
                missing = _table_names([n for n in environment if n not in have])
                shown = ", ".join(missing[:6]) + (f" and {len(missing) - 6} more"
                                                  if len(missing) > 6 else "")
                problems.append("the FMU has some of the environment parameters but not "
                                f"{shown} (all or none are needed: a long or pchip table needs "
                                "xe_table_file/ke_table_file, sines and chirps their own "
                                "parameters, docs/plant.md). Map the missing ones in "
                                "[plant.parameter_names], or map none of them (and leave out "
                                "[environment]) to let the plant use its own wall")
            else:
                self.notes.append("the FMU has none of the environment parameters (xe_*, ke_*): "
                                  "the scenario's [environment] is not sent, the wall is the "
                                  "plant's own")
        return {self.fmu_parameter_name(n): v for n, v in parameters.items()}, problems

    def environment_parameters(self) -> list[str]:
        """The FMU's variables that are our environment parameters (``xe_*``/``ke_*`` after
        renaming through ``parameter_names``), by the FMU's name."""
        renamed = {self.fmu_parameter_name(n) for n in self.parameter_names
                   if n.startswith(ENVIRONMENT_PREFIXES)}
        out = []
        for v in self._vars.values():
            base = _INDEXED.match(v.name).group(1) if _INDEXED.match(v.name) else v.name
            if v.causality == "parameter" and (v.name.startswith(ENVIRONMENT_PREFIXES)
                                               or v.name in renamed or base in renamed):
                out.append(v.name)
        return out

    def start_value(self, name: str) -> float | None:
        """Start value of our parameter ``name`` in the FMU's model description (None if absent)."""
        v = self._vars.get(self.fmu_parameter_name(name))
        if v is None or v.start is None:
            return None
        try:
            return float(v.start)
        except (TypeError, ValueError):
            return None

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
                self._unzip = extract(str(self.path))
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
        params, problems = self._check_parameters(dict(parameters or {}), dict(environment or {}))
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
