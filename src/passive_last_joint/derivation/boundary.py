"""Boundary conditions of sections 5.1 and 5.2: the flat coordinates (13)-(19) of a rest or moving state.

The printed vectors are in :func:`paper.printed_boundary_conditions`; chapter 3 compares the two.
"""

from __future__ import annotations

import sympy as sp

from . import linearization as S

__all__ = ["derived_boundary_conditions"]


def derived_boundary_conditions(x, y, theta, dx=0, dy=0, dtheta=0, *, xi=S.xi, eta=S.eta, g0=S.g0, K=S.K):
    """Flat coordinates (13), (14), (16), (19) of a state, from :func:`derivation.linearization.derivation`.

    Returns
    -------
    sympy.Matrix, shape (4, 2)
        Row ``k``: k-th derivative of ``(y1, y2)``.
    """
    d = S.derivation()
    sub = {S.x: x, S.y: y, S.theta: theta, S.dx: dx, S.dy: dy, S.dtheta: dtheta,
           S.xi: xi, S.eta: eta, S.g0: g0, S.K: K}
    rows = [[sp.expand(m[i].subs(sub, simultaneous=True)) for i in range(2)] for m in d.flat]
    return sp.Matrix(rows)
