"""The paper's gains at 1 us are the continuous-time behaviour of the equations as written, for either T_F.

An independent computation (tests/ideal_loop.py: the contact-phase ODE with the target impedance
achieved exactly, scipy LSODA, no plant and no inner loop) must give the figures of the full
co-simulation at 1 us, with T_F = 2 s (scenarios/paper-gains/) and with T_F = 1 s
(scenarios/paper-gains-TF1/, the T_F of docs/equations.md §7's paper-gain column). Both agree with §7
only at its T_F: the force error depends on T_F (docs/reproduction.md).
"""
import math
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine.master import run_scenario
from fatcosim.scenario.schema import load_scenario
from ideal_loop import ideal_contact_loop

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
CASES = [(folder, name) for folder in ("paper-gains", "paper-gains-TF1") for name in ("4.1_ke40k", "4.2.1_case1")]


def _figures(t, e_f, t_eval=0.15):
    w = t >= t_eval - 5e-10
    return float(np.max(np.abs(e_f[w]))), math.sqrt(float(np.mean(e_f[w] ** 2)))


@pytest.fixture(scope="module")
def cosim(plant_fmu):
    cache = {}

    def get(folder, name):
        if (folder, name) not in cache:
            s = load_scenario(SCENARIOS / folder / f"{name}.toml")
            cache[folder, name] = s, run_scenario(s, fmu=plant_fmu).metrics
        return cache[folder, name]
    return get


@pytest.mark.slow
@pytest.mark.parametrize("folder, name", CASES)
def test_cosimulation_at_1us_equals_the_ideal_impedance_loop(folder, name, cosim):
    s, m = cosim(folder, name)
    assert m["stable"]
    t, e_f = ideal_contact_loop(s, m["t_contact"])
    ideal_max, ideal_rms = _figures(t, e_f)
    # The inner loop (K + K3/dz = 11200 N s/m at 1 us) makes Z ~ 0 but not 0: 1e-3 N allows for
    # that lag (measured: 1e-4 N in these four); the two computations share no controller code.
    assert m["max_abs_ef"] == pytest.approx(ideal_max, abs=1e-3)
    assert m["rms_ef"] == pytest.approx(ideal_rms, abs=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["4.1_ke40k", "4.2.1_case1"])
def test_independent_paper_gain_figures_are_for_t_f_1s(name, cosim):
    """§7's paper-gain column, quoted to 4 decimals, is our T_F = 1 s run; T_F = 2 s is another run."""
    s1, m1 = cosim("paper-gains-TF1", name)
    s2, m2 = cosim("paper-gains", name)
    assert s1.controller.basis_period == 1.0 and s2.controller.basis_period == 2.0
    assert m1["max_abs_ef"] == pytest.approx(s1.expected_max_abs_ef, abs=5e-5)
    assert m1["rms_ef"] == pytest.approx(s1.expected_rms_ef, abs=5e-5)
    # the error depends on T_F: far more than the agreement above
    assert abs(m2["max_abs_ef"] - m1["max_abs_ef"]) > 0.02
    if s2.expected_max_abs_ef is not None:  # §7: "about 0.027 N with T_F = 2 s" for 4.1
        assert m2["max_abs_ef"] == pytest.approx(s2.expected_max_abs_ef, abs=5e-4)
