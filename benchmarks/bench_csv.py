"""Cost of writing result.csv's rows: the lossless '%.17g' C formatter (fatcosim.engine.csvout)
against the '%.12g' one it replaced (issue 23), np.savetxt and Python's formatting.

Run: python benchmarks/bench_csv.py [--rows N] [--repeat R] [--baseline REV]

Two tables of 28 columns (result.csv's): the samples of a paper run (4.1_ke40k, 0.6 s, its
601 rows repeated to N), and random digits (magnitudes log-uniform over 1e-8..1e4, random
signs: every value 17 significant digits, exponents and layouts mixed, the worst case for
the formatter's branches). Each is handed over in chunks of 256 rows, as the master streams
them to the Recorder, and written

- to a sink that drops the text (formatting only) and
- to a file in a temporary folder, flushed after each chunk as the Recorder does (+ the write),

by csvout.write_rows (C, %.17g), by the %.12g C formatter of git revision REV (default
4d651ce, the last with it: its csv_format.c built into a temporary folder), by
np.savetxt(fmt="%.17g") and np.savetxt(fmt="%.12g") (today's text the Python way), and by
csvout's Python fallback, the rounds interleaved, best of R, CPU time (time.process_time).
Prints us per row and the ratios; checks first that the %.17g writers give the same bytes,
and the two %.12g ones too.
"""

from __future__ import annotations

import argparse
import ctypes
import io
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from fatcosim.engine import csvout  # noqa: E402
from fatcosim.engine.master import CHUNK, run_scenario  # noqa: E402
from fatcosim.engine.results import COLUMNS  # noqa: E402
from fatcosim.plant.build import ensure_fmu  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402


def _savetxt(f, table):
    np.savetxt(f, table, delimiter=",", fmt=csvout.CSV_FORMAT)


def _savetxt12(f, table):
    np.savetxt(f, table, delimiter=",", fmt="%.12g")


def _native(f, table):
    csvout.write_rows(f, table)


def _python(f, table):
    f.write(csvout.format_rows_python(table))


def old_formatter(rev: str, folder: Path):
    """A writer with the %.12g C formatter of git revision ``rev``, built into ``folder``."""
    from fatcosim.native import CLibrary

    for name in ("csv_format.c", "csv_format.h"):
        text = subprocess.run(["git", "show", f"{rev}:src/fatcosim/engine/native/{name}"], cwd=ROOT,
                              capture_output=True, text=True, check=True).stdout
        (folder / name).write_text(text)
    lib = ctypes.CDLL(str(CLibrary("fat_csv_old", folder, ("csv_format.c",), ("csv_format.h",),
                                   "old result.csv formatter").build(folder / "old.so")))
    fn = lib.fc_format_rows
    fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_long]
    fn.restype = ctypes.c_long
    buf = ctypes.create_string_buffer(24 * CHUNK * len(COLUMNS) + 64)

    def write(f, table):
        table = np.ascontiguousarray(table, dtype=np.float64)
        n = fn(table.ctypes.data, table.shape[0], table.shape[1], buf, len(buf))
        assert n >= 0
        f.write(ctypes.string_at(buf, n).decode("ascii"))
    return write


def run_tables() -> dict[str, np.ndarray]:
    scen = load_scenario(ROOT / "scenarios/paper/4.1_ke40k.toml")
    cols = run_scenario(scen, fmu=ensure_fmu()).columns
    return {"paper run": np.column_stack([cols[c] for c in COLUMNS])}


class Discard:
    """A text file that keeps nothing: the formatting alone."""

    def write(self, text: str) -> int:
        return len(text)

    def flush(self) -> None:
        pass


def write_all(writer, table, f) -> None:
    for i in range(0, len(table), CHUNK):
        writer(f, table[i:i + CHUNK])
        f.flush()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rows", type=int, default=20_000, help="rows per table (default 20,000)")
    ap.add_argument("--repeat", type=int, default=7, help="repetitions, best taken (default 7)")
    ap.add_argument("--baseline", default="4d651ce",
                    help="git revision whose %%.12g C formatter is measured beside (default 4d651ce)")
    args = ap.parse_args(argv)
    csvout.load_formatter()  # build it now, not in the first round
    rng = np.random.default_rng(1)
    tables = run_tables()
    base = tables["paper run"]
    tables["paper run"] = np.tile(base, (-(-args.rows // len(base)), 1))[:args.rows]
    tables["random digits"] = (10.0 ** rng.uniform(-8, 4, (args.rows, len(COLUMNS)))
                               * rng.choice([-1.0, 1.0], (args.rows, len(COLUMNS))))
    print(f"{args.rows} rows of {len(COLUMNS)} columns in chunks of {CHUNK}, best of {args.repeat}, "
          "CPU time")
    with tempfile.TemporaryDirectory(prefix="bench_csv_") as tmp:
        writers = {"C %.17g (csvout)": _native, f"C %.12g ({args.baseline})": old_formatter(args.baseline, Path(tmp)),
                   "np.savetxt %.17g": _savetxt, "np.savetxt %.12g": _savetxt12,
                   "Python %.17g": _python}
        same = (("C %.17g (csvout)", "np.savetxt %.17g", "Python %.17g"),
                (f"C %.12g ({args.baseline})", "np.savetxt %.12g"))
        for name, table in tables.items():
            texts = {}
            for wname, writer in writers.items():
                buf = io.StringIO()
                write_all(writer, table, buf)
                texts[wname] = buf.getvalue()
            for group in same:
                assert len({texts[w] for w in group}) == 1, f"{name}: {group} disagree"
            back = np.loadtxt(io.StringIO(texts["C %.17g (csvout)"]), delimiter=",")
            assert np.array_equal(back, table), f"{name}: %.17g did not read back exactly"
            best = {(w, dest): float("inf") for w in writers for dest in ("format", "file")}
            for _ in range(args.repeat):
                for wname, writer in writers.items():
                    t0 = time.process_time()
                    write_all(writer, table, Discard())
                    best[wname, "format"] = min(best[wname, "format"], time.process_time() - t0)
                    with open(Path(tmp) / "result.csv", "w") as f:
                        t0 = time.process_time()
                        write_all(writer, table, f)
                        best[wname, "file"] = min(best[wname, "file"], time.process_time() - t0)
            print(f"\n{name}:")
            print(f"  {'':22s} {'bytes a row':>11s} {'format only':>12s} {'+ write':>12s}   (us per row)")
            for wname in writers:
                print(f"  {wname:22s} {len(texts[wname]) / len(table):11.0f} "
                      f"{best[wname, 'format'] / len(table) * 1e6:12.3f} "
                      f"{best[wname, 'file'] / len(table) * 1e6:12.3f}")
            new, old = "C %.17g (csvout)", f"C %.12g ({args.baseline})"
            for dest in ("format", "file"):
                label = "format only" if dest == "format" else "+ write"
                print(f"  {label}: C %.17g / C %.12g {best[new, dest] / best[old, dest]:.2f}, "
                      f"np.savetxt %.17g / C %.17g {best['np.savetxt %.17g', dest] / best[new, dest]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
