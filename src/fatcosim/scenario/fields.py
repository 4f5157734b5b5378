"""One declaration per scenario key: `key` puts the kind, bounds, choices and how it is written
into a dataclass field's metadata, and the allowed keys, the defaults, the reading and the
writing of a table all come from `dataclasses.fields` of its dataclass.

``dataclasses`` rather than a validation library (pydantic, msgspec, attrs + cattrs): the
declarations stay plain frozen dataclasses, there is no new dependency, and the errors stay the
one-line ``file: dotted.key: problem`` of `fatcosim.scenario.reading`, first problem first, which
a library's aggregated error reports would have to be translated back into.

A bound given as a string names a field of the same table read before it (``lt="stop_time"``).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import MISSING
from typing import Any, Iterable, Mapping, NamedTuple

from .reading import _boolean, _show, _Table

__all__ = ["key", "keys", "read_fields", "write_fields", "MIN_PERIOD"]

#: Shortest period or step a scenario may name [s] (below it, a typo; 2 pi / T must stay finite).
MIN_PERIOD = 1e-9
#: The kinds of key `read_fields` reads; a ``"table"`` is read by its section's own code.
KINDS = ("number", "integer", "string", "boolean", "pair", "string_pair", "table")
#: How `write_fields` writes a key: always, only when not its default, or only when not None.
WRITES = ("always", "changed", "given")


class Spec(NamedTuple):
    """A scenario key's declaration (the metadata of its dataclass field)."""

    kind: str
    bounds: Mapping[str, Any]
    choices: tuple[str, ...] | None
    write: str
    min_period: bool
    refers: bool  # a bound names another field


def key(kind: str, default: Any = MISSING, *, choices: tuple[str, ...] | None = None,
        write: str = "always", min_period: bool = False, **bounds: Any) -> Any:
    """A dataclass field declared as a scenario key.

    Parameters
    ----------
    kind : str
        One of `KINDS`.
    default : any, optional
        The value when the file does not give the key; absent: the key is required. None: the
        key is optional and stays None when absent.
    choices : tuple of str, optional
        The allowed strings (``"string"``, ``"string_pair"``).
    write : str
        One of `WRITES`.
    min_period : bool
        The value is a period or step: at least `MIN_PERIOD`.
    **bounds
        ``gt``, ``ge``, ``lt``, ``le`` for numbers and pairs, ``lo``, ``hi`` for integers; a
        string names a field read before this one.

    Returns
    -------
    dataclasses.Field
    """
    if kind not in KINDS or write not in WRITES:
        raise ValueError(f"bad declaration: kind {kind!r}, write {write!r}")
    refers = any(isinstance(v, str) for v in bounds.values())
    meta = {"scenario": Spec(kind, dict(bounds), choices, write, min_period, refers)}
    return dataclasses.field(default=default, metadata=meta)


@functools.cache
def _specs(cls: type) -> tuple[tuple[str, Spec, Any], ...]:
    """(name, declaration, default) of each declared field of ``cls``, cached (a class's fields
    do not change)."""
    return tuple((f.name, f.metadata["scenario"], f.default) for f in dataclasses.fields(cls)
                 if "scenario" in f.metadata)


@functools.cache
def keys(cls: type) -> tuple[str, ...]:
    """The keys a table of ``cls`` allows, in declaration order."""
    return tuple(name for name, _, _ in _specs(cls))


def read_fields(t: _Table, cls: type, names: Iterable[str] | None = None) -> dict[str, Any]:
    """Read the declared keys of ``cls`` (or those in ``names``) from table ``t``, in order.

    Parameters
    ----------
    t : _Table
        The table being read.
    cls : type
        The dataclass declaring the keys.
    names : iterable of str, optional
        Only these keys (all but the ``"table"`` ones by default); a key whose bound names
        another needs that one read in the same call.

    Returns
    -------
    dict
        Key -> value, ready for ``cls(**values)``.

    Raises
    ------
    ScenarioError
        The first key that is missing, of a wrong type or out of bounds.
    """
    wanted = None if names is None else set(names)
    out: dict[str, Any] = {}
    for name, spec, default in _specs(cls):
        if spec.kind == "table" or (wanted is not None and name not in wanted):
            continue
        lims = spec.bounds
        if spec.refers:
            lims = {k: out[v] if isinstance(v, str) else v for k, v in lims.items()}
        out[name] = _read_one(t, name, spec, default, lims)
    return out


def _read_one(t: _Table, name: str, spec: Spec, default: Any, lims: dict[str, Any]) -> Any:
    if default is None and spec.kind != "boolean":
        if not t.has(name):
            return None
        default = MISSING
    if spec.kind == "number":
        value = t.number(name, default, **lims)
    elif spec.kind == "integer":
        value = t.integer(name, default, **lims)
    elif spec.kind == "string":
        value = t.string(name, default, spec.choices)
    elif spec.kind == "boolean":
        value = _boolean(t, name, default)
    elif spec.kind == "pair":
        value = t.pair(name, list(default) if isinstance(default, tuple) else default, **lims)
    else:
        value = t.string_pair(name, default, spec.choices)
    if spec.min_period and value < MIN_PERIOD:
        raise t.error(name, f"must be >= {MIN_PERIOD:g} s, got {_show(value)}")
    return value


def write_fields(obj: Any, names: Iterable[str] | None = None) -> dict[str, Any]:
    """The declared keys of dataclass ``obj`` (or those in ``names``) as a TOML-ready dict, in
    declaration order, each as its declaration's ``write`` says (tuples as lists; a ``"table"``
    key is left to its section's code).

    Parameters
    ----------
    obj : dataclass instance
    names : iterable of str, optional

    Returns
    -------
    dict
    """
    wanted = None if names is None else set(names)
    out: dict[str, Any] = {}
    for name, spec, default in _specs(type(obj)):
        if spec.kind == "table" or (wanted is not None and name not in wanted):
            continue
        value = getattr(obj, name)
        if (spec.write == "given" and value is None) or (spec.write == "changed" and value == default):
            continue
        out[name] = list(value) if isinstance(value, tuple) else value
    return out
