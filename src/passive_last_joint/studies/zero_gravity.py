"""The zero-gravity case of section 5.1.1 (Figs. 4-8), measured for chapters 4 and 5 and their claims.

The nominal motion and the open-loop replay (Figs. 4-6), the tracking test from the
off-path start (Figs. 7-8) with its linear prediction, the start on the other branch of the
flat map, and the pole study.  Cached per process: a chapter and the report run each
simulation once.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import radians

import numpy as np

from .. import paper
from ..planning import plan_window
from ..simulation import simulate_open_loop, simulate_tracking
from ..tracking.error_dynamics import initial_error, lqr_gains, predicted_error, predicted_error_state, time_below
from ..tracking.law import tracking_gains

__all__ = ["peak", "rotation_centre", "link_tube", "NominalMotion", "case", "tracking_start", "zero_gravity_nominal",
           "open_loop", "open_loop_study", "TrackingCase", "paper_tracking", "flipped_start", "flipped_reach_time",
           "Design", "designs", "pole_study"]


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
def case():
    """``(plan, arm)`` of the zero-gravity transfer of section 5.1.1 (cached)."""
    return paper.case_plan(paper.ZERO_GRAVITY), paper.case_arm(paper.ZERO_GRAVITY)


@lru_cache(maxsize=None)
def zero_gravity_nominal(n=4001):
    """The plan of section 5.1.1 sampled at ``n`` times on [0, T]: Figs. 4-6 (cached).

    Returns
    -------
    NominalMotion
    """
    plan, arm = case()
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

    plan, arm = case()
    r = simulate_open_loop(arm, plan, t_eval=np.linspace(0.0, plan.T, n), rtol=rtol, atol=rtol)
    g = r.extra.get("goal_error", np.full(6, np.nan))
    return {"rtol": rtol, "status": r.status, "position": float(np.hypot(g[0], g[1])), "angle": float(abs(g[2])),
            "velocity": float(np.hypot(g[3], g[4])), "rate": float(abs(g[5])),
            "cp_error": float(np.linalg.norm(r.cp_error, axis=1).max()), "nfev": r.nfev, "result": r}


def open_loop_study(rtols=(1e-6, 1e-8, 1e-10), n=101):
    """:func:`open_loop` at several tolerances: a tuple of its dicts."""
    return tuple(open_loop(rtol, n) for rtol in rtols)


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


def tracking_start(arm):
    """Joint angles of the paper's off-path start (0.5, 0.9, 15 deg) of section 5.1.1."""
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

    plan, arm = case()
    if t_end is not None:
        plan = plan_window(plan, t_end)
    return _track(plan, arm, tracking_start(arm), np.zeros(3), xi0, 0.0, paper.TRACKING_POLES, n, rtol)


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

    plan, arm = case()
    return _track(plan, arm, tracking_start(arm), np.zeros(3), 0.1, 0.0, paper.TRACKING_POLES, n, rtol, max_nfev)


def flipped_reach_time(n=20001):
    """First time at which the flipped branch of the plan leaves the reach of links 1-2.

    On the other branch of the flat map (``theta_d + pi``, same CP) the base
    of the last link sits at ``cp + K (cos theta_d, sin theta_d)``; the arm can
    only hold it while its distance from joint 1 is at most ``l1 + l2``.

    Returns
    -------
    (time, radius) : time (s, nan if never) and the base's distance from joint 1 over the grid.
    """
    plan, arm = case()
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


@lru_cache(maxsize=None)
def designs():
    """The gain designs of chapter 5's pole study: pole placement at -1..-4, Butterworth by LQR."""
    out = [Design(f"all at {p:g}" if p != -2 else "all at -2 (paper)", (float(p),) * 4, "pole placement (acker)")
           for p in (-1, -2, -3, -4)]
    for radius in (2.0, 3.0):
        q = radius**8
        gains, poles = lqr_gains(np.diag([q, 0.0, 0.0, 0.0]), 1.0)
        out.append(Design(f"Butterworth r = {radius:g} (LQR)", tuple(poles),
                          f"ct.lqr, Q = diag({q:g}, 0, 0, 0), R = 1"))
    return tuple(out)


@lru_cache(maxsize=None)
def pole_study(horizon=5.0, rtol=1e-7, n=101, threshold=1e-3):
    """Convergence time against peak torque for the gain designs in :func:`designs` (cached).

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
    plan, arm = case()
    window = plan_window(plan, horizon)
    rows = []
    t_long = np.linspace(0.0, 30.0, 30001)
    for d in designs():
        run = _track(window, arm, tracking_start(arm), np.zeros(3), -0.1, 0.0, d.poles, n, rtol)
        r = run.result
        state = predicted_error_state(run.gains, run.e0, t_long)
        t_conv = time_below(t_long, state[:, 0], threshold)
        peaks = np.linalg.norm(state, axis=2).max(axis=0)                 # per derivative
        e4 = -np.einsum("k,nki->ni", run.gains[::-1], state)             # e'''' = -F x
        p1, tp1 = peak(r.t, r.tau[:, 0])
        rows.append({"label": d.label, "how": d.how, "poles": d.poles, "gains": run.gains, "t_conv": t_conv,
                     "t_conv_sim": time_below(r.t, r.cp_error, threshold), "peak_tau1": p1, "t_peak_tau1": tp1,
                     "peak_tau2": peak(r.t, r.tau[:, 1])[0], "min_rho": float(np.abs(r.rho).min()),
                     "peak_error_rate": float(peaks[1]), "peak_error_jerk": float(peaks[3]),
                     "peak_feedback": float(np.linalg.norm(e4, axis=1).max()),
                     "prediction_error": run.prediction_error, "status": r.status, "nfev": r.nfev, "case": run})
    return tuple(rows)
