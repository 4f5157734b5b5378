"""Parameter overlays: a TOML file of dotted keys, applied exactly like the ``--set``s it holds.

An overlay is what ``fatcosim tune`` writes as ``best.toml`` and what
``fatcosim run/report --params FILE`` reads. Two spellings are accepted, and may
be mixed::

    "controller.k_f" = 160.0          # a quoted dotted key
    "controller.K[0]" = 5.1           # one element of a pair ([0] = x, [1] = y)

    [controller.adaptation]           # or nested tables
    Q1 = 30.0

Every leaf becomes one ``KEY=VALUE`` override (the value written back as TOML),
so ``--params best.toml`` is the same as the ``--set``s listed by
:func:`overlay_sets`. The overrides are validated with the scenario they are
applied to: an unknown key or a value out of bounds is the loader's one-line
``file: key: problem`` error.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..atomic import write_atomic
from .reading import toml_inline
from .schema import ScenarioError, Scenario, read_toml, scenario_to_dict

__all__ = ["read_overlay", "overlay_sets", "write_overlay", "split_key", "get_value",
           "format_set", "toml_value"]


#: A value as one line of TOML (`fatcosim.scenario.reading.toml_inline`, which the messages use too).
toml_value = toml_inline

_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*(\[[0-9]+\])?\Z")


def split_key(key: str) -> tuple[str, int | None]:
    """``"controller.K[0]"`` -> ``("controller.K", 0)``; ``"controller.k_f"`` -> (key, None).

    Raises
    ------
    ValueError
        For a key that is not a dotted name with an optional ``[index]``.
    """
    if not _KEY.match(key):
        raise ValueError(f"not a dotted key (optionally with [index]): {key!r}")
    if key.endswith("]"):
        base, _, idx = key[:-1].rpartition("[")
        return base, int(idx)
    return key, None


def get_value(scenario: Scenario, key: str) -> Any:
    """The value a validated scenario has for a dotted key (with an optional ``[i]``).

    Raises
    ------
    KeyError
        When the scenario has no such key (or the index is out of range).
    """
    base, idx = split_key(key)
    node: Any = scenario_to_dict(scenario)
    for part in base.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(key)
        node = node[part]
    if idx is not None:
        if not isinstance(node, list) or idx >= len(node):
            raise KeyError(key)
        node = node[idx]
    return node


def format_set(key: str, value: Any) -> str:
    """One ``--set`` string, ``KEY=VALUE`` with the value as TOML (numpy scalars as Python ones)."""
    return f"{key}={toml_value(value)}"


def _flatten(node: Mapping[str, Any], prefix: str, out: dict[str, Any]) -> None:
    for k, v in node.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            _flatten(v, key, out)
        else:
            out[key] = v


def read_overlay(path: str | Path) -> dict[str, Any]:
    """The dotted keys and values of an overlay file, in file order.

    Raises
    ------
    ScenarioError
        A missing or unreadable file, invalid TOML, or a key that is not a dotted name.
    """
    file = str(path)
    data = read_toml(path, missing="no such parameter file")
    flat: dict[str, Any] = {}
    _flatten(data, "", flat)
    for key in flat:
        try:
            split_key(key)
        except ValueError:
            raise ScenarioError(file, key, "not a dotted scenario key (optionally with [index])") from None
    if not flat:
        raise ScenarioError(file, None, "no parameters in the file")
    return flat


def overlay_sets(path: str | Path) -> list[str]:
    """The ``--set`` strings an overlay file stands for (see the module docstring)."""
    return [format_set(k, v) for k, v in read_overlay(path).items()]


def write_overlay(path: str | Path, values: Mapping[str, Any], header: Iterable[str] = ()) -> None:
    """Write an overlay of dotted keys (one quoted key per line), comment lines first.

    The file is written under a temporary name and renamed into place.
    """
    lines = [f"# {h}" if h else "#" for h in header]
    for k, v in values.items():
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{k}: not a finite value: {v}")
        lines.append(f"{toml_value(k)} = {toml_value(v)}")
    path = Path(path)
    write_atomic(path, "\n".join(lines) + "\n", path.with_name(path.name + ".tmp"))
