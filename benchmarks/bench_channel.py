"""What the channel from the plant's process costs per step: the shared ring beside main's pipe.

Run: nice python benchmarks/bench_channel.py [--lengths 30 150] [--repeat 3]

Both ways run the same loop (`fatcosim.engine.master.run_stream`, the C loop, on the default
plant, scenario 4.1_ke40k stretched to the lengths given, 1 ms steps) in a child process,
and the parent feeds the same `fatcosim.engine.stream.Recorder` (metrics, checks, no CSV):

- ring (what the engine does): `fatcosim.engine.child.ChildRunner`, the child publishing
  every row in a shared-memory ring (`fatcosim.engine.ring`), the parent taking the rows
  every 10 ms at the latest;
- pipe (main before issue 19, rebuilt here): the child pickles chunks of 256 rows into a
  pipe of 1 MB, the parent unpickles them (only this benchmark's own child writes them).

Per step: the parent's wall time of the longer run minus the shorter one, over the steps
between (start-up and the plant's loading cancel out), best of ``--repeat``; and the
child's own loop time per step (``us_per_step`` of the loop, which includes waiting for
the channel). The ring's child is started before the clock, the pipe's child is a fresh
interpreter each run (the differencing removes its start).
"""

from __future__ import annotations

import argparse
import os
import pickle
import select
import struct
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
_HEADER = struct.Struct("<Q")

_PIPE_CHILD = r"""
import fcntl, os, pickle, signal, struct, sys
from fatcosim.engine.master import resolve_fmu, run_stream
from fatcosim.scenario.schema import load_scenario
H = struct.Struct("<Q")
out = os.dup(1)
os.dup2(2, 1)
try:
    fcntl.fcntl(out, fcntl.F_SETPIPE_SZ, 1 << 20)
except OSError:
    pass
def send(obj):
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        view = memoryview(H.pack(len(data)) + data)
        while view:
            view = view[os.write(out, view):]
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
s = load_scenario(sys.argv[1], [f"run.stop_time={sys.argv[2]}"], force=True)
info = run_stream(s, lambda rows: send(("chunk", rows)), fmu=resolve_fmu(s), chunk=256)
send(("done", info["loop"], info["n_done"]))
"""


def _scenario(length: float):
    from fatcosim.scenario.schema import load_scenario
    return load_scenario(SCEN, [f"run.stop_time={length!r}"], force=True)


def pipe_run(length: float) -> tuple[float, float, int]:
    """(parent's wall, child's loop time, samples) of one run over main's pickled pipe."""
    from fatcosim.engine.stream import Recorder

    s = _scenario(length)
    rec = Recorder(s)
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-c", _PIPE_CHILD, str(SCEN), repr(length)], stdout=subprocess.PIPE,
                         cwd=ROOT)
    fd, buf = p.stdout.fileno(), bytearray()
    while True:
        select.select([fd], [], [])
        data = os.read(fd, 1 << 20)
        if not data:
            raise SystemExit(f"the pipe's child ended early (status {p.wait()})")
        buf += data
        done = None
        while len(buf) >= _HEADER.size:
            (n,) = _HEADER.unpack_from(buf)
            if len(buf) < _HEADER.size + n:
                break
            msg = pickle.loads(bytes(buf[_HEADER.size:_HEADER.size + n]))  # our own child's frames
            del buf[:_HEADER.size + n]
            if msg[0] == "chunk":
                rec.add(msg[1])
            else:
                done = msg
        if done is not None:
            rec.finish()
            wall = time.perf_counter() - t0
            p.wait()
            return wall, done[1], done[2]


def ring_run(runner, fmu, length: float) -> tuple[float, float, int]:
    """(parent's wall, child's loop time, samples) of one run through the engine's ring."""
    from fatcosim.engine.stream import Recorder

    s = _scenario(length)
    rec = Recorder(s)
    t0 = time.perf_counter()
    r = runner.run(s, fmu, rec.add)
    rec.finish()
    wall = time.perf_counter() - t0
    assert r["kind"] == "done", r
    return wall, r["info"]["loop"], r["info"]["n_done"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=float, nargs=2, default=[30.0, 150.0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    from fatcosim.engine.child import ChildRunner
    from fatcosim.engine.master import resolve_fmu

    fmu = resolve_fmu(_scenario(1.0))
    short, long_ = args.lengths
    results: dict[str, list] = {"ring": [], "pipe": []}
    with ChildRunner() as runner:
        ring_run(runner, fmu, 0.1)  # the child started and the plant loaded before the clock
        for _ in range(args.repeat):  # interleaved, so that a busy moment hits both
            for name, fn in (("ring", lambda L: ring_run(runner, fmu, L)), ("pipe", pipe_run)):
                a, b = fn(short), fn(long_)
                steps = b[2] - a[2]
                results[name].append((1e6 * (b[0] - a[0]) / steps, 1e6 * b[1] / b[2]))
    print(f"channel from the plant's process, {SCEN.name} at 1 ms, runs of {short:g} and {long_:g} s, "
          f"best of {args.repeat}")
    print(f"{'channel':>8} | {'parent, us/step (differenced)':>30} | {'child loop, us/step':>20}")
    for name in ("ring", "pipe"):
        per = sorted(r[0] for r in results[name])
        loop = sorted(r[1] for r in results[name])
        print(f"{name:>8} | {per[0]:14.3f} (all {', '.join(f'{x:.3f}' for x in per)}) | "
              f"{loop[0]:8.3f} (all {', '.join(f'{x:.3f}' for x in loop)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
