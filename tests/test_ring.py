"""The channel from the plant's process (issue 19, item 7): the shared ring of rows and the
JSON messages. A writer in another process, a writer that waits for room, a writer that dies
(its published rows stay), and messages that are not ours (refused, never executed)."""
import math
import os
import pickle
import subprocess
import sys
import time

import numpy as np
import pytest

from fatcosim.engine.child import ProtocolError, _FrameReader, _write_frame
from fatcosim.engine.ring import WIDTH, RingError, SampleRing

_WRITER = r"""
import os, signal, sys
from fatcosim.engine.ring import SampleRing, WIDTH
ring = SampleRing(fd=int(sys.argv[1]))
ring.start()
n, end = int(sys.argv[2]), sys.argv[3]
for i in range(n):
    ring.put([float(i)] + [i + j / 100 for j in range(1, WIDTH)])
if end == "kill":
    os.kill(os.getpid(), signal.SIGKILL)
"""


def _writer(ring: SampleRing, n: int, end: str = "exit") -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", _WRITER, str(ring.fd), str(n), end], pass_fds=(ring.fd,))


def _expected(n: int) -> np.ndarray:
    return np.array([[float(i)] + [i + j / 100 for j in range(1, WIDTH)] for i in range(n)])


def test_rows_cross_processes_in_order_and_the_writer_waits_for_room():
    """50 rows through a ring of 8: the writer waits while the ring is full, the reader gets
    every row once, in order, equal to the bit."""
    ring = SampleRing(rows=8)
    try:
        p = _writer(ring, 50)
        got, end = [], time.monotonic() + 60
        while sum(map(len, got)) < 50 and time.monotonic() < end:
            rows = ring.take()
            if rows is not None:
                assert len(rows) <= 8
                got.append(rows)
            time.sleep(0.002)
        assert p.wait(timeout=30) == 0
        assert ring.take() is None
        assert np.array_equal(np.concatenate(got), _expected(50))
    finally:
        ring.close()


def test_the_rows_of_a_killed_writer_stay():
    """A writer killed by SIGKILL after 5 rows: the 5 rows are there after its death."""
    ring = SampleRing(rows=16)
    try:
        p = _writer(ring, 5, "kill")
        assert p.wait(timeout=30) == -9
        rows = ring.take()
        assert np.array_equal(rows, _expected(5))
    finally:
        ring.close()


def test_a_ring_whose_counts_are_not_ours_is_refused():
    ring = SampleRing(rows=4)
    try:
        ring._index[0] = 9  # 9 rows published in a ring of 4: no writer of ours does that
        with pytest.raises(RingError, match="overrun"):
            ring.take()
    finally:
        ring.close()


def test_messages_are_json_and_anything_else_is_refused():
    r, w = os.pipe()
    try:
        _write_frame(w, ["done", {"reason": None, "t_fail": math.nan, "n": 3}])
        msg = _FrameReader(r).next(5.0)
        assert msg[0] == "done" and msg[1]["reason"] is None and math.isnan(msg[1]["t_fail"])

        class Boom:  # what a pickle could carry: never run by the reader
            def __reduce__(self):
                return (os._exit, (99,))
        data = pickle.dumps(("done", Boom()))
        os.write(w, len(data).to_bytes(8, "little") + data)
        with pytest.raises(ProtocolError, match="not JSON"):
            _FrameReader(r).next(5.0)
        data = b'{"kind": "done"}'
        os.write(w, len(data).to_bytes(8, "little") + data)
        with pytest.raises(ProtocolError, match="without its kind"):
            _FrameReader(r).next(5.0)
        os.write(w, (1 << 40).to_bytes(8, "little"))
        with pytest.raises(ProtocolError, match="bytes"):
            _FrameReader(r).next(5.0)
    finally:
        os.close(r)
        os.close(w)


@pytest.mark.parametrize("implementation", ["fast", "reference"])
def test_a_run_through_the_ring_records_the_in_process_rows_to_the_bit(plant_fmu, implementation):
    """The C loop (``fast``) and the Python loop (``reference``: the law has no C kernel) write
    the ring in the child; the rows equal those of the same run in this process, bit for bit."""
    from pathlib import Path

    from fatcosim.engine.child import ChildRunner
    from fatcosim.engine.master import run_scenario
    from fatcosim.engine.stream import Recorder
    from fatcosim.scenario.schema import load_scenario

    s = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "4.1_ke40k.toml",
                      [f"plant.fmu='{plant_fmu}'", "run.stop_time=0.2",
                       f"controller.implementation='{implementation}'"])
    ref = run_scenario(s)
    rec = Recorder(s, keep=True, every=1)
    with ChildRunner() as runner:
        r = runner.run(s, plant_fmu, rec.add)
    rec.finish()
    assert r["kind"] == "done" and r["info"]["run_info"]["loop"] == ("c" if implementation == "fast" else "python")
    got = rec.columns()
    assert len(got["time"]) == 201
    for name, col in ref.columns.items():
        assert np.array_equal(got[name], col, equal_nan=True), name


def test_an_interrupt_between_two_runs_stops_the_next_one(plant_fmu):
    """The engine's threads take their next spec while the command stops: an ``interrupt()``
    that comes between two runs of a runner stops the next run (``interrupted``, within the
    grace), instead of being forgotten when the run starts (the race a CI run hit: the run
    set up after the signal came back ``failed``)."""
    from pathlib import Path

    from fatcosim.engine.child import GRACE_S, ChildRunner
    from fatcosim.scenario.schema import load_scenario

    path = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "4.1_ke40k.toml"
    short = load_scenario(path, [f"plant.fmu='{plant_fmu}'", "run.stop_time=0.05"])
    long = load_scenario(path, [f"plant.fmu='{plant_fmu}'", "run.stop_time=5000"])  # 5M steps: 8 s or more
    with ChildRunner() as runner:
        assert runner.run(short, plant_fmu)["kind"] == "done"
        runner.interrupt()  # no run in progress
        t0 = time.monotonic()
        r = runner.run(long, plant_fmu)
        took = time.monotonic() - t0
        # (a loop cut short ends "done" with info["interrupted"]; one cut before it began, "interrupted")
        assert r["kind"] == "interrupted" or r["info"]["interrupted"], r
        assert r["kind"] == "interrupted" or r["info"]["n_done"] < 5_000_001, r
        assert took < GRACE_S + 5.0, took  # stopped, not run to its end
        # and the flag went with that run: the next run is whole
        assert runner.run(short, plant_fmu)["kind"] == "done"
