"""Chebyshev interpolation on s in [0, 1] for spectrally accurate (cumulative) quadrature."""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import chebyshev as cheb


@functools.lru_cache(maxsize=8)
def _grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    x = cheb.chebpts1(n)  # first-kind points in (-1, 1), ascending
    V = cheb.chebvander(x, n - 1)
    return x, np.linalg.inv(V)


class ChebyshevGrid:
    """Interpolation nodes ``s_k`` in (0, 1) and operations on functions sampled there.

    Args:
        n: number of nodes (the interpolant has degree n - 1).
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self._x, self._Vinv = _grid(n)
        self.nodes = (self._x + 1.0) / 2.0

    def coefficients(self, values: np.ndarray) -> np.ndarray:
        """Chebyshev coefficients (in x = 2 s - 1) of samples at the nodes (last axis)."""
        return np.asarray(values) @ self._Vinv.T

    def cumulative_integral(self, values: np.ndarray) -> np.ndarray:
        """Coefficients of ``F(s) = int_0^s f`` for samples ``f`` at the nodes."""
        c = self.coefficients(values)
        # ds = dx / 2; lbnd = -1 is s = 0.
        return cheb.chebint(c, lbnd=-1.0, scl=0.5, axis=-1)

    @staticmethod
    def evaluate(coefficients: np.ndarray, s: np.ndarray | float) -> np.ndarray:
        """Evaluate a series (from this class) at phases ``s``."""
        x = 2.0 * np.asarray(s, dtype=float) - 1.0
        c = np.asarray(coefficients)
        return cheb.chebval(x, c.T if c.ndim > 1 else c, tensor=True)
