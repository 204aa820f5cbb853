"""The 7th-degree interpolation (25), numerically: coefficients and time derivatives 0..4, vectorised.

The coefficient map is the exact rational matrix of :func:`derivation.septic.septic_matrix`.
"""

from __future__ import annotations

from functools import lru_cache
from math import factorial

import numpy as np

from ..derivation.septic import DEGREE, septic_matrix

__all__ = ["FALLING", "septic_coefficients", "septic_solve", "septic_derivatives"]

_N = DEGREE + 1


@lru_cache(maxsize=None)
def _numeric_matrix():
    return np.array(septic_matrix().tolist(), dtype=float)


# FALLING[k, j] = j! / (j - k)!: the k-th derivative of lambda^j is FALLING[k, j] lambda^(j-k).
FALLING = np.array([[factorial(j) // factorial(j - k) if j >= k else 0 for j in range(_N)]
                     for k in range(_N)], dtype=float)


def septic_coefficients(start, goal, T):
    """Coefficients a0..a7 of (25) in normalised time ``lambda = t / T``.

    Parameters
    ----------
    start, goal : array_like, shape (4, ...)
        Derivatives 0..3 (in time units) at ``t = 0`` and ``t = T``; trailing
        axes (e.g. the two outputs) are carried along.
    T : float
        Duration, > 0.

    Returns
    -------
    ndarray, shape (8, ...)
    """
    T = float(T)
    if not np.isfinite(T) or T <= 0:
        raise ValueError(f"T must be finite and > 0, got {T}")
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    if start.shape[:1] != (4,) or goal.shape != start.shape:
        raise ValueError(f"start and goal must both have shape (4, ...), got {start.shape} and {goal.shape}")
    return septic_solve(start, goal, T)


def septic_solve(start, goal, T):
    """:func:`septic_coefficients` without the checks (arrays of shape (4, ...), T > 0)."""
    scale = (T ** np.arange(4.0)).reshape((4,) + (1,) * (start.ndim - 1))
    b = np.concatenate([start * scale, goal * scale])
    return (_numeric_matrix() @ b.reshape(8, -1)).reshape(b.shape)


def septic_derivatives(a, T, t, order=4):
    """Time derivatives 0..order of the polynomial (25) at times ``t``.

    Parameters
    ----------
    a : array_like, shape (8, ...)
        Coefficients from :func:`septic_coefficients`.
    T : float
    t : array_like, shape (N,)
        Times in [0, T] (not checked here; extrapolation is plain polynomial).
    order : int, at most 7

    Returns
    -------
    ndarray, shape (N, order + 1, ...)
        ``out[n, k] = d^k y / dt^k (t[n])``.
    """
    a = np.asarray(a, dtype=float)
    lam = np.atleast_1d(np.asarray(t, dtype=float)) / T
    trailing = a.shape[1:]
    flat_a = a.reshape(_N, -1)
    # Time on the last axis in memory: each series below, and each one a caller takes out
    # (out[:, k, i]), is contiguous; the result is a view with the documented shape.
    out = np.empty((order + 1, flat_a.shape[1], lam.size))
    # Horner's rule per derivative and output, in plain ufuncs: a matrix product with the
    # powers of lambda goes through multithreaded BLAS, which on a shared 2-core machine
    # was up to 8x slower on 10^5 times than this.
    for k in range(order + 1):
        ck = (FALLING[k, k:] / T**k)[:, None] * flat_a[k:]
        for i in range(ck.shape[1]):
            acc = out[k, i]
            acc.fill(ck[-1, i])
            for c in ck[-2::-1, i]:
                acc *= lam
                acc += c
    return np.moveaxis(out.reshape((order + 1,) + trailing + (lam.size,)), -1, 0)
