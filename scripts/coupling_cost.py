"""Print the markdown table of docs/export.md: max |e_f| over t >= run.t_eval with
run.coupling = "sequential" and "jacobi" for every scenario file given (the paper's 1 ms gain
set and the robust tuned set).

    python scripts/coupling_cost.py scenarios/paper/*.toml scenarios/tuned/robust/*.toml
"""
import sys
from pathlib import Path

from fatcosim.engine.master import run_scenario
from fatcosim.scenario.schema import load_scenario


def cell(m):
    if m["status"] == "complete" and m["max_abs_ef"] is not None:
        return f"{m['max_abs_ef']:.4g}" + ("" if m["stable"] else " (implausible)")
    return f"{m['status']} at {m['t_fail']:.3g} s"


print("| scenario | window | sequential max abs e_f [N] | jacobi max abs e_f [N] |")
print("| --- | --- | --- | --- |")
for f in sys.argv[1:]:
    p = Path(f)
    row = []
    for coupling in ("sequential", "jacobi"):
        s = load_scenario(p, [f"run.coupling={coupling}"])
        row.append(cell(run_scenario(s).metrics))
    print(f"| {p.parent.name}/{p.stem} | t >= {s.run.t_eval:g} s of {s.run.stop_time:g} s | {row[0]} | {row[1]} |",
          flush=True)
