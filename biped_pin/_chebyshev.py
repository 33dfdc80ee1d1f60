"""Chebyshev interpolation on s in [0, 1] for spectrally accurate (cumulative) quadrature."""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import chebyshev as cheb

from ._jit import kernel


@kernel(nogil=True)
def _clenshaw(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Series c (k, degree + 1) at points x: numpy's ``chebval`` recurrence, operation for
    operation (so the same numbers to the last bit), without its Python loop over the degree."""
    k, m = c.shape
    out = np.empty((k, x.shape[0]))
    for r in range(k):
        for j in range(x.shape[0]):
            xj = x[j]
            if m == 1:
                c0, c1 = c[r, 0], 0.0
            elif m == 2:
                c0, c1 = c[r, 0], c[r, 1]
            else:
                x2 = 2.0 * xj
                c0, c1 = c[r, m - 2], c[r, m - 1]
                for i in range(3, m + 1):
                    tmp = c0
                    c0 = c[r, m - i] - c1
                    c1 = tmp + c1 * x2
            out[r, j] = c0 + c1 * xj
    return out


@functools.lru_cache(maxsize=8)
def _grid(n: int) -> tuple[np.ndarray, ...]:
    x = cheb.chebpts1(n)  # first-kind points in (-1, 1), ascending
    V = cheb.chebvander(x, n - 1)
    Vinv = np.linalg.inv(V)
    # Samples -> coefficients -> antiderivative from s = 0 is linear: one (n, n + 1) matrix.
    # chebint of the identity's rows integrates each T_k (ds = dx / 2; lbnd = -1 is s = 0).
    cumulative = Vinv.T @ cheb.chebint(np.eye(n), lbnd=-1.0, scl=0.5, axis=-1)
    nodes = (x + 1.0) / 2.0
    # T_0..T_n at the nodes, (n + 1, n): to degree n for the antiderivatives' series too.
    node_basis = np.ascontiguousarray(cheb.chebvander(x, n).T)
    for a in (x, Vinv, cumulative, nodes, node_basis):
        a.flags.writeable = False  # shared by every grid of this size
    return x, Vinv, cumulative, nodes, node_basis


@functools.lru_cache(maxsize=16)
def _uniform(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """``m`` uniform phases on [0, 1] and T_0..T_n there, (n + 1, m), for an n-node grid."""
    s = np.linspace(0.0, 1.0, m)
    basis = np.ascontiguousarray(cheb.chebvander(2.0 * s - 1.0, n).T)
    s.flags.writeable = basis.flags.writeable = False
    return s, basis


class ChebyshevGrid:
    """Interpolation nodes ``s_k`` in (0, 1) and operations on functions sampled there.

    Args:
        n: number of nodes (the interpolant has degree n - 1).

    Attributes:
        nodes: the nodes s_k [-].
        cumulative_matrix: samples at the nodes to the Chebyshev coefficients of their
            cumulative integral from 0 (:meth:`cumulative_integral` is ``values @`` it).
        node_basis: the Chebyshev polynomials at the nodes, one row per degree.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self._x, self._Vinv, self.cumulative_matrix, self.nodes, self.node_basis = _grid(n)

    def coefficients(self, values: np.ndarray) -> np.ndarray:
        """Chebyshev coefficients (in x = 2 s - 1) of samples at the nodes (last axis)."""
        return np.asarray(values) @ self._Vinv.T

    def cumulative_integral(self, values: np.ndarray) -> np.ndarray:
        """Coefficients of ``F(s) = int_0^s f`` for samples ``f`` at the nodes."""
        return np.asarray(values) @ self.cumulative_matrix

    def uniform(self, m: int) -> np.ndarray:
        """``m`` uniform phases on [0, 1] (ends included), the same read-only array each call,
        so that :meth:`at` evaluates series there with a cached basis."""
        return _uniform(self.n, m)[0]

    def at(self, coefficients: np.ndarray, s: np.ndarray | float) -> np.ndarray | float:
        """:meth:`evaluate`, by one matrix product on the grid's own nodes, on an array from
        :meth:`uniform` and at s = 1 (T_k(1) = 1: the sum of the coefficients); the same
        numbers to round-off."""
        c = np.asarray(coefficients, dtype=float)
        if isinstance(s, float) and s == 1.0:
            return c.sum(axis=-1)
        if s is self.nodes:
            return c @ self.node_basis[: c.shape[-1]]
        if isinstance(s, np.ndarray) and s.ndim == 1 and not s.flags.writeable:
            cached, basis = _uniform(self.n, s.size)
            if s is cached:
                return c @ basis[: c.shape[-1]]
        return self.evaluate(c, s)

    @staticmethod
    def evaluate(coefficients: np.ndarray, s: np.ndarray | float) -> np.ndarray:
        """Evaluate a series (from this class) at phases ``s``."""
        x = 2.0 * np.asarray(s, dtype=float) - 1.0
        c = np.asarray(coefficients, dtype=float)
        if c.ndim > 2 or c.size == 0:
            return cheb.chebval(x, c.T if c.ndim > 1 else c, tensor=True)
        rows = np.ascontiguousarray(c.reshape(-1, c.shape[-1]))
        out = _clenshaw(rows, np.ascontiguousarray(x.reshape(-1)))
        values = out.reshape(c.shape[:-1] + x.shape)
        return values if values.ndim else values[()]
