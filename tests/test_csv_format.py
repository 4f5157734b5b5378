"""The C result.csv formatter (engine/native/csv_format.c via fatcosim.engine.csvout).

Its text must be byte-for-byte what np.savetxt(fmt="%.17g", delimiter=",") writes, i.e.
Python's ``'%.17g' % v`` for each value (17 significant digits: lossless). The value sets aim at the places a hand-made
digit generator goes wrong: every binary exponent (random bit patterns), decimal inputs
(k * 10^j), exact rounding ties and their neighbours, powers of ten and their neighbours,
the fixed/exponential boundaries (1e-4 and 1e17), integers, subnormals, the extremes, NaNs
of both signs, infinities and zeros. Each set also checks that the fast path (digit
generator) and the snprintf fallback are both exercised where they should be, so that a
formatter that always fell back could not pass as the fast one.
"""

from __future__ import annotations

import ctypes
import io
import math
import warnings
from decimal import ROUND_FLOOR, Decimal, localcontext
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine import csvout, stream
from fatcosim.engine.results import write_csv
from fatcosim.native import library

ROOT = Path(__file__).resolve().parents[1]
S40K = str(ROOT / "scenarios" / "paper" / "4.1_ke40k.toml")
FAST, FALLBACK, SPECIAL = 1, 0, 2  # fc_path's answers


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    """The library built into a tmp cache, used by csvout for this module's tests too."""
    cache = tmp_path_factory.mktemp("csv_cache")
    saved = dict(csvout._state)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FATCOSIM_CACHE_DIR", str(cache))
        csvout._state.clear()
        csvout.load_formatter()
        handle = ctypes.CDLL(str(library("fat_csv").ensure()))
        handle.fc_path.argtypes, handle.fc_path.restype = [ctypes.c_double], ctypes.c_int
        handle.fc_digits.argtypes = [ctypes.c_double, ctypes.c_int, ctypes.POINTER(ctypes.c_int64),
                                     ctypes.POINTER(ctypes.c_int)]
        handle.fc_digits.restype = ctypes.c_int
        yield handle
    csvout._state.clear()
    csvout._state.update(saved)


def _paths(lib, values) -> np.ndarray:
    """How many values take each path: [fallback, fast, special]."""
    return np.bincount([lib.fc_path(v) for v in np.asarray(values, float).tolist()], minlength=3)


def _check(values) -> None:
    """format_rows of the values as one column is '%.17g' % v, line by line, and reads back
    as the same doubles (NaN as a NaN)."""
    values = np.asarray(values, dtype=float).ravel()
    got = csvout.format_rows(values, native=True)
    assert got.endswith("\n") or not len(values)
    lines = got.split("\n")[:-1]
    ref = ["%.17g" % v for v in values.tolist()]
    assert len(lines) == len(ref)
    bad = [(v, g, r) for v, g, r in zip(values.tolist(), lines, ref) if g != r]
    assert not bad, f"{len(bad)} of {len(ref)} differ, e.g. {bad[:5]}"
    back = np.array([float(t) for t in lines])
    same = (back.view(np.uint64) == values.view(np.uint64)) | (np.isnan(back) & np.isnan(values))
    assert same.all(), values[~same][:5]


def _neighbours(x: np.ndarray, ulps: int = 2) -> np.ndarray:
    """x and the doubles up to ``ulps`` away on either side."""
    out, lo, hi = [x], x, x
    for _ in range(ulps):
        lo, hi = np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)
        out += [lo, hi]
    return np.concatenate(out)


def test_random_bit_patterns(lib):
    """Every exponent, both signs, NaN payloads, subnormals: 400,000 random doubles."""
    rng = np.random.default_rng(20240501)
    values = rng.integers(0, 2**64, size=400_000, dtype=np.uint64, endpoint=False).view(np.float64)
    _check(values)
    # uniform bits: decimal exponents -28..16 (binary -93..56) are 150 / 2048 = 7.3 % of them
    fallback, fast, special = _paths(lib, values[:50_000])
    assert 0.065 < fast / 50_000 < 0.08 and special > 0


def test_log_uniform_over_all_exponents(lib):
    rng = np.random.default_rng(7)
    mags = 10.0 ** rng.uniform(-325, 308.25, size=300_000)
    values = mags * rng.choice([-1.0, 1.0], size=mags.size)
    _check(values)
    inner = values[(np.abs(values) > 1e-27) & (np.abs(values) < 1e16)]
    fallback, fast, _ = _paths(lib, inner[:20_000])
    # inside the covered decades only a near tie after two roundings (within 2^-40, below
    # 1e-6) falls back: none of these
    assert fallback == 0 and fast == 20_000


def test_decimal_inputs(lib):
    """k * 10^j, what scenario files and counted time grids produce."""
    rng = np.random.default_rng(3)
    k = rng.integers(-10**7, 10**7, size=300_000)
    j = rng.integers(-12, 13, size=k.size)
    values = np.concatenate([k * 1e-3, k * 10.0 ** j, np.arange(0, 20_000) * 1e-4])
    _check(values)
    assert _paths(lib, (k * 1e-3)[:20_000])[FAST] > 19_950


def test_rounding_ties_and_their_neighbours(lib):
    """Near ties: the decimal midpoint of two 17-digit neighbours, rounded to double, +-2 ulps.
    Exact ties (a double exactly halfway, rounded half to even) at exponents -6..15."""
    rng = np.random.default_rng(11)
    digits = rng.integers(10**16, 10**17, size=40_000)
    exps = rng.integers(-30, 50, size=digits.size)
    mid = np.array([float(Decimal(int(d) * 10 + 5).scaleb(int(e) - 17)) for d, e in zip(digits, exps)])
    near = _neighbours(mid)
    _check(near)
    _check(-near)
    # from 1e-6 to 1e17 the product by 10^k is exact (no margin): all of them take the fast path
    covered = near[(near >= 1e-6) & (near < 1e16)]
    assert len(covered) > 10_000 and _paths(lib, covered[:5_000])[FAST] == 5_000

    ties = []
    for e in range(-6, 16):  # x = m 2^-(k+1), m odd: x 10^k = m 5^k / 2 (k = 16 - e)
        k = 16 - e
        lo = math.ceil(10**e * 2**(k + 1))
        hi = min(math.floor(10**(e + 1) * 2**(k + 1)), 2**53)
        m = rng.integers(lo, hi, size=200) | 1 if hi - lo > 400 else np.arange(lo | 1, hi, 2)
        ties += [math.ldexp(int(mi), -(k + 1)) for mi in m
                 if 10**e <= math.ldexp(int(mi), -(k + 1)) < 10**(e + 1)]
    ties = np.array(ties)
    assert len(ties) > 2_000
    # they are exact ties: the 18th significant digit is a 5 and nothing follows
    for t in ties[::97]:
        s = format(Decimal(float(t)), "f").rstrip("0").rstrip(".").replace(".", "").lstrip("0")
        assert len(s) == 18 and s[-1] == "5", t
    _check(_neighbours(ties, 3))
    _check(-ties)
    assert _paths(lib, ties[:2_000])[FAST] == 2_000  # decided exactly, not by the fallback


def test_powers_of_ten_and_boundaries(lib):
    p = 10.0 ** np.arange(-325, 309)
    values = _neighbours(np.concatenate([p, 5 * p[:-1], 2 * p[:-1]]), 3)
    _check(values)
    _check(-values)
    # the %g switches: fixed from 1e-4, exponential from 1e17, the 17-digit carry
    edges = [1e-4, 9.9999999999999991e-5, 1.0000000000000001e-4, 1e16, 1e16 - 2, 1e16 + 2, 1e17,
             1e17 - 16, 1e17 + 16, 99999999999999999.0, 9999999999999998.0, 1e15, 0.1, 0.3, 1 / 3,
             2 / 3, 1e-5, 1e-6, 1e-28, 1e-29, 1e55, 1e56, 9.5, 0.95, 123456789012345678.0]
    _check(_neighbours(np.array(edges), 4))
    # exact powers of ten take the fast path (they are common in result.csv: 0.001, 1, 10, 100)
    assert _paths(lib, [1.0, 10.0, 100.0, 1e11, 1e-3])[FAST] == 5


def test_integers_and_specials(lib):
    rng = np.random.default_rng(5)
    ints = np.concatenate([np.arange(-20_000, 20_000), rng.integers(-2**53, 2**53, size=50_000),
                           rng.integers(-10**13, 10**13, size=50_000)]).astype(float)
    _check(ints)
    tiny = np.array([5e-324, 1e-323, 2.2250738585072009e-308, 2.2250738585072014e-308,
                     1.7976931348623157e308, 1e-310, 4.9406564584124654e-324 * 12345])
    nan = np.float64("nan")
    neg_nan = np.uint64(0xFFF8000000000001).view(np.float64)
    specials = np.array([nan, -nan, neg_nan, np.inf, -np.inf, 0.0, -0.0])
    assert math.copysign(1, neg_nan) < 0
    _check(np.concatenate([tiny, -tiny, specials]))
    assert csvout.format_rows([[nan, -nan, neg_nan, np.inf, -np.inf, 0.0, -0.0]]) == "nan,nan,nan,inf,-inf,0,-0\n"
    assert _paths(lib, specials)[SPECIAL] == len(specials)
    assert _paths(lib, tiny[:3])[FALLBACK] == 3  # subnormals


def _near_tie(x: float, e: int) -> bool:
    """x 10^(16 - e), exactly, is within 2^-39 of a half-integer: the C code's margin for its
    computed value (2^-40) plus the computation's error (below 2^-41); or k = 16 - e outside
    0..44, which the generator leaves to snprintf."""
    if not 0 <= 16 - e <= 44:
        return True
    with localcontext() as ctx:
        ctx.prec = 1200
        y = Decimal(x).scaleb(16 - e)
        return abs(y - y.to_integral_value(ROUND_FLOOR) - Decimal("0.5")) < Decimal(2) ** -39


def test_the_search_from_a_wrong_exponent(lib):
    """The digit search gives %.17g's digits from two decades off either way, or declines.

    Its estimate is nearly always right, so format_rows alone rarely takes the other
    branches: the carry to 10^16 when starting a decade too high (exact powers of ten), the
    moves up and down."""
    rng = np.random.default_rng(13)
    p = 10.0 ** rng.integers(-26, 15, size=3_000)
    below = p * (1 - rng.integers(1, 60, size=p.size) * 1e-16)  # 16th and 17th digit 9s
    values = np.concatenate([below, p, np.nextafter(p, 0), p * (1 + 4e-16),
                             10.0 ** rng.uniform(-26, 15, size=3_000)])
    d, e = ctypes.c_int64(), ctypes.c_int()
    decided = 0
    for v in values.tolist():
        mant, exp = ("%.16e" % v).split("e")
        want = (int(mant.replace(".", "")), int(exp))
        for start in range(want[1] - 2, want[1] + 3):
            if lib.fc_digits(v, start, ctypes.byref(d), ctypes.byref(e)):
                assert (d.value, e.value) == want, (v, start)
                decided += 1
            else:  # only for a near tie on the way, or a decade the generator does not cover
                on_the_way = range(min(start, want[1]) - 1, max(start, want[1]) + 2)
                assert any(_near_tie(v, k) for k in on_the_way), (v, start)
    assert decided > 0.95 * 5 * len(values)
    assert not lib.fc_digits(5e-324, -324, ctypes.byref(d), ctypes.byref(e))  # subnormal


def _savetxt(table) -> str:
    buf = io.StringIO()
    np.savetxt(buf, table, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def test_tables_match_savetxt_byte_for_byte(lib):
    rng = np.random.default_rng(9)
    table = rng.normal(size=(3_000, 28)) * 10.0 ** rng.integers(-20, 20, size=(1, 28))
    table[::50, 3] = np.nan
    table[::70, 5] = -np.inf
    table[::30, 7] = -0.0
    table[:, 0] = np.arange(len(table)) * 1e-3
    table[:, 11] = 40000.0
    assert csvout.format_rows(table, native=True) == _savetxt(table)
    assert csvout.format_rows(table[:1]) == _savetxt(table[:1])
    assert csvout.format_rows(np.zeros((0, 28))) == "" == _savetxt(np.zeros((0, 28)))
    assert csvout.format_rows(table[:, 4]) == _savetxt(table[:, 4])  # 1-D: one column
    # a non-contiguous view and a buffer that has to grow on the way
    assert csvout.format_rows(table[::-3, ::2]) == _savetxt(table[::-3, ::2])
    out = io.StringIO()
    csvout.write_rows(out, table, block=7)
    assert out.getvalue() == _savetxt(table)


def test_write_rows_to_binary_and_text_files(lib, tmp_path):
    """The bytes route (a binary file gets the C buffer as it is) and the text route (str pieces
    of TEXT_BLOCK rows) write the same text as np.savetxt, header included."""
    rng = np.random.default_rng(5)
    table = rng.normal(size=(2 * csvout.TEXT_BLOCK + 37, 28)) * 10.0 ** rng.integers(-9, 9, (1, 28))
    table[::40, 2] = np.nan
    expected = "a,b\n" + _savetxt(table)
    raw = io.BytesIO()
    csvout.write_text(raw, "a,b\n")
    csvout.write_rows(raw, table, block=100)
    assert raw.getvalue() == expected.encode("ascii")
    text = io.StringIO()
    csvout.write_text(text, "a,b\n")
    csvout.write_rows(text, table)
    assert text.getvalue() == expected
    with csvout.open_csv(tmp_path / "r.csv") as f:
        csvout.write_text(f, "a,b\n")
        csvout.write_rows(f, table[:0])  # nothing
        csvout.write_rows(f, table)
    with open(tmp_path / "old.csv", "w") as f:  # text mode, as np.savetxt's file
        f.write(expected)
    assert (tmp_path / "r.csv").read_bytes() == (tmp_path / "old.csv").read_bytes()


def test_write_csv_matches_savetxt(lib, tmp_path):
    rng = np.random.default_rng(2)
    cols = {"time": np.arange(1001) * 1e-3, "f_e": rng.normal(size=1001) * 40,
            "e_y": rng.normal(size=1001) * 1e-7}
    write_csv(tmp_path / "new.csv", cols, every=10, quoted=True)
    data = np.column_stack(list(cols.values()))[list(range(0, 1001, 10))]
    np.savetxt(tmp_path / "old.csv", data, delimiter=",", header='"time","f_e","e_y"', comments="",
               fmt="%.17g")
    assert (tmp_path / "new.csv").read_bytes() == (tmp_path / "old.csv").read_bytes()


def test_python_fallback_is_the_same_text(lib):
    rng = np.random.default_rng(4)
    table = rng.integers(0, 2**64, size=(2_000, 28), dtype=np.uint64).view(np.float64)
    assert csvout.format_rows(table, native=False) == csvout.format_rows(table, native=True) \
        == _savetxt(table)


def test_without_a_compiler_python_formats_with_one_warning(lib, tmp_path, monkeypatch):
    monkeypatch.setattr(csvout, "_state", {})
    monkeypatch.setenv("FATCOSIM_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("CC", "no-such-compiler")
    table = np.array([[0.1, -0.0, np.nan, 1e300], [2.5e-7, 3.0, -np.inf, 123456789012.5]])
    with pytest.warns(RuntimeWarning, match="no-such-compiler.*Python's formatting"):
        text = csvout.format_rows(table)
    assert text == _savetxt(table)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the second time: no warning, no build attempt
        assert csvout.format_rows(table) == text
    with pytest.raises(csvout.FormatterUnavailable):
        csvout.format_rows(table, native=True)
    assert not list(tmp_path.iterdir())


def test_a_runs_result_csv_is_unchanged(lib, tmp_path, monkeypatch):
    """fatcosim run writes the same result.csv with the C formatter as with np.savetxt."""
    from fatcosim.cli import main

    args = ["run", S40K, "--quiet", "--no-plots", "--set", "run.stop_time=0.3"]
    assert main([*args, "--out", str(tmp_path / "new")]) == 0
    calls = []

    def old_way(f, table):
        calls.append(len(table))
        np.savetxt(f, table, delimiter=",", fmt=stream.CSV_FORMAT)

    monkeypatch.setattr(stream, "write_rows", old_way)
    assert main([*args, "--out", str(tmp_path / "old")]) == 0
    new = (tmp_path / "new" / "4.1_ke40k" / "result.csv").read_bytes()
    old = (tmp_path / "old" / "4.1_ke40k" / "result.csv").read_bytes()
    assert sum(calls) == 301 and new.count(b"\n") == 302  # header + t = 0 .. 0.3 s by 1 ms
    assert new == old
