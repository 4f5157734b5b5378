"""Reading a scenario's TOML: the one-line `ScenarioError`, typed getters that name the dotted
key at fault, ``--set`` overrides applied to the raw dict, and `read_toml`.

The getters are what every declared field (`fatcosim.scenario.fields`) and every hand-written
check of `fatcosim.scenario.schema` reads through, so every message has one spelling.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import MISSING as _MISSING  # the required keys' default, as dataclasses spell it
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

__all__ = ["ScenarioError", "apply_overrides", "read_toml", "toml_inline"]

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


def toml_inline(v: Any) -> str:
    """A value as one line of TOML: tables and arrays inline, scalars as `tomli_w` writes them
    (floats with all their digits, so they read back exactly; numpy scalars as Python ones).

    Parameters
    ----------
    v : any
        A TOML-compatible value.

    Returns
    -------
    str

    Raises
    ------
    TypeError
        For a value TOML cannot hold (e.g. None).
    """
    if isinstance(v, Mapping):
        keys = [str(k) if _BARE_KEY.match(str(k)) else toml_inline(str(k)) for k in v]
        return "{" + ", ".join(f"{k} = {toml_inline(x)}" for k, x in zip(keys, v.values())) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_inline(x) for x in v) + "]"
    if hasattr(v, "item"):  # numpy scalars
        v = v.item()
    import tomli_w

    return tomli_w.dumps({"v": v}).strip()[len("v = "):]


_toml_inline = toml_inline  # the name studies/tune.py imports


def _show(v: Any) -> str:
    """Short TOML-ish rendering of a value for messages."""
    try:
        text = toml_inline(v)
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


def _did_you_mean(name: str, known: Iterable[str]) -> str:
    """`` did you mean 'x'?`` for the closest of `known` to a misspelt `name`, or ``""``.

    Case is ignored (``K_f`` -> ``k_f``), then `difflib`'s ratio must reach 0.75, which
    takes one wrong, missing or swapped letter in a short key (``kf``, ``n_basi``) and no
    unrelated word (``bogus``).
    """
    import difflib

    known = tuple(known)
    by_case = {k.lower(): k for k in known}
    if name.lower() in by_case:
        return f" did you mean {by_case[name.lower()]!r}?"
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.75)
    return f" did you mean {close[0]!r}?" if close else ""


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
                raise ctx.error(self.path(name), f"unknown key;{_did_you_mean(name, allowed)} "
                                                 f"allowed: {allowed_text}")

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
            hint = _did_you_mean(v, choices)
            raise self.error(name, f"must be one of {', '.join(map(repr, choices))}, got {v!r}"
                                   + (f";{hint}" if hint else ""))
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
    # the bounds in this order, each compared directly (no closures: this runs some 80 times
    # for every scenario a plant child rebuilds, issue 24)
    if gt is not None and not x > gt:
        raise _bound_error(ctx, key, where, "> ", gt, x)
    if ge is not None and not x >= ge:
        raise _bound_error(ctx, key, where, ">= ", ge, x)
    if lt is not None and not x < lt:
        raise _bound_error(ctx, key, where, "< ", lt, x)
    if le is not None and not x <= le:
        raise _bound_error(ctx, key, where, "<= ", le, x)
    return x


def _bound_error(ctx: _Ctx, key: str, where: str, op: str, lim: float, x: float) -> ScenarioError:
    bound = int(lim) if float(lim).is_integer() and abs(lim) < 1e15 else float(lim)
    return ctx.error(key, f"{where}must be {op}{_show(bound)}, got {_show(x)}")


def _boolean(t: _Table, name: str, default: bool) -> bool:
    value = t.raw(name, default)
    if not isinstance(value, bool):
        raise t.error(name, f"must be true or false, got {_show(value)}")
    return value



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
