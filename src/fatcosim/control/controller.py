"""The FAT adaptive force-tracking impedance controller: ``step(t, measurement) -> torques``."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .adaptive import FATWeights
from .basis import FourierBasis
from .control_law import control_force, jacobian, joint_torques
from .impedance import (FreeSpaceAxis, contact_reference_velocity, desired_force_compensator,
                        robust_compensator)

__all__ = ["FATController", "MEASUREMENT_NAMES"]

#: Order of the measurement sequence passed to :meth:`FATController.step`.
MEASUREMENT_NAMES = ("q1", "q2", "dq1", "dq2", "x", "y", "vx", "vy", "f_e")


class FATController:
    """FAT adaptive impedance controller of the paper (Sec. 2-3), sampled with period h.

    Pure: no I/O, no clock. Each call of :meth:`step` is one control sample.

    Phases. x is in *free* space until the first sample with measured f_e > 0;
    from then on (latched) x is in *contact*: its reference velocity comes from
    the FAT target impedance (53)/(54), f_d follows its schedule (it is taken as
    0 before contact), the weights integrate and the backward difference of
    xr_dot restarts. y always uses the free-space impedance (55)-(56). There is
    no stiffness-gain switching.

    Parameters
    ----------
    config
        A :class:`fatcosim.scenario.schema.ControllerConfig` (variant, gains,
        adaptation, robust term, kinematics).
    x_d, y_d, f_d
        References with ``eval(t) -> (value, d/dt, d2/dt2)``
        (:mod:`fatcosim.scenario.profiles`).
    h : float
        Control period [s] (explicit-Euler step of the update laws and of
        e_fl, and the backward difference of xr_dot).
    contact_threshold : float
        Contact is latched at the first sample with f_e > this [N]; 0 (the
        default) is the paper's latch. A noisy sensor needs more (baselines.md (N1)).
    dot : callable, optional
        The weights' sums (`FATWeights`'s ``dot``); default numpy's (BLAS order).
    hypot : callable, optional
        ``hypot(a, b)`` of the norms in (58); default ``math.hypot`` (CPython's own, not
        libm's). With the C kernel's two (index-order sums, libm's hypot) the reference computes
        what `fatcosim.control.fast.FastFATController` computes, to the bit (tests/test_fast.py).

    Attributes
    ----------
    contact : bool
        Whether the contact phase has begun.
    t_contact : float or None
        Time of the first contact sample.
    weights : FATWeights
        The adaptive weights (``weights.as_dict()`` by the paper's names).
    e_f, f_d, x_d, y_d, xr_dot, yr_dot, z_x, z_y, omega_sum, fx, fy
        Values of the last sample, for recording and plots.
    """

    def __init__(self, config, x_d, y_d, f_d, h: float, contact_threshold: float = 0.0, *,
                 dot=None, hypot=math.hypot) -> None:
        self.config = c = config
        self._hypot = hypot
        self.h = float(h)
        self.contact_threshold = float(contact_threshold)
        self.refs = (x_d, y_d, f_d)
        self.basis = FourierBasis(c.n_basis, c.basis_period)
        a = c.adaptation
        self.weights = FATWeights(
            c.variant, c.n_basis, b_d=c.B_d[0], k_d=c.K_d[0], k_f=c.k_f, k_e_guess=c.k_e_guess,
            Q={"Q1": a.Q1, "Q2": a.Q2, "Q3": a.Q3, "Q4": a.Q4, "Q6": a.Q6, "Q6v": a.Q6v, "Q7v": a.Q7v},
            sigma=a.sigma, sigma6=a.sigma6, dot=dot)
        self.free_x = FreeSpaceAxis(c.M_d[0], c.B_d[0], c.K_d[0], c.free_space_root[0])
        self.free_y = FreeSpaceAxis(c.M_d[1], c.B_d[1], c.K_d[1], c.free_space_root[1])
        self.l1, self.l2 = c.kinematics.l1, c.kinematics.l2
        # constants of the hot path, looked up once
        self._eval_x_d, self._eval_y_d, self._eval_f_d = x_d.eval, y_d.eval, f_d.eval
        self._b_d, self._k_d, self._k_f = c.B_d[0], c.K_d[0], c.k_f
        self._k_e_guess, self._x_e_guess = c.k_e_guess, c.x_e_guess
        self._robust = (c.robust.delta, c.robust.function, c.robust.delta_ef)
        self._gains_x = tuple(g[0] for g in (c.K, c.K1, c.K2, c.K3, c.dz))
        self._gains_y = tuple(g[1] for g in (c.K, c.K1, c.K2, c.K3, c.dz))
        self.contact = False
        self.t_contact: float | None = None
        self._xr_dot_prev: float | None = None
        self._omega5 = self._omega6 = self._omega_rob = 0.0
        self.e_f = self.f_d = self.x_d = self.y_d = 0.0
        self.xr_dot = self.yr_dot = self.xr_ddot = self.yr_ddot = 0.0
        self.z_x = self.z_y = self.omega_sum = self.fx = self.fy = 0.0

    @property
    def phase(self) -> str:
        """``"free"`` or ``"contact"``."""
        return "contact" if self.contact else "free"

    @property
    def omegas(self) -> dict[str, float]:
        """The compensators of the last sample by the paper's names (Omega1.., Omega5, Omega6(v), Omega7v, robust)."""
        lin = self.weights.linear_omegas() if self.contact else np.zeros(len(self.weights.names))
        out = {"Omega" + n[1:]: float(v) for n, v in zip(self.weights.names, lin)}
        out["Omega5"] = self._omega5
        out["Omega6v" if self.weights.varying else "Omega6"] = self._omega6
        out["Omega_robust"] = self._omega_rob
        return out

    def _contact_x(self, t: float, x: float, f_e: float) -> tuple[float, float]:
        """Reference velocity and acceleration of x in contact; advances the weights."""
        b_d, k_d, k_e_guess = self._b_d, self._k_d, self._k_e_guess
        f_d, fd_dot, _ = self._eval_f_d(t)
        e_f = f_e - f_d
        z = self.basis(t)
        w = self.weights
        omega_lin, self._omega6 = w.compensators(z, e_f)
        self._omega5 = desired_force_compensator(f_d, fd_dot, b_d, k_d, k_e_guess)
        delta, function, delta_ef = self._robust
        self._omega_rob = robust_compensator(e_f, delta, function, delta_ef, k_e_guess)
        self.omega_sum = omega_lin + self._omega5 + self._omega6 + self._omega_rob
        xr_dot = contact_reference_velocity(x, self._x_e_guess, self.omega_sum, e_f, b_d, k_d, self._k_f)
        # xr_ddot only enters rho of (57): backward difference, 0 on the first contact sample
        prev = self._xr_dot_prev
        xr_ddot = 0.0 if prev is None else (xr_dot - prev) / self.h
        self._xr_dot_prev = xr_dot
        w.update(z, e_f, self.h)
        self.f_d, self.e_f = f_d, e_f
        return xr_dot, xr_ddot

    def step(self, t: float, m: Sequence[float]) -> tuple[float, float]:
        """One control sample.

        Parameters
        ----------
        t : float
            Sample time [s].
        m : sequence of float
            Measurement in the order of :data:`MEASUREMENT_NAMES`:
            q1, q2 [rad], dq1, dq2 [rad/s], x, y [m], vx, vy [m/s], f_e [N].

        Returns
        -------
        tau1, tau2 : float
            Joint torques [N m] to hold until the next sample.
        """
        q1, q2, _, _, x, y, vx, vy, f_e = m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]
        if not self.contact and f_e > self.contact_threshold:
            self.contact, self.t_contact = True, t
        x_d, xd_dot, xd_ddot = self._eval_x_d(t)
        y_d, yd_dot, yd_ddot = self._eval_y_d(t)
        # y: free-space impedance always; no force is controlled along y (K_f,y = 0)
        yr_dot, yr_ddot = self.free_y.reference(y - y_d, vy - yd_dot, yd_dot, yd_ddot, 0.0, self.h)
        if self.contact:
            xr_dot, xr_ddot = self._contact_x(t, x, f_e)
        else:
            # free space: f_d = f_e = 0, so e_f = 0
            self.f_d, self.e_f = 0.0, f_e
            xr_dot, xr_ddot = self.free_x.reference(x - x_d, vx - xd_dot, xd_dot, xd_ddot, f_e, self.h)
        # (58)
        z_x, z_y = vx - xr_dot, vy - yr_dot
        hypot = self._hypot
        xr_ddot_norm = hypot(xr_ddot, yr_ddot)
        x_dot_norm = hypot(vx, vy)
        xr_dot_norm = hypot(xr_dot, yr_dot)
        K, K1, K2, K3, dz = self._gains_x
        # (57), F_e = [f_e, 0]
        fx = control_force(z_x, f_e, K, K1, K2, K3, dz, xr_ddot_norm, x_dot_norm, xr_dot_norm)
        K, K1, K2, K3, dz = self._gains_y
        fy = control_force(z_y, 0.0, K, K1, K2, K3, dz, xr_ddot_norm, x_dot_norm, xr_dot_norm)
        self.x_d, self.y_d = x_d, y_d
        self.xr_dot, self.yr_dot, self.xr_ddot, self.yr_ddot = xr_dot, yr_dot, xr_ddot, yr_ddot
        self.z_x, self.z_y, self.fx, self.fy = z_x, z_y, fx, fy
        return joint_torques(jacobian(q1, q2, self.l1, self.l2), fx, fy)
