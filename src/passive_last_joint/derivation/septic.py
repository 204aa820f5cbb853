"""The 7th-degree interpolation (25): the exact map from boundary values to the coefficients a0..a7.

``y(t) = sum_j a_j lambda^j`` with ``lambda = t / T`` meets four derivatives at
each end.  The coefficients are linear in the scaled boundary values
``(y_s, T dy_s, T^2 ddy_s, T^3 y3_s, y_g, T dy_g, T^2 ddy_g, T^3 y3_g)``; the
8 x 8 rational matrix of that map is obtained *once* by solving the boundary
conditions with SymPy (:func:`septic_matrix`), not typed in.  The book
compares it with the printed a0..a7 (:func:`paper.printed_septic`); the numeric
evaluation is :mod:`maps.septic`.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

__all__ = ["DEGREE", "septic_matrix", "symbolic_coefficients"]

DEGREE = 7
_N = DEGREE + 1
_ORDERS = 4  # derivatives matched at each end: 0..3


@lru_cache(maxsize=None)
def septic_matrix() -> sp.Matrix:
    """Exact map from scaled boundary values to the coefficients a0..a7.

    Solves ``d^k/dlambda^k y(lambda0) = T^k y^{(k)}(t0)`` for ``k = 0..3`` and
    ``lambda0 in {0, 1}``.

    Returns
    -------
    sympy.Matrix, 8 x 8, rational
        ``a = C @ (y_s, T dy_s, T^2 ddy_s, T^3 y3_s, y_g, T dy_g, T^2 ddy_g, T^3 y3_g)``.
    """
    lam = sp.Symbol("lambda")
    basis = [lam**j for j in range(_N)]
    rows = [[sp.diff(p, lam, k).subs(lam, end) for p in basis]
            for end in (0, 1) for k in range(_ORDERS)]
    return sp.Matrix(rows).inv()


def symbolic_coefficients(start, goal, T):
    """The coefficients a0..a7 of (25) as SymPy expressions of symbolic boundary values.

    Parameters
    ----------
    start, goal : sequences of 4 SymPy expressions
        Derivatives 0..3 at ``t = 0`` and ``t = T``.
    T : SymPy expression

    Returns
    -------
    list of 8 expressions, ``septic_matrix()`` times the scaled boundary values.
    """
    b = sp.Matrix([v * T**k for k, v in enumerate(start)] + [v * T**k for k, v in enumerate(goal)])
    return list(septic_matrix() * b)
