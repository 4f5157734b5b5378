"""`fatcosim inspect`: what a plant FMU offers and how it could meet the plant contract.

`inspect_fmu` reads an FMU's model description (nothing of the FMU's code runs unless
``probe`` is asked for) and returns an `Inspection`:

- every variable: name, causality, variability, type, unit, start, description;
- for each contract variable (`fatcosim.plant.contract.CONTRACT`) the FMU variable it is or
  could be mapped to, guessed from the names, units and causality, with a factor where a
  declared unit gives one, and what is uncertain (the name, the sign of f_e, degrees)
  (`fatcosim.plant.guess`);
- a draft ``[plant.variables]`` / ``[plant.parameter_names]`` for the scenario file;
- with a `PlantSetup` (a scenario's plant tables): the load-time contract check of
  `fatcosim.plant.fmu.FMUPlant` on that mapping, without running;
- with ``probe``: the outputs after initialisation, in a child process (the FMU is
  untrusted code), and whether the joint angles are radians or degrees, decided by the
  forward kinematics of the start posture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, NamedTuple

from .contract import PlantError
from .opening import interface_options, open_plant, read_plant_description
# the guessed mapping (`propose_mapping`, `Proposal` and `_tokens` re-exported: the public names and the tests')
from .guess import DEG, Proposal, _propose, _propose_parameters, _quote, _tokens, propose_mapping  # noqa: F401
from .units import unit_of

__all__ = ["inspect_fmu", "propose_mapping", "check_setup", "Inspection", "Proposal", "VariableRow", "PlantSetup", "Probe",
           "Verdict", "DEG", "KINEMATICS_TOL"]

#: The plant's default link lengths [m] (docs/plant.md; = fatcosim.scenario.schema.DEFAULT_L1/L2),
#: for the probe's kinematics when neither the scenario nor the FMU gives them.
DEFAULT_LINKS = (0.045, 0.035)
#: Tip position mismatch [m] below which the forward kinematics of the start posture count as
#: agreeing with the plant's tip: 1e-5 of the finger's 80 mm reach, far above rounding
#: (1e-17 m) and far below the millimetre errors a wrong unit or link length gives.
KINEMATICS_TOL = 1e-6



class VariableRow(NamedTuple):
    """One variable of the FMU, as the model description declares it."""

    name: str
    causality: str
    variability: str
    type: str
    unit: str
    start: str
    description: str




class PlantSetup(NamedTuple):
    """A scenario's plant tables, to check against the FMU (what `fatcosim.engine.master`
    passes to `FMUPlant`): ``environment`` as `fatcosim.plant.environment.env_parameters`
    gives it (empty when the scenario has no ``[environment]``), ``kinematics`` the
    controller's (l1, l2) [m], ``label`` the scenario file for messages, ``interface`` and
    ``rtol`` the scenario's ``[plant] interface`` ("auto", "cs" or "me") and ``rtol``."""

    parameters: Mapping[str, Any]
    variables: Mapping[str, Any]
    parameter_names: Mapping[str, str]
    environment: Mapping[str, Any]
    kinematics: tuple[float, float]
    label: str = "the scenario"
    interface: str = "auto"
    rtol: float | None = None


@dataclass
class Probe:
    """The outputs right after initialisation (``values``, by FMU name) and what the
    forward kinematics of that posture say about the angles: ``angles`` is ``"rad"``,
    ``"deg"``, ``"neither"`` or ``"unknown"`` (no angles or tip found); ``error``
    is set when the FMU could not be initialised (then nothing else is)."""

    values: dict[str, float] = field(default_factory=dict)
    angles: str = "unknown"
    tip_error: dict[str, float] = field(default_factory=dict)  # interpretation -> |dX| [m]
    error: str | None = None


@dataclass
class Inspection:
    """What `inspect_fmu` found; `lines` is the text `fatcosim inspect` prints."""

    path: Path
    fmi_version: str
    model_name: str
    generation_tool: str
    interfaces: list[str]
    variables: list[VariableRow]
    proposals: list[Proposal]
    parameter_names: dict[str, str]
    environment: str  # "all" (our names), "renamed", "some", "none"
    environment_found: list[str]
    probe: Probe | None = None
    check: list[str] | None = None  # with a PlantSetup: the problems; [] when it passes
    check_notes: list[str] = field(default_factory=list)
    setup_label: str | None = None
    #: Inputs and outputs that a run cannot map (arrays, clocks), as (name, why).
    unmappable: list[tuple[str, str]] = field(default_factory=list)
    verdict: "Verdict | None" = None

    def draft(self) -> str:
        """The proposed scenario tables, as TOML text."""
        lines = ["[plant]", f"fmu = {_quote(str(self.path))}", "", "[plant.variables]"]
        entries = [p for p in self.proposals if p.needs_entry or p.fmu_name is None
                   and p.contract.required]
        lines += [p.toml() for p in entries] or ["# every contract variable has its own name"]
        same = [p.contract.name for p in self.proposals if p.fmu_name is not None and not p.needs_entry]
        if same:
            lines.append(f"# same name, no entry needed: {', '.join(same)}")
        if self.parameter_names:
            lines += ["", "[plant.parameter_names]    # CHECK: guessed from the names"]
            lines += [f"{k} = {_quote(v)}" for k, v in self.parameter_names.items()]
        if self.environment == "none" and not self._missing():
            lines += ["", "# The FMU has no environment parameters: it brings its own wall. Leave "
                      "[environment] out", "# (the plant's x_e/k_e outputs, if mapped, show the "
                      "wall in the plots)."]
        return "\n".join(lines) + "\n"

    def lines(self) -> list[str]:
        """The report `fatcosim inspect` prints."""
        out = [f"{self.path}: FMI {self.fmi_version} {' + '.join(self.interfaces) or 'no interface'}, "
               f"model {self.model_name!r}" + (f", made by {self.generation_tool}"
                                                if self.generation_tool else "")]
        out += ["", f"Variables ({len(self.variables)}):"]
        out += _table(["name", "causality", "variability", "type", "unit", "start", "description"],
                      [list(v) for v in self.variables])
        out += ["", "Plant contract (docs/plant-interface.md): how each variable is or could be mapped"]
        rows = []
        for p in self.proposals:
            c = p.contract
            want = f"{c.causality} [{c.unit}]" + ("" if c.required else ", optional")
            target = "-" if p.fmu_name is None else p.fmu_name
            conv = "" if (p.factor, p.offset) == (1.0, 0.0) else (
                f"factor {p.factor:.17g}" + (f", offset {p.offset:g}" if p.offset else ""))
            status = p.how + (f"; CHECK {', '.join(p.uncertain)}" if p.uncertain else "")
            rows.append([c.name, want, target, conv, status])
        out += _table(["contract", "expected", "FMU variable", "conversion", "how found"], rows)
        notes = [(p.contract.name, n) for p in self.proposals for n in p.notes]
        if notes:
            out += [""] + [f"  {name}: {n}" for name, n in notes]
        if self.unmappable:
            out += ["", "Not mappable (a run refuses these as contract variables):"]
            out += [f"  {name}: {why}" for name, why in self.unmappable]
        env = self.environment
        out += ["", "Environment: " + (_ENV_TEXT[env] if env != "none" or not self._missing()
                                       else "the FMU has no environment parameters")]
        if self.environment_found and self.environment in ("some", "renamed"):
            out.append(f"  found: {', '.join(self.environment_found)}")
        if self.probe is not None:
            out += [""] + self._probe_lines()
        out += ["", "Draft for the scenario file (review the lines marked CHECK):", ""]
        out += ["    " + line if line else "" for line in self.draft().splitlines()]
        if self.check is not None:
            out += ["", f"Check of {self.setup_label}'s mapping (load-time contract check, "
                        "nothing run):"]
            if self.check:
                out += [f"  - {p}" for p in self.check]
                out.append(f"  {len(self.check)} problem(s): the run would be refused")
            else:
                out.append("  OK: the mapping meets the plant contract")
            out += [f"  note: {n}" for n in self.check_notes]
        if self.verdict is not None:
            out += ["", f"Verdict: {self.verdict.text}"]
        return out

    def _missing(self) -> list[str]:
        """The required contract variables that nothing in the FMU fits."""
        return [p.contract.name for p in self.proposals if p.fmu_name is None and p.contract.required]

    def _probe_lines(self) -> list[str]:
        pr = self.probe
        if pr.error:
            return [f"Probe (initialised in a child process): failed: {pr.error}"]
        vals = ", ".join(f"{k} = {v:.6g}" for k, v in pr.values.items())
        out = [f"Probe (initialised in a child process, outputs at the start time): {vals}"]
        errs = ", ".join(f"{k}: {1e3 * v:.3g} mm" for k, v in pr.tip_error.items())
        text = {"rad": "the joint angles are radians (the forward kinematics of the start "
                       "posture give the plant's tip)",
                "deg": "the joint angles are DEGREES (read as degrees, the forward kinematics "
                       "give the plant's tip; as radians they do not): factor "
                       f"{DEG!r} on q1, q2 (and dq1, dq2)",
                "neither": "the forward kinematics of the start posture match the plant's tip "
                           "neither in radians nor in degrees: the link lengths or the angle "
                           "convention (q2 relative to link 1, q1 from +x) differ",
                "unknown": "no angles and tip found to compare"}[pr.angles]
        out.append(f"  {text}" + (f" (tip mismatch {errs})" if errs else ""))
        return out


@dataclass(frozen=True)
class Verdict:
    """What `fatcosim inspect` concludes, in one line.

    ``kind`` is ``"usable"`` (a complete mapping that needs no entry, or the scenario's mapping
    passes the load-time check), ``"needs mapping"`` (a complete mapping was found; ``text``
    says what to write and what to check), ``"not a finger plant"`` (the FMU cannot serve:
    ``text`` gives the reasons) or ``"mapping refused"`` (the scenario's mapping fails the
    load-time check). :attr:`serves` tells whether a complete mapping was found (``fatcosim inspect``
    exits 0 then, else 1).
    """

    kind: str
    text: str

    @property
    def serves(self) -> bool:
        """True for ``usable`` and ``needs mapping``: the FMU can serve as a finger plant."""
        return self.kind in ("usable", "needs mapping")


def _names(items: list[str], most: int = 6) -> str:
    return ", ".join(items[:most]) + (f" and {len(items) - most} more" if len(items) > most else "")


def _interface_problem(md, version: int) -> str | None:
    """Why no interface of the FMU can be driven (None when one can): fatcosim runs FMI 2.0 and
    3.0 co-simulation and FMI 2.0 Model Exchange."""
    if md.coSimulation is not None or (version == 2 and md.modelExchange is not None):
        return None
    offers = [name for name, attr in (("Model Exchange", "modelExchange"),
                                      ("Scheduled Execution", "scheduledExecution"))
              if getattr(md, attr, None) is not None]
    return (f"no co-simulation interface (it offers {' and '.join(offers) or 'none'}); fatcosim runs "
            "FMI 2.0/3.0 co-simulation and FMI 2.0 Model Exchange FMUs")


def _verdict(ins: "Inspection", md, version: int) -> Verdict:
    reasons = []
    iface = _interface_problem(md, version)
    if iface is not None and ins.check is None:  # with a scenario the check reports the interface
        reasons.append(iface)
    missing = ins._missing()
    by = {p.contract.name: p for p in ins.proposals}
    for causality, word in (("input", "input"), ("output", "output")):
        gone = [n for n in missing if by[n].contract.causality == causality]
        if gone:
            reasons.append(f"no Real {word} fits {_names(gone, 12)}")
    if reasons:
        return Verdict("not a finger plant", "not a finger plant: " + "; ".join(reasons))
    if ins.check is not None:
        if ins.check:
            return Verdict("mapping refused", f"{ins.setup_label}'s mapping is refused: "
                                               f"{len(ins.check)} problem(s), listed above")
        return Verdict("usable", f"usable as a finger plant with {ins.setup_label}'s mapping")
    entries = [f"{p.contract.name} = {p.fmu_name}" + ("" if (p.factor, p.offset) == (1.0, 0.0)
                                                     else f" (factor {p.factor:.6g})")
               for p in ins.proposals if p.needs_entry]
    checks = [f"{p.contract.name}: {', '.join(p.uncertain)}" for p in ins.proposals
              if p.fmu_name is not None and p.uncertain]
    todo = []
    if entries:
        todo.append(f"[plant.variables] {_names(entries)}")
    if ins.parameter_names or ins.environment in ("renamed", "some"):
        todo.append("[plant.parameter_names] " + (_names([f"{k} = {v}" for k, v in ins.parameter_names.items()])
                                                  or "for the environment parameters"))
    if not todo and not checks:
        return Verdict("usable", "usable as a finger plant with this mapping (every contract variable "
                                 "by its own name, no [plant.variables] needed)")
    text = "needs a mapping: " + ("; ".join(todo) if todo else "none to write")
    if checks:
        text += f"; CHECK {_names(checks)}"
    return Verdict("needs mapping", text + " (`fatcosim inspect FMU --draft` writes it)")


_ENV_TEXT = {
    "all": "the FMU has our environment parameters (xe_*, ke_*): the scenario's [environment] "
           "is sent",
    "renamed": "the FMU seems to have the environment parameters under other names (draft "
               "below); map all of them in [plant.parameter_names], or none",
    "some": "the FMU has only some of the environment parameters: map all of them in "
            "[plant.parameter_names], or none (then the plant uses its own wall)",
    "none": "the FMU has no environment parameters: it brings its own wall, [environment] can "
            "be left out of the scenario",
}



def _table(header: list[str], rows: list[list[str]], max_width: int = 48) -> list[str]:
    def cut(s: str) -> str:
        s = " ".join(str(s).split())
        return s if len(s) <= max_width else s[: max_width - 3] + "..."
    rows = [[cut(c) for c in r] for r in rows]
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(header)]
    fmt = "  " + "  ".join(f"{{:<{w}}}" for w in widths)
    return [fmt.format(*header).rstrip(), fmt.format(*("-" * w for w in widths)).rstrip()] + [
        fmt.format(*r).rstrip() for r in rows]


# --------------------------------------------------------------------------- the inspection



def _row(v) -> VariableRow:
    start = "" if v.start is None else str(v.start)
    return VariableRow(v.name, v.causality or "", v.variability or "", v.type, unit_of(v) or "",
                       start, v.description or "")


def inspect_fmu(path, setup: PlantSetup | None = None, *, probe: bool = False,
                probe_timeout: float = 60.0) -> Inspection:
    """Inspect a plant FMU (see the module docstring).

    Parameters
    ----------
    path : path-like
        The FMU.
    setup : PlantSetup, optional
        A scenario's plant tables: their mapping is checked as a run would check it on load.
    probe : bool
        Also instantiate and initialise the FMU (in a child process, killed after
        ``probe_timeout`` seconds) and read its outputs at the start time.

    Raises
    ------
    PlantError
        The file is missing, not an FMU, or of an FMI version fatcosim does not run.
    """
    path = Path(path)
    md = read_plant_description(path)
    version = 2 if md.fmiVersion == "2.0" else 3
    interfaces = [name for name, attr in (("Co-Simulation", "coSimulation"),
                                          ("Model Exchange", "modelExchange"),
                                          ("Scheduled Execution", "scheduledExecution"))
                  if getattr(md, attr, None) is not None]
    ins = Inspection(path=path, fmi_version=md.fmiVersion, model_name=md.modelName or "",
                     generation_tool=md.generationTool or "", interfaces=interfaces,
                     variables=[_row(v) for v in md.modelVariables], proposals=_propose(md, version),
                     parameter_names={}, environment="none", environment_found=[])
    ins.parameter_names, ins.environment, ins.environment_found = _propose_parameters(md)
    ins.unmappable = _unmappable(md)
    if probe:
        kin = setup.kinematics if setup is not None else None
        ins.probe = _probe(path, md, ins, kin, probe_timeout)
        _apply_probe(ins)
    if setup is not None:
        ins.setup_label = setup.label
        ins.check, ins.check_notes = check_setup(path, setup)
    ins.verdict = _verdict(ins, md, version)
    return ins


def _unmappable(md) -> list[tuple[str, str]]:
    """The inputs and outputs no contract variable can be mapped to: arrays and clocks."""
    out = []
    for v in md.modelVariables:
        if v.causality not in ("input", "output"):
            continue
        if v.type == "Clock":
            out.append((v.name, "a clock (fatcosim samples on its own time grid)"))
        elif getattr(v, "dimensions", None):
            out.append((v.name, f"an array {v.type} {v.causality} (contract variables are scalars)"))
    return out


def check_setup(path, setup: PlantSetup) -> tuple[list[str], list[str]]:
    """The problems (empty: the run would load) and notes of a scenario's mapping, from
    `FMUPlant`'s load-time checks (for the interface the run would drive, ``[plant] interface``)
    and the kinematics comparison; nothing of the FMU runs."""
    try:
        plant = open_plant(path, setup.parameters, variables=setup.variables,
                           parameter_names=setup.parameter_names, environment=setup.environment,
                           **interface_options(path, setup.interface, setup.rtol))
    except PlantError as exc:
        return (exc.problems or [str(exc).split(": ", 1)[-1]]), []
    try:
        notes = list(plant.notes)
        for name, value in zip(("l1", "l2"), setup.kinematics):
            fmu_value = plant.start_value(name) if name not in setup.parameters else None
            if fmu_value is not None and fmu_value != value:
                notes.append(f"controller.kinematics.{name} = {value:g} m, but the plant's "
                             f"{plant.fmu_parameter_name(name)} is {fmu_value:g}")
        names = {v.name for v in plant.model_description.modelVariables}
        if not any(plant.fmu_parameter_name(n) in names for n in ("l1", "l2")):
            notes.append("the FMU has no link-length parameters l1, l2 (or they are not mapped in "
                         "[plant.parameter_names]): the controller's kinematics cannot be compared "
                         "with the plant's before the run (the run compares them on the samples)")
        return [], notes
    finally:
        plant.close()


# --------------------------------------------------------------------------- the probe


def _probe_child(path: str, names: list[str]) -> dict[str, float]:
    """In the child process: instantiate, initialise at t = 0, read ``names`` (Real outputs)."""
    from fmpy import extract, instantiate_fmu, read_model_description
    import shutil

    md = read_model_description(path, validate=False)
    unzip = extract(path)
    try:
        fmu = instantiate_fmu(unzip, md, fmi_type="CoSimulation")
        vrs = {v.name: v.valueReference for v in md.modelVariables}
        if md.fmiVersion == "2.0":
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            values = fmu.getReal([vrs[n] for n in names])
        else:
            fmu.enterInitializationMode(startTime=0.0)
            fmu.exitInitializationMode()
            values = fmu.getFloat64([vrs[n] for n in names])
        fmu.terminate()
        fmu.freeInstance()
        return dict(zip(names, map(float, values)))
    finally:
        shutil.rmtree(unzip, ignore_errors=True)


def _probe(path: Path, md, ins: Inspection, kinematics, timeout: float) -> Probe:
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures import TimeoutError as FutureTimeout
    from multiprocessing import get_context

    if md.coSimulation is None:
        return Probe(error="the probe needs a co-simulation interface")
    names = [p.fmu_name for p in ins.proposals if p.fmu_name is not None and p.contract.causality == "output"]
    pool = ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn"))
    try:
        values = pool.submit(_probe_child, str(path), names).result(timeout=timeout)
    except FutureTimeout:
        # shutdown() does not stop a running task: kill the one child this pool started
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.kill()
        return Probe(error=f"no answer within {timeout:g} s (the FMU hangs?)")
    except Exception as exc:  # the FMU failed, or crashed its process (BrokenProcessPool)
        return Probe(error=f"{type(exc).__name__}: {exc}")
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
    pr = Probe(values=values)
    fmu = {p.contract.name: p for p in ins.proposals}
    if kinematics is None:  # the FMU's own link lengths, else the plant's defaults
        starts = {v.name: v.start for v in md.modelVariables}
        kinematics = []
        for ours, default in zip(("l1", "l2"), DEFAULT_LINKS):
            name = ins.parameter_names.get(ours, ours)
            try:
                kinematics.append(float(starts[name]))
            except (KeyError, TypeError, ValueError):
                kinematics.append(default)
    need = ("q1", "q2", "x", "y")
    if all(fmu[n].fmu_name in values for n in need):
        q1, q2, x, y = (values[fmu[n].fmu_name] for n in need)
        # offsets from declared units are applied; the question is only rad or deg
        f1, f2 = fmu["q1"].factor, fmu["q2"].factor
        l1, l2 = kinematics
        for label, s1, s2 in (("rad", 1.0, 1.0), ("deg", DEG, DEG), ("as proposed", f1, f2)):
            a, b = s1 * q1, s2 * q2
            pr.tip_error[label] = math.hypot(l1 * math.cos(a) + l2 * math.cos(a + b) - x,
                                             l1 * math.sin(a) + l2 * math.sin(a + b) - y)
        if pr.tip_error["rad"] <= KINEMATICS_TOL:
            pr.angles = "rad"
        elif pr.tip_error["deg"] <= KINEMATICS_TOL:
            pr.angles = "deg"
        else:
            pr.angles = "neither"
    return pr


def _apply_probe(ins: Inspection) -> None:
    """Settle the angles' unit from the probe: drop the "degrees" doubt, or set the factor."""
    pr = ins.probe
    if pr is None or pr.angles not in ("rad", "deg"):
        return
    for p in ins.proposals:
        if p.contract.unit in ("rad", "rad/s") and "degrees" in p.uncertain:
            p.uncertain.remove("degrees")
            p.notes = [n for n in p.notes if not n.startswith("no unit declared")]
            if pr.angles == "deg":
                p.factor = DEG
                p.notes.append("degrees, from the probe's forward kinematics" +
                               (" (rates assumed like the angles)" if p.contract.unit == "rad/s" else ""))
            else:
                p.notes.append("radians, from the probe's forward kinematics")
