"""Update laws (10), (32), (36) against hand-worked values."""
import numpy as np
import pytest

from fatcosim.control.adaptive import FATWeights

Q = {"Q1": 30.0, "Q2": 0.3, "Q3": 3.0, "Q4": 0.3, "Q6": 0.3, "Q6v": 0.5, "Q7v": 2.0}
Z = np.array([1.0, 0.5, -0.5])


def weights(variant="constant_stiffness", sigma=0.0):
    return FATWeights(variant, 3, b_d=1270.0, k_d=3000.0, k_f=30.0, k_e_guess=50000.0, Q=Q, sigma=sigma)


def test_one_euler_step_constant_stiffness():
    w = weights()
    w.update(Z, 0.1, 1e-3)
    d = w.as_dict()
    # dW1 = -Q1 b_d Z e_f = -30*1270*0.1 Z = -3810 Z; times h
    np.testing.assert_allclose(d["W1"], -3.81 * Z, rtol=1e-12)
    np.testing.assert_allclose(d["W2"], -0.09 * Z, rtol=1e-12)   # -0.3*3000*0.1*1e-3
    np.testing.assert_allclose(d["W3"], 0.381 * Z, rtol=1e-12)   # +3*1270*0.1*1e-3
    np.testing.assert_allclose(d["W4"], 0.09 * Z, rtol=1e-12)
    np.testing.assert_allclose(d["W6"], [-0.3 * 30 * 0.01 * 1e-3], rtol=1e-12)  # -Q6 k_f e_f^2 h


def test_omegas_from_weights_hand_worked():
    w = weights()
    w.update(Z, 0.1, 1e-3)
    zz = Z @ Z  # 1.5
    om = w.linear_omegas(Z)
    expected = [-1270 * (-3.81 * zz) / 50000, -3000 * (-0.09 * zz) / 50000,
                1270 * (0.381 * zz) / 50000, 3000 * (0.09 * zz) / 50000]
    np.testing.assert_allclose(om, expected, rtol=1e-12)
    # docs/equations.md §6: the four add up to (Gamma / k'_e) h e_f |Z|^2,
    # Gamma = b_d^2 (Q1 + Q3) + k_d^2 (Q2 + Q4)
    gamma = 1270.0 ** 2 * 33.0 + 3000.0 ** 2 * 0.6
    assert om.sum() == pytest.approx(gamma / 50000 * 1e-3 * 0.1 * zz, rel=1e-12)
    # Omega6 = -k_f W6 e_f / k'_e
    assert w.stiffness_omega(Z, 0.2) == pytest.approx(-30 * (-9e-5) * 0.2 / 50000, rel=1e-12)


def test_varying_stiffness_laws_36():
    w = weights("varying_stiffness")
    assert w.names == ("W1", "W2", "W3", "W4", "W7v")
    w.update(Z, -0.2, 1e-3)
    d = w.as_dict()
    np.testing.assert_allclose(d["W7v"], 2.0 * 1270 * (-0.2) * 1e-3 * Z, rtol=1e-12)   # +Q7v b_d Z e_f
    np.testing.assert_allclose(d["W6v"], -0.5 * 30 * 0.04 * 1e-3 * Z, rtol=1e-12)     # -Q6v k_f Z e_f^2
    # Omega6v = -k_f (W6v . Z) e_f / k'_e, Omega7v = +b_d W7v . Z / k'_e
    assert w.stiffness_omega(Z, 0.3) == pytest.approx(-30 * (d["W6v"] @ Z) * 0.3 / 50000, rel=1e-12)
    assert w.linear_omegas(Z)[4] == pytest.approx(1270 * (d["W7v"] @ Z) / 50000, rel=1e-12)


def test_sigma_modification_32_leaks_toward_zero():
    w = weights(sigma=2.0)
    w.update(Z, 0.1, 1e-3)
    before = w.as_dict()
    w.update(Z, 0.0, 1e-3)  # no force error: only the sigma terms act
    after = w.as_dict()
    # dW1 = -Q1 sigma W1 -> factor 1 - 30*2*1e-3; dW3 = -Q3 sigma W3 -> 1 - 3*2*1e-3; dW6 = -Q6 sigma W6
    np.testing.assert_allclose(after["W1"], before["W1"] * (1 - 0.06), rtol=1e-12)
    np.testing.assert_allclose(after["W3"], before["W3"] * (1 - 0.006), rtol=1e-12)
    np.testing.assert_allclose(after["W6"], before["W6"] * (1 - 0.0006), rtol=1e-12)


def test_without_sigma_no_force_error_keeps_weights():
    w = weights()
    w.update(Z, 0.1, 1e-3)
    before = w.as_dict()
    w.update(Z, 0.0, 1e-3)
    for k, v in w.as_dict().items():
        np.testing.assert_array_equal(v, before[k])


def test_unknown_variant_refused():
    with pytest.raises(ValueError, match="variant"):
        FATWeights("bogus", 3, 1.0, 1.0, 1.0, 1.0, Q)


def test_separate_sigma_for_the_stiffness_law():
    # (32) has its own sigma_k for W6: only W6 leaks when sigma = 0, sigma6 = 5
    w = FATWeights("constant_stiffness", 3, b_d=1270.0, k_d=3000.0, k_f=30.0, k_e_guess=50000.0, Q=Q,
                   sigma=0.0, sigma6=5.0)
    w.update(Z, 0.1, 1e-3)
    before = w.as_dict()
    w.update(Z, 0.0, 1e-3)
    after = w.as_dict()
    np.testing.assert_array_equal(after["W1"], before["W1"])
    np.testing.assert_allclose(after["W6"], before["W6"] * (1 - 0.3 * 5.0 * 1e-3), rtol=1e-12)
    assert w.stiffness_norm() == pytest.approx(abs(after["W6"][0]))
