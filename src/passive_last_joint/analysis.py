"""Linear error dynamics of the tracking law (26), and the studies of chapters 4-5.

Under the linearizing controller each CP error ``e_i = y_id - y_i`` obeys the
chain of four integrators closed by (26),

    e'''' + f3 e''' + f2 e'' + f1 e' + f0 e = 0,

exactly (as long as rho != 0), whatever the robot does.  This module writes
that system with python-control (:func:`error_system`), predicts the CP error
of a simulation from its initial state alone (:func:`predicted_error`), and
measures decay rates, convergence times and the cost of other gain choices.

The second half holds the cached computations of the zero-gravity case of
section 5.1.1 (Figs. 4-8) that chapters 4 and 5 and the claims share, so that a
chapter and the report run each simulation once per process:
:func:`zero_gravity_nominal`, :func:`open_loop_study`, :func:`paper_tracking`,
:func:`flipped_start`, :func:`pole_study`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import radians

import numpy as np

from . import flat as F
from .tracking import chain_of_integrators, tracking_gains

__all__ = [
    "closed_loop_matrix", "closed_loop_polynomial", "error_system", "reference_system", "initial_error",
    "predicted_error_state", "predicted_error", "DecayFit", "decay_fit", "envelope_ratio", "time_below",
    "butterworth_poles", "conjugate_pairs", "lqr_gains", "plan_window", "peak", "rotation_centre", "link_tube",
    "NominalMotion", "zero_gravity_nominal", "open_loop", "open_loop_study", "TrackingCase", "paper_tracking",
    "flipped_start", "flipped_reach_time", "Design", "DESIGNS", "pole_study",
]

STATE_NAMES = ("e", "de", "dde", "d3e")


# --------------------------------------------------------------------- the linear error system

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
    at ``t0`` minus :func:`flat.flat_from_state` of the actual state.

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


# --------------------------------------------------------------------- other gain designs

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
    :func:`simulate.simulate_tracking`.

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


# --------------------------------------------------------------------- plans seen through a window

def plan_window(plan, t_end, t_start=0.0):
    """The part ``[t_start, t_end]`` of a plan, as a :class:`planning.Plan` of its own starting at 0.

    :func:`simulate.simulate_tracking` integrates over the whole plan; a window
    lets it run on a shorter horizon, or from a later start, with the same
    desired motion. The window is planned with :func:`planning.plan_via`
    through the plan's states and compensator values at ``t_start``, at the
    knots inside the window and at ``t_end``: the 7th-degree polynomial of each
    piece is fixed by derivatives 0-3 at its two ends, so it *is* the
    original one (to round-off, about 1e-13 here).

    Parameters
    ----------
    plan : Plan
    t_end, t_start : float
        ``0 <= t_start < t_end <= plan.T``.

    Returns
    -------
    Plan
        ``window.flat(t) == plan.flat(t + t_start)`` for ``t`` in ``[0, t_end - t_start]``.
    """
    from .planning import LinkState, plan_via

    t_start, t_end = float(t_start), float(t_end)
    if not (0.0 <= t_start < t_end <= plan.T):
        raise ValueError(f"need 0 <= t_start < t_end <= T = {plan.T:g}, got [{t_start:g}, {t_end:g}]")
    knots = [t_start] + [t for t in plan.times[1:-1] if t_start < t < t_end] + [t_end]
    s = plan.sample(knots)
    states = [LinkState(s.x[k], s.y[k], s.theta[k], s.dx[k], s.dy[k], s.dtheta[k]) for k in range(len(knots))]
    return plan_via(states, [t - t_start for t in knots], K=plan.K, g0=plan.g0, xi=s.xi, eta=s.eta)


# --------------------------------------------------------------------- measurements on motions

def peak(t, values):
    """``(max |values|, time of it)`` over a sampled signal of shape (N,)."""
    values = np.asarray(values, dtype=float)
    i = int(np.argmax(np.abs(values)))
    return float(np.abs(values[i])), float(np.asarray(t)[i])


def rotation_centre(sample):
    """Instantaneous centre of rotation of the last link, relative to its CP.

    For a planar rigid body with angular speed ``w``, the point of zero
    velocity is ``cp + perp(v_cp) / w``. Returned in the link frame.

    Parameters
    ----------
    sample : PlanSample

    Returns
    -------
    along, across : ndarray, shape (N,)
        Coordinates along the link axis (towards the tip positive, so the base
        is at ``-K``) and normal to it; ``nan`` where ``w = 0``.
    """
    v = sample.flat[:, 1]
    w = np.asarray(sample.dtheta, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.stack([-v[:, 1], v[:, 0]], axis=-1) / w[:, None]
    c, s = np.cos(sample.theta), np.sin(sample.theta)
    return rel[:, 0] * c + rel[:, 1] * s, -rel[:, 0] * s + rel[:, 1] * c


def link_tube(arm, q, cp_desired, bound):
    """How the whole last link sits in the tube around the *desired* CP.

    The link's points lie within ``K`` of the actual CP (its base at ``K``, its
    tip at ``l3 - K <= K``), hence within ``K + |e(t)|`` of the desired CP.

    Parameters
    ----------
    arm : Arm3R
    q : array_like, shape (N, 3)
    cp_desired : array_like, shape (N, 2)
    bound : array_like, shape (N,)
        Radius to test, e.g. ``K + |e_predicted(t)|``.

    Returns
    -------
    dict
        ``base``: distances of the link base from the desired CP (N,);
        ``farthest``: largest distance of a link point (base or tip) (N,);
        ``margin``: ``max(farthest - bound)`` (<= 0 when the link stays inside).
    """
    x, y, th = arm.forward_kinematics(np.asarray(q, dtype=float))
    cpd = np.asarray(cp_desired, dtype=float)
    base = np.hypot(x - cpd[:, 0], y - cpd[:, 1])
    l3 = arm.lengths[2]
    tip = np.hypot(x + l3 * np.cos(th) - cpd[:, 0], y + l3 * np.sin(th) - cpd[:, 1])
    farthest = np.maximum(base, tip)   # distance is convex along the segment
    return {"base": base, "farthest": farthest, "margin": float((farthest - np.asarray(bound)).max())}


# --------------------------------------------------------------------- the zero-gravity case (Figs. 4-6)

@dataclass(frozen=True)
class NominalMotion:
    """The planned zero-gravity motion on a time grid: plan, arm, sample, joints, torques."""

    plan: object
    arm: object
    t: np.ndarray
    sample: object
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray


@lru_cache(maxsize=None)
def _case():
    from . import paper
    return paper.case_plan(paper.ZERO_GRAVITY), paper.case_arm(paper.ZERO_GRAVITY)


@lru_cache(maxsize=None)
def zero_gravity_nominal(n=4001):
    """The plan of section 5.1.1 sampled at ``n`` times on [0, T]: Figs. 4-6 (cached).

    Returns
    -------
    NominalMotion
    """
    plan, arm = _case()
    t = np.linspace(0.0, plan.T, n)
    s = plan.sample(t)
    q, dq, ddq = arm.joint_trajectory(plan, t)
    return NominalMotion(plan, arm, t, s, q, dq, ddq, arm.nominal_torques(plan, t))


@lru_cache(maxsize=None)
def open_loop(rtol=1e-8, n=101):
    """Replay the nominal torques of section 5.1.1 on the full arm, ``rtol = atol`` (cached).

    Returns
    -------
    dict
        ``rtol``, ``status``, ``position`` (final base position error, m),
        ``angle`` (final |theta error|, rad), ``velocity`` (m/s), ``rate``
        (rad/s), ``cp_error`` (max CP deviation over the motion, m), ``nfev``,
        ``result`` (SimulationResult). The goal error is the final
        ``(x, y, theta, dx, dy, dtheta)`` minus the plan's.
    """
    from .simulate import simulate_open_loop

    plan, arm = _case()
    r = simulate_open_loop(arm, plan, t_eval=np.linspace(0.0, plan.T, n), rtol=rtol, atol=rtol)
    g = r.extra.get("goal_error", np.full(6, np.nan))
    return {"rtol": rtol, "status": r.status, "position": float(np.hypot(g[0], g[1])), "angle": float(abs(g[2])),
            "velocity": float(np.hypot(g[3], g[4])), "rate": float(abs(g[5])),
            "cp_error": float(np.linalg.norm(r.cp_error, axis=1).max()), "nfev": r.nfev, "result": r}


def open_loop_study(rtols=(1e-6, 1e-8, 1e-10), n=101):
    """:func:`open_loop` at several tolerances: a tuple of its dicts."""
    return tuple(open_loop(rtol, n) for rtol in rtols)


# --------------------------------------------------------------------- tracking (Figs. 7-8)

@dataclass(frozen=True)
class TrackingCase:
    """A tracking simulation with its linear prediction.

    Attributes
    ----------
    result : SimulationResult
    plan : Plan
        The plan tracked (a :func:`plan_window` for a short horizon).
    arm : Arm3R
    gains : ndarray, shape (4,)
    e0 : ndarray, shape (4, 2)
        Initial error state from the initial state (not from the simulation).
    predicted : ndarray, shape (N, 2)
        Linear prediction of ``result.cp_error`` at ``result.t``.
    desired : PlanSample
        The plan at ``result.t``.
    """

    result: object
    plan: object
    arm: object
    gains: np.ndarray
    e0: np.ndarray
    predicted: np.ndarray
    desired: object

    @property
    def prediction_error(self):
        """Max over time of ``|simulated - predicted|`` CP error (m)."""
        return float(np.abs(self.result.cp_error - self.predicted).max())

    @property
    def theta(self):
        """Actual (continuous) orientation of the last link."""
        return self.result.q.sum(axis=1)


def _track(plan, arm, q0, dq0, xi0, eta0, poles, n, rtol, max_nfev=50_000):
    from .simulate import simulate_tracking

    t = np.linspace(0.0, plan.T, n)
    r = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, poles=poles, t_eval=t, rtol=rtol, atol=rtol,
                          max_nfev=max_nfev)
    x, y, th = arm.forward_kinematics(np.asarray(q0, dtype=float))
    dx, dy, dth = arm.task_velocity(np.asarray(q0, dtype=float), np.asarray(dq0, dtype=float))
    e0 = initial_error(plan, x, y, th, dx, dy, dth, xi0=xi0, eta0=eta0)
    gains = tracking_gains(poles)
    pred = predicted_error(gains, e0, r.t) if r.t.size else np.zeros((0, 2))
    desired = plan.sample(r.t) if r.t.size else None
    return TrackingCase(r, plan, arm, gains, e0, pred, desired)


def _paper_start(arm):
    from . import paper
    x0, y0, th0 = paper.TRACKING_START
    return arm.inverse_kinematics(x0, y0, radians(th0))


@lru_cache(maxsize=None)
def paper_tracking(xi0=-0.1, n=201, rtol=1e-8, t_end=None):
    """The tracking test of section 5.1.1 (Figs. 7-8), cached.

    Start ``(x, y, theta) = (0.5, 0.9, 15 deg)`` at rest, ``eta(0) = 0``, poles
    all at -2, elbow "up".

    Parameters
    ----------
    xi0 : float
        Initial compensator state (the paper: -0.1, the value of the plan).
    n : int
        Output times on the horizon.
    rtol : float
        ``rtol = atol`` of the integrator.
    t_end : float, optional
        Horizon (default: the plan's T).

    Returns
    -------
    TrackingCase
    """
    from . import paper

    plan, arm = _case()
    if t_end is not None:
        plan = plan_window(plan, t_end)
    return _track(plan, arm, _paper_start(arm), np.zeros(3), xi0, 0.0, paper.TRACKING_POLES, n, rtol)


@lru_cache(maxsize=None)
def flipped_start(n=1001, rtol=1e-8, max_nfev=20_000):
    """The paper's tracking test with ``xi(0) = +0.1`` instead of -0.1 (cached).

    The sign of ``rho(0)`` is then opposite to the plan's. The CP error still
    obeys the linear error system, but the flat map has two branches
    (``theta`` and ``theta + pi`` give the same CP trajectory with opposite
    rho), and the closed loop converges to the other one; on this plan the arm
    cannot follow that branch beyond :func:`flipped_reach_time`, and the run
    stops there (status ``"diverged"``, or ``"stalled"`` with a small budget).

    Returns
    -------
    TrackingCase
    """
    from . import paper

    plan, arm = _case()
    return _track(plan, arm, _paper_start(arm), np.zeros(3), 0.1, 0.0, paper.TRACKING_POLES, n, rtol, max_nfev)


def flipped_reach_time(n=20001):
    """First time at which the flipped branch of the plan leaves the reach of links 1-2.

    On the other branch of the flat map (``theta_d + pi``, same CP) the base
    of the last link sits at ``cp + K (cos theta_d, sin theta_d)``; the arm can
    only hold it while its distance from joint 1 is at most ``l1 + l2``.

    Returns
    -------
    (time, radius) : time (s, nan if never) and the base's distance from joint 1 over the grid.
    """
    plan, arm = _case()
    t = np.linspace(0.0, plan.T, n)
    s = plan.sample(t)
    radius = np.hypot(s.flat[:, 0, 0] + plan.K * np.cos(s.theta), s.flat[:, 0, 1] + plan.K * np.sin(s.theta))
    out = np.nonzero(radius > sum(arm.lengths[:2]))[0]
    return (float(t[out[0]]) if out.size else float("nan")), radius


@dataclass(frozen=True)
class Design:
    """A gain design for the pole study: a label, its poles, and how they were chosen."""

    label: str
    poles: tuple
    how: str


def _designs():
    out = [Design(f"all at {p:g}" if p != -2 else "all at -2 (paper)", (float(p),) * 4, "pole placement (acker)")
           for p in (-1, -2, -3, -4)]
    for radius in (2.0, 3.0):
        q = radius**8
        gains, poles = lqr_gains(np.diag([q, 0.0, 0.0, 0.0]), 1.0)
        out.append(Design(f"Butterworth r = {radius:g} (LQR)", tuple(poles),
                          f"ct.lqr, Q = diag({q:g}, 0, 0, 0), R = 1"))
    return tuple(out)


#: The designs of chapter 5's pole study.
DESIGNS = _designs()


@lru_cache(maxsize=None)
def pole_study(horizon=5.0, rtol=1e-7, n=101, threshold=1e-3):
    """Convergence time against peak torque for the gain designs in :data:`DESIGNS` (cached).

    Each design runs the full nonlinear closed loop from the paper's off-path
    start over ``[0, horizon]``; the convergence time (CP error norm below
    ``threshold`` for good) comes from the linear prediction on a long fine
    grid (exact for the error, and checked against the simulation on the
    horizon).

    Returns
    -------
    tuple of dict
        Per design: ``label``, ``how``, ``poles``, ``gains``, ``t_conv`` (s),
        ``t_conv_sim`` (from the simulation, nan beyond the horizon),
        ``peak_tau1``, ``peak_tau2`` (N m, on the horizon), ``t_peak_tau1``,
        ``min_rho``, ``prediction_error`` (m), ``status``, ``nfev``, ``case``;
        from the linear prediction, the peak norms of the CP velocity error
        ``peak_error_rate`` (m/s), of its jerk error ``peak_error_jerk``
        (m/s^3) and of the feedback part of ``v``, ``peak_feedback`` (m/s^4).
    """
    plan, arm = _case()
    window = plan_window(plan, horizon)
    rows = []
    t_long = np.linspace(0.0, 30.0, 30001)
    for d in DESIGNS:
        case = _track(window, arm, _paper_start(arm), np.zeros(3), -0.1, 0.0, d.poles, n, rtol)
        r = case.result
        state = predicted_error_state(case.gains, case.e0, t_long)
        t_conv = time_below(t_long, state[:, 0], threshold)
        peaks = np.linalg.norm(state, axis=2).max(axis=0)                 # per derivative
        e4 = -np.einsum("k,nki->ni", case.gains[::-1], state)             # e'''' = -F x
        p1, tp1 = peak(r.t, r.tau[:, 0])
        rows.append({"label": d.label, "how": d.how, "poles": d.poles, "gains": case.gains, "t_conv": t_conv,
                     "t_conv_sim": time_below(r.t, r.cp_error, threshold), "peak_tau1": p1, "t_peak_tau1": tp1,
                     "peak_tau2": peak(r.t, r.tau[:, 1])[0], "min_rho": float(np.abs(r.rho).min()),
                     "peak_error_rate": float(peaks[1]), "peak_error_jerk": float(peaks[3]),
                     "peak_feedback": float(np.linalg.norm(e4, axis=1).max()),
                     "prediction_error": case.prediction_error, "status": r.status, "nfev": r.nfev, "case": case})
    return tuple(rows)
