"""The plant contract (docs/plant-interface.md): the variables every plant FMU must have, and
the error a plant that is missing, unusable or failing raises.

The bottom of the plant layer: `fatcosim.plant.fmu` (the stepping plant), `.mapping` (the
contract and parameter checks), `.opening` (reading an FMU and picking its interface) and
`.inspect` all take their names from here.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from ..control.controller import MEASUREMENT_NAMES

__all__ = ["PlantError", "ContractVariable", "CONTRACT", "CONTRACT_INPUTS", "CONTRACT_OUTPUTS",
           "OPTIONAL_OUTPUTS", "ENVIRONMENT_PREFIXES", "inspect_hint"]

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

