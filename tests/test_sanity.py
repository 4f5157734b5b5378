"""engine/sanity.py on hand-made samples: each check's threshold, and chunks = one call."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fatcosim.engine import sanity
from fatcosim.engine.sanity import SanityAccumulator, sanity_warnings
from fatcosim.scenario.schema import load_scenario

KE40K = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "4.1_ke40k.toml"
L1, L2 = 0.045, 0.035


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(KE40K)


def samples(n=601, h=1e-3, f_e=None, contact=None, scale=1.0, l1=L1, l2=L2):
    """A finger sweeping its joints slowly, its tip by the forward kinematics with l1, l2;
    the angles recorded divided by ``scale`` (scale = pi/180: recorded in degrees)."""
    t = np.arange(n) * h
    q1 = 1.4577 - 0.3 * t
    q2 = -2.0560 + 0.2 * t
    x = l1 * np.cos(q1) + l2 * np.cos(q1 + q2)
    y = l1 * np.sin(q1) + l2 * np.sin(q1 + q2)
    f = np.zeros(n) if f_e is None else f_e
    c = (f > 0).astype(float) if contact is None else contact
    return {"time": t, "q1": q1 / scale, "q2": q2 / scale, "x": x, "y": y, "f_e": f, "contact": c}


def test_clean_run_has_no_warning(scenario):
    f = np.where(np.arange(601) > 80, 25.0, 0.0)
    assert sanity_warnings(samples(f_e=f), scenario) == []


@pytest.mark.parametrize("n_neg, n_pos, warned", [
    (sanity.MIN_NEGATIVE, 0, True),
    (sanity.MIN_NEGATIVE - 1, 0, False),  # a few samples: a damper pulling as the tip leaves
    (50, 50, True),
    (50, 51, False),  # mostly positive: a real contact with some pull
])
def test_negative_force_threshold(scenario, n_neg, n_pos, warned):
    f = np.zeros(601)
    f[100:100 + n_neg] = -0.5
    f[300:300 + n_pos] = 2.0
    w = sanity_warnings(samples(f_e=f, contact=np.zeros(601)), scenario)
    sign = [x for x in w if x.startswith("f_e was negative")]
    assert bool(sign) == warned
    if warned:
        assert sign[0].startswith(f"f_e was negative in {n_neg} of 601 samples (down to -0.5 N at "
                                  f"t = 0.1 s) and positive in {n_pos}")
        assert sign[0].endswith('f_e = {name = "f_e", factor = -1}')


def test_force_within_eps_is_zero(scenario):
    f = np.full(601, -0.9 * sanity.FORCE_EPS)
    assert not any(x.startswith("f_e") for x in sanity_warnings(samples(f_e=f), scenario))


def test_no_contact_only_when_f_d_asks_for_force(scenario):
    (w,) = sanity_warnings(samples(), scenario)
    assert w.startswith("no contact in the whole run") and "reaches 25 N (at t = 0.13 s)" in w
    # a run that stopped before f_d rose (f_d = 0 until 0.08 s): nothing to say
    assert sanity_warnings(samples(n=80), scenario) == []
    free = load_scenario(KE40K, ["references.f_d.table=[[0.0, 0.0]]"])
    assert sanity_warnings(samples(), free) == []


def test_f_d_breakpoints_are_seen_between_subsamples(scenario, monkeypatch):
    # one evaluation per chunk: still the table's 0.13 s breakpoint inside the chunk
    monkeypatch.setattr(sanity, "F_D_POINTS", 1)
    pulse = load_scenario(KE40K, ["references.f_d.table=[[0.0, 0.0], [0.2, 0.0], [0.21, 3.0], [0.22, 0.0]]"])
    (w,) = sanity_warnings(samples(), pulse)
    assert "reaches 3 N (at t = 0.21 s)" in w


def test_degrees_from_the_range_and_the_kinematics(scenario):
    f = np.where(np.arange(601) > 80, 25.0, 0.0)
    (w,) = sanity_warnings(samples(f_e=f, scale=math.pi / 180), scenario)
    assert w.startswith("the joint angles look like degrees (|q| reaches 117.8, more than a full "
                        "turn in radians; the tip (x, y) matches the controller's kinematics only "
                        "when the angles are read as degrees")


def test_kinematics_mismatch(scenario):
    f = np.where(np.arange(601) > 80, 25.0, 0.0)
    (w,) = sanity_warnings(samples(f_e=f, l1=L1 + 1e-3), scenario)
    # the tip is off by the extra millimetre along link 1
    assert w.startswith("the plant's tip (x, y) is up to 1 mm from the controller's kinematics "
                        "(l1 = 0.045 m, l2 = 0.035 m)")
    # below the tolerance: silent
    assert sanity_warnings(samples(f_e=f, l1=L1 + 0.5 * sanity.KINEMATICS_TOL), scenario) == []
    # with the plant's note, one warning: the note, with the measured size
    note = "controller.kinematics.l1 = 0.045 m, but the plant's l1 is 0.046"
    (w,) = sanity_warnings(samples(f_e=f, l1=L1 + 1e-3), scenario, [note, "other note"])
    assert w.startswith(note + " (on the samples: the plant's tip (x, y) is up to 1 mm")


def test_chunks_give_the_same_warnings(scenario):
    f = np.zeros(601)
    f[200:400] = -0.3
    f[450] = math.nan
    cols = samples(f_e=f, l1=L1 + 2e-3)
    whole = sanity_warnings(cols, scenario, ["controller.kinematics.l1 = 0.045 m, but x"])
    acc = SanityAccumulator(scenario, ["controller.kinematics.l1 = 0.045 m, but x"])
    for lo in range(0, 601, 97):
        acc.update({k: v[lo:lo + 97] for k, v in cols.items()})
    acc.update({k: v[:0] for k, v in cols.items()})  # an empty chunk changes nothing
    assert acc.warnings() == whole and len(whole) == 3


def test_fk_errors_are_the_formula_to_the_bit():
    """_fk_errors (one cos and one sin call over radians and degrees) gives each value of
    hypot(l1 cos a + l2 cos(a + b) - x, l1 sin a + l2 sin(a + b) - y) exactly."""
    from fatcosim.engine.sanity import DEG, _fk_errors

    rng = np.random.default_rng(3)
    q1, q2 = rng.normal(size=(2, 5000)) * 3.0
    q1[::97] *= 57.3  # degree-sized angles
    q1[5], q2[7], q1[9] = np.nan, np.inf, -0.0
    x, y = rng.normal(size=(2, 5000)) * 0.05
    l1, l2 = 0.05, 0.035
    with np.errstate(invalid="ignore"):  # cos(inf)
        for got, scale in zip(_fk_errors(q1, q2, x, y, l1, l2), (1.0, DEG)):
            a, b = scale * q1, scale * q2
            want = np.hypot(l1 * np.cos(a) + l2 * np.cos(a + b) - x,
                            l1 * np.sin(a) + l2 * np.sin(a + b) - y)
            assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
