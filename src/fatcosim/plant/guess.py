"""The contract mapping guessed from an FMU's names and units (what `fatcosim inspect` proposes).

Each contract variable (`fatcosim.plant.contract.CONTRACT`) gets the FMU variable it is or could
be: the same name, else one whose name's tokens (``Torque_1``, ``tipForceX``, ...) identify it,
with a factor where a declared unit gives one, and what the user must check (the name, the sign
of f_e, degrees). Our parameters (link lengths, the wall's profile) are looked for the same way.
`fatcosim.plant.inspect` shows the proposals; `fatcosim.plant.fmu.FMUPlant` names the guess in
its "missing" problems.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .contract import CONTRACT, ENVIRONMENT_PREFIXES, ContractVariable
from .units import unit_conversion, unit_of

__all__ = ["Proposal", "propose_mapping"]

#: The factor from degrees to radians (and deg/s to rad/s).
DEG = math.pi / 180.0

#: Name tokens that say nothing about which contract variable a name is.
_NEUTRAL = {"tip", "finger", "end", "effector", "ee", "out", "output", "meas", "measured",
            "sensor", "actual", "act", "joint", "signal", "value"}
_A1, _A2 = ("1",), ("2",)
#: Per contract variable, token sets that identify it, best first. A name matches a set when
#: it has all of its tokens and otherwise only neutral ones.
_PATTERNS: dict[str, list[tuple[str, ...]]] = {
    "tau1": [("tau", "1"), ("torque", "1"), ("u", "1"), ("motor", "torque", "1"), ("effort", "1")],
    "q1": [("q", "1"), ("angle", "1"), ("theta", "1"), ("phi", "1"), ("position", "1"),
           ("pos", "1")],
    "dq1": [("dq", "1"), ("qd", "1"), ("der", "q", "1"), ("rate", "1"), ("omega", "1"),
            ("velocity", "1"), ("vel", "1"), ("speed", "1"), ("angular", "velocity", "1"),
            ("w", "1")],
    "x": [("x",), ("pos", "x"), ("position", "x"), ("px",)],
    "y": [("y",), ("pos", "y"), ("position", "y"), ("py",)],
    "vx": [("vx",), ("v", "x"), ("vel", "x"), ("velocity", "x"), ("dx",), ("der", "x")],
    "vy": [("vy",), ("v", "y"), ("vel", "y"), ("velocity", "y"), ("dy",), ("der", "y")],
    "f_e": [("f", "e"), ("fe",), ("force",), ("contact", "force"), ("f", "contact"),
            ("force", "x"), ("fx",), ("reaction", "force"), ("f",)],
    "x_e": [("x", "e"), ("xe",), ("wall", "position"), ("wall", "x"), ("wall", "pos"),
            ("wall", "location"), ("surface", "position")],
    "k_e": [("k", "e"), ("ke",), ("wall", "stiffness"), ("stiffness",), ("wall", "k"),
            ("contact", "stiffness")],
}
for _one, _two in (("tau1", "tau2"), ("q1", "q2"), ("dq1", "dq2")):
    _PATTERNS[_two] = [tuple("2" if t == "1" else t for t in p) for p in _PATTERNS[_one]]

#: Our parameters a foreign plant may have under its own names: the link lengths (for the
#: kinematics check) and the environment (our wall's profile parameters).
_PARAM_PATTERNS: dict[str, list[tuple[str, ...]]] = {
    "l1": [("l", "1"), ("link", "1"), ("length", "1"), ("link", "1", "length"), ("link", "length", "1")],
    "l2": [("l", "2"), ("link", "2"), ("length", "2"), ("link", "2", "length"), ("link", "length", "2")],
}
_WALL_PREFIX = {"xe": [("xe",), ("x", "e"), ("wall", "x"), ("wall", "position"), ("wall", "pos")],
                "ke": [("ke",), ("k", "e"), ("wall", "k"), ("wall", "stiffness")]}
_WALL_SUFFIX = ("n", "t", "v", "offset", "amplitude", "period", "phase")

_CAMEL = re.compile(r"[A-Z]?[a-z]+|[A-Z]+(?![a-z])|[0-9]+")
_DEGREE_WORDS = re.compile(r"\b(deg|degs|degree|degrees|°)\b|°", re.IGNORECASE)
_ACTION_WORDS = re.compile(r"(exerts|exerted|applies|applied) on the wall|force on the wall",
                           re.IGNORECASE)
_REACTION_WORDS = re.compile(r"reaction|on the finger|on the tip|from the wall|by the wall",
                             re.IGNORECASE)


def _tokens(name: str) -> tuple[str, ...]:
    """``tip_vx`` -> (tip, vx); ``angle1`` -> (angle, 1); ``der(q1)`` -> (der, q, 1);
    ``tipForceX`` -> (tip, force, x)."""
    out = []
    for part in re.split(r"[^A-Za-z0-9]+", name):
        out += [t.lower() for t in _CAMEL.findall(part)]
    return tuple(out)


def _match(tokens: tuple[str, ...], pattern: tuple[str, ...], neutral: set[str]) -> bool:
    rest = list(tokens)
    for t in pattern:
        if t not in rest:
            return False
        rest.remove(t)
    return all(t in neutral for t in rest)


#: Patterns too generic to trust: a match by one of them is marked CHECK name.
_WEAK = {("u", "1"), ("u", "2"), ("w", "1"), ("w", "2"), ("f",), ("position", "1"),
         ("position", "2"), ("pos", "1"), ("pos", "2"), ("stiffness",), ("speed", "1"),
         ("speed", "2"), ("effort", "1"), ("effort", "2"), ("force", "x"), ("fx",)}

# --------------------------------------------------------------------------- results


@dataclass
class Proposal:
    """How one contract variable is or could be mapped.

    ``fmu_name`` is None when nothing fits. ``how``: ``"same name"``, ``"from the name"``
    (a guess) or ``"not found"``. ``uncertain`` lists what the user must check (``"name"``,
    ``"sign"``, ``"degrees"``); ``notes`` says why, in words.
    """

    contract: ContractVariable
    fmu_name: str | None
    factor: float = 1.0
    offset: float = 0.0
    how: str = "not found"
    uncertain: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def needs_entry(self) -> bool:
        """True when ``[plant.variables]`` needs a line for it (renamed or converted)."""
        return self.fmu_name is not None and (self.fmu_name != self.contract.name
                                              or (self.factor, self.offset) != (1.0, 0.0))

    def toml(self) -> str:
        """The ``[plant.variables]`` line (with the uncertain points as a comment)."""
        name = self.contract.name
        if self.fmu_name is None:
            return f"# {name} = \"?\"    # not found: {'; '.join(self.notes)}"
        if (self.factor, self.offset) == (1.0, 0.0):
            value = _quote(self.fmu_name)
        else:
            value = "{name = " + _quote(self.fmu_name) + f", factor = {self.factor!r}"
            value += (f", offset = {self.offset!r}" if self.offset else "") + "}"
        flag = f"    # CHECK {', '.join(self.uncertain)}" if self.uncertain else ""
        return f"{name} = {value}{flag}"


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'



def _describe(v) -> str:
    return f"{'an' if v.type[:1] in 'AEIOU' else 'a'} {v.type} {v.causality or ''}".rstrip()


def _real_types(version: int) -> tuple[str, ...]:
    return ("Real",) if version == 2 else ("Float64", "Float32")


def propose_mapping(md) -> list[Proposal]:
    """The proposed mapping of every contract variable for an fmpy model description, in
    `CONTRACT` order (what `fatcosim inspect` shows, without the probe)."""
    return _propose(md, 2 if md.fmiVersion == "2.0" else 3)


def _propose(md, version: int) -> list[Proposal]:
    reals = _real_types(version)
    units = {u.name: u for u in (md.unitDefinitions or [])}
    by_name = {v.name: v for v in md.modelVariables}
    usable = [v for v in md.modelVariables if v.type in reals and v.causality in ("input", "output")
              and not getattr(v, "dimensions", None)]
    proposals = {c.name: Proposal(c, None) for c in CONTRACT}
    taken: set[str] = set()
    # 1. the contract's own names
    for c in CONTRACT:
        v = by_name.get(c.name)
        if v is not None and v.type in reals and v.causality == c.causality and not getattr(v, "dimensions", None):
            proposals[c.name] = Proposal(c, v.name, how="same name")
            taken.add(v.name)
    # 2. the rest from the names: every (contract, variable, rank) match, best rank first
    matches = []
    for c in CONTRACT:
        if proposals[c.name].fmu_name is not None:
            continue
        neutral = _NEUTRAL
        for v in usable:
            if v.causality != c.causality or v.name in taken:
                continue
            toks = _tokens(v.name)
            for rank, pattern in enumerate(_PATTERNS[c.name]):
                if _match(toks, pattern, neutral):
                    matches.append((rank, len(toks), c.name, v.name, pattern in _WEAK))
                    break
    for rank, _, cname, vname, weak in sorted(matches):
        if proposals[cname].fmu_name is None and vname not in taken:
            proposals[cname] = Proposal(proposals[cname].contract, vname, how="from the name",
                                        uncertain=["name"] if weak else [])
            taken.add(vname)
    # 3. units, signs, degrees
    for c in CONTRACT:
        p = proposals[c.name]
        if p.fmu_name is None:
            same = by_name.get(c.name)
            if same is not None and getattr(same, "dimensions", None):
                p.notes.append(f"the FMU's {c.name!r} is an array; a contract variable is a scalar")
            elif same is not None:
                p.notes.append(f"the FMU's {c.name!r} is {_describe(same)}, not a {_real_types(version)[0]} "
                               f"{c.causality}")
            left = [v.name for v in usable if v.causality == c.causality and v.name not in taken]
            p.notes.append("no variable fits" + (f"; unmapped {c.causality}s: {', '.join(left[:8])}"
                                                 f"{', ...' if len(left) > 8 else ''}" if left else
                                                 f"; the FMU has no other Real {c.causality}s"))
            if c.required:
                p.uncertain.append("missing")
            continue
        v = by_name[p.fmu_name]
        unit = unit_of(v)
        text = f"{v.description or ''} {unit or ''}"
        conv = unit_conversion(unit, c.unit, units)
        if unit is not None and conv is None:
            p.uncertain.append("unit")
            p.notes.append(f"the FMU's unit {unit!r} is not convertible to {c.unit} from its "
                           "unit definitions: give the factor by hand")
        elif conv is not None and conv != (1.0, 0.0):
            p.factor, p.offset = conv
            p.notes.append(f"factor from the FMU's unit {unit!r}")
        if c.unit in ("rad", "rad/s") and unit is None:
            if _DEGREE_WORDS.search(text):
                p.factor = DEG
                p.notes.append("the description says degrees")
            else:
                p.uncertain.append("degrees")
                p.notes.append("no unit declared: radians assumed; if the FMU gives degrees use "
                               f"factor = {DEG!r} (`--probe` decides it from the start posture; "
                               "a run warns when the angles' range suggests degrees)")
        if c.name == "f_e":
            if _REACTION_WORDS.search(v.description or "") or "reaction" in _tokens(v.name):
                p.factor = -p.factor
                p.notes.append("the name or description says it is the reaction on the finger: "
                               "factor -1")
            elif _ACTION_WORDS.search(v.description or ""):
                p.notes.append("the description says it is the force on the wall: factor +1")
                continue
            p.uncertain.append("sign")
            p.notes.append("the contract's f_e is the force the finger exerts on the wall, >= 0 "
                           "in contact; if the FMU gives the wall's force on the finger, negate "
                           "the factor (a run warns when f_e stays negative)")
    return [proposals[c.name] for c in CONTRACT]


def _propose_parameters(md) -> tuple[dict[str, str], str, list[str]]:
    """Our parameter name -> the FMU's (guessed), the environment state, the FMU names found."""
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    names = {v.name for v in params}
    bases = {}
    for v in params:
        m = re.match(r"(.+)\[([0-9]+)\]\Z", v.name)
        bases.setdefault(m.group(1) if m else v.name, v.name)
    out: dict[str, str] = {}
    for ours, patterns in _PARAM_PATTERNS.items():
        if ours in names:
            continue
        for pattern in patterns:
            hits = [b for b in bases if _match(_tokens(b), pattern, {"link", "length"} - set(pattern))]
            if len(hits) == 1:
                out[ours] = hits[0]
                break
    ours_env = [b for b in bases if b.startswith(ENVIRONMENT_PREFIXES)]
    if ours_env:  # "all": the classic set (table rows, offset, one sinusoid) of both walls
        classic = {f"{p}_{x}" for p in _WALL_PREFIX for x in _WALL_SUFFIX}
        return out, "all" if classic <= set(ours_env) else "some", sorted(ours_env)
    found = []
    for prefix, alternatives in _WALL_PREFIX.items():
        for suffix in _WALL_SUFFIX:
            for alt in alternatives:
                want = tuple(sorted(alt + (suffix,)))
                hits = [b for b in bases if tuple(sorted(_tokens(b))) == want]
                if len(hits) == 1:
                    out[f"{prefix}_{suffix}"] = hits[0]
                    found.append(hits[0])
                    break
    n_env = sum(1 for k in out if k.startswith(ENVIRONMENT_PREFIXES))
    if n_env == 0:
        return out, "none", []
    return out, "renamed" if n_env == 2 * len(_WALL_SUFFIX) else "some", found
