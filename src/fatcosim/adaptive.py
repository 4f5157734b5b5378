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

    - linear ones, ``W1..W4`` (and ``W7v`` for time-varying stiffness), one row
      each of ``self.W`` (shape (m, n)): compensator ``s c W_i.Z / k'_e``;
    - the stiffness weight ``W6`` (a scalar, constant stiffness) or ``W6v``
      (a vector on the basis, time-varying stiffness), ``self.w6``:
      compensator ``-k_f (W6 . Z6) e_f / k'_e`` with Z6 = [1] or Z.

    All start at zero. :meth:`update` integrates the laws once per control
    period with explicit Euler.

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
        sigma-modification constant (32), 0 for the plain laws (10), (36).
    """

    def __init__(self, variant: str, n: int, b_d: float, k_d: float, k_f: float,
                 k_e_guess: float, Q: dict, sigma: float = 0.0) -> None:
        if variant not in LINEAR_LAWS:
            raise ValueError(f"unknown variant {variant!r}; expected one of {sorted(LINEAR_LAWS)}")
        laws = LINEAR_LAWS[variant]
        coef = {"b_d": b_d, "k_d": k_d}
        self.variant = variant
        self.names = tuple(name for name, _, _ in laws)
        self.k_e_guess = float(k_e_guess)
        self.k_f = float(k_f)
        self.sigma = float(sigma)
        # s c of each linear law
        self._sc = np.array([s * coef[c] for _, s, c in laws])
        self._sc_over_ke = self._sc / self.k_e_guess
        self._q = np.array([float(Q["Q" + name[1:]]) for name in self.names])[:, None]
        self.varying = variant == "varying_stiffness"
        self.q6 = float(Q["Q6v"] if self.varying else Q["Q6"])
        self.n = int(n)
        self.W = np.zeros((len(laws), self.n))
        self.w6 = np.zeros(self.n if self.varying else 1)

    def _z6(self, z: np.ndarray) -> np.ndarray:
        return z if self.varying else np.ones(1)

    def linear_omegas(self, z: np.ndarray) -> np.ndarray:
        """Omega_i = s c (W_i . Z) / k'_e for each linear law, in ``self.names`` order (9), (35)."""
        return self._sc_over_ke * (self.W @ z)

    def stiffness_omega(self, z: np.ndarray, e_f: float) -> float:
        """Omega6 = -k_f W6 e_f / k'_e (9), or Omega6v = -k_f (W6v . Z) e_f / k'_e (35)."""
        return -self.k_f * float(self.w6 @ self._z6(z)) * e_f / self.k_e_guess

    def rates(self, z: np.ndarray, e_f: float) -> tuple[np.ndarray, np.ndarray]:
        """Time derivatives (dW/dt, dw6/dt) of all weights at this instant."""
        # (10), (32), (36): dW_i = Q_i^-1 (s c Z e_f - sigma W_i)
        dW = self._q * (np.outer(self._sc * e_f, z) - self.sigma * self.W)
        # (10), (32): dW6 = -Q6^-1 (k_f e_f^2 + sigma W6); (36): dW6v = -Q6v^-1 (k_f Z e_f^2 + sigma W6v)
        dw6 = -self.q6 * (self.k_f * e_f * e_f * self._z6(z) + self.sigma * self.w6)
        return dW, dw6

    def update(self, z: np.ndarray, e_f: float, h: float) -> None:
        """One explicit-Euler step of length h of every update law."""
        dW, dw6 = self.rates(z, e_f)
        self.W += h * dW
        self.w6 += h * dw6

    def as_dict(self) -> dict[str, np.ndarray]:
        """Copies of the weights by the paper's names (W1..W4, W6 or W6v, W7v)."""
        out = {name: self.W[i].copy() for i, name in enumerate(self.names)}
        out["W6v" if self.varying else "W6"] = self.w6.copy()
        return out

    def norms(self) -> dict[str, float]:
        """Euclidean norm of each weight vector (for plots of boundedness)."""
        return {k: float(np.linalg.norm(v)) for k, v in self.as_dict().items()}
