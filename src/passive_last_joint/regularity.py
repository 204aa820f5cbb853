"""When does a septic plan (25) meet the singularity rho = 0?  Sections 5.1-5.2, eqs. (27)-(29).

On a phase of a plan, by (24),

.. math::  \\rho^2 = \\ddot y_1^2 + (\\ddot y_2 + g_0)^2 ,

and both components are quintics in the normalised time ``lambda = t / T``.
So the plan is singular exactly when ``w1 = ydd1`` and ``w2 = ydd2 + g0`` have
a common **real root in [0, 1]**.  This module gives

* the two quintics (:func:`acceleration_polynomials`), for a plan or for
  boundary values, one at a time or in batches;
* their Sylvester resultant (:func:`sylvester_matrix`, :func:`resultant`,
  :func:`resultant_condition`).  The resultant vanishes when the quintics
  have a common root *anywhere in the complex plane* (or when both leading
  coefficients vanish), which is necessary, not sufficient, for a singular
  plan;
* the decision on [0, T] itself: :func:`direct_common_roots` (roots of both
  quintics, paired), :func:`singular_times` (confirmed by the exact minimum of
  |rho|), :func:`plan_regularity` (adds the sign condition on rho), and
  :func:`exact_common_roots` (SymPy gcd and Sturm count, for exact data);
* the zero-gravity rest-to-rest family of section 5.1 in closed form
  (:func:`zero_gravity_family`): ``ydd(lambda) = M w(lambda)`` with a fixed
  vector ``w = (p, q_s, q_g)`` of quintics and ``M = [D / T^2, xi_s n_s, xi_g
  n_g]``; the resultant is ``-3528 F(c)`` with ``c`` the cross product of the
  rows of ``M`` and ``F`` an irreducible quintic form (:func:`resultant_quintic`,
  :func:`zero_gravity_resultant`);
* the paper's printed conditions as verdicts (:func:`paper_conditions`);
* vectorised maps of min |rho| over a grid of ``(xi_s, xi_g)`` or of goal
  positions (:func:`singularity_map`, :func:`goal_position_map`), and the
  exact singular curve of the zero-gravity family (:func:`singular_xi_curve`);
* random task families and the three verdicts on each (:func:`sample_tasks`,
  :func:`task_verdicts`, :func:`batch_verdicts`, :func:`agreement_table`);
* the boundary vectors of sections 5.1-5.2, derived and as printed
  (:func:`derived_boundary_conditions`, :func:`printed_boundary_conditions`).

Polynomial coefficient arrays are ordered from the constant term up
(``numpy.polynomial`` convention), in ``lambda``, in m/s^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import sympy as sp
from numpy.polynomial import polynomial as P

from . import paper as _paper
from . import symbolic as S
from .planning import RHO_RTOL, LinkState, Plan, boundary_conditions, plan_transfer
from .septic import septic_coefficients, septic_matrix

__all__ = [
    "LAM", "basis_quintics", "acceleration_polynomials", "sylvester_matrix", "resultant",
    "ResultantCondition", "resultant_condition", "ZeroGravityFamily", "zero_gravity_family",
    "resultant_quintic", "RESULTANT_CONSTANT", "plucker_vector", "quintic_form",
    "ZeroGravityResultant", "zero_gravity_resultant",
    "direct_common_roots", "singular_times", "PlanRegularity", "plan_regularity",
    "min_abs_rho_batch", "exact_common_roots",
    "ExactRoots", "PaperConditions", "paper_conditions", "paper_line_xi_g",
    "singular_xi_curve", "xi_on_singular_curve", "SingularityMap", "singularity_map",
    "goal_position_map", "derived_boundary_conditions", "printed_boundary_conditions",
    "Task", "FAMILIES", "sample_tasks", "task_verdicts", "batch_verdicts", "agreement_table",
]

#: The normalised time ``lambda = t / T`` of the symbolic results.
LAM = sp.Symbol("lambda", real=True)


# --- the three basis quintics ---------------------------------------------------------------

@lru_cache(maxsize=None)
def basis_quintics():
    """The quintics ``(p, q_s, q_g)`` of the zero-gravity rest-to-rest family, derived from (25).

    For boundary values ``(y_s, 0, ydd_s, 0)`` and ``(y_g, 0, ydd_g, 0)`` the
    acceleration of the septic (25) is
    ``ydd(t) = (y_g - y_s) p(lambda) / T^2 + ydd_s q_s(lambda) + ydd_g q_g(lambda)``.
    Each is the second ``lambda``-derivative of the septic with one unit
    boundary value, from :func:`septic.septic_matrix`.

    Returns
    -------
    tuple of three sympy expressions in :data:`LAM`
    """
    C = septic_matrix()

    def second(k):
        a = C[:, k]
        return sp.expand(sp.diff(sum(a[j] * LAM**j for j in range(8)), LAM, 2))

    return second(4), second(2), second(6)


@lru_cache(maxsize=None)
def _basis_numeric():
    """(3, 6) array: coefficients (constant first) of p, q_s, q_g."""
    return np.array([[float(sp.Poly(b, LAM).coeff_monomial(LAM**j)) for j in range(6)]
                     for b in basis_quintics()])


# --- the two quintics of a plan ------------------------------------------------------------

def _second_derivative_coeffs(a, T):
    """(8, ...) septic coefficients in lambda -> (6, ...) coefficients of ydd(t) in lambda."""
    j = np.arange(2, 8).reshape((-1,) + (1,) * (a.ndim - 1))
    return j * (j - 1) * a[2:] / T**2


def acceleration_polynomials(plan_or_start, goal=None, T=None, *, g0=None, phase=0):
    """The quintics ``w1 = ydd1`` and ``w2 = ydd2 + g0`` of one phase, in ``lambda``.

    ``|(w1, w2)(lambda)| = |rho(lambda T)|`` by (24).

    Parameters
    ----------
    plan_or_start : Plan or array_like, shape (..., 4, 2)
        Either a :class:`planning.Plan` (then ``goal`` and ``T`` must be
        omitted), or the flat coordinates at the start of the phase, e.g. from
        :func:`planning.boundary_conditions`; leading axes make a batch.
    goal : array_like, shape (..., 4, 2), optional
        Flat coordinates at the end of the phase (broadcast with the start).
    T : float, optional
        Duration of the phase.
    g0 : float, optional
        Gravity; taken from the plan, else 0.
    phase : int
        Which phase of a plan (default the first).

    Returns
    -------
    (w1, w2) : ndarrays, shape (..., 6)
        Coefficients from the constant term up, in m/s^2.
    """
    if isinstance(plan_or_start, Plan):
        if goal is not None or T is not None:
            raise ValueError("pass either a Plan or (start, goal, T), not both")
        plan = plan_or_start
        if not 0 <= phase < plan.n_phases:
            raise ValueError(f"phase must be in 0..{plan.n_phases - 1}, got {phase}")
        a = plan.coefficients[phase]
        duration = plan.times[phase + 1] - plan.times[phase]
        g0 = plan.g0 if g0 is None else float(g0)
        acc = _second_derivative_coeffs(a, duration)
        w1, w2 = acc[:, 0].copy(), acc[:, 1].copy()
        w2[0] += g0
        return w1, w2
    if goal is None or T is None:
        raise ValueError("boundary values need both goal and T")
    g0 = 0.0 if g0 is None else float(g0)
    start = np.asarray(plan_or_start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    start, goal = np.broadcast_arrays(start, goal)
    if start.shape[-2:] != (4, 2):
        raise ValueError(f"start and goal must have shape (..., 4, 2), got {start.shape}")
    # septic_coefficients carries trailing axes: move the batch behind (4, 2).
    s = np.moveaxis(start, (-2, -1), (0, 1))
    g = np.moveaxis(goal, (-2, -1), (0, 1))
    a = septic_coefficients(s, g, T)                        # (8, 2, ...)
    acc = _second_derivative_coeffs(a, float(T))            # (6, 2, ...)
    acc = np.moveaxis(acc, (0, 1), (-1, -2))                # (..., 2, 6)
    w1 = acc[..., 0, :].copy()
    w2 = acc[..., 1, :].copy()
    w2[..., 0] += g0
    return w1, w2


# --- resultant ------------------------------------------------------------------------------

def sylvester_matrix(f, g):
    """Sylvester matrix of two polynomials with *formal* degrees ``len - 1``.

    Parameters
    ----------
    f, g : array_like, shape (..., n + 1) and (..., m + 1)
        Coefficients from the constant term up; leading zeros are kept (formal
        degree), so the determinant vanishes when both leading coefficients do.

    Returns
    -------
    ndarray, shape (..., n + m, n + m)
        Rows: ``m`` shifts of ``f`` then ``n`` shifts of ``g``, highest power first.
    """
    f = np.asarray(f, dtype=float)
    g = np.asarray(g, dtype=float)
    n, m = f.shape[-1] - 1, g.shape[-1] - 1
    batch = np.broadcast_shapes(f.shape[:-1], g.shape[:-1])
    out = np.zeros(batch + (n + m, n + m))
    fr = np.broadcast_to(f[..., ::-1], batch + (n + 1,))
    gr = np.broadcast_to(g[..., ::-1], batch + (m + 1,))
    for i in range(m):
        out[..., i, i:i + n + 1] = fr
    for i in range(n):
        out[..., m + i, i:i + m + 1] = gr
    return out


def resultant(f, g):
    """Numeric resultant ``det(sylvester_matrix(f, g))`` (vectorised over leading axes)."""
    return np.linalg.det(sylvester_matrix(f, g))


class ResultantCondition(NamedTuple):
    """The resultant test of section 5.1 on one phase.

    Attributes
    ----------
    value : float
        ``Res(w1, w2)`` with formal degree 5, in (m/s^2)^10.
    normalized : float
        ``value / det(W W^T)^(5/2)``, ``W`` the 2 x 6 matrix of coefficient
        rows: the resultant of an orthonormal basis ``(v1, v2)`` of the span
        of ``(w1, w2)``.  Since ``Res(a w1 + b w2, c w1 + d w2) = (ad - bc)^5
        Res(w1, w2)`` for equal formal degrees, it depends only on that span
        (not on units or scaling) and is at most 1 in magnitude (Hadamard).
    leading : tuple of float
        The leading (lambda^5) coefficients of ``w1`` and ``w2``.
    vanishes : bool
        ``|normalized| <= rtol``: the quintics have a common root somewhere in
        the complex plane, or both leading coefficients vanish.  This does
        **not** decide the singularity: see :func:`singular_times`.
    """

    value: float
    normalized: float
    leading: tuple
    vanishes: bool


def resultant_condition(plan_or_start, goal=None, T=None, *, g0=None, phase=0, rtol=1e-16):
    """Resultant of ``ydd1`` and ``ydd2 + g0`` for a plan phase or boundary values.

    Parameters are those of :func:`acceleration_polynomials`; ``rtol`` is the
    threshold on the normalised resultant below which it counts as zero.

    Notes
    -----
    The Sylvester determinant in the monomial basis is badly scaled: for
    regular plans of section 5.1 its normalised value is typically 1e-15 to
    1e-6, on exactly singular data (rounded to floats) below 1e-17.  The
    default ``rtol`` sits in that gap, but it is a heuristic; for the
    zero-gravity rest-to-rest family use :func:`zero_gravity_resultant`
    (well conditioned), and for exact data SymPy's ``resultant``.

    Returns
    -------
    ResultantCondition
    """
    w1, w2 = acceleration_polynomials(plan_or_start, goal, T, g0=g0, phase=phase)
    value = float(resultant(w1, w2))
    W = np.stack([w1, w2])
    gram = float(np.linalg.det(W @ W.T))
    norm = value / gram**2.5 if gram > 0 else 0.0
    return ResultantCondition(value, float(norm), (float(w1[-1]), float(w2[-1])), abs(norm) <= rtol)


# --- the zero-gravity rest-to-rest family in closed form ----------------------------------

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
    return sp.lambdify(cs, F, modules="numpy")


def quintic_form(c):
    """Numeric ``F(c)`` for ``c`` of shape (..., 3) (homogeneous of degree 5)."""
    c = np.asarray(c, dtype=float)
    return _quintic_numeric()(c[..., 0], c[..., 1], c[..., 2])


@lru_cache(maxsize=None)
def _quintic_gradient():
    F, cs = resultant_quintic()
    return sp.lambdify(cs, [sp.diff(F, c) for c in cs], modules="numpy")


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
    ys, yg, _, _ = _geometry(start, goal, K)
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
    ys, yg, ns, ng = _geometry(start, goal, K)
    D = yg - ys
    xs, xg = float(xi[0]), float(xi[1])
    cr = lambda u, v: u[0] * v[1] - u[1] * v[0]  # noqa: E731
    return np.array([xs * xg * cr(ns, ng), xg * cr(ng, D) / T**2, xs * cr(D, ns) / T**2])


def _geometry(start, goal, K):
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
        of :func:`symbolic.derivation`.
    ydd : Matrix (2, 1)
        ``(ydd1, ydd2)`` as quintics in ``lam`` (from :func:`septic.septic_matrix`).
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


# --- deciding the singularity on [0, 1] ------------------------------------------------------

def _real_roots_in(coeffs, lo=0.0, hi=1.0, imag_tol=1e-7, edge=1e-9):
    c = np.trim_zeros(np.asarray(coeffs, dtype=float), "b")
    if c.size <= 1:
        return np.array([])
    r = P.polyroots(c)
    r = r[np.abs(r.imag) <= imag_tol * (1 + np.abs(r.real))].real
    r = r[(r >= lo - 1e-3) & (r <= hi + 1e-3)]
    dc = P.polyder(c)
    for _ in range(4):   # Newton polish (small leading coefficients spoil polyroots)
        den = P.polyval(r, dc)
        r = np.where(den != 0, r - P.polyval(r, c) / np.where(den != 0, den, 1.0), r)
    return np.clip(r[(r >= lo - edge) & (r <= hi + edge)], lo, hi)


def direct_common_roots(w1, w2, *, tol=1e-6, zero_tol=1e-12, rtol=RHO_RTOL):
    """Common real roots in [0, 1] of two polynomials, from the roots of each.

    The real roots of both in [0, 1] (``numpy.polynomial.polynomial.polyroots``,
    polished by Newton steps) are candidates; a root ``r`` of one is common
    when the other has a root closer than ``tol``, or when the other's value
    at ``r`` is at most ``rtol`` times ``max |(w1, w2)|`` on [0, 1] (which
    catches a polynomial that is zero up to round-off, e.g. ``ydd1`` of a
    vertical swing-up).  A polynomial whose coefficients are all below
    ``zero_tol`` times the other's is identically zero: then every root of
    the other is common.  ``tol`` is large against the ``sqrt(eps)`` error of
    a double root and small against any regular plan's root separation; this
    is *not* an exact test (see :func:`exact_common_roots` for exact data).

    Returns
    -------
    ndarray
        Sorted common roots in [0, 1] (empty if none).
    """
    w1 = np.array(w1, dtype=float)
    w2 = np.array(w2, dtype=float)
    scale = max(np.abs(w1).max(), np.abs(w2).max())
    if scale == 0:
        return np.array([0.0, 1.0])   # identically zero: everything is singular
    # round-off coefficients (a cancelled leading one) would spoil the roots: drop them
    w1[np.abs(w1) <= _TRIM * scale] = 0.0
    w2[np.abs(w2) <= _TRIM * scale] = 0.0
    z1, z2 = np.abs(w1).max() <= zero_tol * scale, np.abs(w2).max() <= zero_tol * scale
    if z1 or z2:
        return np.unique(_real_roots_in(w2 if z1 else w1))
    grid = np.linspace(0.0, 1.0, 65)
    top = np.hypot(P.polyval(grid, w1), P.polyval(grid, w2)).max()
    r1, r2 = _real_roots_in(w1), _real_roots_in(w2)
    common = []
    for mine, theirs, other in ((r1, r2, w2), (r2, r1, w1)):
        for r in mine:
            near = theirs.size and np.abs(theirs - r).min() <= tol
            if near or abs(P.polyval(r, other)) <= rtol * top:
                common.append(r)
    if not common:
        return np.array([])
    common = np.sort(np.array(common))
    return common[np.concatenate([[True], np.diff(common) > tol])]


def _polymul_batch(a, b):
    """Product of coefficient arrays over the last axis, batched over the others."""
    n, m = a.shape[-1], b.shape[-1]
    out = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (n + m - 1,))
    for i in range(n):
        out[..., i:i + m] += a[..., i:i + 1] * b
    return out


def _eval_batch(c, lam):
    """Horner evaluation: c (..., n), lam (..., k) -> (..., k)."""
    out = np.zeros(np.broadcast_shapes(c.shape[:-1] + (1,), lam.shape))
    for j in range(c.shape[-1] - 1, -1, -1):
        out = out * lam + c[..., j:j + 1]
    return out


_TRIM = 1e-13


def min_abs_rho_batch(w1, w2):
    """Exact min and max of ``|(w1, w2)(lambda)|`` over [0, 1], vectorised.

    As :meth:`planning.Plan.min_abs_rho`: the extrema of ``|w|^2`` (degree 10)
    are at ``lambda = 0, 1`` or at a real root of its derivative (degree 9).
    The roots come from batched companion-matrix eigenvalues; rows whose
    leading coefficient (nearly) vanishes fall back to ``polyroots``.  Real
    parts of all roots are candidates (clipped to [0, 1]): extra candidates
    are harmless and none is missed.  Coefficients below 1e-13 of the
    largest are dropped first (see the comment in the code): unlike
    :meth:`planning.Plan.min_abs_rho`, this stays exact when a leading
    coefficient is round-off.

    Parameters
    ----------
    w1, w2 : array_like, shape (..., 6)

    Returns
    -------
    (min, lam_min, max) : ndarrays of shape (...)
    """
    w1 = np.asarray(w1, dtype=float)
    w2 = np.asarray(w2, dtype=float)
    w1, w2 = np.broadcast_arrays(w1, w2)
    batch = w1.shape[:-1]
    a = w1.reshape(-1, w1.shape[-1]).copy()
    b = w2.reshape(-1, w2.shape[-1]).copy()
    # Coefficients at round-off level (e.g. a leading coefficient that cancels, as for
    # straight lines or (28) = (29) = 0) are set to zero: this changes |w| on [0, 1] by
    # at most 1e-13 of its size, while keeping them would give a companion matrix with
    # entries ~1e14 and ruin the accuracy of the small roots.
    size = np.maximum(np.abs(a).max(axis=1), np.abs(b).max(axis=1))[:, None]
    a[np.abs(a) <= _TRIM * size] = 0.0
    b[np.abs(b) <= _TRIM * size] = 0.0
    j = np.arange(1, a.shape[1])
    da, db = a[:, 1:] * j, b[:, 1:] * j
    d = _polymul_batch(a, da) + _polymul_batch(b, db)          # (N, 10): half d|w|^2/dlam
    n = d.shape[1] - 1
    lead = d[:, -1]
    size = np.abs(d).max(axis=1)
    good = np.abs(lead) > 1e-12 * np.where(size > 0, size, 1.0)
    cand = np.full((a.shape[0], n), 0.0)
    if good.any():
        comp = np.zeros((int(good.sum()), n, n))
        comp[:, 1:, :-1] = np.eye(n - 1)
        comp[:, :, -1] = -d[good, :-1] / lead[good, None]
        cand[good] = np.linalg.eigvals(comp).real
    for k in np.nonzero(~good)[0]:
        c = np.trim_zeros(d[k], "b")
        r = P.polyroots(c).real if c.size > 1 else np.array([])
        cand[k, : r.size] = r
    cand = np.clip(cand, 0.0, 1.0)
    # Newton polish on d (quadratic convergence): the eigenvalues of a companion matrix
    # with a small leading coefficient are off by ~eps / |lead|.  Both versions are kept.
    dd = d[:, 1:] * np.arange(1, d.shape[1])
    pol = cand.copy()
    for _ in range(4):
        num, den = _eval_batch(d, pol), _eval_batch(dd, pol)
        ok = np.abs(den) > 0
        pol = np.where(ok, pol - np.where(ok, num, 0.0) / np.where(ok, den, 1.0), pol)
        pol = np.clip(np.nan_to_num(pol, nan=0.0), 0.0, 1.0)
    lam = np.concatenate([np.zeros((a.shape[0], 1)), np.ones((a.shape[0], 1)), cand, pol], axis=1)
    vals = np.hypot(_eval_batch(a, lam), _eval_batch(b, lam))
    i = np.argmin(vals, axis=1)
    rows = np.arange(a.shape[0])
    return (vals[rows, i].reshape(batch), lam[rows, i].reshape(batch),
            vals.max(axis=1).reshape(batch))


def singular_times(plan, *, rtol=RHO_RTOL, tol=1e-6):
    """Times in [0, T] where rho vanishes on a plan (empty when the plan is regular).

    Candidates are the common roots from :func:`direct_common_roots` and the
    minimiser of |rho| on each phase (:func:`min_abs_rho_batch`, which is
    exact up to round-off); a candidate is kept when
    ``|rho| <= rtol * max |rho|`` on its phase.  On exact data a plan is
    either singular or not; on floating-point data a relative tolerance is
    unavoidable, and ``rtol`` is the one :func:`planning.plan_via` uses.

    Returns
    -------
    ndarray
        Sorted times (s).
    """
    out = []
    for k in range(plan.n_phases):
        w1, w2 = acceleration_polynomials(plan, phase=k)
        t0, T = plan.times[k], plan.times[k + 1] - plan.times[k]
        vmin, lmin, vmax = min_abs_rho_batch(w1, w2)
        cand = np.concatenate([direct_common_roots(w1, w2, tol=tol), [float(lmin)]])
        vals = np.hypot(P.polyval(cand, w1), P.polyval(cand, w2))
        keep = cand[vals <= rtol * max(float(vmax), 1e-300)]
        out.extend(t0 + keep * T)
    out = np.sort(np.array(out, dtype=float))
    if out.size:   # merge candidates closer than tol (the same root found twice)
        out = out[np.concatenate([[True], np.diff(out) > tol * max(plan.T, 1.0)])]
    return out


class PlanRegularity(NamedTuple):
    """Verdict on a plan: :func:`plan_regularity`.

    Attributes
    ----------
    singular : bool
        ``times`` is not empty or ``sign_change``.
    times : ndarray
        Where rho vanishes (:func:`singular_times`).
    sign_change : bool
        ``rho = xi + g0 sin(theta)`` has opposite signs at the two knots of a
        phase: then even if ``|rho|`` stays positive the plan reaches
        ``theta + pi`` instead of the knot's ``theta`` (the two have the same
        flat coordinates), so the motion asked for must cross rho = 0.
    min_abs_rho, t_min : float
        :meth:`planning.Plan.min_abs_rho`.
    """

    singular: bool
    times: np.ndarray
    sign_change: bool
    min_abs_rho: float
    t_min: float


def plan_regularity(plan, *, rtol=RHO_RTOL):
    """Decide whether a plan meets the singularity (rho = 0 or a sign change of rho).

    Returns
    -------
    PlanRegularity
    """
    times = singular_times(plan, rtol=rtol)
    rho = [x + plan.g0 * math.sin(st.theta) for st, x in zip(plan.states, plan.xi)]
    change = any(a * b <= 0 for a, b in zip(rho[:-1], rho[1:]))
    v, tm = plan.min_abs_rho()
    return PlanRegularity(bool(times.size or change), times, bool(change), float(v), float(tm))


class ExactRoots(NamedTuple):
    """Exact common roots of two polynomials with exact coefficients.

    Attributes
    ----------
    gcd : sympy.Poly
        Their greatest common divisor (monic).
    n_in_interval : int
        Number of distinct real roots of the gcd in [0, 1] (Sturm count).
    roots : list
        Those roots, exact (rationals or ``CRootOf``).
    singular : bool
        ``n_in_interval > 0``.
    """

    gcd: sp.Poly
    n_in_interval: int
    roots: list
    singular: bool


def exact_common_roots(f, g, lam=LAM, *, interval=(0, 1)):
    """Decide exactly whether ``f`` and ``g`` have a common real root in ``interval``.

    Parameters
    ----------
    f, g : sympy expressions in ``lam`` with rational (or algebraic) coefficients
    lam : Symbol
    interval : pair of rationals

    Returns
    -------
    ExactRoots
    """
    lo, hi = (sp.nsimplify(v) for v in interval)
    ext = any(not a.is_rational for e in (f, g) for a in sp.Poly(e, lam).coeffs())
    pf = sp.Poly(f, lam, extension=True) if ext else sp.Poly(f, lam)
    pg = sp.Poly(g, lam, extension=True) if ext else sp.Poly(g, lam)
    if pf.is_zero and pg.is_zero:
        raise ValueError("both polynomials are identically zero: every instant is singular")
    gcd = sp.gcd(pf, pg).monic() if not (pf.is_zero or pg.is_zero) else (pg if pf.is_zero else pf).monic()
    if gcd.degree() <= 0:
        return ExactRoots(gcd, 0, [], False)
    gp = sp.Poly(gcd.as_expr(), lam, extension=True)
    if gp.domain.is_AlgebraicField:
        # Count on the rational norm (a multiple of the gcd), keep the roots of the gcd itself.
        sq = sp.Poly(sp.sqf_part(gp.norm().as_expr()), lam)
        roots = [r for r in sp.real_roots(sq) if lo <= r <= hi
                 and abs(complex(gp.as_expr().subs(lam, r).evalf(60))) < 1e-40]
    else:
        sq = sp.Poly(sp.sqf_part(gp.as_expr()), lam)
        roots = [r for r in sp.real_roots(sq) if lo <= r <= hi]
    return ExactRoots(gcd, len(roots), roots, bool(roots))


# --- the printed conditions (27)-(29) --------------------------------------------------------

class PaperConditions(NamedTuple):
    """Left-hand sides of (27), (28), (29) and the paper's verdict.

    Attributes
    ----------
    c27, c28, c29 : float or sympy expression
    nonzero27, nonzero28, nonzero29 : bool
    regular : bool or None
        The paper's verdict: True if (27) != 0 and ((28) != 0 or (29) != 0);
        False if (27) = 0 while (28) or (29) != 0; None if (28) = (29) = 0
        (where the paper makes no claim).
    """

    c27: object
    c28: object
    c29: object
    nonzero27: bool
    nonzero28: bool
    nonzero29: bool
    regular: object


def paper_conditions(start, goal, T, xi, *, K, rtol=1e-12):
    """Evaluate the printed regularity conditions (27)-(29) for a rest-to-rest task.

    Section 5.1 (zero gravity, ``eta_s = eta_g = 0``), through
    :func:`paper.printed_regularity`.  ``y_{1s}, y_{2s}, ...`` are the
    centre-of-percussion coordinates of the start and goal states.

    Parameters
    ----------
    start, goal : LinkState, or tuples ``(x, y, theta)`` of SymPy numbers for exact work
    T : float or sympy number
    xi : pair ``(xi_s, xi_g)``
    K : float or sympy number
    rtol : float
        With floats, a value counts as zero when ``|c| <= rtol * scale``,
        ``scale`` the sum of the magnitudes of its terms.  With SymPy input the
        test is exact.

    Returns
    -------
    PaperConditions
    """
    exact = not isinstance(start, LinkState)
    if exact:
        (x_s, y_s, th_s), (x_g, y_g, th_g) = start, goal
        cos, sin = sp.cos, sp.sin
    else:
        x_s, y_s, th_s, x_g, y_g, th_g = start.x, start.y, start.theta, goal.x, goal.y, goal.theta
        cos, sin = math.cos, math.sin
    y1s, y2s = x_s + K * cos(th_s), y_s + K * sin(th_s)
    y1g, y2g = x_g + K * cos(th_g), y_g + K * sin(th_g)
    xs, xg = xi
    c27, c28, c29 = _paper.printed_regularity(y1s, y2s, y1g, y2g, th_s, th_g, xs, xg, T)
    if exact:
        c27, c28, c29 = (sp.radsimp(sp.expand(c)) for c in (c27, c28, c29))
        nz = [sp.simplify(c) != 0 for c in (c27, c28, c29)]
    else:
        dy1, dy2 = abs(y1g - y1s), abs(y2g - y2s)
        s27 = abs(xg) * T**2 + 10 * (dy1 + dy2)
        s28 = 10 * dy1 + (abs(xs) + abs(xg)) * T**2
        s29 = 10 * dy2 + (abs(xs) + abs(xg)) * T**2
        nz = [abs(float(c)) > rtol * s for c, s in zip((c27, c28, c29), (s27, s28, s29))]
        c27, c28, c29 = float(c27), float(c28), float(c29)
    regular = None if not (nz[1] or nz[2]) else bool(nz[0])
    return PaperConditions(c27, c28, c29, nz[0], nz[1], nz[2], regular)


def paper_line_xi_g(start, goal, T, *, K):
    """The value of ``xi_g`` at which (27) vanishes (for any ``xi_s``), zero gravity.

    (27) is linear in ``xi_g`` and free of ``xi_s``: it vanishes at
    ``xi_g = 10 (D1 sin th_s - D2 cos th_s) / (sin(th_g - th_s) T^2)``.
    Raises ``ValueError`` when ``sin(th_g - th_s) = 0``.
    """
    ys, yg, ns, ng = _geometry(start, goal, K)
    D = yg - ys
    s = math.sin(goal.theta - start.theta)
    if abs(s) < 1e-15:
        raise ValueError("theta_g = theta_s (mod pi): (27) does not depend on xi_g")
    return 10 * (D[0] * ns[1] - D[1] * ns[0]) / (s * T**2)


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
    ys, yg, ns, ng = _geometry(start, goal, K)
    D = yg - ys
    s = ns[0] * ng[1] - ns[1] * ng[0]
    if abs(s) < 1e-15:
        raise ValueError("theta_g = theta_s (mod pi): the singular set is not a curve in xi")
    a = (ng[0] * D[1] - ng[1] * D[0]) / T**2
    b = (D[0] * ns[1] - D[1] * ns[0]) / T**2
    B = _basis_numeric()
    lam = np.asarray(lam, dtype=float)
    p, qs, qg = (P.polyval(lam, B[k]) for k in range(3))
    with np.errstate(divide="ignore", invalid="ignore"):
        return a * p / (s * qs), b * p / (s * qg)


def xi_on_singular_curve(start, goal, T, lam, *, K):
    """Scalar version of :func:`singular_xi_curve`: the ``(xi_s, xi_g)`` singular at ``t = lam T``."""
    xs, xg = singular_xi_curve(start, goal, T, np.array([lam]), K=K)
    return float(xs[0]), float(xg[0])


# --- maps ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SingularityMap:
    """min |rho| of single-phase plans over a 2-D grid.

    Attributes
    ----------
    u, v : ndarray, shape (n,), (m,)
        The grid axes (``xi_s, xi_g`` or ``x_g, y_g``).
    min_abs_rho, t_min, max_abs_rho : ndarray, shape (m, n)
        Row ``j`` is ``v[j]``, column ``i`` is ``u[i]`` (as for ``pcolormesh``).
    same_sign : ndarray of bool, shape (m, n)
        ``rho`` has the same sign at both ends (``xi + g0 sin theta``); where it
        does not, the plan is singular whatever min |rho| says (it would reach
        ``theta_g + pi``).
    names : tuple of str
    """

    u: np.ndarray
    v: np.ndarray
    min_abs_rho: np.ndarray
    t_min: np.ndarray
    max_abs_rho: np.ndarray
    same_sign: np.ndarray
    names: tuple


def _flat(state, xi, eta, K, g0):
    return boundary_conditions(state, xi, eta, K=K, g0=g0)


def singularity_map(start, goal, T, xi_s, xi_g, *, K, g0, eta=(0.0, 0.0)):
    """min |rho| over a grid of compensator values ``(xi_s, xi_g)``, exact per grid point.

    The boundary values are affine in ``xi`` and the septic is linear in them,
    so ``w(lambda) = W_s(xi_s) + W_g(xi_g)`` with one term from each end;
    the grid is built by broadcasting and minimised by
    :func:`min_abs_rho_batch`.  Any gravity, any start and goal states.

    Parameters
    ----------
    start, goal : LinkState
    T : float
    xi_s, xi_g : array_like, shape (n,), (m,)
    K, g0 : float
    eta : pair of float

    Returns
    -------
    SingularityMap
    """
    xi_s = np.asarray(xi_s, dtype=float)
    xi_g = np.asarray(xi_g, dtype=float)
    zero = np.zeros((4, 2))
    bs = np.stack([_flat(start, x, eta[0], K, g0) for x in xi_s])       # (n, 4, 2)
    bg = np.stack([_flat(goal, x, eta[1], K, g0) for x in xi_g])        # (m, 4, 2)
    ws1, ws2 = acceleration_polynomials(bs, zero, T, g0=g0)             # (n, 6): + g0 once
    wg1, wg2 = acceleration_polynomials(zero, bg, T, g0=0.0)            # (m, 6)
    w1 = ws1[None, :, :] + wg1[:, None, :]
    w2 = ws2[None, :, :] + wg2[:, None, :]
    vmin, lmin, vmax = min_abs_rho_batch(w1, w2)
    rs = xi_s + g0 * math.sin(start.theta)
    rg = xi_g + g0 * math.sin(goal.theta)
    same = (rs[None, :] * rg[:, None]) > 0
    return SingularityMap(xi_s, xi_g, vmin, lmin * T, vmax, same, ("xi_s", "xi_g"))


def goal_position_map(start, goal_theta, T, x_g, y_g, *, K, g0, xi, eta=(0.0, 0.0)):
    """min |rho| over a grid of goal positions ``(x_g, y_g)`` (rest goal, orientation fixed).

    Parameters
    ----------
    start : LinkState
    goal_theta : float
        Goal orientation (rad).
    x_g, y_g : array_like, shape (n,), (m,)
    xi, eta : pairs

    Returns
    -------
    SingularityMap
    """
    x_g = np.asarray(x_g, dtype=float)
    y_g = np.asarray(y_g, dtype=float)
    bs = _flat(start, xi[0], eta[0], K, g0)
    g0grid = _flat(LinkState(0.0, 0.0, goal_theta), xi[1], eta[1], K, g0)
    bg = np.broadcast_to(g0grid, (y_g.size, x_g.size, 4, 2)).copy()
    bg[:, :, 0, 0] += x_g[None, :]
    bg[:, :, 0, 1] += y_g[:, None]
    w1, w2 = acceleration_polynomials(bs, bg, T, g0=g0)
    vmin, lmin, vmax = min_abs_rho_batch(w1, w2)
    same = np.full(vmin.shape, (xi[0] + g0 * math.sin(start.theta)) * (xi[1] + g0 * math.sin(goal_theta)) > 0)
    return SingularityMap(x_g, y_g, vmin, lmin * T, vmax, same, ("x_g", "y_g"))


# --- boundary conditions of sections 5.1 and 5.2 ---------------------------------------------

def derived_boundary_conditions(x, y, theta, dx=0, dy=0, dtheta=0, *, xi=S.xi, eta=S.eta, g0=S.g0, K=S.K):
    """Flat coordinates (13), (14), (16), (19) of a state, from :func:`symbolic.derivation`.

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


def printed_boundary_conditions(kind):
    """The boundary vectors printed in sections 5.1 and 5.2 (transcribed), as (4, 2) Matrices.

    In the symbols of :mod:`symbolic` (``x, y, theta, dx, dy, dtheta, xi, eta, K, g0``).

    Parameters
    ----------
    kind : {"rest_zero_gravity", "inverted", "hanging", "intermediate_theta0"}
        5.1: rest state, ``g0 = 0``, any ``theta``; 5.2: rest at ``theta =
        90 deg`` (inverted), rest at ``theta = -90 deg`` (the swing-up start),
        and the moving intermediate state at ``theta_m = 0``.

    Notes
    -----
    In the swing-up vector the paper labels the last row ``y_{2s}`` and
    ``y_{2g}`` instead of ``y^{[3]}_{2s}``, ``y^{[3]}_{2g}`` (a typo in the
    left-hand side; the right-hand side is what is transcribed).
    """
    x, y, th, dx, dy, dth, xi, eta, K, g0 = S.x, S.y, S.theta, S.dx, S.dy, S.dtheta, S.xi, S.eta, S.K, S.g0
    c, s = sp.cos(th), sp.sin(th)
    table = {
        "rest_zero_gravity": [[x + K * c, y + K * s], [0, 0], [xi * c, xi * s], [eta * c, eta * s]],
        "inverted": [[x, y + K], [0, 0], [0, xi], [0, eta]],
        "hanging": [[x, y - K], [0, 0], [0, -xi], [0, -eta]],
        "intermediate_theta0": [[x + K, y], [dx, dy + K * dth], [xi, -g0], [eta + g0 * dth, xi * dth]],
    }
    if kind not in table:
        raise ValueError(f"kind must be one of {sorted(table)}, got {kind!r}")
    return sp.Matrix(table[kind])


# --- random task families and the verdicts --------------------------------------------------

@dataclass(frozen=True)
class Task:
    """A zero-gravity rest-to-rest task with compensator values (section 5.1)."""

    start: LinkState
    goal: LinkState
    T: float
    xi: tuple
    family: str


#: Task families of :func:`sample_tasks`.
FAMILIES = {
    "generic": "random start, goal, T and xi (same sign)",
    "on (27) = 0": "random task, xi_g chosen so that (27) = 0",
    "singular arc": "c parallel to w(lambda0), lambda0 random in (0, 1): rho(lambda0 T) = 0",
    "F = 0, lambda0 outside [0, 1]": "c parallel to w(lambda0), lambda0 real outside [0, 1]",
    "straight line": "theta_g = theta_s (mod pi), D parallel to the link",
}


def _task_from_geometry(rng, ths, thg, D, xi, T, K, family):
    y1 = rng.uniform(-1.0, 1.0, size=2)
    y2 = y1 + D
    s = LinkState(y1[0] - K * math.cos(ths), y1[1] - K * math.sin(ths), ths)
    g = LinkState(y2[0] - K * math.cos(thg), y2[1] - K * math.sin(thg), thg)
    return Task(s, g, float(T), (float(xi[0]), float(xi[1])), family)


def _solve_D_on_curve(ths, thg, xi, T, lam0):
    """D such that c is parallel to w(lam0), given the angles and xi (zero gravity)."""
    B = _basis_numeric()
    p, qs, qg = (P.polyval(lam0, B[k]) for k in range(3))
    ns = np.array([math.cos(ths), math.sin(ths)])
    ng = np.array([math.cos(thg), math.sin(thg)])
    c1 = xi[0] * xi[1] * (ns[0] * ng[1] - ns[1] * ng[0])
    mu = c1 / p
    # c2 = xi_g (ng x D) / T^2 = mu qs ;  c3 = xi_s (D x ns) / T^2 = mu qg
    A = np.array([[-ng[1], ng[0]], [ns[1], -ns[0]]])
    rhs = np.array([mu * qs * T**2 / xi[1], mu * qg * T**2 / xi[0]])
    return np.linalg.solve(A, rhs)


def sample_tasks(family, n, rng, *, K=_paper.K_PAPER):
    """Draw ``n`` random tasks of one of the :data:`FAMILIES`.

    All tasks are rest-to-rest in zero gravity with ``eta = 0`` and
    ``xi_s xi_g > 0`` (the paper's necessary condition), ``T`` in [1, 10] s,
    ``|xi|`` in [0.05, 1] m/s^2, CP displacements of at most 5 m.

    Parameters
    ----------
    family : str, a key of :data:`FAMILIES`
    n : int
    rng : numpy.random.Generator

    Returns
    -------
    list of Task
    """
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {list(FAMILIES)}, got {family!r}")
    out = []
    while len(out) < n:
        T = rng.uniform(1.0, 10.0)
        sign = rng.choice([-1.0, 1.0])
        xi = sign * rng.uniform(0.05, 1.0, size=2)
        ths = rng.uniform(-math.pi, math.pi)
        if family == "generic":
            thg = rng.uniform(-math.pi, math.pi)
            D = rng.uniform(-2.0, 2.0, size=2)
        elif family == "straight line":
            thg = ths + (math.pi if rng.random() < 0.5 else 0.0)
            D = rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 2.0) * np.array([math.cos(ths), math.sin(ths)])
        else:
            thg = ths + rng.choice([-1.0, 1.0]) * rng.uniform(0.2, math.pi - 0.2)
            if family == "on (27) = 0":
                D = rng.uniform(-2.0, 2.0, size=2)
                probe = _task_from_geometry(rng, ths, thg, D, xi, T, K, family)
                xg = paper_line_xi_g(probe.start, probe.goal, T, K=K)
                if not 0.05 <= abs(xg) <= 5.0:
                    continue
                xi = (math.copysign(abs(xi[0]), xg), xg)
            else:
                if family == "singular arc":
                    lam0 = rng.uniform(0.02, 0.98)
                else:
                    lam0 = rng.uniform(-1.0, 0.0) if rng.random() < 0.5 else rng.uniform(1.0, 2.0)
                D = _solve_D_on_curve(ths, thg, xi, T, lam0)
        if np.linalg.norm(D) > 5.0:
            continue
        out.append(_task_from_geometry(rng, ths, thg, D, xi, T, K, family))
    return out


def task_verdicts(task, *, K=_paper.K_PAPER, with_plan=True):
    """The verdicts on one task: paper, resultant, direct roots, exact min |rho|.

    Returns
    -------
    dict
        ``paper_regular`` (bool or None), ``resultant_zero`` (bool, from
        :func:`zero_gravity_resultant`),
        ``direct_singular`` (bool: common real root in [0, 1] of the two
        quintics), ``plan_singular`` (bool: ``Plan.min_abs_rho`` <= RHO_RTOL
        times max |rho|; only with ``with_plan``), ``batch_singular`` (the
        same from :func:`min_abs_rho_batch`), ``min_abs_rho``, ``t_min``.
    """
    plan = plan_transfer(task.start, task.goal, task.T, K=K, g0=0.0, xi=task.xi, check=False) \
        if with_plan else None
    bs = boundary_conditions(task.start, task.xi[0], 0.0, K=K, g0=0.0)
    bg = boundary_conditions(task.goal, task.xi[1], 0.0, K=K, g0=0.0)
    w1, w2 = acceleration_polynomials(bs, bg, task.T)
    vmin, lmin, vmax = min_abs_rho_batch(w1, w2)
    out = {
        "paper_regular": paper_conditions(task.start, task.goal, task.T, task.xi, K=K).regular,
        "resultant_zero": zero_gravity_resultant(task.start, task.goal, task.T, task.xi, K=K).vanishes,
        "direct_singular": direct_common_roots(w1, w2).size > 0,
        "batch_singular": bool(vmin <= RHO_RTOL * vmax),
        "min_abs_rho": float(vmin),
        "t_min": float(lmin) * task.T,
    }
    if plan is not None:
        v, tm = plan.min_abs_rho()
        out["plan_singular"] = bool(v <= RHO_RTOL * vmax)
        out["plan_min_abs_rho"] = float(v)
    return out


def batch_verdicts(tasks, *, K=_paper.K_PAPER):
    """:func:`task_verdicts` without plans, for many tasks (min |rho| in one batched call).

    Returns
    -------
    list of dict
        Keys ``paper_regular``, ``resultant_zero``, ``direct_singular``,
        ``batch_singular``, ``sign_change``, ``min_abs_rho``, ``t_min``.
    """
    if not tasks:
        return []
    bs = np.stack([boundary_conditions(t.start, t.xi[0], 0.0, K=K, g0=0.0) for t in tasks])
    bg = np.stack([boundary_conditions(t.goal, t.xi[1], 0.0, K=K, g0=0.0) for t in tasks])
    out = []
    by_T = {}
    for k, t in enumerate(tasks):
        by_T.setdefault(t.T, []).append(k)
    W1 = np.empty((len(tasks), 6))
    W2 = np.empty((len(tasks), 6))
    for T, idx in by_T.items():
        W1[idx], W2[idx] = acceleration_polynomials(bs[idx], bg[idx], T)
    vmin, lmin, vmax = min_abs_rho_batch(W1, W2)
    for k, t in enumerate(tasks):
        out.append({
            "paper_regular": paper_conditions(t.start, t.goal, t.T, t.xi, K=K).regular,
            "resultant_zero": zero_gravity_resultant(t.start, t.goal, t.T, t.xi, K=K).vanishes,
            "direct_singular": direct_common_roots(W1[k], W2[k]).size > 0,
            "batch_singular": bool(vmin[k] <= RHO_RTOL * vmax[k]),
            "sign_change": t.xi[0] * t.xi[1] <= 0,
            "min_abs_rho": float(vmin[k]),
            "t_min": float(lmin[k]) * t.T,
        })
    return out


def agreement_table(n_per_family=400, seed=0, *, K=_paper.K_PAPER, with_plan=True):
    """Sample each family of :data:`FAMILIES` and count the verdicts.

    Parameters
    ----------
    n_per_family : int
    seed : int
        Seed of ``numpy.random.default_rng``.
    with_plan : bool
        Also build each :class:`planning.Plan` and use ``Plan.min_abs_rho``
        (slower); otherwise min |rho| comes from :func:`min_abs_rho_batch`.

    Returns
    -------
    list of dict
        One row per family: ``family``, ``n``, ``paper_singular`` (paper says
        singular), ``resultant_zero``, ``direct_singular``, ``plan_singular``,
        ``paper_right`` (the paper's verdict equals the direct-root verdict),
        ``resultant_implies`` (resultant nonzero => regular held),
        ``direct_equals_plan`` (direct roots and min |rho| agree).
    """
    rng = np.random.default_rng(seed)
    rows = []
    for fam in FAMILIES:
        tasks = sample_tasks(fam, n_per_family, rng, K=K)
        if with_plan:
            v = [task_verdicts(t, K=K, with_plan=True) for t in tasks]
        else:
            v = batch_verdicts(tasks, K=K)
        truth = np.array([d["direct_singular"] for d in v])
        paper_sing = np.array([d["paper_regular"] is False for d in v])
        res0 = np.array([d["resultant_zero"] for d in v])
        plan_sing = np.array([d.get("plan_singular", d["batch_singular"]) for d in v])
        rows.append({
            "family": fam, "n": len(tasks),
            "paper_singular": int(paper_sing.sum()),
            "resultant_zero": int(res0.sum()),
            "direct_singular": int(truth.sum()),
            "plan_singular": int(plan_sing.sum()),
            "paper_right": int((paper_sing == truth).sum()),
            "resultant_implies": int((res0 | ~truth).sum()),
            "direct_equals_plan": int((truth == plan_sing).sum()),
        })
    return rows
