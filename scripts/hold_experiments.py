"""The experiments of docs/tuning.md, "Why the per-case sets diverge after the window" (issue 21).

    nice python scripts/hold_experiments.py      # writes scenarios/tuned/hold_experiments.json

Every experiment changes one thing of Case 1's window-only tuned set (the one that diverges at
0.741 s; scenarios/tuned/params/4.2.1_case1.toml before issue 21, kept here as WINDOW_ONLY) and
runs it to 3 s on the inline engine. Then the two loose ends: Case 3 with finely rounded wall
corners, and 4.4 with the robust term at h = 0.2 ms and last-bit changes.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "scripts"))

from fatcosim.engine.tasks import Engine, RunSpec  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402
from fatcosim.studies.tune import hold_metrics  # noqa: E402
from tuning_experiments import toml_table  # noqa: E402

PAPER, TUNED = ROOT / "scenarios" / "paper", ROOT / "scenarios" / "tuned"
#: Case 1's set tuned on the 0.6 s window alone (the campaign before issue 21): diverges at 0.741 s
WINDOW_ONLY = {"controller.K[0]": 20.548402108627812, "controller.K1[0]": 0.0010308607718481526,
               "controller.K2[0]": 0.0044764850661111145, "controller.K3[0]": 10.427636172046338,
               "controller.k_f": 119.82180600602304, "controller.adaptation.Q1": 0.13360417538771524,
               "controller.adaptation.Q2": 29.703893156022545, "controller.adaptation.Q3": 3.8423842009644993,
               "controller.adaptation.Q4": 28.772472307927977, "controller.basis_period": 3.4467770352415408,
               "controller.adaptation.Q6v": 12.135352992785068, "controller.adaptation.Q7v": 29.880415001589466}
BASE = [f"{k}={v!r}" for k, v in WINDOW_ONLY.items()]
CASE1 = PAPER / "4.2.1_case1.toml"


def runs(items, T=3.0, path=CASE1, base=BASE, keep=True):
    specs = [RunSpec(load_scenario(path, base + sets + [f"run.stop_time={T!r}"]), label, keep) for label, sets in items]
    with Engine(scheduler="inline") as e:
        return {o.label: o for o in e.run_many(specs)}


def brief(o, T=3.0):
    d = {"status": o.status, "t_fail": o.metrics.get("t_fail"), "max_abs_ef": o.metrics.get("max_abs_ef")}
    if o.columns is not None and o.status == "complete" and T > 0.6:
        h = hold_metrics(o.columns, 0.15, 0.6, T)
        d.update(max_abs_ef_window=h["max_abs_ef_window"], growth_ef=h["growth_ef"], growth_w=h["growth_w"])
    return d


def fine_corners(table, w, dt=1e-3):
    """Each corner of a piecewise-linear table replaced by the parabolic blend of half-width w
    (the slope changing linearly across it), sampled every dt."""
    pts = [tuple(r) for r in table]
    out = []
    for i, (t, v) in enumerate(pts):
        s0 = 0.0 if i == 0 else (v - pts[i - 1][1]) / (t - pts[i - 1][0])
        s1 = 0.0 if i == len(pts) - 1 else (pts[i + 1][1] - v) / (pts[i + 1][0] - t)
        for k in range(int(round(2 * w / dt)) + 1):
            x = t - w + k * dt
            out.append([round(x, 9), v + s0 * (x - t) + (s1 - s0) * (x - t + w) ** 2 / (4 * w)])
    return out


def main() -> int:
    res: dict = {}
    q = lambda a, b: [f"controller.adaptation.Q2={a!r}", f"controller.adaptation.Q4={b!r}"]  # noqa: E731
    # 1. Q2 and Q4 enter only as their sum (docs/equations.md §6, the one Fourier-kernel integrator)
    pairs = [(10.0, 15.0), (15.0, 10.0), (29.703893156022545, 28.772472307927977), (29.7, 25.0), (25.0, 28.77),
             (25.0, 25.0), (29.7, 20.0), (20.0, 28.77), (10.0, 10.0)]
    out = runs([(f"Q2={a:g}, Q4={b:g}", q(a, b)) for a, b in pairs])
    res["Q2+Q4"] = {k: dict(brief(o), sum=a + b) for (k, o), (a, b) in zip(out.items(), pairs)}
    # the same pairs to a 1.2 s hold: is the growth visible early?
    out = runs([(f"Q2={a:g}, Q4={b:g}", q(a, b)) for a, b in pairs], T=1.2)
    res["Q2+Q4, hold to 1.2 s"] = {k: brief(o, 1.2) for k, o in out.items()}
    # 2. T_F alone
    out = runs([(f"T_F={t:g}", [f"controller.basis_period={t!r}"]) for t in (1.2, 2.0, 3.4467770352415408, 6.0, 12.0)])
    res["T_F"] = {k: brief(o) for k, o in out.items()}
    # 3. the wall's stiffness alone; its phase alone
    ke = lambda v: ["environment.k_e.amplitude=0.0", f"environment.k_e.offset={v!r}"]  # noqa: E731
    out = runs([("k_e(t) as given", []), ("k_e = 15000", ke(15000.0)), ("k_e = 25000", ke(25000.0)),
                ("k_e = 35000", ke(35000.0)), ("k_e phase +0.25 s", ["environment.k_e.phase=0.3333"]),
                ("k_e = 35000, Q2+Q4 = 48.77", ke(35000.0) + q(20.0, 28.77))])
    res["k_e"] = {k: brief(o) for k, o in out.items()}
    # 4. the control period alone (a margin of the sampled loop shrinks with h)
    out = runs([("h = 1 ms", []), ("h = 0.5 ms", ["run.step=0.0005"]), ("h = 0.25 ms", ["run.step=0.00025"]),
                ("k_e = 35000, h = 0.5 ms", ke(35000.0) + ["run.step=0.0005"])])
    res["h"] = {k: brief(o) for k, o in out.items()}
    c = out["h = 1 ms"].columns
    t, e = c["time"], c["e_f"]
    s = (t >= 0.700) & (t <= 0.735) & np.isfinite(e)
    x = e[s] - e[s].mean()
    crossings = int(np.sum(np.diff(np.sign(x)) != 0))
    res["unstable mode"] = {"zero crossings of e_f in 0.700-0.735 s": crossings,
                            "frequency_hz": crossings / 2 / 0.035,
                            "max |e_f| per 0.1 s": {f"{a:.1f}-{a + 0.1:.1f}": float(np.nanmax(np.abs(e[(t >= a) & (t < a + 0.1)])))
                                                   for a in (0.2, 0.3, 0.4, 0.5, 0.6)},
                            "max ||W|| per 0.1 s": {f"{a:.1f}-{a + 0.1:.1f}": float(np.nanmax(c["w_norm"][(t >= a) & (t < a + 0.1)]))
                                                   for a in (0.2, 0.3, 0.4, 0.5, 0.6)}}
    # 5. loose ends: Case 3 with finely rounded corners; 4.4 at 0.2 ms and last-bit changes
    f3 = TUNED / "4.2.3_case3.toml"
    b3 = load_scenario(f3)
    k3, x3 = ([list(r) for r in p.table] for p in (b3.environment.k_e, b3.environment.x_e))
    items = [("as is", [])] + [(f"corners {w:g} s ({len(fine_corners(k3, w))} + {len(fine_corners(x3, w))} rows)",
                                [f"environment.k_e.table={toml_table(fine_corners(k3, w))}",
                                 f"environment.x_e.table={toml_table(fine_corners(x3, w))}"]) for w in (0.005, 0.01, 0.02)]
    res["case3 fine corners"] = {k: brief(o, 0.6) for k, o in runs(items, 0.6, f3, [], False).items()}
    f44 = TUNED / "4.4_robust4_nb3.toml"
    b44 = load_scenario(f44)
    items = [(f"h={h!r}", [f"run.step={h!r}"]) for h in (1e-3, 2e-4, 1e-4)]
    items += [("h=0.0002, k_f x (1 + 1e-12)", ["run.step=0.0002", f"controller.k_f={b44.controller.k_f * (1 + 1e-12)!r}"]),
              ("h=0.0002, k'_e x (1 + 1e-12)", ["run.step=0.0002",
                                                f"controller.k_e_guess={b44.controller.k_e_guess * (1 + 1e-12)!r}"]),
              ("h=0.0002, delta x (1 + 1e-12)", ["run.step=0.0002",
                                                 f"controller.robust.delta={b44.controller.robust.delta * (1 + 1e-12)!r}"])]
    res["4.4 at 0.2 ms"] = {k: brief(o, 0.6) for k, o in runs(items, 0.6, f44, [], False).items()}
    (TUNED / "hold_experiments.json").write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
