"""Start-up cost (issue 24): what `fatcosim run` no longer does twice or at all."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
S40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"


def test_parsing_run_imports_no_numpy():
    code = ("import sys; from fatcosim.cli import build_parser; "
            "a = build_parser('run').parse_args(['run', 'x.toml', '--no-plots']); "
            "print(int('numpy' in sys.modules), a.no_plots)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["0", "True"]


def test_the_other_commands_keep_their_help_and_defaults():
    from fatcosim.cli import build_parser
    from fatcosim.studies.compare import IMAGE_TOL
    from fatcosim.studies.baselines import STUDY

    c = build_parser("compare").parse_args(["compare", "a", "b"])
    assert c.image_tol == IMAGE_TOL
    full = build_parser()
    sub = next(a for a in full._actions if a.__class__.__name__ == "_SubParsersAction")
    text = sub.choices["baselines"].format_help()
    assert all(b.name in text for b in STUDY)
    from fatcosim.cli import _wrap_all
    only = build_parser("baselines")  # main wraps it when a help text is printed
    _wrap_all(only)
    assert text == next(a for a in only._actions
                        if a.__class__.__name__ == "_SubParsersAction").choices["baselines"].format_help()


def test_the_model_description_is_read_once_per_process(plant_fmu, monkeypatch):
    """The parent's check and a run's plant share one read of modelDescription.xml."""
    import fatcosim.plant.opening as fmu
    from fatcosim.engine.batch import check_plants
    from fatcosim.engine.master import open_plant
    from fatcosim.scenario.schema import load_scenario

    calls = []
    real = fmu.read_model_description
    monkeypatch.setattr(fmu, "read_model_description", lambda *a, **k: calls.append(a) or real(*a, **k))
    monkeypatch.setattr(fmu, "_DESCRIPTIONS", {})
    s = load_scenario(S40K, [f"plant.fmu='{plant_fmu}'"])
    assert check_plants([s], [plant_fmu]) is None
    open_plant(s, plant_fmu).close()
    assert len(calls) == 1
