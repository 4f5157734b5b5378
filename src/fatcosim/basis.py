"""Fourier basis functions of the function approximation technique (FAT)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FourierBasis"]


class FourierBasis:
    """Truncated Fourier series ``Z(t) = [1, cos wt, sin wt, cos 2wt, sin 2wt, ...]``.

    The same basis serves Z1..Z4, Z6v and Z7v of the paper (Sec. 4 uses the
    first 11 terms, i.e. up to the 5th harmonic).

    Parameters
    ----------
    n : int
        Number of terms, >= 1 (odd n ends on a sine, even n on a cosine).
    period : float
        Fundamental period T_F [s], w = 2 pi / T_F. The paper asks for T_F
        longer than the simulated time so that the basis stays orthogonal
        over the run.
    """

    def __init__(self, n: int, period: float) -> None:
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period}")
        self.n = int(n)
        self.period = float(period)
        self.omega = 2.0 * math.pi / self.period
        # harmonic number of the cos terms (indices 1, 3, ...) and sin terms (2, 4, ...)
        self._kc = self.omega * np.arange(1, self.n // 2 + 1, dtype=float)
        self._ks = self.omega * np.arange(1, (self.n - 1) // 2 + 1, dtype=float)
        self._z = np.empty(self.n)
        self._z[0] = 1.0

    def __call__(self, t: float) -> np.ndarray:
        """Return Z(t) as a new array of shape (n,)."""
        z = self._z.copy()
        z[1::2] = np.cos(self._kc * t)
        z[2::2] = np.sin(self._ks * t)
        return z

    def __repr__(self) -> str:
        return f"FourierBasis(n={self.n}, period={self.period})"
