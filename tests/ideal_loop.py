"""Test oracle: the contact phase in continuous time with the target impedance achieved exactly.

The paper's theorems (Sec. 2.1, 2.4) assume that the target impedance holds, i.e. that the inner
loop (57)-(58) makes Z = 0, so x_dot = xr_dot. Then the contact phase is one ODE in x and the
weights, written here from the paper's equations without any of fatcosim's controller code:

    b_d x_dot = -(k_d (x - x'_e) + sum(Omega) + k_f e_f)                     (8)/(34) -> (53)/(54)
    e_f = k_e(t) max(0, x - x_e(t)) - f_d(t)                                  (11)
    Omega1..4 = -b_d W1.Z/k'_e, -k_d W2.Z/k'_e, +b_d W3.Z/k'_e, +k_d W4.Z/k'_e   (9)
    Omega5 = (-b_d fd_dot - k_d f_d)/k'_e                                      (9)
    Omega6 = -k_f W6 e_f/k'_e  or  Omega6v = -k_f W6v.Z e_f/k'_e, Omega7v = b_d W7v.Z/k'_e   (9), (35)
    dW1 = -Q1 b_d Z e_f, dW2 = -Q2 k_d Z e_f, dW3 = Q3 b_d Z e_f, dW4 = Q4 k_d Z e_f      (10)
    dW6 = -Q6 k_f e_f^2,  dW6v = -Q6v k_f Z e_f^2,  dW7v = Q7v b_d Z e_f                  (10), (36)

solved with scipy's LSODA from contact (x = x_e, weights 0), restarted at every kink of f_d.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def fourier(t: float, n: int, period: float) -> np.ndarray:
    w = 2 * math.pi / period
    k = np.arange(1, n // 2 + 1)
    z = np.empty(2 * len(k) + 1)
    z[0], z[1::2], z[2::2] = 1.0, np.cos(k * w * t), np.sin(k * w * t)
    return z[:n]


def ideal_contact_loop(s, t_contact: float, t_end: float | None = None, dt: float = 1e-4):
    """Times and e_f of the ideal-impedance contact phase of scenario ``s`` from ``t_contact``."""
    c, a = s.controller, s.controller.adaptation
    b_d, k_d, k_f, keg, xeg = c.B_d[0], c.K_d[0], c.k_f, c.k_e_guess, c.x_e_guess
    xe, ke, fd = s.environment.x_e, s.environment.k_e, s.references.f_d
    n, varying = c.n_basis, c.variant == "varying_stiffness"
    sign_coef_q = [(-1, b_d, a.Q1), (-1, k_d, a.Q2), (1, b_d, a.Q3), (1, k_d, a.Q4)]
    if varying:
        sign_coef_q.append((1, b_d, a.Q7v))
    sc = np.array([sg * cf for sg, cf, _ in sign_coef_q])
    q = np.array([qq for _, _, qq in sign_coef_q])
    m, n6, q6 = len(sc), (n if varying else 1), (a.Q6v if varying else a.Q6)

    def e_f_at(t, x):
        return max(0.0, ke.value(t) * (x - xe.value(t))) - fd.value(t)

    def rhs(t, y):
        x, W, w6 = y[0], y[1:1 + m * n].reshape(m, n), y[1 + m * n:]
        z = fourier(t, n, c.basis_period)
        z6 = z if varying else np.ones(1)
        f_d, fd_dot, _ = fd.eval(t)
        e_f = max(0.0, ke.value(t) * (x - xe.value(t))) - f_d
        omega = (float(sc @ (W @ z)) / keg - k_f * float(w6 @ z6) * e_f / keg
                 + (-b_d * fd_dot - k_d * f_d) / keg)
        x_dot = -(k_d * (x - xeg) + omega + k_f * e_f) / b_d
        return np.concatenate(([x_dot], (q[:, None] * np.outer(sc * e_f, z)).ravel(),
                               -q6 * k_f * e_f * e_f * z6))

    t_end = s.run.stop_time if t_end is None else t_end
    y = np.zeros(1 + m * n + n6)
    y[0] = xe.value(t_contact)
    grid = t_contact + dt * np.arange(int(round((t_end - t_contact) / dt)) + 1)
    edges = sorted({t_contact, t_end, *(t for t, _ in fd.table if t_contact < t < t_end)})
    times, xs = [], []
    for t0, t1 in zip(edges[:-1], edges[1:]):
        sel = grid[(grid >= t0) & (grid <= t1)]
        sol = solve_ivp(rhs, (t0, t1), y, method="LSODA", rtol=1e-10, atol=1e-13, max_step=dt, t_eval=sel)
        times.append(sol.t)
        xs.append(sol.y[0])
        y = sol.y[:, -1]
    t = np.concatenate(times)
    x = np.concatenate(xs)
    keep = np.concatenate(([True], np.diff(t) > 0))
    t, x = t[keep], x[keep]
    return t, np.array([e_f_at(ti, xi) for ti, xi in zip(t, x)])
