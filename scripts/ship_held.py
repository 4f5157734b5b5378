"""Write the sets tuned to hold (scripts/tune_hold_campaign.py) into scenarios/tuned/ (issue 21).

    python scripts/ship_held.py [--work /tmp/hold-work] NAME ...

For each NAME whose tune in --work ends with a verification that holds (tune.json, ``verify``):
``params/NAME.toml`` becomes the robust overlay (where the tune started) with the tune's best values,
``NAME.toml`` the paper file with that overlay (its expected_* rerun on the 0.6 s window), and
``campaign.json``'s case keeps the window-only set it replaces under ``tuned_window_only``.
A tune that does not hold is refused (nothing written).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "scripts"))

from fatcosim.engine.tasks import Engine, RunSpec  # noqa: E402
from fatcosim.scenario.overlay import overlay_sets, read_overlay, write_overlay  # noqa: E402
from fatcosim.scenario.schema import load_scenario  # noqa: E402
from tune_paper_cases import write_tuned  # noqa: E402

TUNED, PAPER = ROOT / "scenarios" / "tuned", ROOT / "scenarios" / "paper"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="+")
    ap.add_argument("--work", type=Path, default=Path("/tmp/hold-work"))
    a = ap.parse_args(argv)
    camp_path = TUNED / "campaign.json"
    camp = json.loads(camp_path.read_text())
    for name in a.names:
        t = json.loads((a.work / name / "tune.json").read_text())
        v = t["verify"]
        if not v["holds"]:
            print(f"{name}: the tune does not hold ({v['worst']}); not written")
            continue
        values = dict(read_overlay(TUNED / "params" / "robust.toml"))
        values.update(read_overlay(a.work / name / "best.toml"))
        overlay = TUNED / "params" / f"{name}.toml"
        write_overlay(overlay, values, [
            f"{name}: tuned to hold (issue 21): scripts/tune_hold_campaign.py --only {name}, from the robust set,",
            f"hold {t['config']['hold']} s, perturbations {', '.join(t['config']['perturb'])}; "
            f"{t['evaluations']} evaluation(s), worst over the hold and perturbations {t['best']['value']:.6g} N",
            "apply with: fatcosim run SCENARIO.toml --params THIS.toml"])
        s = load_scenario(PAPER / f"{name}.toml", overlay_sets(overlay))
        with Engine(scheduler="inline") as e:
            m = next(e.run_many([RunSpec(s, name, keep_samples=False)])).metrics
        write_tuned(PAPER / f"{name}.toml", overlay, TUNED / f"{name}.toml", m,
                    "its own gain set, tuned to hold to 3 s and at k_e x0.8 / x1.2")
        case = camp["cases"][name]
        if "tuned_window_only" not in case:
            case["tuned_window_only"] = {k: case.get(k) for k in ("tuned", "tuned_values", "evaluations", "penalised")}
        case["tuned"] = {k: m.get(k) for k in case["tuned_window_only"]["tuned"]}
        case["tuned_values"] = values
        case["evaluations"], case["penalised"] = t["evaluations"], t["penalised"]
        case["held_tune"] = {"command": t["command"], "hold": t["config"]["hold"], "perturb": t["config"]["perturb"],
                             "seed": t["config"]["seed"], "sigma0": t["config"]["sigma0"],
                             "budget": t["config"]["budget"], "objective_value": t["best"]["value"],
                             "verify": v}
        print(f"{name}: written (window {m['max_abs_ef']:.4f} N, worst held {v['worst']['max_abs_ef']:.4f} N)")
    camp_path.write_text(json.dumps(camp, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
