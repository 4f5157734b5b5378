"""Experiments behind docs/reproduction.md: our figures against docs/equations.md §7 (independent implementation).

1. Every 1 ms case agrees with §7 to the digits §7 quotes (the figures are taken on the 1 ms control
   samples, as ours are).
2. The figures §7 gave before its correction (1.052 / 0.162, 1.103, 0.050 / 0.026, 0.233, 10.5) are the
   same runs sampled on the plant's 0.1 ms grid from its first sample after t_eval. The experiment
   changes only the sampling of the metric: the controller still runs every 1 ms with its torques
   held, the plant is stepped in ten 0.1 ms pieces (one RK4 step each, the same steps as one 1 ms
   doStep), and e_f = f_e - f_d is recorded at every piece.
3. The slope convention of f_d at its kinks is a real sensitivity (documented), but not the cause of
   any difference: §7 takes the right-hand slope, as we do, and the left-hand one moves the figures
   away from §7.
"""
import bisect
import dataclasses
import decimal
import math
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine.master import make_controller, run_scenario
from fatcosim.plant.fmu import FMUPlant
from fatcosim.scenario import profiles
from fatcosim.plant.environment import env_parameters
from fatcosim.scenario.schema import load_scenario

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper"
WITH_FIGURES = sorted(p.stem for p in PAPER.glob("*.toml") if load_scenario(p).expected_max_abs_ef is not None)


def quoted_tol(figure: float) -> float:
    """Half a unit in the last digit of a figure as §7 quotes it (1.0505 -> 5e-5, 9.01 -> 5e-3)."""
    digits = -decimal.Decimal(repr(figure)).normalize().as_tuple().exponent
    return 0.5 * 10.0 ** -max(digits, 0) + 1e-9


def quoted(s, key):
    """The tolerance of a §7 comparison: the file's expected_tol, else the rounding of the figure."""
    return s.expected.get("expected_tol") or quoted_tol(getattr(s, key))


@pytest.fixture(scope="module")
def runs(plant_fmu):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = run_scenario(load_scenario(PAPER / f"{name}.toml"), fmu=plant_fmu).metrics
        return cache[name]
    return get


@pytest.mark.parametrize("name", WITH_FIGURES)
def test_one_ms_figures_agree_with_the_independent_ones_to_the_quoted_digits(name, runs):
    s = load_scenario(PAPER / f"{name}.toml")
    m = runs(name)
    assert m["stable"]
    assert m["max_abs_ef"] == pytest.approx(s.expected_max_abs_ef, abs=quoted(s, "expected_max_abs_ef"))
    if s.expected_rms_ef is not None:
        assert m["rms_ef"] == pytest.approx(s.expected_rms_ef, abs=quoted(s, "expected_rms_ef"))


def test_quoted_tol():
    # (a trailing zero is lost in the float: 0.0920 counts as 0.092, the looser side)
    assert quoted_tol(0.1652) == pytest.approx(5e-5, abs=2e-9) and quoted_tol(9.01) == pytest.approx(5e-3)
    assert quoted_tol(0.092) == pytest.approx(5e-4, abs=2e-9) and quoted_tol(1.0505) == pytest.approx(5e-5, abs=2e-9)


# --------------------------------------------------------------------------- the metric grid


def fine_grid_run(scenario, fmu, sub: int = 10):
    """The scenario with its controller at run.step and the plant stepped in ``sub`` pieces.

    Returns (k, e_f, contact) at every piece, k counting pieces from t0 (t = t0 + k step/sub).
    """
    run = scenario.run
    h, N = run.step, run.n_steps
    ctl = make_controller(scenario)
    pc = scenario.plant
    plant = FMUPlant(fmu, pc.parameters, variables=pc.variables, parameter_names=pc.parameter_names,
                     environment=env_parameters(scenario))
    fd = scenario.references.f_d
    k, e_f, contact = [], [], []
    try:
        y = plant.initialize(run.start_time, run.start_time + N * h)
        for n in range(N + 1):
            t = run.start_time + n * h
            tau1, tau2 = ctl.step(t, y[:])
            k.append(n * sub)
            e_f.append(ctl.e_f)
            contact.append(ctl.contact)
            if n == N:
                break
            for j in range(sub):
                y = plant.step(t + j * h / sub, h / sub, tau1, tau2)
                if j < sub - 1:
                    tj = t + (j + 1) * h / sub
                    k.append(n * sub + j + 1)
                    e_f.append(y[8] - fd.value(tj) if ctl.contact else 0.0)
                    contact.append(ctl.contact)
    finally:
        plant.close()
    return np.array(k), np.array(e_f), np.array(contact)


def _figures(e_f, window):
    return float(np.max(np.abs(e_f[window]))), math.sqrt(float(np.mean(e_f[window] ** 2)))


# §7 before its correction (docs/equations.md history; docs/reproduction.md): max, RMS or None.
OLD_FIGURES = {"4.1_ke10k": (1.052, 0.162), "4.2.2_case2_f65": (1.103, None), "4.2.4_case4": (0.050, 0.026),
               "4.3_robust3_nb3": (0.233, None), "4.4_robust4_nb3": (10.5, None)}


@pytest.mark.parametrize("name", sorted(OLD_FIGURES))
def test_old_independent_figures_are_the_same_runs_on_the_plants_grid(name, plant_fmu, runs):
    s = load_scenario(PAPER / f"{name}.toml")
    k, e_f, contact = fine_grid_run(s, plant_fmu)
    first = round(s.run.t_eval / s.run.step) * 10
    # on the control samples the sub-stepped plant gives our run (the experiment changes only the grid)
    on_samples = contact & (k >= first) & (k % 10 == 0)
    m = runs(name)
    # (the chattering 4.4 run is sensitive to the last bit: the sub-stepped plant rounds its time
    # differently, and the RMS of the limit cycle moves by about 0.01 N; the other runs agree to 1e-9 N)
    same = 0.02 if name == "4.4_robust4_nb3" else 1e-9
    mx_s, rms_s = _figures(e_f, on_samples)
    assert mx_s == pytest.approx(m["max_abs_ef"], abs=1e-9)
    assert rms_s == pytest.approx(m["rms_ef"], abs=same)
    # on the 0.1 ms grid, from its first sample after t_eval, they are §7's old figures
    mx, rms = _figures(e_f, contact & (k > first))
    old_max, old_rms = OLD_FIGURES[name]
    assert mx == pytest.approx(old_max, abs=quoted_tol(old_max))
    if old_rms is not None:
        assert rms == pytest.approx(old_rms, abs=quoted_tol(old_rms))


def test_corrected_section_7_quotes_the_plant_grid_figures(plant_fmu):
    """§7 now says: on the 0.1 ms grid, 4.1 k_e = 10000 gives 1.0522 / 0.1618 and 4.4 chatters at 10.5 N."""
    s = load_scenario(PAPER / "4.1_ke10k.toml")
    k, e_f, contact = fine_grid_run(s, plant_fmu)
    mx, rms = _figures(e_f, contact & (k > 1500))
    assert (mx, rms) == (pytest.approx(1.0522, abs=5e-5), pytest.approx(0.1618, abs=5e-5))
    # including the sample at t_eval itself moves only the RMS (the max is at 0.1522 s)
    mx0, rms0 = _figures(e_f, contact & (k >= 1500))
    assert mx0 == mx and abs(rms0 - rms) > 5e-4


# --------------------------------------------------------------------------- the kink slope: a sensitivity


def _left_segment(self, t):
    """Table value, slope and curvature with the slope of the segment *ending* at a breakpoint
    (left derivative); the paper's f_d tables are linear."""
    tab = self.table
    if not tab:
        return 0.0, 0.0, 0.0
    if t <= tab[0][0]:
        return tab[0][1], 0.0, 0.0
    if t > tab[-1][0]:
        return tab[-1][1], 0.0, 0.0
    i = bisect.bisect_left(self._times, t)
    (t0, v0), (t1, v1) = tab[i - 1], tab[i]
    slope = (v1 - v0) / (t1 - t0)
    return v0 + slope * (t - t0), slope, 0.0


class _LeftSlope(profiles.Profile):
    """A Profile with the left-hand slope at its breakpoints (another class: the fast
    controller evaluates it in Python, by its own eval)."""

    _segment = _left_segment


def _left_slopes(s):
    """Scenario ``s`` with every reference that is a Profile (y_d, f_d; x_d is a Quintic) taking
    the left-hand slope."""
    def left(p):
        if type(p) is not profiles.Profile:
            return p
        return _LeftSlope(**{f.name: getattr(p, f.name) for f in dataclasses.fields(p) if f.init})
    r = s.references
    refs = dataclasses.replace(r, x_d=left(r.x_d), y_d=left(r.y_d), f_d=left(r.f_d))
    assert refs.f_d.value(0.08) == r.f_d.value(0.08)  # the same values: only slopes differ
    return dataclasses.replace(s, references=refs)


@pytest.mark.parametrize("name", ["4.1_ke10k", "4.2.2_case2_f65", "4.2.4_case4", "4.3_robust3_nb3"])
def test_kink_slope_is_a_sensitivity_not_the_cause(name, plant_fmu, runs):
    """The f_d tables have kinks exactly on control samples (0.08, 0.13 s, ...); the slope fd_dot
    takes there enters Omega5 = -(b_d fd_dot + k_d f_d)/k'_e for one sample. Ours (and §7's) is the
    right-hand slope. The left-hand one moves these maxima by 3e-3 to 7e-2 N, away from §7."""
    s = load_scenario(PAPER / f"{name}.toml")
    right = runs(name)
    left = run_scenario(_left_slopes(s), fmu=plant_fmu).metrics
    tol = quoted_tol(s.expected_max_abs_ef)
    assert abs(right["max_abs_ef"] - s.expected_max_abs_ef) <= tol
    assert abs(left["max_abs_ef"] - s.expected_max_abs_ef) > 3e-3 > 10 * tol


def test_cases_without_kinks_in_the_window_do_not_care(runs, plant_fmu):
    """4.1_ke40k's maximum (at 0.40 s, far from any kink) is the same under both conventions."""
    right = runs("4.1_ke40k")
    left = run_scenario(_left_slopes(load_scenario(PAPER / "4.1_ke40k.toml")), fmu=plant_fmu).metrics
    assert left["max_abs_ef"] == pytest.approx(right["max_abs_ef"], abs=1e-4)
