"""Adaptive weights of the FAT compensators and their update laws (10), (32), (36)."""

from __future__ import annotations

import numpy as np

__all__ = ["FATWeights", "LINEAR_LAWS"]

#: The compensators linear in the weights, as (name, sign s, which impedance
#: coefficient c): Omega_i = s c (W_i . Z) / k'_e (9), (35), and the matching
#: update law dW_i/dt = Q_i^-1 (s c Z e_f - sigma W_i) (10), (32), (36).
LINEAR_LAWS = {
    "constant_stiffness": (("W1", -1, "b_d"), ("W2", -1, "k_d"), ("W3", +1, "b_d"), ("W4", +1, "k_d")),
    "varying_stiffness": (("W1", -1, "b_d"), ("W2", -1, "k_d"), ("W3", +1, "b_d"), ("W4", +1, "k_d"),
                          ("W7v", +1, "b_d")),
}


class FATWeights:
    """The estimated weights of one FAT target impedance and their update laws.

    Two families of weights:

    - linear ones, ``W1..W4`` (and ``W7v`` for time-varying stiffness), the rows
      of ``self.W`` (shape (m, n)): compensator ``s c W_i.Z / k'_e``;
    - the stiffness weight: ``W6``, a scalar (constant stiffness), compensator
      ``-k_f W6 e_f / k'_e``; or ``W6v``, a vector on the basis (time-varying
      stiffness), compensator ``-k_f (W6v . Z) e_f / k'_e``. ``self.w6`` is it
      as an array (length 1 or n).

    All start at zero. :meth:`update` integrates the laws once per control
    period with explicit Euler. All vector weights live in one matrix so that
    a control sample costs a handful of numpy calls.

    Parameters
    ----------
    variant : {"constant_stiffness", "varying_stiffness"}
    n : int
        Number of basis terms.
    b_d, k_d, k_f : float
        Target impedance coefficients of the force-controlled axis.
    k_e_guess : float
        k'_e, the designer's stiffness guess [N/m].
    Q : dict
        Scalar Q^-1 gains, keys ``Q1 Q2 Q3 Q4`` and ``Q6`` or ``Q6v, Q7v``.
    sigma : float
        sigma-modification constant (32) of the linear laws, 0 for the plain laws (10), (36).
    sigma6 : float, optional
        sigma of the stiffness law (the paper's sigma_k in (32)); default ``sigma``.
    dot : callable, optional
        ``dot(a, b) -> float`` of two 1-D arrays: the sums of the compensators and the norms
        (``M Z`` row by row, the Omega sum, ||W||). Default (None): numpy's ``@`` and ``vdot``,
        which hand them to BLAS and its order of summation. The C kernel sums in index order;
        tests/test_fast.py passes such a ``dot`` to compare the two bit for bit.
    """

    def __init__(self, variant: str, n: int, b_d: float, k_d: float, k_f: float,
                 k_e_guess: float, Q: dict, sigma: float = 0.0, sigma6: float | None = None,
                 dot=None) -> None:
        if variant not in LINEAR_LAWS:
            raise ValueError(f"unknown variant {variant!r}; expected one of {sorted(LINEAR_LAWS)}")
        laws = LINEAR_LAWS[variant]
        coef = {"b_d": b_d, "k_d": k_d}
        self.variant = variant
        self.varying = variant == "varying_stiffness"
        self.names = tuple(name for name, _, _ in laws)
        self.n = int(n)
        self.k_e_guess = float(k_e_guess)
        self.k_f = float(k_f)
        self.sigma = float(sigma)
        self.sigma6 = self.sigma if sigma6 is None else float(sigma6)
        m = len(laws)
        self._m = m
        sc = np.array([s * coef[c] for _, s, c in laws])  # s c of each linear law
        q = np.array([float(Q["Q" + name[1:]]) for name in self.names])
        self.q6 = float(Q["Q6v"] if self.varying else Q["Q6"])
        rows = m + 1 if self.varying else m
        # one matrix holds W1..W4 (, W7v) and, for varying stiffness, W6v as its last row
        self._M = np.zeros((rows, self.n))
        self.W = self._M[:m]
        self._w6 = 0.0  # W6 of the constant-stiffness law
        # per row: Omega weight (s c / k'_e; 0 for the W6v row), Q^-1, and Q^-1 s c (rate per e_f)
        self._sc = sc
        self._sc_over_ke = sc / self.k_e_guess
        self._omega_coef = np.append(self._sc_over_ke, [0.0] * (rows - m))
        self._q = np.append(q, [self.q6] * (rows - m))
        self._q_sc = np.append(q * sc, [0.0] * (rows - m))
        self._q_sigma = np.append(q * self.sigma, [self.q6 * self.sigma6] * (rows - m))
        self._h = None
        self._v = np.zeros(rows)  # M @ Z at the last sample
        self._dot = dot

    @property
    def w6(self) -> np.ndarray:
        """W6 (length-1 array) or W6v (a view of length n)."""
        return self._M[self._m] if self.varying else np.array([self._w6])

    def compensators(self, z: np.ndarray, e_f: float) -> tuple[float, float]:
        """(sum of the linear Omegas, the stiffness Omega) at this sample, from the current weights."""
        dot = self._dot
        v = self._M @ z if dot is None else np.array([dot(row, z) for row in self._M])
        self._v = v
        # (9), (35): Omega1..4 (, Omega7v) = s c W_i.Z / k'_e
        omega_lin = float(self._omega_coef @ v) if dot is None else dot(self._omega_coef, v)
        # (9): Omega6 = -k_f W6 e_f / k'_e; (35): Omega6v = -k_f (W6v . Z) e_f / k'_e
        w6z = float(v[self._m]) if self.varying else self._w6
        return omega_lin, -self.k_f * w6z * e_f / self.k_e_guess

    def linear_omegas(self, z: np.ndarray | None = None) -> np.ndarray:
        """Omega_i = s c (W_i . Z) / k'_e of each linear law, in ``self.names`` order.

        Without ``z``: the values of the last :meth:`compensators` call.
        """
        v = self._v[: self._m] if z is None else self.W @ z
        return self._sc_over_ke * v

    def stiffness_omega(self, z: np.ndarray, e_f: float) -> float:
        """Omega6 = -k_f W6 e_f / k'_e (9), or Omega6v = -k_f (W6v . Z) e_f / k'_e (35)."""
        w6z = float(self.w6 @ z) if self.varying else self._w6
        return -self.k_f * w6z * e_f / self.k_e_guess

    def rates(self, z: np.ndarray, e_f: float) -> tuple[np.ndarray, np.ndarray]:
        """Time derivatives (dW/dt, dw6/dt) of all weights at this instant."""
        # (10), (32), (36): dW_i = Q_i^-1 (s c Z e_f - sigma W_i)
        dW = self._q[: self._m, None] * (np.multiply.outer(self._sc * e_f, z) - self.sigma * self.W)
        z6 = z if self.varying else np.ones(1)
        # (10), (32): dW6 = -Q6^-1 (k_f e_f^2 + sigma W6); (36): dW6v = -Q6v^-1 (k_f Z e_f^2 + sigma W6v)
        dw6 = -self.q6 * (self.k_f * e_f * e_f * z6 + self.sigma6 * self.w6)
        return dW, dw6

    def update(self, z: np.ndarray, e_f: float, h: float) -> None:
        """One explicit-Euler step of length h of every update law (the rates use the weights before it)."""
        if h != self._h:
            self._h = h
            self._decay = (1.0 - h * self._q_sigma)[:, None]
            self._h_q_sc = h * self._q_sc
        M = self._M
        if self.sigma or self.sigma6:
            # (32): the -Q^-1 sigma W part of every law
            M *= self._decay
        # (10), (36): + h Q^-1 s c e_f Z, and for W6v - h Q6v^-1 k_f e_f^2 Z
        a = self._h_q_sc * e_f
        stiff = -h * self.q6 * self.k_f * e_f * e_f
        if self.varying:
            a[self._m] = stiff
        else:
            # (10), (32): W6 is a scalar
            self._w6 = self._w6 * (1.0 - h * self.sigma6 * self.q6) + stiff
        M += np.multiply.outer(a, z)

    def norm(self) -> float:
        """Euclidean norm of all weights together."""
        M = self._M
        mm = np.vdot(M, M) if self._dot is None else self._dot(M.ravel(), M.ravel())
        return float(np.sqrt(mm + self._w6 * self._w6))

    def stiffness_norm(self) -> float:
        """|W6| or ||W6v||: the stiffness weight, whose law (10)/(36) integrates e_f^2 and so
        drifts one way for as long as any force error remains, unless sigma (32) is on."""
        if not self.varying:
            return abs(self._w6)
        dot = np.vdot if self._dot is None else self._dot
        return float(np.sqrt(dot(self._M[self._m], self._M[self._m])))

    def as_dict(self) -> dict[str, np.ndarray]:
        """Copies of the weights by the paper's names (W1..W4, W6 or W6v, W7v)."""
        out = {name: self.W[i].copy() for i, name in enumerate(self.names)}
        out["W6v" if self.varying else "W6"] = self.w6.copy()
        return out

    def norms(self) -> dict[str, float]:
        """Euclidean norm of each weight vector (for plots of boundedness)."""
        return {k: float(np.linalg.norm(v)) for k, v in self.as_dict().items()}
