"""Parameter spaces of sweeps and tunes: ``KEY=LO:HI[:log]`` ranges, ``KEY=V1,V2`` grids.

A key is a dotted scenario key as ``--set`` takes it, with ``[i]`` for one
element of a pair (``controller.K[0]`` is K's x gain, ``controller.K[1]`` its y
gain). A range maps the unit interval onto ``[LO, HI]``, linearly or (``:log``)
logarithmically; the optimiser and the Latin-hypercube sampler work in those
unit coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..scenario.overlay import split_key
from ..scenario.schema import _parse_override_value

__all__ = ["SpaceError", "Range", "parse_range", "parse_grid", "split_values", "count_values", "unit_samples"]


class SpaceError(ValueError):
    """A malformed ``--grid``, ``--random`` or ``--param`` argument (one line, exit status 2)."""


@dataclass(frozen=True)
class Range:
    """One searched key: ``[lo, hi]``, on a log scale when ``log``."""

    key: str
    lo: float
    hi: float
    log: bool = False

    def value(self, u: float) -> float:
        """The key's value at unit coordinate ``u`` (clipped into [0, 1])."""
        u = min(1.0, max(0.0, float(u)))
        if self.log:
            return float(math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo))))
        return float(self.lo + u * (self.hi - self.lo))

    def unit(self, v: float) -> float:
        """The unit coordinate of value ``v`` (clipped into [0, 1])."""
        if self.log:
            u = (math.log(v) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo)) if v > 0 else 0.0
        else:
            u = (v - self.lo) / (self.hi - self.lo)
        return float(min(1.0, max(0.0, u)))

    def text(self) -> str:
        """The range as it is written on the command line."""
        return f"{self.key}={self.lo!r}:{self.hi!r}" + (":log" if self.log else "")


def _key(text: str, arg: str) -> str:
    key = text.strip()
    try:
        split_key(key)
    except ValueError:
        raise SpaceError(f"{arg}: {key!r} is not a dotted scenario key (e.g. controller.k_f, "
                         "controller.K[0])") from None
    return key


def parse_range(text: str, arg: str = "--param") -> Range:
    """``"controller.k_f=10:300:log"`` -> Range; LO < HI, both > 0 on a log scale."""
    key, eq, spec = text.partition("=")
    if not eq:
        raise SpaceError(f"{arg} {text!r}: expected KEY=LO:HI or KEY=LO:HI:log")
    key = _key(key, arg)
    parts = spec.split(":")
    log = False
    if len(parts) == 3 and parts[2].strip() in ("log", "lin"):
        log = parts[2].strip() == "log"
        parts = parts[:2]
    if len(parts) != 2:
        raise SpaceError(f"{arg} {text!r}: expected KEY=LO:HI or KEY=LO:HI:log")
    try:
        lo, hi = (float(p) for p in parts)
    except ValueError:
        raise SpaceError(f"{arg} {text!r}: LO and HI must be numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise SpaceError(f"{arg} {text!r}: need finite LO < HI")
    if log and lo <= 0:
        raise SpaceError(f"{arg} {text!r}: a log range needs LO > 0")
    return Range(key, lo, hi, log)


def _top_commas(spec: str):
    """The positions of the commas of ``spec`` outside brackets (``[...]``, ``{...}``)."""
    depth = 0
    for i, ch in enumerate(spec):
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            yield i


def split_values(spec: str) -> list[str]:
    """Split ``"1,2,[3, 4]"`` at the commas outside brackets."""
    cuts = [-1, *_top_commas(spec), len(spec)]
    return [spec[a + 1:b].strip() for a, b in zip(cuts, cuts[1:])]


def count_values(text: str) -> int:
    """How many values ``--grid KEY=V1,V2,...`` (or its ``V1,V2,...`` part) gives, the commas
    outside brackets counted without splitting or parsing the values."""
    spec = text.partition("=")[2] if "=" in text else text
    if "[" not in spec and "{" not in spec:
        return spec.count(",") + 1
    return 1 + sum(1 for _ in _top_commas(spec))


def parse_grid(text: str, arg: str = "--grid") -> tuple[str, list[Any]]:
    """``"controller.k_f=10,30,100"`` -> ``("controller.k_f", [10, 30, 100])``.

    Each value is read as a TOML value (``[4.2, 0.5]`` for a whole pair).
    """
    key, eq, spec = text.partition("=")
    if not eq or not spec.strip():
        raise SpaceError(f"{arg} {text!r}: expected KEY=V1,V2,...")
    key = _key(key, arg)
    values = [_parse_override_value(v) for v in split_values(spec)]
    if any(v == "" for v in values):
        raise SpaceError(f"{arg} {text!r}: an empty value")
    return key, values


def unit_samples(n: int, d: int, seed: int, method: str) -> np.ndarray:
    """``n`` points in the unit cube [0, 1]^d: seeded uniform random or Latin-hypercube."""
    if method == "lhs":
        from scipy.stats import qmc
        try:  # scipy >= 1.15 names the generator rng, older ones seed
            sampler = qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed))
        except TypeError:  # pragma: no cover - old scipy
            sampler = qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed))
        return sampler.random(n)
    if method == "random":
        return np.random.default_rng(seed).random((n, d))
    raise SpaceError(f"unknown sampling method {method!r} (random, lhs)")
