"""What double precision can plan honestly: bounds on a plan's numbers, checked before planning.

A phase of duration ``D`` interpolates knot data ``b_k`` (derivative ``k = 0..3`` of the centre
of percussion, SI) by (25); the ``m``-th time derivative of the polynomial (``m = 0..4``: what
:meth:`Plan.sample` returns) has coefficients bounded by ``C[k, m] |b_k| D^(k - m)`` summed over
``k``.  The plan is refused when such a term exceeds :data:`PLAN_LIMIT` (products of three planned
quantities, as in the compensator (21), must stay finite), or when ``|rho|`` at both knots of a
phase is below :data:`RHO_TINY` (its square and the divisions by it in (23) would underflow).
Durations outside ``[1e-70, 1e70]`` s are refused whatever the data ((25) takes ``D^4`` and
``D^-4``).  Each bound is a half-line in ``log D``: the refusal gives the range of durations that
would pass.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..maps.septic import FALLING, septic_solve

__all__ = ["DURATION_DECADES", "PLAN_LIMIT", "RHO_TINY", "K_RANGE", "duration_range", "check_plannable",
           "check_rho_representable", "check_K_representable"]

#: Largest magnitude (SI) of a planned quantity: the flat coordinates and their derivatives 0..4.
PLAN_LIMIT = 1e60
#: Smallest |rho| (m/s^2) allowed at both knots of a phase: below, rho^2 and 1/rho lose precision.
RHO_TINY = 1e-60

#: Durations outside [1e-70, 1e70] s are refused whatever the data: (25) takes D^4 and D^-4.
DURATION_DECADES = 70.0

#: CP distances K (m) that the maps of (23) can divide by: they take g0 / K and powers of 1 / K
#: (the arm's lengths are held to the same range, ``robots.arm3r.ARM_RANGE``).
K_RANGE = (1e-50, 1e50)

_WHAT = ("a position", "a velocity", "an acceleration", "a jerk")


@lru_cache(maxsize=None)
def _term_bounds():
    """``C[k, m] = max_j FALLING[m, j] (|M[j, k]| + |M[j, 4 + k]|)``, ``M`` the matrix of (25)."""
    eye = np.eye(8)
    M = septic_solve(eye[:4], eye[4:], 1.0)                      # (8, 8): a = M b at D = 1
    absM = np.abs(M[:, :4]) + np.abs(M[:, 4:])                   # (8 j, 4 k)
    return np.array([[float((FALLING[m] * absM[:, k]).max()) for m in range(5)] for k in range(4)])


def duration_range(beta):
    """Durations ``(lo, hi)`` for which every term ``C[k, m] beta_k D^(k - m)`` stays within the limit.

    Parameters
    ----------
    beta : sequence of 4 float
        The largest ``|b_k|`` of the two knots, k = 0..3 (finite, >= 0).

    Returns
    -------
    (lo, hi) : floats, ``lo > hi`` when no duration passes (the data alone are too large)
    """
    log_c = _log_term_bounds()
    top = math.log10(PLAN_LIMIT)
    lo, hi = -DURATION_DECADES, DURATION_DECADES     # D^4 and 1/D^4 stay far from over/underflow
    for k in range(4):
        if beta[k] == 0:
            continue
        log_b = math.log10(beta[k])
        for m in range(5):
            room = top - log_c[k][m] - log_b
            if k > m:
                hi = min(hi, room / (k - m))
            elif k < m:
                lo = max(lo, -room / (m - k))
            elif room < 0:
                return math.inf, 0.0
    return _pow10(lo), _pow10(hi)


@lru_cache(maxsize=None)
def _log_term_bounds():
    """``log10 C[k, m]`` of :func:`_term_bounds` as nested tuples (planning calls it per phase)."""
    C = _term_bounds()
    return tuple(tuple(math.log10(float(C[k, m])) for m in range(5)) for k in range(4))


def _pow10(x):
    """``10 ** x`` without OverflowError: inf above the largest double, 0 below the smallest."""
    return math.inf if x > 308.25 else 0.0 if x < -323.0 else 10.0 ** x


def check_plannable(bc, times):
    """Refuse, with one line giving the range, knot data that double precision cannot plan.

    Parameters
    ----------
    bc : list of ndarray, shape (4, 2)
        Flat coordinates of the knots (SI).
    times : list of float
        Knot times.

    Raises
    ------
    ValueError
    """
    mags = []                                   # per knot: max |b_k| over the two outputs, k = 0..3
    for i, b in enumerate(bc):
        rows = b.tolist()
        values = [v for row in rows for v in row]
        if all(map(math.isfinite, values)) and max(map(abs, values)) <= PLAN_LIMIT:
            mags.append([max(abs(v0), abs(v1)) for v0, v1 in rows])
            continue
        k = int(np.argmax([np.abs(row).max() if np.all(np.isfinite(row)) else np.inf for row in b]))
        raise ValueError(
            f"the knot at t = {times[i]:g} s gives the centre of percussion {_WHAT[k]} of "
            f"{np.abs(b[k]).max():.3g} (SI), beyond {PLAN_LIMIT:g}: numbers this large cannot be planned "
            f"in double precision (the states, xi, eta, K and g0 must keep it within {PLAN_LIMIT:g})")
    for i in range(len(bc) - 1):
        D = times[i + 1] - times[i]
        beta = [max(a, b) for a, b in zip(mags[i], mags[i + 1])]
        lo, hi = duration_range(beta)
        what = "T" if len(bc) == 2 else f"phase {i} [{times[i]:g}, {times[i + 1]:g}] s lasts D"
        if lo > hi:
            raise ValueError(
                f"{what} = {D:g} s: with these states and compensator values no duration can be planned "
                f"in double precision (planned quantities would exceed {PLAN_LIMIT:g} in SI units)")
        if not lo <= D <= hi:
            raise ValueError(
                f"{what} = {D:g} s: with these states and compensator values, durations outside "
                f"[{lo:.3g}, {hi:.3g}] s cannot be planned in double precision (planned quantities "
                f"would exceed {PLAN_LIMIT:g} in SI units)")


def check_rho_representable(times, rho_knots):
    """Refuse phases whose ``|rho|`` is below :data:`RHO_TINY` at both knots (ValueError, one line).

    A regular phase has ``min |rho| > RHO_RTOL max |rho|`` (:mod:`.rho`), so with one knot at
    ``RHO_TINY`` or more, ``|rho| > 1e-69`` m/s^2 all along and ``rho^4`` stays a normal double.
    """
    for i in range(len(rho_knots) - 1):
        r0, r1 = abs(rho_knots[i]), abs(rho_knots[i + 1])
        if max(r0, r1) < RHO_TINY:
            raise ValueError(
                f"|rho| = |xi + g0 sin(theta)| is {r0:.3g} and {r1:.3g} m/s^2 at the knots of phase {i} "
                f"[{times[i]:g}, {times[i + 1]:g}] s, below {RHO_TINY:g} m/s^2: double precision cannot plan "
                f"so small a rho (its square underflows); choose |xi + g0 sin(theta)| >= {RHO_TINY:g} at one "
                f"knot at least")


def check_K_representable(K):
    """Refuse a CP distance ``K`` outside :data:`K_RANGE` (ValueError, one line)."""
    lo, hi = K_RANGE
    if not lo <= K <= hi:
        raise ValueError(f"K = {K:g} m: double precision cannot plan with K outside [{lo:g}, {hi:g}] m "
                         f"(the maps (23) divide by K and its powers)")
    return K
