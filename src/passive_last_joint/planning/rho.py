"""The regularity index along a phase: |rho| = |(ydd1, ydd2 + g0)| by (24), a planar quintic curve.

:func:`min_abs_rho_batch` finds its exact minimum (the stationary points of a degree-10
polynomial) for many phases at once; :func:`certainly_regular` proves regularity cheaply
from a grid and a Bernstein bound on the speed, and the planner runs the exact test only
when the certificate fails.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.polynomial import polynomial as P

__all__ = ["RHO_RTOL", "certainly_regular", "min_abs_rho", "min_abs_rho_batch"]

#: A phase is singular when min |rho| falls below this fraction of max |rho| on it.
RHO_RTOL = 1e-9


def _stationary_points(w1, w2):
    """Stationary points in [0, 1] of ``|w|^2 = w1^2 + w2^2`` (polynomials, low order first).

    Roots of the derivative ``2 (w1 w1' + w2 w2')``: leading coefficients that
    are round-off (straight-line tasks, vertical swing-ups) are trimmed, since a
    tiny leading term throws ``np.roots`` off, and every root is polished by
    Newton steps on the full polynomial.  The real parts of complex roots are
    kept as candidates too: extra candidates are harmless, none is missed.
    """
    d = np.convolve(w1, w1[1:] * np.arange(1, w1.size)) + np.convolve(w2, w2[1:] * np.arange(1, w2.size))
    scale = np.abs(d).max()
    if scale == 0:
        return np.array([])
    keep = np.flatnonzero(np.abs(d) > 1e-13 * scale)
    trimmed = d[: keep[-1] + 1]
    if trimmed.size < 2:
        return np.array([])
    lam = np.clip(np.real(np.roots(trimmed[::-1])), 0.0, 1.0)
    dd = d[1:] * np.arange(1, d.size)
    for _ in range(3):
        slope = np.polyval(dd[::-1], lam)
        step = np.divide(np.polyval(d[::-1], lam), slope, out=np.zeros_like(lam), where=slope != 0)
        lam = np.clip(lam - step, 0.0, 1.0)
    return lam


def min_abs_rho(w1, w2):
    """Exact ``(min |w|, its lambda, max |w|)`` of one phase's curve ``w = (w1, w2)`` over [0, 1].

    The extrema of ``|w|^2`` (degree 10) are at ``lambda = 0, 1`` or at a stationary point
    (:func:`_stationary_points`); ``|w|`` is evaluated from the degree-5 factors, not from
    ``|w|^2``: no cancellation near zero.  :func:`min_abs_rho_batch` is the vectorised form
    for many phases, with a companion-matrix root finder; the two agree to round-off (they
    differ by about 1e-17 m/s^2 where min |rho| is itself round-off).
    """
    e = _exponent(w1, w2)                 # |w|^2 of coefficients near 1e300 would overflow:
    w1, w2 = np.ldexp(w1, -e), np.ldexp(w2, -e)     # scale by 2^-e (exact), scale back at the end
    lam = np.concatenate([[0.0, 1.0], _stationary_points(w1, w2)])
    vals = np.hypot(np.polyval(w1[::-1], lam), np.polyval(w2[::-1], lam))
    i = int(np.argmin(vals))
    return math.ldexp(float(vals[i]), e), float(lam[i]), math.ldexp(float(vals.max()), e)


def _exponent(w1, w2):
    """The binary exponent of the largest coefficient (0 for a zero curve): ``2^-e w`` is of order 1."""
    top = max(float(np.abs(w1).max()), float(np.abs(w2).max()))
    return math.frexp(top)[1] if 0 < top < math.inf else 0


_TO_BERNSTEIN = np.array([[math.comb(j, i) / math.comb(5, i) if i <= j else 0.0 for i in range(6)]
                          for j in range(6)])


# A coarse grid proves most regular plans; the fine one those that pass close to rho = 0.
_GRIDS = tuple(np.vander(np.linspace(0.0, 1.0, n), 6, increasing=True) for n in (257, 4097))


def certainly_regular(w1, w2, rtol=RHO_RTOL, floor=1.0):
    """A cheap sufficient test that ``|w| = |rho|`` stays above ``rtol * max(max |w|, floor)`` on [0, 1].

    ``w(lambda) = (w1, w2)`` is a planar curve of degree 5 (low order first).  The speed
    ``|w'|`` is at most ``L``, the largest of its Bernstein control points (convex hull), so
    between grid points ``h`` apart ``|w|`` cannot fall more than ``L h / 2`` below the
    nearest grid value.  ``True`` proves regularity (the exact test of
    :meth:`Plan.rho_extrema` would pass); ``False`` proves nothing: run the exact test.
    """
    e = _exponent(w1, w2)                         # scaled by 2^-e: exact, and no overflow below
    w = np.ldexp(np.stack([w1, w2], axis=-1), -e)                        # (6, 2)
    ctrl = _TO_BERNSTEIN @ w
    step = ctrl[1:] - ctrl[:-1]
    speed = 5.0 * float(np.hypot(step[:, 0], step[:, 1]).max())
    threshold = rtol * max(float(np.hypot(ctrl[:, 0], ctrl[:, 1]).max()), math.ldexp(floor, -e))   # top >= max |w|
    for grid in _GRIDS:
        values = grid @ w
        low = float(np.hypot(values[:, 0], values[:, 1]).min()) - 0.5 * speed / (grid.shape[0] - 1)
        if low > threshold:
            return True
    return False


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

    The exact test of :meth:`plan.Plan.min_abs_rho`: the extrema of ``|w|^2`` (degree 10)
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
