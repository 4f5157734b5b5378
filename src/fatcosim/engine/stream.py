"""Streamed recording of one run: chunks of measured samples in, metrics and kept samples out.

A run's samples arrive in chunks (:data:`fatcosim.engine.derived.MEASURED` rows). For
each chunk, :class:`Recorder` computes the derived columns, updates the metrics on every
sample (:class:`MetricsAccumulator`, equal to `fatcosim.engine.results.compute_metrics`
over the whole run), keeps every ``output_every``-th sample (and the last one), and
hands the kept rows to a CSV file as it goes (formatted in C by `fatcosim.engine.csvout`)
and/or keeps them in memory. Memory is one chunk plus what is kept, whatever the run's length.
"""

from __future__ import annotations

import math
import time
from typing import IO

import numpy as np

from .csvout import CSV_FORMAT, write_rows, write_text
from .derived import DERIVED, MEASURED, derive
from .results import COLUMNS
from .sanity import SanityAccumulator

__all__ = ["MetricsAccumulator", "Recorder", "CSV_FORMAT", "BATCH", "FLUSH_S"]

#: Rows the Recorder processes at once (about 0.75 MB).
BATCH = 4096
#: The longest the Recorder holds received rows back [s] (wall time).
FLUSH_S = 0.1


# result.csv's columns (COLUMNS) are the measured ones with the derived ones after k_e
_SPLIT = MEASURED.index("k_e") + 1
assert COLUMNS == MEASURED[:_SPLIT] + DERIVED + MEASURED[_SPLIT:], "COLUMNS and MEASURED disagree"


def _table(rows: np.ndarray, cols: dict[str, np.ndarray]) -> np.ndarray:
    """The rows in COLUMNS order: three block copies (a column at a time costs 4x as much)."""
    n, k = len(rows), _SPLIT + len(DERIVED)
    table = np.empty((n, len(COLUMNS)))
    table[:, :_SPLIT] = rows[:, :_SPLIT]
    for j, name in enumerate(DERIVED):
        table[:, _SPLIT + j] = cols[name]
    table[:, k:] = rows[:, _SPLIT:]
    return table

class MetricsAccumulator:
    """The figures of `fatcosim.engine.results.compute_metrics`, updated chunk by chunk.

    Non-finite samples (the last row of a run stopped by a NaN) are left out of the
    maxima and the RMS values.
    """

    def __init__(self, t_eval: float) -> None:
        self.t_eval = float(t_eval)
        self.n_eval = 0
        self._ef_max, self._ef_tmax, self._ef_sq, self._ef_n = -1.0, None, 0.0, 0
        self._fd_max = -1.0
        self._efc_max = -1.0
        self._ey_max, self._ey_sq, self._ey_n = -1.0, 0.0, 0
        self.t_contact: float | None = None

    def update(self, cols: dict[str, np.ndarray]) -> None:
        """Add a chunk (columns ``time``, ``contact``, ``e_f``, ``e_y``, ``f_d``)."""
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging run's squares may overflow
            self._update(cols)

    def _update(self, cols: dict[str, np.ndarray]) -> None:
        t, e_f, e_y = cols["time"], cols["e_f"], cols["e_y"]
        contact = cols["contact"] > 0.5
        if self.t_contact is None and contact.any():
            self.t_contact = float(t[np.argmax(contact)])
        # half a nanosecond of slack: t comes from a counted grid t0 + n h
        window = contact & (t >= self.t_eval - 5e-10)
        self.n_eval += int(window.sum())
        fw = cols["f_d"][t >= self.t_eval - 5e-10]  # the time window, in contact or not
        if fw.size:
            self._fd_max = max(self._fd_max, float(np.max(np.abs(fw))))
        ew, tw = e_f[window], t[window]
        fin = np.isfinite(ew)
        ew, tw = ew[fin], tw[fin]
        if ew.size:
            i = int(np.argmax(np.abs(ew)))
            if abs(ew[i]) > self._ef_max:
                self._ef_max, self._ef_tmax = float(abs(ew[i])), float(tw[i])
            self._ef_sq += float(np.dot(ew, ew))
            self._ef_n += ew.size
        ec = e_f[contact]
        ec = ec[np.isfinite(ec)]
        if ec.size:
            self._efc_max = max(self._efc_max, float(np.max(np.abs(ec))))
        ey = e_y[np.isfinite(e_y)]
        if ey.size:
            self._ey_max = max(self._ey_max, float(np.max(np.abs(ey))))
            self._ey_sq += float(np.dot(ey, ey))
            self._ey_n += ey.size

    def result(self) -> dict:
        """The metrics so far, keyed as `compute_metrics` keys them (None over an empty window)."""
        m: dict = {"t_eval": self.t_eval, "n_eval": self.n_eval}
        if self._ef_n:
            m["max_abs_ef"] = self._ef_max
            m["t_max_abs_ef"] = self._ef_tmax
            m["rms_ef"] = math.sqrt(self._ef_sq / self._ef_n)
        else:
            m["max_abs_ef"] = m["t_max_abs_ef"] = m["rms_ef"] = None
        m["max_abs_fd"] = self._fd_max if self._fd_max >= 0 else None
        m["max_abs_ef_contact"] = self._efc_max if self._efc_max >= 0 else None
        m["t_contact"] = self.t_contact
        m["max_abs_ey"] = self._ey_max if self._ey_max >= 0 else None
        m["rms_ey"] = math.sqrt(self._ey_sq / self._ey_n) if self._ey_n else None
        return m


class Recorder:
    """Takes a run's measured chunks; keeps metrics, writes and/or keeps the decimated samples.

    Parameters
    ----------
    scenario : Scenario
        For its references (derived columns), ``run.t_eval`` and ``run.output_every``.
    csv : file, optional
        An open file, text or binary (`fatcosim.engine.csvout.open_csv`, the faster): the
        header is written now, the kept rows as they come.
    keep : bool
        Keep the kept rows in memory too (:meth:`columns`).
    every : int, optional
        Keep every ``every``-th sample (default: the scenario's ``run.output_every``).
    observers : list, optional
        Objects with ``update(columns)``, given every chunk's columns (all samples, derived
        ones included) after the metrics: the hook for more running checks (e.g. a sanity
        accumulator whose findings go into ``metrics.json``).

    Attributes
    ----------
    n_samples : int
        Samples received (before decimation).
    n_kept : int
        Rows kept (written) so far.
    last_time : float or None
        Time of the last sample received.

    Chunks are processed :data:`BATCH` rows at a time: the derived columns, the metrics,
    the checks and the CSV rows cost about 0.5 ms per call of numpy work whatever the number
    of rows, more than 256 samples of the C loop take. The rows received wait in memory
    until :data:`BATCH` rows are waiting (a crash of the plant's process loses nothing
    that reached here). When :data:`FLUSH_S` seconds pass first, the waiting rows are
    derived and written ahead (so the CSV on disk is never more than that behind the run,
    in the chunks as they came), while the metrics and checks still wait for the batch: the
    figures depend on the samples only, never on the wall clock. :meth:`finish` processes
    the rest, so read the results after it.
    """

    def __init__(self, scenario, csv: IO | None = None, keep: bool = False,
                 every: int | None = None, observers: list | None = None) -> None:
        self.references = scenario.references
        self.every = max(1, int(scenario.run.output_every if every is None else every))
        self.metrics = MetricsAccumulator(scenario.run.t_eval)
        self.csv, self.keep = csv, keep
        #: the run-time sanity checks (issue 11), their warnings go into metrics.json
        self.sanity = SanityAccumulator(scenario)
        self.observers = [self.sanity, *(observers or [])]
        self.n_samples = self.n_kept = 0
        self._kept: list[np.ndarray] = []
        self._last: np.ndarray | None = None  # the latest sample, if it was not kept
        self._pending: list[np.ndarray] = []  # received, not yet derived nor written
        self._derived: list[dict[str, np.ndarray]] = []  # written, not yet in the metrics
        self._n_pending = 0  # samples not yet in the metrics
        self._n_written = 0  # samples derived (and kept or written as decimation says)
        self._written_at = time.monotonic()
        self.last_time: float | None = None
        if csv is not None:
            write_text(csv, ",".join(COLUMNS) + "\n")

    def add(self, rows: np.ndarray) -> None:
        """One chunk of :data:`~fatcosim.engine.derived.MEASURED` rows (accounted once
        :data:`BATCH` rows are waiting, written ahead after :data:`FLUSH_S` seconds)."""
        rows = np.asarray(rows, dtype=float)
        if not rows.size:
            return
        self._pending.append(rows)
        self._n_pending += len(rows)
        self.n_samples += len(rows)
        self.last_time = float(rows[-1, 0])
        if self._n_pending >= BATCH:
            self._process()
        elif time.monotonic() - self._written_at >= FLUSH_S:
            self._write_ahead()

    def _write_ahead(self) -> None:
        """Derive and write (or keep) the rows not written yet; their metrics and checks wait
        for the batch, so that the figures never depend on when this ran."""
        self._written_at = time.monotonic()
        if not self._pending:
            return
        rows = self._pending[0] if len(self._pending) == 1 else np.concatenate(self._pending)
        self._pending = []
        cols = derive(rows, self.references)
        self._derived.append(cols)
        n0 = self._n_written
        self._n_written += len(rows)
        if self.every == 1:
            keep = _table(rows, cols)
        else:  # only the kept rows are put together (the paper-gain runs keep 1 in 100)
            sel = slice((-n0) % self.every, None, self.every)
            keep = _table(rows[sel], {name: cols[name][sel] for name in DERIVED})
        last = (self._n_written - 1) % self.every != 0
        self._last = _table(rows[-1:], {name: cols[name][-1:] for name in DERIVED}) if last else None
        self._emit(keep)

    def _process(self, last: bool = False) -> None:
        """Write what is waiting, then account it: metrics and checks over whole batches of
        :data:`BATCH` rows counted from the run's first sample (the rest waits for the next call,
        or is accounted as it is when ``last``). The sums of the RMS values are then taken over
        the same blocks however the chunks arrived, so the figures are the same to the last bit
        from run to run (the chunks' sizes depend on the timing of the plant's process)."""
        self._write_ahead()
        if not self._derived:
            return
        parts, self._derived = self._derived, []
        cols = parts[0] if len(parts) == 1 else {k: np.concatenate([c[k] for c in parts]) for k in parts[0]}
        n = len(cols["time"])
        keep = n if last else n - n % BATCH
        if keep < n:  # the rows after the last whole batch wait
            self._derived = [{k: v[keep:] for k, v in cols.items()}]
            cols = {k: v[:keep] for k, v in cols.items()}
        self._n_pending = n - keep
        if not keep:
            return
        for i in range(0, keep, BATCH):
            block = {k: v[i:i + BATCH] for k, v in cols.items()}
            self.metrics.update(block)
            for obs in self.observers:
                obs.update(block)

    def _emit(self, table: np.ndarray) -> None:
        if not len(table):
            return
        self.n_kept += len(table)
        if self.csv is not None:
            write_rows(self.csv, table)  # np.savetxt's text (CSV_FORMAT), in C
            self.csv.flush()
        if self.keep:
            self._kept.append(table)

    def finish(self) -> None:
        """Process the rows still waiting and write the last sample if decimation skipped it
        (call once, at the end, before reading the metrics, checks or columns)."""
        self._process(last=True)
        if self._last is not None:
            self._emit(self._last)
            self._last = None

    def columns(self, max_rows: int | None = None) -> dict[str, np.ndarray]:
        """The kept samples by column (:data:`~fatcosim.engine.results.COLUMNS`).

        ``max_rows``: at most about that many rows, every k-th kept row and the last (the rule
        of `fatcosim.engine.results.thin_columns`, k = :meth:`thin_every`), taken from the
        kept chunks without putting all of them together first (an interrupted report's long
        runs come back in a second, not in minutes).
        """
        k = self.thin_every(max_rows)
        if k == 1:
            table = np.concatenate(self._kept) if self._kept else np.zeros((0, len(COLUMNS)))
        else:
            parts, n0 = [], 0
            for chunk in self._kept:
                parts.append(chunk[(-n0) % k::k])
                n0 += len(chunk)
            if (self.n_kept - 1) % k:  # the last row, when the stride skipped it
                parts.append(self._kept[-1][-1:])
            table = np.concatenate(parts)
        # one transposing copy, then each column a contiguous row of it (28 strided copies
        # of a long table cost several times more)
        by_column = np.ascontiguousarray(table.T)
        return {c: by_column[i] for i, c in enumerate(COLUMNS)}

    def thin_every(self, max_rows: int | None = None) -> int:
        """The stride :meth:`columns` uses for ``max_rows`` (1: every kept row)."""
        if max_rows is None or self.n_kept <= max_rows:
            return 1
        return -(-self.n_kept // max(1, int(max_rows)))
