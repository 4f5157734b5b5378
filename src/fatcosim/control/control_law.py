"""Finger kinematics and the robust impedance control law (57)-(58), tau = J^T F_in."""

from __future__ import annotations

import math

__all__ = ["forward_kinematics", "jacobian", "control_force", "joint_torques"]


def forward_kinematics(q1: float, q2: float, l1: float, l2: float) -> tuple[float, float]:
    """Fingertip (x, y) of the 2-link planar finger: x = l1 cos q1 + l2 cos(q1+q2), y likewise with sin."""
    q12 = q1 + q2
    return l1 * math.cos(q1) + l2 * math.cos(q12), l1 * math.sin(q1) + l2 * math.sin(q12)


def jacobian(q1: float, q2: float, l1: float, l2: float, xp=math) -> tuple[float, float, float, float]:
    """J = d(x, y)/d(q1, q2), returned row-major as (J11, J12, J21, J22).

    ``xp`` gives ``sin`` and ``cos``: `math` for one sample (the controller), `numpy` for arrays of
    joint angles (the recorded samples of a run, e.g. `fatcosim.studies.baselines.fx_from_torques`).
    """
    s1, c1 = xp.sin(q1), xp.cos(q1)
    s12, c12 = xp.sin(q1 + q2), xp.cos(q1 + q2)
    return -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12


def control_force(z: float, f_e: float, K: float, K1: float, K2: float, K3: float, dz: float,
                  xr_ddot_norm: float, x_dot_norm: float, xr_dot_norm: float) -> float:
    """Control input force of one Cartesian axis.

    F_in = F_e - K Z - rho Z / (|Z| + dz),
    rho = K1 ||Xr_ddot|| + K2 ||X_dot|| ||Xr_dot|| + K3.
    The paper prints Z/(Z + dz); |Z| is meant (otherwise the term changes sign
    with Z and has a pole at Z = -dz).
    """
    # (57)
    rho = K1 * xr_ddot_norm + K2 * x_dot_norm * xr_dot_norm + K3
    # (57), Z from (58)
    return f_e - K * z - rho * z / (abs(z) + dz)


def joint_torques(J: tuple[float, float, float, float], fx: float, fy: float) -> tuple[float, float]:
    """tau = J^T F_in."""
    J11, J12, J21, J22 = J
    return J11 * fx + J21 * fy, J12 * fx + J22 * fy
