"""The tuning campaign of docs/tuning.md: every §4 paper case on its own, then one robust set.

    nice python scripts/tune_paper_cases.py [--budget 400] [--work tune-work] [--only NAME ...]

Runs ``fatcosim tune`` (through :func:`fatcosim.studies.tune.run_tune`) per file of
scenarios/paper/ and once over all of them, then writes scenarios/tuned/:
``<name>.toml`` (the case with its own tuned set), ``robust/<name>.toml`` (with the
robust set), ``params/<name>.toml`` and ``params/robust.toml`` (the overlays) and
``campaign.json`` (every number of the table in docs/tuning.md). The tuned files'
``expected_max_abs_ef`` / ``expected_rms_ef`` are the figures the tune measured.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from fatcosim.engine.tasks import Engine, RunSpec  # noqa: E402
from fatcosim.scenario.overlay import overlay_sets  # noqa: E402
from fatcosim.scenario.schema import dumps_toml, load_scenario, scenario_to_dict  # noqa: E402
from fatcosim.studies.report import collect_files  # noqa: E402
from fatcosim.studies.tune import run_tune  # noqa: E402

#: The search space (x elements of the gains: the y gains drive y tracking, which the
#: objective does not see; the control law itself is unchanged).
COMMON = ["controller.K[0]=0.5:40:log", "controller.K1[0]=0.001:1:log", "controller.K2[0]=0.001:1:log",
          "controller.K3[0]=0.5:70:log", "controller.k_f=3:1000:log",
          "controller.adaptation.Q1=0.1:3000:log", "controller.adaptation.Q2=0.001:30:log",
          "controller.adaptation.Q3=0.01:300:log", "controller.adaptation.Q4=0.001:30:log",
          "controller.basis_period=0.6:4:log"]
CONSTANT = ["controller.adaptation.Q6=0.001:30:log"]
VARYING = ["controller.adaptation.Q6v=0.001:30:log", "controller.adaptation.Q7v=0.001:30:log"]


def space(variants: set[str]) -> list[str]:
    out = list(COMMON)
    if "constant_stiffness" in variants:
        out += CONSTANT
    if "varying_stiffness" in variants:
        out += VARYING
    return out


def write_tuned(src: Path, overlay: Path, target: Path, metrics: dict, what: str) -> None:
    s = load_scenario(src, overlay_sets(overlay))
    d = scenario_to_dict(s)
    d["description"] = f"{s.description}; {what} (docs/tuning.md)"
    for k in ("expected_max_abs_ef", "expected_rms_ef"):
        d.pop(k, None)
    d = {**{k: d[k] for k in ("name", "description", "paper_claim")},
         "expected_max_abs_ef": round(metrics["max_abs_ef"], 4),
         "expected_rms_ef": round(metrics["rms_ef"], 4),
         **{k: v for k, v in d.items() if k not in ("name", "description", "paper_claim")}}
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(f"# {s.name} with {what}: written by scripts/tune_paper_cases.py from {src.relative_to(ROOT)}\n"
                      f"# and {overlay.relative_to(ROOT)}; expected_* = the figures the tune measured (docs/tuning.md).\n"
                      + dumps_toml(d))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budget", type=int, default=400)
    ap.add_argument("--robust-budget", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", type=Path, default=ROOT / "tune-work")
    ap.add_argument("--only", nargs="*", default=None, help="case names (default: all)")
    ap.add_argument("--skip-robust", action="store_true")
    ap.add_argument("--robust-name", default="robust", help="name of the robust set (params/NAME.toml, NAME/)")
    ap.add_argument("--robust-exclude", nargs="*", default=None, help="cases the robust set is not tuned on")
    ap.add_argument("--skip-cases", action="store_true")
    ap.add_argument("--skip-unseen", action="store_true")
    ap.add_argument("--collect", action="store_true",
                    help="do not tune: rebuild scenarios/tuned/ from the tune.json files already in --work")
    ap.add_argument("--table", action="store_true", help="only print the markdown table of campaign.json")
    a = ap.parse_args(argv)
    if a.table:
        print(markdown_table(json.loads((ROOT / "scenarios" / "tuned" / "campaign.json").read_text())))
        return 0
    files = collect_files([ROOT / "scenarios" / "paper"])
    tuned = ROOT / "scenarios" / "tuned"
    (tuned / "params").mkdir(parents=True, exist_ok=True)
    camp_path = tuned / "campaign.json"
    camp = json.loads(camp_path.read_text()) if camp_path.is_file() else {"cases": {}}
    camp.update(budget=a.budget, robust_budget=a.robust_budget, seed=a.seed, space_common=COMMON,
                space_constant=CONSTANT, space_varying=VARYING)
    for f in files:
        s = load_scenario(f)
        if a.skip_cases or (a.only and s.name not in a.only):
            continue
        out = a.work / s.name
        if not a.collect:
            rc = run_tune([f], out, params=space({s.controller.variant}), budget=a.budget, seed=a.seed, hold=0,
                          command=f"scripts/tune_paper_cases.py ({s.name})")
            if rc not in (0, 1):
                return rc
        t = json.loads((out / "tune.json").read_text())
        shutil.copyfile(out / "best.toml", tuned / "params" / f"{s.name}.toml")
        after = t["scenarios"][s.name]["after"]
        if after["status"] == "complete":
            write_tuned(f, tuned / "params" / f"{s.name}.toml", tuned / f"{s.name}.toml", after,
                        "its own tuned gain set")
        camp["cases"].setdefault(s.name, {}).update(
            file=str(f.relative_to(ROOT)), paper_claim=s.paper_claim,
            before=t["scenarios"][s.name]["before"], tuned=after, tuned_values=t["best"]["values"],
            evaluations=t["evaluations"], penalised=t["penalised"])
        camp_path.write_text(json.dumps(camp, indent=2) + "\n")
    if not a.skip_robust:
        label = a.robust_name
        rfiles = [f for f in files if load_scenario(f).name not in (a.robust_exclude or ())]
        out = a.work / label
        variants = {load_scenario(f).controller.variant for f in rfiles}
        if not a.collect:
            rc = run_tune(rfiles, out, params=space(variants), budget=a.robust_budget, seed=a.seed, hold=0,
                          command=f"scripts/tune_paper_cases.py ({label})")
            if rc not in (0, 1):
                return rc
        t = json.loads((out / "tune.json").read_text())
        shutil.copyfile(out / "best.toml", tuned / "params" / f"{label}.toml")
        camp[label] = {"values": t["best"]["values"], "value": t["best"]["value"],
                       "evaluations": t["evaluations"], "penalised": t["penalised"],
                       "cases": [load_scenario(f).name for f in rfiles]}
        # every case with this set, also those it was not tuned on
        sets = overlay_sets(tuned / "params" / f"{label}.toml")
        with Engine() as e:
            outs = {o.label: o for o in e.run_many(
                [RunSpec(load_scenario(f, sets), load_scenario(f).name, keep_samples=False) for f in files])}
        for f in files:
            s = load_scenario(f)
            o = outs[s.name]
            after = {k: o.metrics.get(k) for k in ("status", "reason", "max_abs_ef", "rms_ef", "max_abs_ef_contact",
                                                   "max_abs_ey", "t_max_abs_ef")}
            case = camp["cases"].setdefault(s.name, {})
            case.update({label: after, "file": str(f.relative_to(ROOT)), "paper_claim": s.paper_claim})
            if after["status"] == "complete":
                write_tuned(f, tuned / "params" / f"{label}.toml", tuned / label / f"{s.name}.toml", after,
                            f"the {label} tuned gain set" + (" (not tuned on this case)" if f not in rfiles else ""))
        camp_path.write_text(json.dumps(camp, indent=2) + "\n")
    if not a.skip_unseen:
        camp["unseen"] = check_unseen(tuned)
        camp_path.write_text(json.dumps(camp, indent=2) + "\n")
    return 0


def markdown_table(camp: dict) -> str:
    """The table of docs/tuning.md from campaign.json."""
    def f(m):
        if not m:
            return "-"
        if m.get("status") != "complete" or m.get("max_abs_ef") is None:
            return str(m.get("status"))
        return f"{m['max_abs_ef']:.4f}"

    def holds(m):
        return m is not None and m.get("status") == "complete" and m.get("max_abs_ef") is not None \
            and m["max_abs_ef"] < 0.1
    n_robust = len(camp.get("robust", {}).get("cases", ()))
    rows = [f"| case | paper's claim | 1 ms set | tuned per case | tuned robust ({n_robust} cases) | "
            "tuned robust (all 20) | < 0.1 N: 1 ms / per case / robust / robust all |",
            "|---|---|---|---|---|---|---|"]
    for name, c in camp["cases"].items():
        claim = (c.get("paper_claim") or "-").replace("|", "\\|")
        mark = "" if name in camp.get("robust", {}).get("cases", ()) else " (not tuned on)"
        yes = " / ".join("yes" if holds(c.get(k)) else "no" for k in ("before", "tuned", "robust", "robust_all"))
        rows.append(f"| `{name}` | {claim} | {f(c.get('before'))} | {f(c.get('tuned'))} | "
                    f"{f(c.get('robust'))}{mark} | {f(c.get('robust_all'))} | {yes} |")
    return "\n".join(rows)


#: The per-case set tried on the profiles the paper lacks: Case 1's (the same wall family and law).
UNSEEN_CASE = "4.2.1_case1"


def check_unseen(tuned: Path) -> dict:
    """max |e_f| of scenarios/tuned/unseen/*.toml with the 1 ms set, Case 1's tuned set and the robust set
    (and, for the stiffness step, from 0.35 s on as well: 50 ms after the step)."""
    from fatcosim.engine.tasks import Engine, RunSpec
    sets = {"1 ms set": [], f"tuned {UNSEEN_CASE}": overlay_sets(tuned / "params" / f"{UNSEEN_CASE}.toml")}
    for p in sorted((tuned / "params").glob("robust*.toml")):
        sets[f"tuned {p.stem}"] = overlay_sets(p)
    specs = []
    for f in sorted((tuned / "unseen").glob("*.toml")):
        for label, ss in sets.items():
            for t_eval in ((0.15, 0.35) if "step" in f.name else (0.15,)):
                s = load_scenario(f, ss + [f"run.t_eval={t_eval}"])
                specs.append(RunSpec(s, f"{s.name}|{label}|{t_eval}", keep_samples=t_eval == 0.15))
    out: dict = {}
    traces: dict = {}
    with Engine() as e:
        for o in e.run_many(specs):
            name, label, t_eval = o.label.split("|")
            out.setdefault(name, {}).setdefault(label, {})[f"t_eval={t_eval}"] = {
                k: o.metrics.get(k) for k in ("status", "max_abs_ef", "rms_ef", "max_abs_ey", "t_max_abs_ef")}
            if o.columns is not None:
                traces[(name, label)] = (o.status, o.columns)
    unseen_figure(traces, ROOT / "docs" / "tuning" / "unseen.png")
    return out


def unseen_figure(traces: dict, path: Path) -> None:
    """e_f of each unseen profile with the 1 ms set, Case 1's tuned set and the robust set."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    names = sorted({n for n, _ in traces})
    fig = Figure(figsize=(8, 2.6 * len(names)), layout="tight")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names):
        for i, label in enumerate(("1 ms set", f"tuned {UNSEEN_CASE}", "tuned robust")):
            if (name, label) not in traces:
                continue
            status, c = traces[(name, label)]
            ax.plot(c["time"], c["e_f"], color=f"C{i}", linewidth=1,
                    label=label + ("" if status == "complete" else f" ({status} at {c['time'][-1]:.3f} s)"))
        ax.axhspan(-0.1, 0.1, color="C2", alpha=0.15)
        ax.axvspan(0, 0.15, color="0.93")
        ax.set_ylim(-0.5, 0.5)
        ax.set_xlim(0.05, 0.6)
        ax.set_ylabel("e_f [N]")
        ax.set_title(name, fontsize="small")
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize="x-small", loc="upper right")
    axes[-1].set_xlabel("time [s] (e_f clipped to +-0.5 N; green band: |e_f| < 0.1 N)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)


if __name__ == "__main__":
    sys.exit(main())
