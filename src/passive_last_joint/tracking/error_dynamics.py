"""Linear error dynamics of the tracking law (26).

Under the linearizing controller each CP error ``e_i = y_id - y_i`` obeys the
chain of four integrators closed by (26),

    e^(4) + f3 e^(3) + f2 e'' + f1 e' + f0 e = 0,

exactly (as long as rho != 0), whatever the robot does.  This module writes
that system with python-control (:func:`error_system`), predicts the CP error
of a simulation from its initial state alone (:func:`initial_error`,
:func:`predicted_error`, :func:`predicted_cp_error`), and measures decay rates,
convergence times and the cost of other gain choices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..maps import flat as F
from .law import chain_of_integrators, tracking_gains

__all__ = [
    "closed_loop_matrix", "closed_loop_polynomial", "error_system", "reference_system", "initial_error",
    "predicted_error_state", "predicted_error", "predicted_cp_error", "free_response", "DecayFit", "decay_fit",
    "envelope_ratio", "time_below", "butterworth_poles", "conjugate_pairs", "lqr_gains",
]

STATE_NAMES = ("e", "de", "dde", "d3e")


def _gains(gains):
    g = np.asarray(gains, dtype=float)
    if g.shape != (4,) or not np.all(np.isfinite(g)):
        raise ValueError(f"gains must be 4 finite numbers [f3, f2, f1, f0], got {gains!r}")
    return g


def closed_loop_matrix(gains):
    """Companion matrix of the error chain closed by (26).

    Parameters
    ----------
    gains : array_like, shape (4,)
        ``[f3, f2, f1, f0]`` in the paper's order (highest derivative first).

    Returns
    -------
    ndarray, shape (4, 4)
        ``A - B k`` on the state ``(e, e', e'', e''')``, with ``k = [f0, f1, f2, f3]``.
    """
    A, B = chain_of_integrators()
    return A - B @ _gains(gains)[::-1][None, :]


def closed_loop_polynomial(gains):
    """Characteristic polynomial of :func:`closed_loop_matrix`, computed from the matrix.

    ``numpy.poly`` of the matrix (its coefficients are computed from the
    eigenvalues, so they carry round-off): compare with
    :func:`tracking.characteristic_polynomial`, and compare polynomials, not
    roots (a fourfold root comes back split by about 4e-4).

    Returns
    -------
    ndarray, shape (5,)
        Monic, highest power first.
    """
    return np.real(np.poly(closed_loop_matrix(gains)))


def error_system(gains, name="cp_error"):
    """The CP error of one output as a python-control state-space system.

    State ``(e, e', e'', e''')``, output ``e = C x`` with ``C = [1, 0, 0, 0]``;
    the input ``d`` enters the fourth derivative, ``e'''' = -F x + d`` (a
    perturbation of the commanded ``v``, with the opposite sign). With
    ``d = 0``, :func:`control.initial_response` from ``e(0)`` is the error of
    the nonlinear closed loop.

    Parameters
    ----------
    gains : array_like, shape (4,)
        ``[f3, f2, f1, f0]``.
    name : str

    Returns
    -------
    control.StateSpace
    """
    import control as ct

    _, B = chain_of_integrators()
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return ct.ss(closed_loop_matrix(gains), B, C, 0.0, name=name, states=list(STATE_NAMES), inputs=["d"],
                 outputs=["e"])


def reference_system(gains, name="cp_setpoint"):
    """The CP's response to a step of its desired position, ``f0 / (s^4 + f3 s^3 + ... + f0)``.

    A unit step of ``y_d`` with no feed-forward of its derivatives gives
    ``y(t) = 1 - e(t)`` with ``e(0) = (1, 0, 0, 0)``: the step response of this
    system is the complement of the error system's initial response, so
    :func:`control.step_info` of it gives the rise and settling times of the
    tracking error (give it an explicit time vector: the automatic one stops at
    about 3.45 s for poles at -2 and reports a NaN settling time).

    Returns
    -------
    control.StateSpace
    """
    import control as ct

    g = _gains(gains)
    _, B = chain_of_integrators()
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    return ct.ss(closed_loop_matrix(g), g[3] * B, C, 0.0, name=name, states=["y", "dy", "ddy", "d3y"],
                 inputs=["y_d"], outputs=["y"])


def initial_error(plan, x, y, theta, dx=0.0, dy=0.0, dtheta=0.0, *, xi0, eta0=0.0, t0=0.0):
    """Initial CP error state from the robot's initial state and the compensator, by (13)-(19).

    Independent of any simulation: the desired flat coordinates ``plan.flat``
    at ``t0`` minus :func:`maps.flat.flat_from_state` of the actual state.

    Returns
    -------
    ndarray, shape (4, 2)
        ``e0[k, i]``: k-th derivative of the error of output i.
    """
    desired = plan.flat([t0], 3)[0]
    actual = F.flat_from_state(x, y, theta, dx, dy, dtheta, xi0, eta0, K=plan.K, g0=plan.g0)
    return desired - actual


def predicted_error_state(gains, e0, t):
    """Error state ``(e, e', e'', e''')`` predicted by the linear error system, per output.

    ``control.initial_response`` of :func:`error_system` (with its states)
    from ``e0``.

    Parameters
    ----------
    gains : array_like, shape (4,)
    e0 : array_like, shape (4, 2)
        Initial error state (see :func:`initial_error`).
    t : array_like, shape (N,)
        Times from the start (``t[0]`` is the time of ``e0``, taken as 0).
        Equally spaced times go through ``ct.initial_response``; others (a
        run stopped by an event ends off its grid) through the transition
        matrix ``expm(A t)``, the same solution.

    Returns
    -------
    ndarray, shape (N, 4, 2)
        ``[:, k, i]``: k-th derivative of the error of output i.
    """
    import control as ct

    e0 = np.asarray(e0, dtype=float)
    if e0.shape != (4, 2):
        raise ValueError(f"e0 must have shape (4, 2), got {e0.shape}")
    t = np.asarray(t, dtype=float)
    sys = error_system(gains)
    tr = t - t[0]
    step = np.diff(tr)
    if tr.size > 1 and np.allclose(step, step[0], rtol=1e-9, atol=0.0):
        out = [np.asarray(ct.initial_response(sys, tr, e0[:, i], return_states=True).states, dtype=float)
               for i in range(2)]                                   # each (4, N)
        return np.stack(out, axis=-1).transpose(1, 0, 2)
    from scipy.linalg import expm

    A = np.asarray(sys.A)
    return np.stack([expm(A * tk) @ e0 for tk in tr])


def predicted_error(gains, e0, t):
    """CP error predicted by the linear error system: ``e = C x`` of :func:`predicted_error_state`.

    Returns
    -------
    ndarray, shape (N, 2)
    """
    return predicted_error_state(gains, e0, t)[:, 0, :]


@dataclass(frozen=True)
class DecayFit:
    """Result of :func:`decay_fit`: ``e_i(t) ~ p_i(t) exp(-rate t)``.

    Attributes
    ----------
    rate : float
        Fitted exponential rate (1/s).
    coefficients : ndarray, shape (degree + 1, m)
        Polynomial coefficients, low order first, per component.
    relative_residual : float
        ``||e - fit|| / ||e||``.
    """

    rate: float
    coefficients: np.ndarray
    relative_residual: float


def decay_fit(t, e, degree=3, bounds=(0.1, 20.0)):
    """Fit ``e(t) = p(t) exp(-rate t)`` with a polynomial ``p`` of ``degree`` (variable projection).

    For a fourfold pole at ``-a`` the error is exactly a cubic times
    ``exp(-a t)``, so the fitted rate is ``a`` to the accuracy of the data. For
    each trial rate the polynomial is a linear least-squares fit; the rate
    minimises the residual (a log-spaced scan of ``bounds``, then Brent's
    method around the best few local minima of the scan).

    Parameters
    ----------
    t : array_like, shape (N,)
    e : array_like, shape (N,) or (N, m)
    degree : int
    bounds : (float, float)
        Search interval for the rate.

    Returns
    -------
    DecayFit

    Notes
    -----
    The rate is well determined when the data need the full degree (the
    generic error of a repeated pole). Data that are nearly a lower-degree
    polynomial times an exponential are ill-conditioned: ``t^2 exp(-a t)`` is
    matched by a cubic times ``exp(-(a - d) t)`` to a relative 1e-6 for ``d``
    of a few percent, and the residual's minimum at ``a`` is a narrow notch.
    """
    from scipy.optimize import minimize_scalar

    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float).reshape(t.size, -1)
    powers = t[:, None] ** np.arange(degree + 1)

    def solve(rate):
        phi = powers * np.exp(-rate * t)[:, None]
        c, *_ = np.linalg.lstsq(phi, e, rcond=None)
        return c, np.linalg.norm(phi @ c - e)

    # the residual has local minima: scan a log-spaced grid, refine the best few local minima
    # of the scan with Brent's method, keep the best
    grid = np.geomspace(bounds[0], bounds[1], 481)
    scan = np.array([solve(r)[1] for r in grid])
    interior = [i for i in range(1, grid.size - 1) if scan[i] <= scan[i - 1] and scan[i] <= scan[i + 1]]
    ends = [i for i in (0, grid.size - 1) if i not in interior]
    candidates = sorted(interior + ends, key=lambda i: scan[i])[:6]
    best = None
    for i in candidates:
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = minimize_scalar(lambda r: solve(r)[1], bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-12, "maxiter": 500})
        if best is None or res.fun < best.fun:
            best = res
    c, r = solve(best.x)
    return DecayFit(float(best.x), c, float(r / np.linalg.norm(e)))


def envelope_ratio(t, e, rate=2.0, degree=3):
    """``max_t |e(t)| exp(rate t) / (1 + t^degree)``: bounded iff ``|e| = O(t^degree exp(-rate t))``.

    ``e`` of shape (N,) or (N, m) (the Euclidean norm over the last axis is used).
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float).reshape(t.size, -1)
    return float((np.linalg.norm(e, axis=1) * np.exp(rate * t) / (1.0 + t**degree)).max())


def time_below(t, e, threshold):
    """First time after which the error norm stays at or below ``threshold``.

    Linear interpolation on the last downward crossing; ``t[0]`` if the error
    is below from the start, ``nan`` if it is still above at ``t[-1]``.

    Parameters
    ----------
    t : array_like, shape (N,)
    e : array_like, shape (N,) or (N, m)
    threshold : float
    """
    t = np.asarray(t, dtype=float)
    n = np.linalg.norm(np.asarray(e, dtype=float).reshape(t.size, -1), axis=1)
    above = np.nonzero(n > threshold)[0]
    if above.size == 0:
        return float(t[0])
    i = above[-1]
    if i == t.size - 1:
        return float("nan")
    return float(t[i] + (t[i + 1] - t[i]) * (n[i] - threshold) / (n[i] - n[i + 1]))


def conjugate_pairs(poles, tol=1e-9):
    """Poles with exact conjugate pairs and exactly real real ones.

    Eigenvalues computed by LAPACK (e.g. those of :func:`control.lqr`) are
    conjugate only to round-off; :func:`tracking.tracking_gains` sorts them
    and asks for exact pairs.

    Returns
    -------
    ndarray, shape (n,), complex
        Real poles first (ascending), then each pair ``(p, conj p)`` with ``imag p > 0``.
    """
    p = np.asarray(poles, dtype=complex).ravel()
    real = np.sort(p[np.abs(p.imag) <= tol * np.maximum(1.0, np.abs(p))].real)
    upper = p[p.imag > tol * np.maximum(1.0, np.abs(p))]
    lower = p[p.imag < -tol * np.maximum(1.0, np.abs(p))]
    if upper.size != lower.size:
        raise ValueError(f"poles are not closed under conjugation: {poles!r}")
    upper = upper[np.argsort(upper.real)]
    out = list(real.astype(complex))
    for u in upper:
        out.extend([u, np.conj(u)])
    return np.array(out, dtype=complex)


def butterworth_poles(radius, n=4):
    """The Butterworth pattern: ``n`` poles on the left half circle of ``radius``, exact pairs.

    For ``n = 4`` the angles from the negative real axis are +-22.5 and +-67.5
    degrees (damping ratios 0.924 and 0.383).
    """
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be finite and > 0, got {radius!r}")
    k = np.arange(1, n + 1)
    p = radius * np.exp(1j * np.pi * (0.5 + (2 * k - 1) / (2 * n)))
    return conjugate_pairs(p)


def lqr_gains(Q, R=1.0):
    """LQR gains (``control.lqr``) of one error chain, in the paper's order, and their poles.

    Minimises ``int (x' Q x + R d^2) dt`` for ``x = (e, e', e'', e''')`` and the
    chain ``e'''' = d``. A single-input chain's gains are fixed by its poles,
    so ``tracking_gains(poles)`` returns the same gains: pass the poles to
    :func:`simulation.simulate_tracking`.

    Parameters
    ----------
    Q : array_like, shape (4, 4)
    R : float

    Returns
    -------
    gains : ndarray, shape (4,)
        ``[f3, f2, f1, f0]``.
    poles : ndarray, shape (4,), complex
        Closed-loop poles (exact conjugate pairs, see :func:`conjugate_pairs`).

    Notes
    -----
    With ``Q = q C'C`` (weight on the position error only) and ``R = 1`` the
    optimal poles are the Butterworth pattern of radius ``q^(1/8)``.
    """
    import control as ct

    A, B = chain_of_integrators()
    k, _, poles = ct.lqr(A, B, np.asarray(Q, dtype=float), np.atleast_2d(float(R)))
    return np.asarray(k, dtype=float).ravel()[::-1].copy(), conjugate_pairs(poles)


def predicted_cp_error(arm, plan, q0, dq0, xi0, eta0, t, poles=(-2, -2, -2, -2)):
    """CP error ``y_d - y`` that the linear error dynamics of (26) predict from the initial state.

    Each component obeys ``e'''' + f3 e''' + f2 e'' + f1 e' + f0 e = 0``; its
    initial value and derivatives 1-3 are :func:`initial_error` of the arm's initial
    state.  Independent of the simulation: ``e(t) = C expm(A t) e(0)`` (:func:`free_response`;
    :func:`predicted_error` gives the same through ``control.initial_response``).

    Returns
    -------
    ndarray, shape (N, 2)
    """
    q0 = np.asarray(q0, dtype=float)
    x, y, th = (float(v) for v in arm.forward_kinematics(q0))
    dx, dy, dth = (float(v) for v in arm.task_velocity(q0, np.asarray(dq0, dtype=float)))
    e0 = initial_error(plan, x, y, th, dx, dy, dth, xi0=xi0, eta0=eta0)       # (4, 2)
    return free_response(closed_loop_matrix(tracking_gains(poles)), e0, t)[:, 0]


def free_response(A, e0, t):
    """``expm(A t_k) e0`` for increasing ``t``, shape ``(N,) + e0.shape``.

    Marches ``e(t_k) = expm(A (t_k - t_{k-1})) e(t_{k-1})``: one ``expm`` per distinct step
    (one on a uniform grid).
    """
    from scipy.linalg import expm

    t = np.atleast_1d(np.asarray(t, dtype=float))
    if t.ndim != 1 or np.any(np.diff(t) < 0):
        raise ValueError("t must be a 1-D array of increasing times")
    steps = {}
    e = expm(A * t[0]) @ e0
    out = [e]
    for dt in np.diff(t):
        key = round(float(dt), 12)
        if key not in steps:
            steps[key] = expm(A * dt)
        e = steps[key] @ e
        out.append(e)
    return np.array(out)
