"""What `stable` means (bounded and plausible) and `--strict` (issue 23, item 2).

The three runs the issue found reported "complete, stable yes" and exit status 0: a plant with
every contract name and the physics of a first-order lag, a wrong sign of f_e, and k_f = 10.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.engine.master import implausible, run_scenario
from fatcosim.engine.results import compute_metrics
from fatcosim.scenario.schema import ScenarioError, load_scenario

HERE = Path(__file__).resolve().parent
KE40K = "scenarios/paper/4.1_ke40k.toml"
FLIPPED = 'plant.variables.f_e={name="f_e", factor=-1.0}'


def _metrics(**kw):
    m = {"max_abs_ef": None, "max_abs_fd": None, "t_eval": 0.15, "warnings": []}
    m.update(kw)
    return m


def test_implausible_by_hand():
    assert implausible(_metrics(max_abs_ef=0.092, max_abs_fd=25.0)) is None
    assert implausible(_metrics(max_abs_ef=24.99, max_abs_fd=25.0)) is None
    # within FORCE_EPS (1e-6 N) of f_d: no measurable force (the impostor's lag decays to 6e-14 N)
    assert implausible(_metrics(max_abs_ef=25.0 - 6e-14, max_abs_fd=25.0)) is not None
    assert implausible(_metrics(max_abs_ef=25.0 - 2e-6, max_abs_fd=25.0)) is None
    assert implausible(_metrics(max_abs_ef=25.0, max_abs_fd=25.0)).startswith(
        "implausible: max |e_f| = 25 N over t >= 0.15 s is as large as the largest desired force there (25 N)")
    assert implausible(_metrics(max_abs_ef=None, max_abs_fd=25.0)).startswith(
        "implausible: no contact at t >= 0.15 s, although f_d asks for up to 25 N")
    # no desired force in the window: nothing to compare with
    assert implausible(_metrics(max_abs_ef=3.0, max_abs_fd=0.0)) is None
    assert implausible(_metrics(max_abs_ef=None, max_abs_fd=None)) is None
    assert implausible(_metrics(warnings=["no contact in the whole run (f_e never rose above 0), ..."])
                       ).startswith("implausible: no contact in the whole run")


def test_max_abs_fd_is_the_largest_desired_force_in_the_window(plant_fmu):
    r = run_scenario(load_scenario(KE40K), fmu=plant_fmu)
    assert r.metrics["max_abs_fd"] == 25.0  # the 4.1 plateau
    assert compute_metrics(r.columns, 0.15)["max_abs_fd"] == r.metrics["max_abs_fd"]
    assert r.metrics["stable"] and r.metrics["status"] == "complete"


def _run_cli(tmp_path, *args):
    out = tmp_path / "out"
    rc = main(["run", KE40K, "--out", str(out), "--no-plots", "--quiet", *args])
    return rc, json.loads((out / "4.1_ke40k" / "metrics.json").read_text())


def test_kf_10_is_not_stable(tmp_path):
    rc, m = _run_cli(tmp_path, "--set", "controller.k_f=10")
    assert rc == 1 and m["status"] == "complete" and m["stable"] is False
    assert m["max_abs_ef"] > 100.0  # 139 N against f_d's 25 N
    assert m["reason"].startswith(f"implausible: max |e_f| = {m['max_abs_ef']:.4g} N")


def test_flipped_sign_is_not_stable_and_strict_fails_it(tmp_path):
    rc, m = _run_cli(tmp_path, "--set", FLIPPED)
    assert rc == 1 and m["status"] == "complete" and not m["stable"]
    assert m["reason"].startswith("implausible: no contact in the whole run")
    rc, m = _run_cli(tmp_path, "--set", FLIPPED, "--strict")
    assert rc == 1 and m["status"] == "failed" and not m["stable"]
    assert m["reason"] == "--strict: " + m["warnings"][0] and "f_e was negative" in m["reason"]


def test_strict_keeps_a_clean_run_clean(tmp_path):
    rc, m = _run_cli(tmp_path, "--strict")
    assert rc == 0 and m["status"] == "complete" and m["stable"] and m["warnings"] == []
    assert m["max_abs_ef"] == pytest.approx(0.0920, abs=5e-5)


def test_strict_in_the_scenario_file(tmp_path):
    s = load_scenario(KE40K, ["run.strict=true", FLIPPED])
    assert s.run.strict is True
    with pytest.raises(ScenarioError, match=r"4.1_ke40k.toml: run.strict: must be true or false, got \"yes\""):
        load_scenario(KE40K, ['run.strict="yes"'])


@pytest.fixture(scope="module")
def impostor(tmp_path_factory):
    pytest.importorskip("pythonfmu")
    sys.path.insert(0, str(HERE))
    import pythonfmu_plant
    return pythonfmu_plant.build(pythonfmu_plant.IMPOSTOR_SCRIPT, tmp_path_factory.mktemp("impostor"))


def test_first_order_lag_impostor_is_not_stable(impostor, tmp_path):
    """Every contract name, no finger: it runs to the end, and the force drops to 0 in the window
    while f_d asks for 25 N."""
    rc, m = _run_cli(tmp_path, "--set", f"plant.fmu={impostor}")
    assert m["status"] == "complete" and not m["stable"] and rc == 1
    assert m["max_abs_fd"] == 25.0 and m["max_abs_ef"] == pytest.approx(25.0, abs=1e-9)
    assert m["reason"].startswith("implausible: max |e_f|")
