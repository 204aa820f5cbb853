"""The zero-gravity rest-to-rest family of section 5.1 in closed form.

``ydd(lambda) = M w(lambda)`` with a fixed vector ``w = (p, q_s, q_g)`` of quintics
(:func:`resultant.basis_quintics`) and ``M = [D / T^2, xi_s n_s, xi_g n_g]``; the resultant is
``-3528 F(c)`` with ``c`` the cross product of the rows of ``M`` and ``F`` an irreducible quintic
form (:func:`resultant_quintic`, :func:`zero_gravity_resultant`), and the singular set in
``(xi_s, xi_g)`` is an explicit curve (:func:`singular_xi_curve`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import sympy as sp
from numpy.polynomial import polynomial as P

from ..derivation import linearization as S
from ..derivation.boundary import derived_boundary_conditions
from ..derivation.septic import septic_matrix
from ..util.cache import lambdify
from .resultant import LAM, basis_coefficients, basis_quintics

__all__ = ["RESULTANT_CONSTANT", "resultant_quintic", "quintic_form", "ZeroGravityResultant", "zero_gravity_resultant",
           "plucker_vector", "cp_geometry", "ZeroGravityFamily", "zero_gravity_family", "singular_xi_curve"]

#: ``Res_lambda(m1 . w, m2 . w) = RESULTANT_CONSTANT * F(m1 x m2)`` (checked in the tests).
RESULTANT_CONSTANT = -3528


_C1, _C2, _C3 = sp.symbols("c_1 c_2 c_3", real=True)


@lru_cache(maxsize=None)
def resultant_quintic():
    """The quintic form ``F(c1, c2, c3)`` with ``Res(m1 . w, m2 . w) = -3528 F(m1 x m2)``.

    ``w = (p, q_s, q_g)`` (:func:`basis_quintics`).  The resultant of two
    quintics is homogeneous of degree 5 in each coefficient row and invariant
    (up to ``det^5``) under row operations, so it is a quintic in the cross
    product ``c = m1 x m2`` (the Plücker coordinates of ``M``).  It is
    obtained from the rows ``(c3, 0, -c1)`` and ``(0, c3, -c2)``, whose cross
    product is ``c3 c``, dividing by ``c3^5``; ``F`` is made primitive with a
    positive ``c1^5`` coefficient, and the constant fixed by one generic
    integer matrix.

    Returns
    -------
    (F, (c1, c2, c3)) : sympy expression and its symbols
    """
    p, qs, qg = basis_quintics()
    r1 = _C3 * p - _C1 * qg
    r2 = _C3 * qs - _C2 * qg
    res = sp.resultant(sp.Poly(r1, LAM), sp.Poly(r2, LAM))
    F = sp.cancel(res.as_expr() / _C3**5)
    poly = sp.Poly(F, _C1, _C2, _C3)
    _, prim = poly.primitive()
    if prim.coeff_monomial(_C1**5) < 0:
        prim = -prim
    return prim.as_expr(), (_C1, _C2, _C3)


@lru_cache(maxsize=None)
def _quintic_numeric():
    F, cs = resultant_quintic()
    return lambdify(cs, F, modules="numpy")


def quintic_form(c):
    """Numeric ``F(c)`` for ``c`` of shape (..., 3) (homogeneous of degree 5)."""
    c = np.asarray(c, dtype=float)
    return _quintic_numeric()(c[..., 0], c[..., 1], c[..., 2])


@lru_cache(maxsize=None)
def _quintic_gradient():
    F, cs = resultant_quintic()
    return lambdify(cs, [sp.diff(F, c) for c in cs], modules="numpy")


class ZeroGravityResultant(NamedTuple):
    """The resultant of section 5.1 in closed form, ``Res = -3528 F(c)``.

    Attributes
    ----------
    c : ndarray, shape (3,)
        :func:`plucker_vector`.
    value : float
        ``Res_lambda(ydd1, ydd2) = -3528 F(c)`` (equal to the 10 x 10 Sylvester
        determinant of the two quintics, see :func:`resultant`).
    distance : float
        ``|F(u)| / |grad F(u)|`` at ``u = c / |c|``: to first order the angle
        between ``c`` and the nearest point of the curve ``F = 0`` (0 when
        ``c = 0``).  Scale-free, and well conditioned where the Sylvester
        determinant is not.
    vanishes : bool
        ``c = 0`` (relative to its terms) or ``distance <= tol``: the two
        quintics have a common root somewhere in the complex plane, or at
        ``lambda = infinity``.
    """

    c: np.ndarray
    value: float
    distance: float
    vanishes: bool


def zero_gravity_resultant(start, goal, T, xi, *, K, tol=1e-8):
    """Closed-form resultant of the zero-gravity rest-to-rest plan (section 5.1, ``eta = 0``).

    Parameters
    ----------
    start, goal : LinkState (rest)
    T : float
    xi : pair ``(xi_s, xi_g)``
    K : float
    tol : float
        Threshold on :attr:`ZeroGravityResultant.distance`.

    Returns
    -------
    ZeroGravityResultant
    """
    c = plucker_vector(start, goal, T, xi, K=K)
    ys, yg, _, _ = cp_geometry(start, goal, K)
    D = np.linalg.norm(yg - ys)
    xs, xg = abs(float(xi[0])), abs(float(xi[1]))
    scale = xs * xg + (xs + xg) * D / T**2
    value = RESULTANT_CONSTANT * float(quintic_form(c))
    n = float(np.linalg.norm(c))
    if n <= 1e-12 * scale:
        return ZeroGravityResultant(c, value, 0.0, True)
    u = c / n
    dist = abs(float(quintic_form(u))) / float(np.linalg.norm(_quintic_gradient()(*u)))
    return ZeroGravityResultant(c, value, dist, dist <= tol)


def plucker_vector(start, goal, T, xi, *, K):
    """The cross product ``c`` of the rows of ``M = [D / T^2, xi_s n_s, xi_g n_g]``.

    Zero gravity, rest-to-rest, ``eta = 0`` (section 5.1).  With ``u x v =
    u1 v2 - u2 v1``: ``c1 = xi_s xi_g (n_s x n_g)``, ``c2 = xi_g (n_g x D) / T^2``,
    ``c3 = xi_s (D x n_s) / T^2``; ``D = y_g - y_s`` is the displacement of
    the centre of percussion.  The plan has a common root of ``ydd1, ydd2`` at
    ``lambda`` iff ``c`` is parallel to ``(p, q_s, q_g)(lambda)`` (or ``c = 0``).

    Returns
    -------
    ndarray, shape (3,)
    """
    ys, yg, ns, ng = cp_geometry(start, goal, K)
    D = yg - ys
    xs, xg = float(xi[0]), float(xi[1])
    cr = lambda u, v: u[0] * v[1] - u[1] * v[0]  # noqa: E731
    return np.array([xs * xg * cr(ns, ng), xg * cr(ng, D) / T**2, xs * cr(D, ns) / T**2])


def cp_geometry(start, goal, K):
    ys = np.array([start.x + K * math.cos(start.theta), start.y + K * math.sin(start.theta)])
    yg = np.array([goal.x + K * math.cos(goal.theta), goal.y + K * math.sin(goal.theta)])
    ns = np.array([math.cos(start.theta), math.sin(start.theta)])
    ng = np.array([math.cos(goal.theta), math.sin(goal.theta)])
    return ys, yg, ns, ng


@dataclass(frozen=True)
class ZeroGravityFamily:
    """Section 5.1 in closed form: zero gravity, rest-to-rest, ``eta_s = eta_g = 0``.

    Attributes
    ----------
    symbols : dict
        ``xs, ys, ths, xg, yg, thg, xis, xig, T, K`` (task) and ``lam``.
    start, goal : Matrix (4, 2)
        Boundary values derived from the forward maps (13), (14), (16), (19)
        of :func:`derivation.linearization.derivation`.
    ydd : Matrix (2, 1)
        ``(ydd1, ydd2)`` as quintics in ``lam`` (from :func:`derivation.septic.septic_matrix`).
    M : Matrix (2, 3)
        ``ydd = M (p, q_s, q_g)^T``; columns ``D / T^2``, ``xi_s n_s``, ``xi_g n_g``.
    c : Matrix (3, 1)
        Cross product of the rows of ``M``.
    leading : Matrix (2, 1)
        The ``lam^5`` coefficients of ``ydd1, ydd2``.
    """

    symbols: dict
    start: sp.Matrix
    goal: sp.Matrix
    ydd: sp.Matrix
    M: sp.Matrix
    c: sp.Matrix
    leading: sp.Matrix

    def resultant(self):
        """``Res_lam(ydd1, ydd2) = -3528 F(c)``, in the task symbols (not expanded)."""
        F, cs = resultant_quintic()
        return RESULTANT_CONSTANT * F.subs(dict(zip(cs, self.c)), simultaneous=True)


@lru_cache(maxsize=None)
def zero_gravity_family():
    """Derive the zero-gravity rest-to-rest family of section 5.1 (see :class:`ZeroGravityFamily`)."""
    xs, ys, ths, xg, yg, thg = sp.symbols("x_s y_s theta_s x_g y_g theta_g", real=True)
    xis, xig = sp.symbols("xi_s xi_g", real=True)
    T = sp.Symbol("T", positive=True)
    K = S.K
    bc = derived_boundary_conditions
    start = bc(xs, ys, ths, xi=xis, eta=0, g0=0)
    goal = bc(xg, yg, thg, xi=xig, eta=0, g0=0)
    C = septic_matrix()
    ydd = []
    for i in range(2):
        b = sp.Matrix([start[k, i] * T**k for k in range(4)] + [goal[k, i] * T**k for k in range(4)])
        a = C * b
        ydd.append(sp.expand(sp.diff(sum(a[j] * LAM**j for j in range(8)), LAM, 2) / T**2))
    ydd = sp.Matrix(ydd)
    # Columns of M from the derived boundary values; ydd = M w is then checked exactly.
    M = sp.Matrix.hstack((goal[0, :] - start[0, :]).T / T**2, start[2, :].T, goal[2, :].T)
    w = sp.Matrix(basis_quintics())
    if sp.expand(ydd - M * w) != sp.zeros(2, 1):
        raise AssertionError("ydd is not M (p, q_s, q_g): the septic or the basis changed")
    c = sp.Matrix([sp.factor_terms(sp.expand(M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1])),
                   sp.factor_terms(sp.expand(M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2])),
                   sp.factor_terms(sp.expand(M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]))])
    leading = sp.Matrix([sp.Poly(e, LAM).coeff_monomial(LAM**5) for e in ydd])
    syms = dict(xs=xs, ys=ys, ths=ths, xg=xg, yg=yg, thg=thg, xis=xis, xig=xig, T=T, K=K, lam=LAM)
    return ZeroGravityFamily(syms, start, goal, ydd, M, c, leading)


def singular_xi_curve(start, goal, T, lam, *, K):
    """The exact singular set in the ``(xi_s, xi_g)`` plane, zero gravity, rest-to-rest.

    ``rho`` vanishes at ``t = lam T`` iff ``c`` is parallel to ``(p, q_s,
    q_g)(lam)``, i.e. iff ``xi_s = a p / (s q_s)`` and ``xi_g = b p / (s
    q_g)`` with ``s = n_s x n_g``, ``a = (n_g x D) / T^2``, ``b = (D x n_s) /
    T^2`` (requires ``s != 0``).  Sweeping ``lam`` over (0, 1) traces every
    singular pair ``(xi_s, xi_g)`` of the task.

    Parameters
    ----------
    lam : array_like
        Singular instants, as fractions of ``T``.

    Returns
    -------
    (xi_s, xi_g) : ndarrays (``inf`` where ``q_s`` or ``q_g`` vanishes)
    """
    ys, yg, ns, ng = cp_geometry(start, goal, K)
    D = yg - ys
    s = ns[0] * ng[1] - ns[1] * ng[0]
    if abs(s) < 1e-15:
        raise ValueError("theta_g = theta_s (mod pi): the singular set is not a curve in xi")
    a = (ng[0] * D[1] - ng[1] * D[0]) / T**2
    b = (D[0] * ns[1] - D[1] * ns[0]) / T**2
    B = basis_coefficients()
    lam = np.asarray(lam, dtype=float)
    p, qs, qg = (P.polyval(lam, B[k]) for k in range(3))
    with np.errstate(divide="ignore", invalid="ignore"):
        return a * p / (s * qs), b * p / (s * qg)
