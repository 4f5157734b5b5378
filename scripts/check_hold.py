"""Check tuned scenario files past their window and at perturbed walls (issue 21, docs/tuning.md).

    nice python scripts/check_hold.py [FILE.toml | DIR ...] [--hold 3] [--out scenarios/tuned/hold.json]

Every file is run as given (its 0.6 s window), continued to ``--hold`` s with its own profiles, and
there at k_e x0.8, k_e x1.2 (the whole k_e(t) profile scaled) and with one sample of force-sensor
delay (``sensor.delay_samples = 1``), through `fatcosim.studies.tune`'s verification
(``_plan``/``_evaluate``/``_verify_summary``, the same code as ``fatcosim tune --verify``). Writes
one JSON (per file: its rows) and prints the table of docs/tuning.md: max |e_f| [N] over
t >= t_eval in the window, to the hold horizon, and at each perturbation to the hold horizon.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from fatcosim.engine.tasks import Engine  # noqa: E402
from fatcosim.studies import tune as T  # noqa: E402

PERTURB = ["environment.k_e=x0.8,x1.2", "sensor.delay_samples=1"]
COLUMNS = ["as given", "environment.k_e=x0.8", "environment.k_e=x1.2", "sensor.delay_samples=1"]


def check(files, hold, engine):
    """{file: verify summary} for every file, each scenario on its own (its own horizon)."""
    perturbs = [p for text in PERTURB for p in T.parse_perturb(text)]
    out = {}
    for f in files:
        scen = T._load([f], [])
        plan = T._plan(scen, perturbs)
        # a file that runs to the hold horizon or past it already is its own horizon
        horizons = [T.hold_horizon(s.run, hold) if s.run.stop_time < hold - 1e-9 else None for s in scen]
        members, _ = T._evaluate(engine, [f], plan, horizons, [], [{}], 0)
        out[str(Path(f).relative_to(ROOT)) if Path(f).is_absolute() else str(f)] = \
            T._verify_summary(plan, scen, members[0], horizons, PERTURB)
    return out


def cell(r):
    if r is None:
        return "-"
    v = r["max_abs_ef"]
    if r["status"] != "complete":
        return f"{r['status']} at {r['t_fail']:.3f} s" if r.get("t_fail") else r["status"]
    return f"{v:.4f}" if v is not None else "no contact"


def table(results) -> str:
    lines = ["| file | 0.6 s | 3 s | k_e x0.8 | k_e x1.2 | 1 sample delay | holds 0.1 N (3 s, k_e x0.8, x1.2) |",
             "|---|---|---|---|---|---|---|"]
    for f, v in results.items():
        rows = {r["condition"]: r for r in v["rows"]}
        first = rows["as given"]
        win = first["max_abs_ef_window"]
        lines.append(f"| `{f}` | {win:.4f} | " if win is not None else f"| `{f}` | - | ")
        lines[-1] += " | ".join(cell(rows.get(c)) for c in COLUMNS) + f" | {'yes' if verdict(v) else 'no'} |"
    return "\n".join(lines)


#: cases where no gains reach 0.1 N at 1 ms (docs/tuning.md, "Where no gains reach 0.1 N"): kept as they are
NEVER = ("4.2.2_case2_f65", "4.2.3_case3", "4.4_robust4_nb3")


def verdict(v) -> bool:
    """Holds: complete and < 0.1 N over the whole horizon as given and at k_e x0.8 and x1.2."""
    rows = {r["condition"]: r for r in v["rows"]}
    need = [rows.get(c) for c in COLUMNS[:3]]
    return all(r is not None and r["status"] == "complete" and r["max_abs_ef"] is not None
               and r["max_abs_ef"] < T.HOLD_LIMIT for r in need)


def annotate(path: Path, v, hold: float) -> None:
    """Record in the file (TOML comments after its leading ones) the horizon and perturbations it was
    checked against and its figures; a set that does not hold says so in its description too."""
    rows = {r["condition"]: r for r in v["rows"]}
    first = rows["as given"]
    ok = verdict(v)
    name = path.stem
    fig = "; ".join(f"{c}: {cell(rows.get(c))}" for c in COLUMNS)
    lines = [f"# hold check (scripts/check_hold.py, issue 21): max |e_f| [N] over t in [{first['t_eval']:g}, "
             f"{first['horizon_end']:g}] s (window {first['t_eval']:g}-{first['window_end']:g} s: "
             f"{cell(dict(first, max_abs_ef=first['max_abs_ef_window']))}),",
             f"# every term of k_e(t) x0.8 / x1.2, one sample of force-sensor delay: {fig}.",
             "# verdict: " + ("holds 0.1 N to the horizon and at k_e x0.8 / x1.2." if ok else
                              ("does not reach 0.1 N at 1 ms (docs/tuning.md, where no gains reach 0.1 N)."
                               if name in NEVER else "DOES NOT HOLD 0.1 N past its window or at k_e x0.8 / x1.2: "
                               "not a result (docs/tuning.md)."))]
    text = path.read_text().splitlines()
    text = [t for t in text if not t.startswith(("# hold check", "# every term of k_e(t)", "# verdict: "))]
    k = 0
    while k < len(text) and text[k].startswith("#"):
        k += 1
    out = text[:k] + lines + text[k:]
    mark = " [does not hold past 0.6 s or at k_e x0.8 / x1.2: docs/tuning.md]"
    for i, t in enumerate(out):
        if t.startswith("description = "):
            body = t.replace(mark, "")
            if not ok and name not in NEVER:
                body = body[:-1] + mark + '"'
            out[i] = body
    path.write_text("\n".join(out) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="+", type=Path)
    ap.add_argument("--hold", type=float, default=3.0)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--scheduler", default="inline")
    ap.add_argument("--annotate", action="store_true", help="write the figures into each file (TOML comments)")
    a = ap.parse_args(argv)
    files = []
    for p in a.paths:
        files += sorted(p.glob("*.toml")) if p.is_dir() else [p]
    files = [f.resolve() for f in files]
    with Engine(jobs=1, scheduler=a.scheduler) as engine:
        res = check(files, a.hold, engine)
    if a.out:
        a.out.write_text(json.dumps({"hold": a.hold, "perturb": PERTURB, "files": res}, indent=1) + "\n")
    if a.annotate:
        for f, v in res.items():
            annotate(ROOT / f, v, a.hold)
    print(table(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
