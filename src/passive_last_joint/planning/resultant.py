"""When does a septic plan (25) meet the singularity rho = 0?  The algebra of sections 5.1-5.2.

On a phase, by (24), rho^2 = ydd1^2 + (ydd2 + g0)^2, and both components are quintics in
the normalised time ``lambda = t / T``.  The plan is singular exactly when ``w1 = ydd1`` and
``w2 = ydd2 + g0`` have a common **real root in [0, 1]**.  This module gives the two quintics
(:func:`acceleration_polynomials`), their Sylvester resultant (:func:`resultant_condition`: it
vanishes for a common root *anywhere in the complex plane*, necessary, not sufficient), and the
decision on [0, T] itself (:func:`direct_common_roots`, :func:`singular_times`,
:func:`plan_regularity`, and :func:`exact_common_roots` for exact data).

Polynomial coefficient arrays are ordered from the constant term up
(``numpy.polynomial`` convention), in ``lambda``, in m/s^2.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import sympy as sp
from numpy.polynomial import polynomial as P

from ..derivation.septic import septic_matrix
from ..maps.septic import septic_coefficients
from .plan import RHO_RTOL, Plan
from .rho import _TRIM, min_abs_rho_batch

__all__ = ["LAM", "basis_quintics", "basis_coefficients", "acceleration_polynomials", "sylvester_matrix", "resultant",
           "ResultantCondition", "resultant_condition", "direct_common_roots", "singular_times", "PlanRegularity",
           "plan_regularity", "ExactRoots", "exact_common_roots"]


#: The normalised time ``lambda = t / T`` of the symbolic results.
LAM = sp.Symbol("lambda", real=True)


@lru_cache(maxsize=None)
def basis_quintics():
    """The quintics ``(p, q_s, q_g)`` of the zero-gravity rest-to-rest family, derived from (25).

    For boundary values ``(y_s, 0, ydd_s, 0)`` and ``(y_g, 0, ydd_g, 0)`` the
    acceleration of the septic (25) is
    ``ydd(t) = (y_g - y_s) p(lambda) / T^2 + ydd_s q_s(lambda) + ydd_g q_g(lambda)``.
    Each is the second ``lambda``-derivative of the septic with one unit
    boundary value, from :func:`derivation.septic.septic_matrix`.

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
def basis_coefficients():
    """(3, 6) array: coefficients (constant first) of p, q_s, q_g."""
    return np.array([[float(sp.Poly(b, LAM).coeff_monomial(LAM**j)) for j in range(6)]
                     for b in basis_quintics()])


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
