"""Bezier polynomials of the virtual constraints (CONVENTIONS.md).

``h(s) = sum_k alpha_k C(M, k) s^k (1 - s)^(M - k)`` for ``s`` in [0, 1], with ``alpha`` of shape
``(n_outputs, M + 1)``. All functions are vectorised over ``s`` and return arrays of shape
``(n_outputs, len(s))`` for an array ``s`` (``(n_outputs,)`` for a scalar).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .._validation import finite_array
from ..exceptions import StateError

__all__ = ["bernstein", "bezier", "bezier_derivative", "bezier_second_derivative"]


def _phases(s: object) -> np.ndarray:
    """``s`` as a float array of finite phases (:class:`StateError` otherwise)."""
    return finite_array(s, "phase s")


def _coefficients(alpha: object) -> np.ndarray:
    """``alpha`` as a finite float array of shape (n_outputs, M + 1)."""
    out = finite_array(alpha, "alpha")
    if out.ndim != 2:
        raise StateError(f"alpha must have shape (n, M + 1), got shape {out.shape}")
    return out


def bernstein(order: int, s: np.ndarray) -> np.ndarray:
    """Bernstein basis ``C(M, k) s^k (1 - s)^(M - k)``, shape ``(M + 1,) + s.shape``."""
    if not isinstance(order, (int, np.integer)) or isinstance(order, bool) or order < 0:
        raise StateError(f"order must be an integer >= 0, got {order!r}")
    s = _phases(s)
    k, binomials = _binomials(int(order))
    shape = (-1,) + (1,) * s.ndim
    k = k.reshape(shape)
    return binomials.reshape(shape) * s**k * (1.0 - s) ** (order - k)


@functools.lru_cache(maxsize=32)
def _binomials(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Exponents ``k = 0..M`` and the exact binomials ``C(M, k)`` as floats (read-only)."""
    k = np.arange(order + 1)
    binomials = np.array([float(math.comb(order, int(i))) for i in k])
    k.flags.writeable = binomials.flags.writeable = False
    return k, binomials


def _evaluate(alpha: np.ndarray, s: np.ndarray) -> np.ndarray:
    order = alpha.shape[1] - 1
    if order < 0:
        return np.zeros((alpha.shape[0], *np.shape(s)))
    basis = bernstein(order, s)
    return (alpha @ basis.reshape(order + 1, -1)).reshape((alpha.shape[0], *basis.shape[1:]))


def bezier(alpha: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Value of the Bezier polynomials with control points ``alpha`` at phase ``s``."""
    return _evaluate(_coefficients(alpha), s)


def bezier_derivative(alpha: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """dh/ds: a Bezier polynomial of order M - 1 with points ``M (alpha_{k+1} - alpha_k)``."""
    a = _coefficients(alpha)
    order = a.shape[1] - 1
    return _evaluate(order * np.diff(a, axis=1), s)


def bezier_second_derivative(alpha: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """d2h/ds2: order M - 2 with points ``M (M - 1) (alpha_{k+2} - 2 alpha_{k+1} + alpha_k)``."""
    a = _coefficients(alpha)
    order = a.shape[1] - 1
    return _evaluate(order * (order - 1) * np.diff(a, n=2, axis=1), s)
