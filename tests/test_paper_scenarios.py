"""The paper's Sec. 4 cases as scenario files (scenarios/paper, scenarios/paper-gains, scenarios/paper-gains-TF1).

No simulation: every file loads, its profiles evaluate to the paper's formulas
(written out here independently of the files), and its gains and Q tables are the
ones of docs/equations.md §6 (1 ms set) or of the paper's (59) and per-case tables.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fatcosim.scenario.schema import Scenario, load_scenario

REPO = Path(__file__).resolve().parents[1]
ONE_MS = REPO / "scenarios" / "paper"
PAPER = REPO / "scenarios" / "paper-gains"
# the paper's gains with T_F = 1 s, the T_F of docs/equations.md §7's paper-gain column
PAPER_TF1 = REPO / "scenarios" / "paper-gains-TF1"

SWEEP = ("20", "50", "60", "80", "100", "120")
NAMES = (
    ["4.1_ke40k", "4.1_ke10k"]
    + [f"4.1.1_kg{k}k" for k in SWEEP]
    + ["4.2.1_case1", "4.2.2_case2_f64", "4.2.2_case2_f65", "4.2.3_case3", "4.2.4_case4",
       "4.3_robust3", "4.3_robust3_nb3", "4.3_norobust_nb3",
       "4.4_robust4_nb3", "4.4_norobust_nb3"]
)
PAPER_ONLY = ["4.1_ke40k_at_1ms"]
# our own cases, not in the paper, 1 ms gain set only (tests/test_sigma.py checks them)
OWN = ["4.x_sigma_nb3", "4.x_nosigma_nb3"]

ONE_MS_FILES = [ONE_MS / f"{n}.toml" for n in NAMES]
PAPER_FILES = [PAPER / f"{n}.toml" for n in NAMES + PAPER_ONLY]
TF1_FILES = [PAPER_TF1 / f"{n}.toml" for n in NAMES]
ALL_FILES = ONE_MS_FILES + PAPER_FILES + TF1_FILES

# Sample times: a fine grid over the run plus every breakpoint and a hair either side.
_BREAKS = [0.08, 0.10, 0.13, 0.15, 0.20, 0.22, 0.25, 0.30, 0.35, 0.40, 0.42, 0.45]
TIMES = np.unique(np.concatenate([
    np.linspace(0.0, 0.6, 1201),
    np.array(_BREAKS),
    np.array(_BREAKS) - 1e-7,
    np.array(_BREAKS) + 1e-7,
]))


def ids(paths):
    return [f"{p.parent.name}/{p.stem}" for p in paths]


# --------------------------------------------------------------------------- the paper's formulas


def xe_60(t):
    """(60) = (62)."""
    return 0.004 * math.sin(2 * math.pi * (t - 0.0833) / (2 / 3)) + 0.0375


def ke_61(t):
    return 25000 + 10000 * math.sin(2 * math.pi * (t - 0.0833) / 0.5)


def ke_66(t):
    """(66) with the slopes corrected (printed -30000 t + 8500 and 50000 t - 16500)."""
    if t <= 0.15:
        return 40000.0
    if t <= 0.25:
        return -3e5 * t + 8.5e4
    if t <= 0.35:
        return 10000.0
    if t <= 0.45:
        return 5e5 * t - 1.65e5
    return 60000.0


def xe_67(t):
    """(67) with the slopes corrected (printed -5e-4 t + 5e-4 and 2e-4 t + 2.8e-4)."""
    if t <= 0.25:
        return 0.0375
    if t <= 0.30:
        return -5e-2 * t + 5e-2
    if t <= 0.35:
        return 0.0350
    if t <= 0.40:
        return 2e-2 * t + 2.8e-2
    return 0.0360


def ramp(t):
    """The force ramp shared by all f_d: 0 to 0.08 s, 500 N/s to 25 N at 0.13 s."""
    if t <= 0.08:
        return 0.0, 0.0
    if t <= 0.13:
        return 500.0 * (t - 0.08), 500.0
    return 25.0, 0.0


def fd_const(t):
    return ramp(t)


def fd_63(t):
    """(63), continuous reading: 25 + 6 sin(2 pi (t - 0.13) / 0.25) after 0.13 s."""
    if t < 0.13:
        return ramp(t)
    w = 2 * math.pi / 0.25
    return 25 + 6 * math.sin(w * (t - 0.13)), 6 * w * math.cos(w * (t - 0.13))


def fd_64(t):
    """(64), continuous reading: 25 + 12 sin(2 pi (t - 0.13) / 0.5) after 0.13 s."""
    if t < 0.13:
        return ramp(t)
    w = 2 * math.pi / 0.5
    return 25 + 12 * math.sin(w * (t - 0.13)), 12 * w * math.cos(w * (t - 0.13))


def fd_65(t):
    """(65): the printed plateaus, joined linearly (the printed ramps do not join them)."""
    if t <= 0.08:
        return 0.0, 0.0
    if t <= 0.10:
        return 500.0 * (t - 0.08), 500.0
    if t <= 0.20:
        return 10.0, 0.0
    if t <= 0.22:
        return 10.0 + 615.0 * (t - 0.20), 615.0
    if t <= 0.40:
        return 22.3, 0.0
    if t <= 0.42:
        return 22.3 - 290.0 * (t - 0.40), -290.0
    return 16.5, 0.0


def const(v):
    return lambda t: v


# name -> (x_e, k_e, f_d, variant, k'_e, n_basis, (delta_robust, delta_ef) or None)
CASE1_ENV = (xe_60, ke_61)
CASES = {
    "4.1_ke40k": (xe_60, const(40000.0), fd_const, "constant_stiffness", 50000.0, 11, None),
    "4.1_ke10k": (xe_60, const(10000.0), fd_const, "constant_stiffness", 20000.0, 11, None),
    **{f"4.1.1_kg{k}k": (xe_60, const(40000.0), fd_const, "constant_stiffness", float(k) * 1000,
                         11, None) for k in SWEEP},
    "4.2.1_case1": (*CASE1_ENV, fd_63, "varying_stiffness", 50000.0, 11, None),
    "4.2.2_case2_f64": (*CASE1_ENV, fd_64, "varying_stiffness", 50000.0, 11, None),
    "4.2.2_case2_f65": (*CASE1_ENV, fd_65, "varying_stiffness", 50000.0, 11, None),
    "4.2.3_case3": (xe_67, ke_66, fd_63, "varying_stiffness", 50000.0, 11, None),
    "4.2.4_case4": (const(0.0375), const(40000.0), fd_63, "varying_stiffness", 50000.0, 11, None),
    "4.3_robust3": (xe_60, const(40000.0), fd_const, "constant_stiffness", 50000.0, 11, (50.0, 0.04)),
    "4.3_robust3_nb3": (xe_60, const(40000.0), fd_const, "constant_stiffness", 50000.0, 3,
                        (50.0, 0.04)),
    "4.3_norobust_nb3": (xe_60, const(40000.0), fd_const, "constant_stiffness", 50000.0, 3, None),
    "4.4_robust4_nb3": (*CASE1_ENV, fd_63, "varying_stiffness", 50000.0, 3, (3e7, 0.01)),
    "4.4_norobust_nb3": (*CASE1_ENV, fd_63, "varying_stiffness", 50000.0, 3, None),
    "4.1_ke40k_at_1ms": (xe_60, const(40000.0), fd_const, "constant_stiffness", 50000.0, 11, None),
}

# docs/equations.md §7: (max, rms) of e_f; None where it gives none. The 1 ms figures are taken on the
# 1 ms control samples, T_F = 2 s; 4.4_robust4_nb3 chatters and is quoted to 2 decimals.
EXPECTED_1MS = {
    "4.1_ke40k": (0.0920, 0.0591), "4.1_ke10k": (1.0505, 0.1652),
    **{f"4.1.1_kg{k}k": (m, None) for k, m in zip(SWEEP, (0.0917, 0.0920, 0.0921, 0.0921, 0.0921,
                                                             0.0921))},
    "4.2.1_case1": (0.1580, 0.0689), "4.2.2_case2_f64": (0.1066, None),
    "4.2.2_case2_f65": (1.0971, None), "4.2.3_case3": (3.8485, 0.9327),
    "4.2.4_case4": (0.0489, 0.0258), "4.3_robust3": (0.0920, None), "4.3_robust3_nb3": (0.2351, None),
    "4.3_norobust_nb3": (None, None), "4.4_robust4_nb3": (9.01, 3.75),
    "4.4_norobust_nb3": (0.3076, None),
}
# §7's paper-gain column is for T_F = 1 s (scenarios/paper-gains-TF1/); for T_F = 2 s it gives
# only "about 0.027 N" for 4.1.
EXPECTED_PAPER = {n: (None, None) for n in NAMES + PAPER_ONLY} | {"4.1_ke40k": (0.027, None)}
EXPECTED_TF1 = {
    "4.1_ke40k": (0.0533, 0.0349), "4.1_ke10k": (0.4162, 0.1053),
    **{f"4.1.1_kg{k}k": (m, None) for k, m in zip(SWEEP, (0.021, 0.053, 0.064, 0.085, 0.106,
                                                             0.127))},
    "4.2.1_case1": (0.2629, 0.1476), "4.2.2_case2_f64": (0.248, None),
    "4.2.2_case2_f65": (0.7183, None), "4.2.3_case3": (0.755, 0.120),
    "4.2.4_case4": (0.4439, 0.3228), "4.3_robust3": (0.053, None), "4.3_robust3_nb3": (0.051, None),
    "4.3_norobust_nb3": (None, None), "4.4_robust4_nb3": (None, None),
    "4.4_norobust_nb3": (0.323, None),
}

# docs/equations.md §6, before the k'_e / 50000 scaling.
Q_1MS = {"Q1": 30.0, "Q2": 0.3, "Q3": 3.0, "Q4": 0.3, "Q6": 0.3, "Q6v": 0.3, "Q7v": 0.3}
# The paper's Q^-1 tables (Sec. 4.1, 4.2.1, 4.2.3, 4.2.4); the sweep and 4.3 take 4.1's
# k_e = 40000 table, Case 2 and 4.4 take Case 1's.
Q_41_40K = {"Q1": 100.0, "Q2": 1.0, "Q3": 10.0, "Q4": 1.0, "Q6": 1.0}
Q_41_10K = {"Q1": 10.0, "Q2": 1.0, "Q3": 1.0, "Q4": 0.1, "Q6": 1.0}
Q_CASE1 = {"Q1": 10.0, "Q2": 1.0, "Q3": 10.0, "Q4": 0.1, "Q6v": 0.1, "Q7v": 1.0}
Q_CASE3 = {"Q1": 1000.0, "Q2": 10.0, "Q3": 10.0, "Q4": 100.0, "Q6v": 100.0, "Q7v": 100.0}
Q_CASE4 = {"Q1": 0.1, "Q2": 0.1, "Q3": 0.1, "Q4": 0.1, "Q6v": 1.0, "Q7v": 1.0}
Q_PAPER = {
    "4.1_ke40k": Q_41_40K, "4.1_ke10k": Q_41_10K, "4.1_ke40k_at_1ms": Q_41_40K,
    **{f"4.1.1_kg{k}k": Q_41_40K for k in SWEEP},
    "4.2.1_case1": Q_CASE1, "4.2.2_case2_f64": Q_CASE1, "4.2.2_case2_f65": Q_CASE1,
    "4.2.3_case3": Q_CASE3, "4.2.4_case4": Q_CASE4,
    "4.3_robust3": Q_41_40K, "4.3_robust3_nb3": Q_41_40K, "4.3_norobust_nb3": Q_41_40K,
    "4.4_robust4_nb3": Q_CASE1, "4.4_norobust_nb3": Q_CASE1,
}
ALL_Q = ("Q1", "Q2", "Q3", "Q4", "Q6", "Q6v", "Q7v")


def used_q(variant: str) -> tuple[str, ...]:
    return ("Q1", "Q2", "Q3", "Q4") + (("Q6",) if variant == "constant_stiffness"
                                       else ("Q6v", "Q7v"))


_cache: dict[Path, Scenario] = {}


def load(path: Path) -> Scenario:
    if path not in _cache:
        _cache[path] = load_scenario(path)
    return _cache[path]


# --------------------------------------------------------------------------- tests


def test_folders_hold_exactly_the_cases():
    assert sorted(p.stem for p in ONE_MS.glob("*.toml")) == sorted(NAMES + OWN)
    assert sorted(p.stem for p in PAPER.glob("*.toml")) == sorted(NAMES + PAPER_ONLY)
    assert sorted(p.stem for p in PAPER_TF1.glob("*.toml")) == sorted(NAMES)


@pytest.mark.parametrize("path", TF1_FILES, ids=ids(TF1_FILES))
def test_tf1_files_differ_from_paper_gains_only_in_t_f_and_the_expected_figures(path):
    """scenarios/paper-gains-TF1/X.toml is scenarios/paper-gains/X.toml with T_F = 1 s."""
    import dataclasses

    a, b = load(path), load(PAPER / path.name)
    assert a.controller.basis_period == 1.0 and b.controller.basis_period == 2.0
    same = dict(description="", expected_max_abs_ef=None, expected_rms_ef=None, expected={}, source=None)
    assert dataclasses.replace(a, controller=dataclasses.replace(a.controller, basis_period=2.0), **same) \
        == dataclasses.replace(b, **same)


@pytest.mark.parametrize("path", ALL_FILES, ids=ids(ALL_FILES))
def test_loads_and_names_itself(path):
    s = load(path)
    assert s.name == path.stem
    assert s.description
    assert s.run.stop_time == 0.6 and s.run.start_time == 0.0 and s.run.t_eval == 0.15
    if path.stem not in ("4.3_norobust_nb3", "4.4_norobust_nb3"):
        assert s.paper_claim


@pytest.mark.parametrize("path", ALL_FILES, ids=ids(ALL_FILES))
def test_environment_is_the_papers(path):
    xe, ke, *_ = CASES[path.stem]
    s = load(path)
    for t in TIMES:
        assert s.environment.x_e.value(t) == pytest.approx(xe(t), abs=1e-12), t
        assert s.environment.k_e.value(t) == pytest.approx(ke(t), rel=1e-12, abs=1e-7), t


@pytest.mark.parametrize("path", ALL_FILES, ids=ids(ALL_FILES))
def test_desired_force_is_the_papers(path):
    fd = CASES[path.stem][2]
    s = load(path)
    for t in TIMES:
        v, dv, _ = s.references.f_d.eval(t)
        ev, edv = fd(t)
        assert v == pytest.approx(ev, abs=1e-9), t
        if all(abs(t - b) > 1e-6 for b in _BREAKS):   # the derivative away from the kinks
            assert dv == pytest.approx(edv, rel=1e-9, abs=1e-7), t


@pytest.mark.parametrize("path", ALL_FILES, ids=ids(ALL_FILES))
def test_free_space_references(path):
    s = load(path)
    for t in TIMES:
        u = min(max(t / 0.15, 0.0), 1.0)
        xd = 0.034 + 0.006 * (10 * u**3 - 15 * u**4 + 6 * u**5)
        yd = 0.025 + 0.015 * (1 - math.cos(math.pi * t / 0.6)) / 2
        assert s.references.x_d.value(t) == pytest.approx(xd, abs=1e-12)
        assert s.references.y_d.value(t) == pytest.approx(yd, abs=1e-12)


@pytest.mark.parametrize("fd", [fd_63, fd_64, fd_65, fd_const])
def test_readings_are_continuous(fd):
    for b in _BREAKS:
        assert fd(b - 1e-9)[0] == pytest.approx(fd(b + 1e-9)[0], abs=1e-5)


def test_corrected_environment_is_continuous_and_printed_one_is_not():
    for f in (ke_66, xe_67):
        for b in _BREAKS:
            assert f(b - 1e-12) == pytest.approx(f(b + 1e-12), rel=1e-9)
    # As printed, (66) gives 4000 N/m at 0.15 s and (67) 3.75e-4 m at 0.25 s.
    assert -30000 * 0.15 + 8500 == pytest.approx(ke_66(0.15) / 10)
    assert -5e-4 * 0.25 + 5e-4 == pytest.approx(xe_67(0.25) / 100)


@pytest.mark.parametrize("path", ALL_FILES, ids=ids(ALL_FILES))
def test_controller_structure(path):
    _, _, _, variant, keg, nb, robust = CASES[path.stem]
    c = load(path).controller
    assert c.variant == variant
    assert c.k_e_guess == keg
    assert c.x_e_guess == 0.042
    assert c.n_basis == nb
    assert c.basis_period == (1.0 if path.parent == PAPER_TF1 else 2.0)
    assert c.B_d == (1270.0, 110.0) and c.K_d == (3000.0, 3000.0) and c.dz == (1.0, 1.0)
    assert c.M_d == (1.0, 1.0) and c.free_space_root == ("slow", "fast")
    assert c.adaptation.sigma == 0.0
    if robust is None:
        assert c.robust.delta == 0.0
    else:
        assert (c.robust.delta, c.robust.delta_ef) == robust
        assert c.robust.function == "continuous"


@pytest.mark.parametrize("path", ONE_MS_FILES, ids=ids(ONE_MS_FILES))
def test_one_ms_gain_set(path):
    s = load(path)
    c = s.controller
    assert s.run.step == 1e-3
    assert (c.K, c.K1, c.K2, c.K3) == ((4.2, 0.5), (0.01, 0.03), (0.02, 0.01), (7.0, 3.0))
    assert c.k_f == 30.0
    scale = c.k_e_guess / 50000.0
    used = used_q(c.variant)
    for q in ALL_Q:
        want = Q_1MS[q] * scale if q in used else 0.0
        assert getattr(c.adaptation, q) == pytest.approx(want, rel=1e-12), q


@pytest.mark.parametrize("path", PAPER_FILES + TF1_FILES, ids=ids(PAPER_FILES + TF1_FILES))
def test_paper_gains(path):
    s = load(path)
    c = s.controller
    if path.stem == "4.1_ke40k_at_1ms":
        assert s.run.step == 1e-3
    else:
        assert s.run.step == 1e-6 and s.run.n_steps == 600_000 and s.run.output_every == 100
    k = (8000.0, 500.0) if path.stem == "4.2.3_case3" else (4200.0, 500.0)
    assert (c.K, c.K1, c.K2, c.K3) == (k, (10.0, 30.0), (20.0, 10.0), (7000.0, 3000.0))
    assert c.k_f == 10.0
    table = Q_PAPER[path.stem]
    assert set(table) == set(used_q(c.variant))
    for q in ALL_Q:
        assert getattr(c.adaptation, q) == table.get(q, 0.0), q


@pytest.mark.parametrize("path", ALL_FILES, ids=ids(ALL_FILES))
def test_expected_figures(path):
    table = {ONE_MS: EXPECTED_1MS, PAPER: EXPECTED_PAPER, PAPER_TF1: EXPECTED_TF1}[path.parent]
    s = load(path)
    assert (s.expected_max_abs_ef, s.expected_rms_ef) == table[path.stem]
