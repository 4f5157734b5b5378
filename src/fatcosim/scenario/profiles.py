"""Time profiles with value and first two derivatives (references and walls).

A `Profile` is a table (linear or pchip between rows, jumps where two rows share a
time), plus sinusoids and a linear chirp. Its piecewise polynomial is held as the
coefficients of each segment, so that the plant FMU evaluates the very same numbers
(`PlantTable`, docs/plant.md "Profile semantics").
"""

from __future__ import annotations

import bisect
import math
from array import array
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, NamedTuple

__all__ = ["Profile", "Quintic", "Sine", "Chirp", "PlantTable", "TableFileError",
           "read_table_file", "MAX_TABLE_ROWS", "MAX_SINES", "MAX_FILE_ROWS", "INTERPOLATIONS"]

#: Environment tables up to this many rows (and linear) go to the plant as the scalar
#: parameters ``xe_t[i]``, ``xe_v[i]``; longer ones (or pchip) go as a table file.
MAX_TABLE_ROWS = 16
#: The plant takes at most this many sinusoids per environment profile (``xe_sine_*[i]``).
MAX_SINES = 16
#: The plant reads table files of at most this many rows (a documented large bound).
MAX_FILE_ROWS = 10_000_000
#: The values of ``interpolation``.
INTERPOLATIONS = ("linear", "pchip")


class Sine(NamedTuple):
    """One sinusoid ``amplitude * sin(2*pi*(t - phase)/period)``; phase is a time shift [s]."""

    amplitude: float
    period: float
    phase: float = 0.0


class Chirp(NamedTuple):
    """A linear chirp ``amplitude * sin(2*pi*(f0*s + rate*s^2/2))``, s = t - t0, zero before t0.

    The instantaneous frequency is ``f0 + rate*s`` [Hz]."""

    amplitude: float
    f0: float
    rate: float
    t0: float = 0.0


class TableFileError(ValueError):
    """A table file that cannot be used; ``row`` is its 1-based line number (None: the whole file)."""

    def __init__(self, message: str, row: int | None = None):
        super().__init__(f"row {row}: {message}" if row is not None else message)
        self.row, self.message = row, message


def check_table_times(times: Iterable[float]) -> int | None:
    """Index of the first row that breaks the rules (times never decrease, at most two rows
    share a time), or None."""
    prev2 = prev = None
    for i, t in enumerate(times):
        if prev is not None and t < prev:
            return i
        if prev2 is not None and t == prev == prev2:
            return i
        prev2, prev = prev, t
    return None


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def read_table_file(path: str | Path) -> tuple[tuple[float, float], ...]:
    """Read a two-column (time, value) text table.

    Fields are separated by a comma, a semicolon, or white space. Blank lines and lines
    starting with ``#`` are skipped; the first other line may be a header (a line whose
    fields are not both numbers). Rows are counted as lines of the file from 1.

    Raises
    ------
    OSError
        The file cannot be read.
    TableFileError
        A bad row (wrong number of fields, not a number, not finite, times decreasing, three
        rows at one time), or no rows at all.
    """
    rows: list[tuple[float, float]] = []
    header_allowed = True
    with open(path, "r", encoding="utf-8-sig") as fh:
        for lineno, line in enumerate(fh, start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            fields = text.replace(",", " ").replace(";", " ").split()
            nums = [_number(f) for f in fields]
            if header_allowed and (len(fields) != 2 or None in nums) and not rows:
                header_allowed = False
                if any(n is None for n in nums):
                    continue  # a header line
            header_allowed = False
            if len(fields) != 2:
                raise TableFileError(f"expected 2 columns (time, value), got {len(fields)}: "
                                     f"{text[:60]!r}", lineno)
            if None in nums:
                raise TableFileError(f"not a number: {fields[nums.index(None)][:40]!r}", lineno)
            t, v = nums
            if not (math.isfinite(t) and math.isfinite(v)):
                raise TableFileError(f"values must be finite, got {t!r}, {v!r}", lineno)
            if rows and t < rows[-1][0]:
                raise TableFileError(f"times must not decrease, got t = {t!r} after "
                                     f"{rows[-1][0]!r}", lineno)
            if len(rows) >= 2 and t == rows[-1][0] == rows[-2][0]:
                raise TableFileError(f"a third row at t = {t!r} (two rows at one time make a "
                                     "jump; three are ambiguous)", lineno)
            rows.append((t, v))
    if not rows:
        raise TableFileError("no data rows")
    return tuple(rows)


def _pieces(times: tuple[float, ...]) -> list[tuple[int, int]]:
    """Index ranges [i, j) of the rows between jumps (rows sharing a time split the table)."""
    out, start = [], 0
    for i in range(1, len(times)):
        if times[i] == times[i - 1]:
            out.append((start, i))
            start = i
    out.append((start, len(times)))
    return out


def _coefficients(table: tuple[tuple[float, float], ...], interpolation: str
                  ) -> tuple[tuple[float, float, float, float], ...]:
    """Per row i the coefficients (a0, a1, a2, a3) of p = a0 + a1 s + a2 s^2 + a3 s^3,
    s = t - t_i, on [t_i, t_{i+1}); the last row's (and a jump's left row's) are (v, 0, 0, 0)."""
    n = len(table)
    times = tuple(t for t, _ in table)
    coef: list[tuple[float, float, float, float]] = [(v, 0.0, 0.0, 0.0) for _, v in table]
    for i0, i1 in _pieces(times):
        m = i1 - i0
        if m < 2:
            continue
        if interpolation == "pchip" and m >= 3:
            import numpy as np
            from scipy.interpolate import PchipInterpolator

            # scipy's PPoly: c[k, i] multiplies s^(3-k) on segment i
            c = PchipInterpolator(np.array(times[i0:i1]),
                                  np.array([v for _, v in table[i0:i1]])).c
            for k in range(m - 1):
                coef[i0 + k] = (float(c[3, k]), float(c[2, k]), float(c[1, k]), float(c[0, k]))
        else:  # linear (pchip through two points is the line)
            for i in range(i0, i1 - 1):
                (t0, v0), (t1, v1) = table[i], table[i + 1]
                coef[i] = (v0, (v1 - v0) / (t1 - t0), 0.0, 0.0)
    assert len(coef) == n
    return tuple(coef)


@dataclass(frozen=True)
class PlantTable:
    """A table as the plant FMU reads it from a file (docs/plant.md, "Table files").

    ``rows`` are (t, a0, a1, a2, a3); written as 5 columns, or as the two columns (t, v)
    when every segment is linear.
    """

    rows: tuple[tuple[float, float, float, float, float], ...]
    linear: bool

    def write(self, path: str | Path) -> Path:
        """Write the file (``repr`` of each float, so the plant reads the same doubles)."""
        path = Path(path)
        with open(path, "w", encoding="ascii") as fh:
            if self.linear:
                fh.write("t,v\n")
                fh.writelines(f"{r[0]!r},{r[1]!r}\n" for r in self.rows)
            else:
                fh.write("t,a0,a1,a2,a3\n")
                fh.writelines(",".join(repr(x) for x in r) + "\n" for r in self.rows)
        return path


@dataclass(frozen=True)
class Profile:
    """Table plus sinusoids plus a linear chirp.

    ``p(t) = table(t) + offset + [t >= start] * (amplitude*sin(2*pi*(t - phase)/period)
    + sum of sines) + chirp(t)``

    Parameters
    ----------
    table : tuple of (t, v)
        Breakpoints with non-decreasing t; held outside, empty means 0. Two rows with the
        same t make a jump: at that t the value and slope are the right-hand ones.
    offset, amplitude : float
        The offset, and the first sinusoid's amplitude.
    period : float
        Period of the first sinusoid [s], > 0.
    phase : float
        Time shift of the first sinusoid [s] (not radians).
    start : float
        The sinusoids (not the chirp, which has its own t0) are switched on at this time
        (default: always on).
    sines : tuple of Sine
        More sinusoids.
    chirp : Chirp or None
    interpolation : str
        ``"linear"`` or ``"pchip"`` (scipy's shape-preserving piecewise cubic, with a
        continuous slope; computed on each stretch between jumps).
    source : str or None
        The table file the table came from (for messages; not compared).
    """

    table: tuple[tuple[float, float], ...] = ()
    offset: float = 0.0
    amplitude: float = 0.0
    period: float = 1.0
    phase: float = 0.0
    start: float = -math.inf
    sines: tuple[Sine, ...] = ()
    chirp: Chirp | None = None
    interpolation: str = "linear"
    source: str | None = field(default=None, compare=False)
    # compact (8 bytes a number) for tables of millions of rows
    _times: array = field(init=False, repr=False, compare=False)
    _coef: array = field(init=False, repr=False, compare=False)  # a0..a3 of row i at 4i..4i+3
    _waves: tuple[tuple[float, float, float, float, float], ...] = field(
        init=False, repr=False, compare=False)
    _chirp: tuple[float, float, float, float] | None = field(init=False, repr=False,
                                                             compare=False)
    _cubic: bool = field(init=False, repr=False, compare=False)
    # (first time, last time, first value, last value), None for no table
    _ends: tuple[float, float, float, float] | None = field(init=False, repr=False,
                                                            compare=False)

    def __post_init__(self) -> None:
        table = tuple((float(t), float(v)) for t, v in self.table)
        object.__setattr__(self, "table", table)
        times = tuple(t for t, _ in table)
        bad = check_table_times(times)
        if bad is not None:
            raise ValueError("table times must not decrease and at most two rows may share a "
                             f"time (a jump), got t = {times[bad]!r} at row {bad}")
        if not self.period > 0:
            raise ValueError(f"period must be > 0, got {self.period}")
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {INTERPOLATIONS}, "
                             f"got {self.interpolation!r}")
        sines = tuple(Sine(*map(float, s)) for s in self.sines)
        for s in sines:
            if not s.period > 0:
                raise ValueError(f"sine period must be > 0, got {s.period}")
        object.__setattr__(self, "sines", sines)
        if self.chirp is not None:
            object.__setattr__(self, "chirp", Chirp(*map(float, self.chirp)))
        object.__setattr__(self, "_times", array("d", times))
        object.__setattr__(self, "_coef", array("d", (a for row in _coefficients(
            table, self.interpolation) for a in row)))
        # (amplitude, angular frequency, phase) of every sinusoid with a nonzero amplitude
        waves = [(self.amplitude, 2.0 * math.pi / self.period, self.phase)] + [
            (s.amplitude, 2.0 * math.pi / s.period, s.phase) for s in sines]
        object.__setattr__(self, "_waves", tuple((a, w, a * w, a * w * w, ph)
                                                 for a, w, ph in waves if a != 0.0))
        ch = self.chirp
        object.__setattr__(self, "_chirp", None if ch is None or ch.amplitude == 0.0 else
                           (ch.amplitude, ch.f0, ch.rate, ch.t0))
        coef = self._coef
        object.__setattr__(self, "_cubic", any(coef[k] != 0.0 for k in range(len(coef))
                                               if k % 4 >= 2))
        object.__setattr__(self, "_ends", (table[0][0], table[-1][0], table[0][1], table[-1][1])
                           if table else None)

    def _segment(self, t: float) -> tuple[float, float, float]:
        """Value, slope and curvature of the table at t (right-continuous at jumps)."""
        ends = self._ends
        if ends is None:
            return 0.0, 0.0, 0.0
        if t >= ends[1]:
            return ends[3], 0.0, 0.0
        if t < ends[0]:
            return ends[2], 0.0, 0.0
        times = self._times
        i = bisect.bisect_right(times, t) - 1  # t[i] <= t < t[i+1]: the right-hand row
        c = self._coef
        k = 4 * i
        s = t - times[i]
        a0, a1 = c[k], c[k + 1]
        if not self._cubic:
            return a0 + a1 * s, a1, 0.0  # = the cubic's value with a2 = a3 = 0, to the bit
        a2, a3 = c[k + 2], c[k + 3]
        # same order of operations as scipy's PPoly and the plant (ascending powers)
        s2 = s * s
        v = a0 + a1 * s + a2 * s2 + a3 * (s2 * s)
        return v, a1 + 2.0 * a2 * s + 3.0 * a3 * s2, 2.0 * a2 + 6.0 * a3 * s

    def eval(self, t: float) -> tuple[float, float, float]:
        """Return (p, dp/dt, d2p/dt2) at time t, all exact (analytic)."""
        v, dv, d2v = self._segment(t)
        v += self.offset
        if self._waves and t >= self.start:
            for amp, w, amp_w, amp_w2, phase in self._waves:
                arg = w * (t - phase)
                s = math.sin(arg)
                v += amp * s
                dv += amp_w * math.cos(arg)
                d2v -= amp_w2 * s
        ch = self._chirp
        if ch is not None and t >= ch[3]:
            amp, f0, rate, t0 = ch
            s = t - t0
            two_pi = 2.0 * math.pi
            phi = two_pi * (f0 * s + 0.5 * rate * s * s)
            dphi = two_pi * (f0 + rate * s)
            sn, cs = math.sin(phi), math.cos(phi)
            v += amp * sn
            dv += amp * cs * dphi
            d2v += amp * (cs * two_pi * rate - sn * dphi * dphi)
        return v, dv, d2v

    def value(self, t: float) -> float:
        """p(t) alone."""
        return self.eval(t)[0]

    def values(self, t):
        """p(t) over an array of times: the value of :meth:`eval`, vectorised term by term in numpy
        (the derived columns of a run's samples, `fatcosim.engine.derived`); equal to it to a few
        ulps (numpy's and math's sin differ there)."""
        import numpy as np

        t = np.asarray(t, dtype=float)
        ends = self._ends
        if ends is None:
            v = np.zeros_like(t)
        else:
            # the table: row i with t[i] <= t < t[i+1] (right-continuous at a jump), held outside
            times = np.frombuffer(self._times, dtype=float)
            coef = np.frombuffer(self._coef, dtype=float).reshape(-1, 4)
            i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
            s = t - times[i]
            c = coef[i]
            if self._cubic:
                s2 = s * s
                v = c[:, 0] + c[:, 1] * s + c[:, 2] * s2 + c[:, 3] * (s2 * s)
            else:
                v = c[:, 0] + c[:, 1] * s
            v = np.where(t >= ends[1], ends[3], np.where(t < ends[0], ends[2], v))
        v = v + self.offset
        if self._waves:
            on = t >= self.start
            for amp, w, _, _, phase in self._waves:
                v = v + np.where(on, amp * np.sin(w * (t - phase)), 0.0)
        if self._chirp is not None:
            amp, f0, rate, t0 = self._chirp
            s = t - t0
            phi = (2.0 * math.pi) * (f0 * s + 0.5 * rate * s * s)
            v = v + np.where(t >= t0, amp * np.sin(phi), 0.0)
        return v

    @property
    def needs_table_file(self) -> bool:
        """True when the plant must get this table as a file (too long for the scalar
        parameters, or not linear)."""
        return len(self.table) > MAX_TABLE_ROWS or (
            self.interpolation != "linear" and len(self.table) > 2)

    def plant_table(self) -> PlantTable:
        """The table as the plant FMU's table file holds it."""
        c = self._coef
        rows = tuple((t, c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3])
                     for i, t in enumerate(self._times))
        return PlantTable(rows, all(r[3] == 0.0 and r[4] == 0.0 for r in rows))


@dataclass(frozen=True)
class Quintic:
    """Blend from v0 at t0 to v1 at t1 with 10 s^3 - 15 s^4 + 6 s^5, held outside."""

    v0: float
    v1: float
    t0: float
    t1: float

    def __post_init__(self) -> None:
        if not self.t1 > self.t0:
            raise ValueError(f"t1 must be > t0, got t0={self.t0}, t1={self.t1}")

    def eval(self, t: float) -> tuple[float, float, float]:
        """Return (p, dp/dt, d2p/dt2) at time t."""
        T = self.t1 - self.t0
        s = (t - self.t0) / T
        if s <= 0.0:
            return self.v0, 0.0, 0.0
        if s >= 1.0:
            return self.v1, 0.0, 0.0
        d = self.v1 - self.v0
        s2 = s * s
        p = s2 * s * (10.0 - 15.0 * s + 6.0 * s2)
        dp = 30.0 * s2 * (1.0 - s) ** 2
        d2p = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
        return self.v0 + d * p, d * dp / T, d * d2p / (T * T)

    def value(self, t: float) -> float:
        """p(t) alone."""
        return self.eval(t)[0]

    def values(self, t):
        """p(t) over an array of times (the value of :meth:`eval`, in numpy)."""
        import numpy as np

        s = np.clip((np.asarray(t, dtype=float) - self.t0) / (self.t1 - self.t0), 0.0, 1.0)
        s2 = s * s
        return self.v0 + (self.v1 - self.v0) * (s2 * s * (10.0 - 15.0 * s + 6.0 * s2))
