"""Peak memory of one long run against its length: streamed (``fatcosim run``) beside in memory.

Run: nice python benchmarks/bench_memory.py [--lengths 60 150 300 600] [--step 1e-3]

For each run length (scenario 4.1_ke40k stretched to ``stop_time = L`` at 1 ms), two fresh
processes, side by side in this one run:

- streamed: `fatcosim.engine.batch.run_batch`, what ``fatcosim run`` does: the loop in a
  child process, chunks of samples streamed into result.csv, metrics incremental, figures
  from a thinned read-back. Peak RSS of the driver and of the plant's child process
  (``getrusage``: the child's is RUSAGE_CHILDREN of the driver);
- in memory: `fatcosim.engine.master.run_scenario` + `save_run` in one process (every
  sample kept, as the master did before issue 9).

The target (issue 9): 600 s at 1 ms peaks under 150 MB, driver plus child.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"

_STREAMED = r"""
import json, resource, sys
from fatcosim.engine.batch import run_batch
from fatcosim.engine.master import resolve_fmu
from fatcosim.scenario.schema import load_scenario
from fatcosim.studies.plots import run_figures
s = load_scenario(sys.argv[1], [f"run.stop_time={sys.argv[2]}", f"run.step={sys.argv[3]}"], force=True)
outcome = run_batch([s], [resolve_fmu(s)], sys.argv[4], plots=run_figures)
m = json.load(open(f"{sys.argv[4]}/{s.name}/metrics.json"))
print(json.dumps({"rc": 0 if outcome.ok else 1, "self_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "child_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
                  "status": m["status"], "samples": m["steps"] + 1, "wall_s": m["wall_s"]}))
"""

_IN_MEMORY = r"""
import json, resource, sys
from fatcosim.engine.master import run_scenario
from fatcosim.engine.results import save_run
from fatcosim.scenario.schema import load_scenario
from fatcosim.studies.plots import run_figures
s = load_scenario(sys.argv[1], [f"run.stop_time={sys.argv[2]}", f"run.step={sys.argv[3]}"], force=True)
r = run_scenario(s)
save_run(r, s, sys.argv[4], plots=run_figures)
print(json.dumps({"rc": 0, "self_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "child_mb": 0.0,
                  "status": r.metrics["status"], "samples": r.metrics["steps"] + 1, "wall_s": r.metrics["wall_s"]}))
"""


def _measure(code: str, length: float, step: float) -> dict:
    with tempfile.TemporaryDirectory(prefix="fatcosim-bench-mem-") as out:
        r = subprocess.run([sys.executable, "-c", code, str(SCEN), repr(length), repr(step), out],
                           capture_output=True, text=True, cwd=ROOT)
        if r.returncode != 0:
            raise SystemExit(r.stderr)
        return json.loads(r.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=float, nargs="+", default=[60.0, 150.0, 300.0, 600.0])
    ap.add_argument("--step", type=float, default=1e-3)
    args = ap.parse_args(argv)
    print(f"peak RSS [MB] of one run of {SCEN.name} at h = {args.step:g} s, by run length")
    print(f"{'length [s]':>10} {'samples':>9} | {'streamed: driver':>16} {'child':>7} {'sum':>7} | "
          f"{'in memory':>9} | ratio in-memory/streamed")
    for L in args.lengths:
        s = _measure(_STREAMED, L, args.step)
        m = _measure(_IN_MEMORY, L, args.step)
        total = s["self_mb"] + s["child_mb"]
        print(f"{L:10g} {s['samples']:9d} | {s['self_mb']:16.1f} {s['child_mb']:7.1f} {total:7.1f} | "
              f"{m['self_mb']:9.1f} | {m['self_mb'] / total:.2f}   ({s['status']}, {m['status']})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
