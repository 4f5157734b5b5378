"""Physics of the plant FMU against hand-derived formulas (docs/equations.md section 2).

M, G, J and the potential energy are written out here from the parameters,
independently of the C code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fatcosim.scenario.profiles import Profile


# ---------------------------------------------------------------- hand-derived model

def mass_matrix(q, p):
    a = p["I1"] + p["I2"] + p["m1"] * p["lc1"] ** 2 + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2)
    b = p["m2"] * p["l1"] * p["lc2"]
    d = p["I2"] + p["m2"] * p["lc2"] ** 2
    c2 = math.cos(q[1])
    return np.array([[a + 2 * b * c2 + p["Jm1"], d + b * c2], [d + b * c2, d + p["Jm2"]]])


def potential(q, p):
    """Gravity potential, zero at the base height: the centres of mass times m g."""
    y1 = p["lc1"] * math.sin(q[0])
    y2 = p["l1"] * math.sin(q[0]) + p["lc2"] * math.sin(q[0] + q[1])
    return p["g"] * (p["m1"] * y1 + p["m2"] * y2)


def energy(out, p, with_actuators=True):
    q, dq = out[:2], out[2:4]
    pp = p if with_actuators else {**p, "Jm1": 0.0, "Jm2": 0.0}
    return 0.5 * dq @ mass_matrix(q, pp) @ dq + potential(q, p)


def gravity(q, p):
    """G = dV/dq."""
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    return np.array([
        (p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * p["g"] * c1 + p["m2"] * p["lc2"] * p["g"] * c12,
        p["m2"] * p["lc2"] * p["g"] * c12,
    ])


def jacobian(q, p):
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    return np.array([[-p["l1"] * s1 - p["l2"] * s12, -p["l2"] * s12],
                     [p["l1"] * c1 + p["l2"] * c12, p["l2"] * c12]])


FAR_WALL = {"xe_offset": 1.0}  # x_e = 1 m +- 4 mm: out of reach, never touched


# ---------------------------------------------------------------- tests

def test_start_posture_is_inverse_kinematics_on_the_flexed_branch(open_plant, plant_defaults):
    """Tip at (x0, y0) at rest, q2 < 0. Tolerance 1e-15 m: one IK evaluation in doubles."""
    p = open_plant()
    q1, q2, dq1, dq2, x, y = p.outputs()[:6]
    assert q2 < 0
    assert (dq1, dq2) == (0.0, 0.0)
    assert x == pytest.approx(plant_defaults["x0"], abs=1e-15)
    assert y == pytest.approx(plant_defaults["y0"], abs=1e-15)


def test_joint_start_when_use_tip_start_is_false(open_plant):
    p = open_plant({"use_tip_start": False, "q1_0": 1.0, "q2_0": -1.5})
    assert list(p.outputs()[:4]) == [1.0, -1.5, 0.0, 0.0]


def test_energy_is_conserved_in_free_swing(open_plant, plant_defaults):
    """No friction, no contact, zero torque: 1 s of free swing at h_int = 1e-4.

    Tolerance 1e-6 of the initial energy (0.0173 J, potential above the base):
    RK4's energy error here is about (omega h)^4 per step with omega ~ 30 rad/s,
    i.e. ~1e-10 over the run (measured 8e-10); 1e-6 is the requirement.
    """
    p = open_plant(FAR_WALL)
    e = [energy(p.outputs(), plant_defaults)]
    for _ in range(1000):
        e.append(energy(p.step(1e-3), plant_defaults))
    e = np.array(e)
    assert np.max(np.abs(e - e[0])) < 1e-6 * abs(e[0])
    assert np.ptp([p.outputs()[1], p.get("q2_0")[0]]) > 1.0  # it did swing


def test_actuator_inertia_adds_to_the_mass_matrix_diagonal(open_plant, plant_defaults):
    """With Jm1, Jm2 > 0 the conserved energy is the one with M + diag(Jm).
    Tolerance 1e-6 relative as above; without Jm the 'energy' must drift by far more."""
    jm = {"Jm1": 2e-5, "Jm2": 1e-5}
    p = open_plant({**FAR_WALL, **jm})
    par = {**plant_defaults, **jm}
    outs = [p.outputs()] + [p.step(1e-3) for _ in range(500)]
    e = np.array([energy(o, par) for o in outs])
    wrong = np.array([energy(o, par, with_actuators=False) for o in outs])
    assert np.max(np.abs(e - e[0])) < 1e-6 * abs(e[0])
    assert np.max(np.abs(wrong - wrong[0])) > 1e-3 * abs(wrong[0])


def test_joint_friction_dissipates(open_plant, plant_defaults):
    """b1, b2 > 0: dE/dt = -b1 dq1^2 - b2 dq2^2 <= 0, so E never rises (to 1e-12 J,
    far below RK4's error) and has dropped by the end of 0.5 s."""
    b = {"b1": 1e-4, "b2": 5e-5}
    p = open_plant({**FAR_WALL, **b})
    par = {**plant_defaults, **b}
    e = np.array([energy(p.outputs(), par)] + [energy(p.step(1e-3), par) for _ in range(500)])
    assert np.all(np.diff(e) < 1e-12)
    assert e[-1] < e[0] - 1e-4


def test_gravity_torque_holds_the_posture(open_plant, plant_defaults):
    """tau = G(q0) held: an equilibrium (unstable, so only rounding can move it).
    Tolerance |dq| < 1e-9 rad/s after 0.5 s: the C and Python G differ by rounding
    (~1e-18 N.m), amplified by e^(lambda t) with lambda ~ 20 1/s -> ~1e-12."""
    p = open_plant(FAR_WALL)
    q0 = p.outputs()[:2]
    tau = gravity(q0, plant_defaults)
    for _ in range(500):
        out = p.step(1e-3, tau)
    assert np.max(np.abs(out[2:4])) < 1e-9
    assert np.max(np.abs(out[:2] - q0)) < 1e-12


def test_pushing_force_settles_at_the_wall(open_plant, plant_defaults):
    """tau = G(q) + J(q)^T [20, 0], recomputed from q every 1 ms, against a fixed wall at
    x_e = 0.036 m with k_e = 40000 N/m, joint friction 1e-3 N.m.s/rad and contact
    damping 20 N.s/m: rest with f_e = 20 N and penetration 20/40000 = 0.5 mm.

    Tolerances after 1 s: 1e-6 N and 1e-10 m. The slowest mode (sliding along the
    wall, damped by b) decays with ~10 ms; at rest the zero-order-held torque is exact,
    so what is left is the decay of the transient (measured 2e-11 N)."""
    par = {"xe_offset": 0.036, "xe_amplitude": 0.0, "ke_offset": 40000.0,
           "b1": 1e-3, "b2": 1e-3, "d_e": 20.0}
    p = open_plant(par)
    out = p.outputs()
    for _ in range(1000):
        q = out[:2]
        tau = gravity(q, plant_defaults) + jacobian(q, plant_defaults).T @ np.array([20.0, 0.0])
        out = p.step(1e-3, tau)
    x, f_e, x_e, k_e = out[4], out[8], out[9], out[10]
    assert (x_e, k_e) == (0.036, 40000.0)
    assert f_e == pytest.approx(20.0, abs=1e-6)
    assert x - x_e == pytest.approx(20.0 / 40000.0, abs=1e-10)
    assert np.max(np.abs(out[2:4])) < 1e-6


def test_contact_force_law_and_never_pulls(open_plant):
    """Outputs obey f_e = max(0, k_e (x - x_e) + d_e vx) when x > x_e, else 0, at every
    sample of a bouncing run with strong damping (which would pull if not clamped).
    Tolerance 1e-12 relative: the same arithmetic on the same doubles."""
    d_e = 200.0
    p = open_plant({"xe_offset": 0.0345, "xe_amplitude": 0.0, "d_e": d_e})
    tau = np.array([0.02, 0.01])
    pulled, touched = 0, 0
    for _ in range(300):
        q1, q2, dq1, dq2, x, y, vx, vy, f_e, x_e, k_e = p.step(1e-3, tau)
        expected = max(0.0, k_e * (x - x_e) + d_e * vx) if x > x_e else 0.0
        assert f_e == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert f_e >= 0.0
        touched += x > x_e
        pulled += x > x_e and k_e * (x - x_e) + d_e * vx < 0
    assert touched > 0 and pulled > 0  # the clamp was exercised


# ---------------------------------------------------------------- wall profiles

def _table(t, knots):
    ts, vs = zip(*knots)
    return np.interp(t, ts, vs)


PAPER_WALLS = {
    # (60): x_e = 0.004 sin(2 pi (t - 0.0833) / (2/3)) + 0.0375 -- the default
    "(60)": ({}, "x_e", lambda t: 0.004 * np.sin(2 * np.pi * (t - 0.0833) / (2 / 3)) + 0.0375),
    # (61): k_e = 25000 + 10000 sin(2 pi (t - 0.0833) / 0.5)
    "(61)": ({"ke_offset": 25000.0, "ke_amplitude": 10000.0, "ke_period": 0.5, "ke_phase": 0.0833},
             "k_e", lambda t: 25000 + 10000 * np.sin(2 * np.pi * (t - 0.0833) / 0.5)),
    # (66), corrected slopes: 40000; -3e5 t + 8.5e4; 10000; 5e5 t - 1.65e5; 60000
    "(66)": ({"ke_offset": 0.0, "ke_n": 4,
              **{f"ke_t[{i + 1}]": t for i, t in enumerate([0.15, 0.25, 0.35, 0.45])},
              **{f"ke_v[{i + 1}]": v for i, v in enumerate([40000, 10000, 10000, 60000])}},
             "k_e", lambda t: np.piecewise(
                 t, [t <= 0.15, (t > 0.15) & (t <= 0.25), (t > 0.25) & (t <= 0.35),
                     (t > 0.35) & (t <= 0.45), t > 0.45],
                 [40000, lambda t: -3e5 * t + 8.5e4, 10000, lambda t: 5e5 * t - 1.65e5, 60000])),
    # (67), corrected slopes: 0.0375; -5e-2 t + 5e-2; 0.035; 2e-2 t + 2.8e-2; 0.036
    "(67)": ({"xe_offset": 0.0, "xe_amplitude": 0.0, "xe_n": 4,
              **{f"xe_t[{i + 1}]": t for i, t in enumerate([0.25, 0.30, 0.35, 0.40])},
              **{f"xe_v[{i + 1}]": v for i, v in enumerate([0.0375, 0.035, 0.035, 0.036])}},
             "x_e", lambda t: np.piecewise(
                 t, [t <= 0.25, (t > 0.25) & (t <= 0.30), (t > 0.30) & (t <= 0.35),
                     (t > 0.35) & (t <= 0.40), t > 0.40],
                 [0.0375, lambda t: -5e-2 * t + 5e-2, 0.035, lambda t: 2e-2 * t + 2.8e-2, 0.036])),
}


@pytest.mark.parametrize("case", PAPER_WALLS)
def test_wall_outputs_follow_the_papers_profiles(open_plant, plant_defaults, case):
    """x_e, k_e outputs at t = 0, 1, ..., 600 ms equal the paper's formulas written out.
    Tolerance 1e-12 relative: the FMU's time is the master's t + h (a rounding apart from
    n * 1 ms) and the table slopes are computed from the breakpoints."""
    params, name, formula = PAPER_WALLS[case]
    p = open_plant({**params, **FAR_WALL} if name == "k_e" else params)
    idx = 9 if name == "x_e" else 10
    t = [0.0]
    got = [p.outputs()[idx]]
    tau = gravity(p.outputs()[:2], plant_defaults)
    for n in range(1, 601):
        got.append(p.step(1e-3, tau)[idx])
        t.append(n * 1e-3)
    t = np.array(t)
    np.testing.assert_allclose(got, formula(t), rtol=1e-12, atol=0)


def test_wall_outputs_equal_the_python_profile_twin(open_plant):
    """A table + sinusoid with phase against fatcosim.scenario.profiles.Profile (same semantics:
    held outside the table, phase in seconds). Tolerance 1e-12 relative."""
    table = [(0.05, 0.030), (0.10, 0.032), (0.30, 0.031), (0.45, 0.036)]
    sine = dict(offset=0.002, amplitude=0.001, period=0.2, phase=0.03)
    ktab = [(0.0, 30000.0), (0.2, 50000.0)]
    params = {"xe_n": len(table), **{f"xe_{k}": v for k, v in sine.items()},
              "ke_n": len(ktab), "ke_offset": 1000.0, "ke_amplitude": 500.0, "ke_period": 0.07,
              "ke_phase": -0.01}
    for i, (t, v) in enumerate(table):
        params[f"xe_t[{i + 1}]"], params[f"xe_v[{i + 1}]"] = t, v
    for i, (t, v) in enumerate(ktab):
        params[f"ke_t[{i + 1}]"], params[f"ke_v[{i + 1}]"] = t, v
    xe = Profile(table=tuple(table), **sine)
    ke = Profile(table=tuple(ktab), offset=1000.0, amplitude=500.0, period=0.07, phase=-0.01)
    p = open_plant(params)
    for n in range(1, 501):
        out = p.step(1e-3)
        assert out[9] == pytest.approx(xe.value(p.t), rel=1e-12)
        assert out[10] == pytest.approx(ke.value(p.t), rel=1e-12)


# ---------------------------------------------------------------- communication steps

def _hold_run(open_plant, plant_defaults, h, n, h_int=1e-4):
    """Free motion under a constant torque 0.9 G(q0) (the finger sags; |dq| up to
    70 rad/s), wall far away; the state after each of n steps of h."""
    p = open_plant({**FAR_WALL, "h_int": h_int})
    tau = 0.9 * gravity(p.outputs()[:2], plant_defaults)
    return np.array([p.step(h, tau)[:4] for _ in range(n)])


def test_communication_step_does_not_change_the_trajectory(open_plant, plant_defaults):
    """1 ms and 0.5 ms communication steps with h_int = 1e-4 s run the same RK4 grid,
    so they agree to rounding: tolerance 1e-11 (measured 7e-15 rad/s)."""
    a = _hold_run(open_plant, plant_defaults, 1e-3, 300)
    b = _hold_run(open_plant, plant_defaults, 5e-4, 600)[1::2]
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-11)


def test_rk4_accuracy_and_order(open_plant, plant_defaults):
    """h_int = 1e-4 against a 1e-5 s run over 0.3 s: the global RK4 error.
    Measured 3e-12 rad and 8e-10 rad/s; tolerance 1e-10 rad and 1e-8 rad/s (10x margin).
    Halving h_int must cut the error by about 2^4 = 16 (accept 10..25)."""
    ref = _hold_run(open_plant, plant_defaults, 1e-3, 300, h_int=1e-5)
    a = _hold_run(open_plant, plant_defaults, 1e-3, 300, h_int=1e-4)
    b = _hold_run(open_plant, plant_defaults, 1e-3, 300, h_int=5e-5)
    err_a, err_b = np.abs(a - ref).max(axis=0), np.abs(b - ref).max(axis=0)
    assert np.all(err_a[:2] < 1e-10) and np.all(err_a[2:] < 1e-8)
    assert 10 < err_a[3] / err_b[3] < 25


def test_step_not_a_multiple_of_h_int_lands_exactly(open_plant, plant_defaults):
    """h = 1.37 ms = 13 substeps of 0.1 ms + 0.07 ms. The FMU's time after each step is
    currentCommunicationPoint + h exactly, and the trajectory has RK4 accuracy against a
    1e-5 s run (tolerances as in test_rk4_accuracy_and_order)."""
    h, n = 0.00137, 219
    p = open_plant(FAR_WALL)
    tau = 0.9 * gravity(p.outputs()[:2], plant_defaults)
    states = []
    for _ in range(n):
        t_before = p.t
        states.append(p.step(h, tau)[:4])
        assert p.fmu.getRealStatus(2) == t_before + h  # fmi2LastSuccessfulTime
    ref = _hold_run(open_plant, plant_defaults, h, n, h_int=1e-5)
    err = np.abs(np.array(states) - ref).max(axis=0)
    assert np.all(err[:2] < 1e-10) and np.all(err[2:] < 1e-8)


def test_remainder_substep_is_integrated(open_plant, plant_defaults):
    """One step of 1.37 ms equals 1 ms + 0.37 ms on the same 0.1 ms grid (13 + 0.7
    substeps either way) up to rounding: tolerance 1e-12. A 1.3 ms step (the remainder
    dropped) differs by far more."""
    one, two, short = open_plant(FAR_WALL), open_plant(FAR_WALL), open_plant(FAR_WALL)
    tau = 0.9 * gravity(one.outputs()[:2], plant_defaults)
    a = one.step(0.00137, tau)
    two.step(0.001, tau)
    b = two.step(0.00037)
    c = short.step(0.0013, tau)
    np.testing.assert_allclose(a[:4], b[:4], rtol=0, atol=1e-12)
    assert np.max(np.abs(a[:4] - c[:4])) > 1e-6
