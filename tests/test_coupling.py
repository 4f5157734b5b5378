"""run.coupling: "sequential" (the default, the loop as it was) and "jacobi" (the controller at
t_n sees the plant's outputs at t_(n-1); at t_0 the first ones), in both loops, and against a
Jacobi loop over the same plant FMU driven by fmpy directly (tests/jacobi_loop.py)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine.master import run_scenario
from jacobi_loop import fmpy_jacobi
from fatcosim.scenario.schema import ScenarioError, load_scenario, scenario_from_dict, scenario_to_dict

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"


def _with(s, coupling):
    return dataclasses.replace(s, run=dataclasses.replace(s.run, coupling=coupling))


@pytest.fixture(scope="module")
def case(plant_fmu):
    s = load_scenario(CASE)
    return dataclasses.replace(s, plant=dataclasses.replace(s.plant, fmu=str(plant_fmu)))


def test_coupling_parsed_validated_and_round_tripped():
    s = load_scenario(CASE)
    assert s.run.coupling == "sequential"
    assert "coupling" not in scenario_to_dict(s)["run"]  # the default file is unchanged
    j = load_scenario(CASE, ["run.coupling=jacobi"])
    assert j.run.coupling == "jacobi"
    assert scenario_from_dict(scenario_to_dict(j)) == j
    with pytest.raises(ScenarioError, match=r"run\.coupling.*'sequential', 'jacobi'.*'gauss'"):
        load_scenario(CASE, ["run.coupling=gauss"])


def test_sequential_is_the_default_loop_bit_for_bit(case):
    a = run_scenario(case)
    b = run_scenario(_with(case, "sequential"))
    for k in a.columns:
        np.testing.assert_array_equal(a.columns[k], b.columns[k])


@pytest.mark.parametrize("loop", ["auto", "python"])
def test_jacobi_equals_a_jacobi_loop_over_fmpy(case, loop):
    """The hand-built loop: a Jacobi master steps the plant over [t_n, t_n+1] with the torques
    the controller computed at t_n from y(t_(n-1)) (y(t_0) at n = 0), the kernel the same
    `make_controller` builds. Both evaluate the same double operations in the same order, so
    1e-12 N (some 40 ulp of 25 N) only allows for nothing but a different evaluation order."""
    s = _with(case, "jacobi")
    res = run_scenario(s, loop=loop)
    assert res.metrics["loop"] == ("c" if loop == "auto" else "python")
    assert res.metrics["status"] == "complete"
    h = s.run.step
    taus: list = []
    f_e = fmpy_jacobi(s, lambda n: (n * h, (n + 1) * h - n * h), taus)

    np.testing.assert_allclose(res.columns["f_e"], f_e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.columns["tau1"], [t[0] for t in taus], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.columns["tau2"], [t[1] for t in taus], rtol=0, atol=1e-12)
    # and it is another loop: one sample of delay in q, dq and f_e changes the force
    seq = run_scenario(case)
    assert np.max(np.abs(np.asarray(seq.columns["f_e"]) - np.asarray(f_e))) > 1e-3


def test_jacobi_c_loop_equals_python_loop_bit_for_bit(case):
    s = _with(case, "jacobi")
    a, b = run_scenario(s), run_scenario(s, loop="python")
    assert (a.metrics["loop"], b.metrics["loop"]) == ("c", "python")
    for k in a.columns:
        np.testing.assert_array_equal(a.columns[k], b.columns[k], err_msg=k)
