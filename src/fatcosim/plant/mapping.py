"""The contract and parameter checks of a plant FMU: contract names mapped onto the FMU's
variables (``value_contract = factor * value_fmu + offset``), our parameter names onto the FMU's,
and every mismatch found at load time, one line each (`ContractMapping`, which
`fatcosim.plant.fmu.FMUPlant` is made of; nothing here calls into the FMU).
"""

from __future__ import annotations

import math
import re
from typing import Any, Mapping

from .contract import CONTRACT, ENVIRONMENT_PREFIXES, ContractVariable
from .units import same_unit, unit_of

__all__ = ["ContractMapping"]

#: The floating-point type of each FMI version, and the types our parameters may have.
_REAL = {2: "Real", 3: "Float64"}
_INT_TYPES = {2: ("Integer",), 3: ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
                                   "UInt64")}
_FLOAT_TYPES = {2: ("Real",), 3: ("Float64", "Float32")}
_INDEXED = re.compile(r"(.+)\[([0-9]+)\]\Z")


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



class ContractMapping:
    """The load-time checks of `fatcosim.plant.fmu.FMUPlant` on its model description: the
    contract variables through ``variables`` (``_map``: contract name -> (FMU name, factor,
    offset)), the parameters through ``parameter_names``, the environment parameters. The
    plant sets ``model_description``, ``fmi_version``, ``_vars``, ``_units``, ``_map``,
    ``_mapped``, ``parameter_names`` and ``notes`` before calling them."""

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
            from .guess import propose_mapping  # the same guesses as `fatcosim inspect`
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
