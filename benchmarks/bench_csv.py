"""Cost of writing result.csv's rows: np.savetxt against the C formatter (fatcosim.engine.csvout).

Run: python benchmarks/bench_csv.py [--rows N] [--repeat R]

Two tables of 28 columns (result.csv's): the samples of a paper run (4.1_ke40k, 0.6 s, its
601 rows repeated to N), and random digits (magnitudes log-uniform over 1e-8..1e4, random
signs: every value 12 significant digits, exponents and layouts mixed, the worst case for
the formatter's branches). Each is handed over in chunks of 256 rows, as the master streams
them to the Recorder, and written

- to a sink that drops the text (formatting only) and
- to a file in a temporary folder, flushed after each chunk as the Recorder does (+ the write),

by np.savetxt(fmt="%.12g"), by csvout.write_rows (C) and by csvout's Python fallback, the
rounds interleaved, best of R, CPU time (time.process_time). Prints us per row and the ratio
savetxt / C; checks first that all three give the same bytes.
"""

from __future__ import annotations

import argparse
import io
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


def _native(f, table):
    csvout.write_rows(f, table)


def _python(f, table):
    f.write(csvout.format_rows_python(table))


WRITERS = {"np.savetxt": _savetxt, "C (csvout)": _native, "Python fallback": _python}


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
        for name, table in tables.items():
            texts = set()
            for writer in WRITERS.values():
                buf = io.StringIO()
                write_all(writer, table, buf)
                texts.add(buf.getvalue())
            assert len(texts) == 1, f"{name}: the writers disagree"
            best = {(w, dest): float("inf") for w in WRITERS for dest in ("format", "file")}
            for _ in range(args.repeat):
                for wname, writer in WRITERS.items():
                    t0 = time.process_time()
                    write_all(writer, table, Discard())
                    best[wname, "format"] = min(best[wname, "format"], time.process_time() - t0)
                    with open(Path(tmp) / "result.csv", "w") as f:
                        t0 = time.process_time()
                        write_all(writer, table, f)
                        best[wname, "file"] = min(best[wname, "file"], time.process_time() - t0)
            print(f"\n{name} ({len(texts.pop()) / len(table):.0f} bytes a row):")
            print(f"  {'':18s} {'format only':>12s} {'+ write':>12s}   (us per row)")
            for wname in WRITERS:
                print(f"  {wname:18s} {best[wname, 'format'] / len(table) * 1e6:12.3f} "
                      f"{best[wname, 'file'] / len(table) * 1e6:12.3f}")
            for dest in ("format", "file"):
                ratio = best["np.savetxt", dest] / best["C (csvout)", dest]
                print(f"  np.savetxt / C, {'format only' if dest == 'format' else '+ write'}: "
                      f"{ratio:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
