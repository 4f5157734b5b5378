"""The parent's recording cost per row, split, before and after the recfast changes, side by side.

Run: python benchmarks/bench_recorder.py [--stop-time S] [--repeat R]

The rows are a real run's (scenarios/paper/4.1_ke40k.toml, run.stop_time=40.96 by default:
40,961 rows of the measured columns, every row kept as in that scenario), taken once from
`run_stream` into memory. Each piece of the Recorder's work is then timed over the run's
4096-row batches (CPU time, time.process_time, best of R, the old and new ways interleaved in
every round):

- derive, metrics, building the 28-column table (unchanged, for the split);
- sanity checks: the old SanityAccumulator.update (kept below: _fk_error called once as
  radians and once as degrees, _max filtering a copy) against the current one;
- the C formatter alone: the old csv_format.c (benchmarks/native/csv_format_before.c, built
  into a temporary folder) against the current one, into a preallocated buffer;
- writing to a file: the old route (text file, ctypes.string_at + decode + TextIOWrapper, 4096
  rows a str, the old formatter) against the current one (csvout.open_csv's binary file, the C
  buffer written as it is);
- the whole Recorder fed by chunks of 256 rows as the child sends them, writing to a file:
  old (old sanity, old write route and formatter) against new.

Before timing, it checks that both give the same bytes of result.csv and the same sanity
state and warnings. Prints us per row, old, new and old / new.
"""

from __future__ import annotations

import argparse
import ctypes
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from fatcosim import native  # noqa: E402
from fatcosim.engine import csvout, sanity, stream  # noqa: E402
from fatcosim.engine.derived import derive  # noqa: E402
from fatcosim.engine.master import run_stream  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402

BATCH = stream.BATCH
CHUNK = 256


# ---- the old ways -----------------------------------------------------------------------
def _old_fk_error(q1, q2, x, y, l1, l2, scale):
    a, b = scale * q1, scale * q2
    return np.hypot(l1 * np.cos(a) + l2 * np.cos(a + b) - x, l1 * np.sin(a) + l2 * np.sin(a + b) - y)


def _old_max(a):
    a = a[np.isfinite(a)]
    return float(a.max()) if a.size else -math.inf


class OldSanity(sanity.SanityAccumulator):
    """SanityAccumulator.update as it was."""

    def update(self, chunk) -> None:
        t = np.asarray(chunk["time"], dtype=float)
        if t.size == 0:
            return
        self.n += t.size
        self.t_first = float(t[0]) if self.t_first is None else self.t_first
        self.t_last = float(t[-1])
        f = np.asarray(chunk["f_e"], dtype=float)
        self.n_neg += int(np.count_nonzero(f < -sanity.FORCE_EPS))
        self.n_pos += int(np.count_nonzero(f > sanity.FORCE_EPS))
        fin = np.where(np.isfinite(f), f, np.inf)
        i = int(np.argmin(fin))
        if fin[i] < self.f_min:
            self.f_min, self.t_f_min = float(fin[i]), float(t[i])
        self.contact = self.contact or bool(np.any(np.asarray(chunk["contact"]) > 0.5))
        self._f_d(t)
        q1, q2 = (np.asarray(chunk[k], dtype=float) for k in ("q1", "q2"))
        self.q_max = max(self.q_max, _old_max(np.abs(q1)), _old_max(np.abs(q2)))
        x, y = (np.asarray(chunk[k], dtype=float) for k in ("x", "y"))
        l1, l2 = self.scenario.controller.kinematics
        self.fk_rad = max(self.fk_rad, _old_max(_old_fk_error(q1, q2, x, y, l1, l2, 1.0)))
        self.fk_deg = max(self.fk_deg, _old_max(_old_fk_error(q1, q2, x, y, l1, l2, sanity.DEG)))


def load_old_formatter(folder: Path):
    lib = native.CLibrary("fat_csv_before", ROOT / "benchmarks" / "native", ("csv_format_before.c",),
                          (), "old result.csv formatter (benchmark)",
                          includes=lambda: [ROOT / "src" / "fatcosim" / "engine" / "native"])
    fn = ctypes.CDLL(str(lib.ensure(folder))).fc_format_rows
    fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_long]
    fn.restype = ctypes.c_long
    return fn


def old_write_rows(fn, f, table, _buf={}):
    """csvout.write_rows as it was: a str of up to 4096 rows per call, through the text file."""
    table = np.ascontiguousarray(table, dtype=float)
    for i in range(0, len(table), 4096):
        part = np.ascontiguousarray(table[i:i + 4096])
        need = 24 * part.size  # FC_FIELD_MAX bytes a value
        buf = _buf.get("buf")
        if buf is None or len(buf) < need:
            buf = _buf["buf"] = ctypes.create_string_buffer(need)
        n = fn(part.ctypes.data, len(part), part.shape[1], ctypes.addressof(buf), len(buf))
        f.write(ctypes.string_at(buf, n).decode("ascii"))


class OldRecorder(stream.Recorder):
    """The Recorder with the old sanity checks and the old write route (a text file)."""

    old_fn = None

    def __init__(self, scenario, csv=None, **kw) -> None:
        super().__init__(scenario, csv=csv, **kw)
        self.sanity = OldSanity(scenario)
        self.observers = [self.sanity]

    def _emit(self, table) -> None:
        if not len(table):
            return
        self.n_kept += len(table)
        if self.csv is not None:
            old_write_rows(self.old_fn, self.csv, table)
            self.csv.flush()


# ---- timing -----------------------------------------------------------------------------
def best_of(repeat, fns):
    """{name: best CPU seconds}, the functions interleaved in every round."""
    best = {k: math.inf for k in fns}
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.process_time()
            fn()
            best[k] = min(best[k], time.process_time() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stop-time", type=float, default=40.96, help="run.stop_time (default 40.96 s)")
    ap.add_argument("--repeat", type=int, default=9, help="repetitions, best taken (default 9)")
    args = ap.parse_args(argv)
    scen = load_scenario(ROOT / "scenarios/paper/4.1_ke40k.toml", [f"run.stop_time={args.stop_time}"])
    chunks: list[np.ndarray] = []
    run_stream(scen, chunks.append)
    raw = np.concatenate(chunks)
    n = len(raw)
    batches = [raw[i:i + BATCH] for i in range(0, n, BATCH)]
    cols = [derive(b, scen.references) for b in batches]
    tables = [stream._table(b, c) for b, c in zip(batches, cols)]
    new_fn = csvout.load_formatter()
    us = 1e6 / n

    with tempfile.TemporaryDirectory(prefix="bench_recorder_") as tmp:
        tmp = Path(tmp)
        OldRecorder.old_fn = old_fn = load_old_formatter(tmp / "lib")

        def record(cls, opener):
            def go():
                with opener(tmp / "result.csv") as f:
                    rec = cls(scen, csv=f)
                    for i in range(0, n, CHUNK):
                        rec.add(raw[i:i + CHUNK])
                    rec.finish()
                return rec
            return go

        old_rec = record(OldRecorder, lambda p: open(p, "w"))
        new_rec = record(stream.Recorder, csvout.open_csv)
        # the same result.csv, the same checks
        r_old = old_rec()
        old_bytes = (tmp / "result.csv").read_bytes()
        r_new = new_rec()
        assert (tmp / "result.csv").read_bytes() == old_bytes, "result.csv differs"
        state = lambda r: {k: v for k, v in vars(r.sanity).items() if k != "scenario"}  # noqa: E731
        assert state(r_old) == state(r_new) and r_old.sanity.warnings() == r_new.sanity.warnings()
        assert r_old.metrics.result() == r_new.metrics.result()

        def sanity_run(cls):
            def go():
                acc = cls(scen)
                for c in cols:
                    acc.update(c)
            return go

        def metrics_run():
            m = stream.MetricsAccumulator(scen.run.t_eval)
            for c in cols:
                m.update(c)

        cap = 24 * max(t.size for t in tables)
        cbuf = ctypes.create_string_buffer(cap)

        def c_only(fn):
            return lambda: [fn(t.ctypes.data, len(t), t.shape[1], ctypes.addressof(cbuf), cap)
                            for t in tables]

        def write_old():
            with open(tmp / "w.csv", "w") as f:
                for t in tables:
                    old_write_rows(old_fn, f, t)
                    f.flush()

        def write_new():
            with csvout.open_csv(tmp / "w.csv") as f:
                for t in tables:
                    csvout.write_rows(f, t)
                    f.flush()

        b = best_of(args.repeat, {
            "derive": lambda: [derive(x, scen.references) for x in batches],
            "metrics": metrics_run,
            "table": lambda: [stream._table(x, c) for x, c in zip(batches, cols)],
            "sanity old": sanity_run(OldSanity), "sanity new": sanity_run(sanity.SanityAccumulator),
            "C old": c_only(old_fn), "C new": c_only(new_fn),
            "write old": write_old, "write new": write_new,
            "Recorder old": old_rec, "Recorder new": new_rec,
        })
    print(f"{n} rows of 4.1_ke40k (run.stop_time={args.stop_time}), batches of {BATCH}, "
          f"best of {args.repeat}, CPU time, us per row")
    print(f"  {'':34s} {'old':>8s} {'new':>8s} {'old/new':>8s}")
    for name in ("derive", "metrics", "table"):
        print(f"  {name:34s} {b[name] * us:8.3f} {'(same)':>8s}")
    rows = [("sanity checks", "sanity"), ("C formatter alone", "C"),
            ("format + write to a file", "write"), ("whole Recorder (chunks of 256)", "Recorder")]
    for label, key in rows:
        o, w = b[f"{key} old"], b[f"{key} new"]
        print(f"  {label:34s} {o * us:8.3f} {w * us:8.3f} {o / w:8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
