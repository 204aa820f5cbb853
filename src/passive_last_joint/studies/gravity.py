"""Measurements on the cases of section 5.2.1: inverted transfers (Figs. 9-12) and the swing-up (Figs. 13-15).

Chapters 6 and 7 and :mod:`claims.gravity` read their numbers from here.
Everything is cached per process (``functools.lru_cache``): a chapter that
glues a claim and plots the same run pays for the simulation once.  Returned
arrays are shared between callers: do not modify them.

Cases are named ``"fast"`` (inverted transfer, T = 1 s), ``"slow"`` (T = 5 s)
and ``"swing"`` (two-phase swing-up); plans and arms come from :mod:`paper`.

Open-loop stability.  Replaying the nominal torques ``tau(t)`` on the full arm
gives the 6-state system ``z' = f(t, z) = (dq, M(q)^-1 (tau(t) - c - g))``.
A small error ``dz`` obeys the variational equation ``dz' = A(t) dz`` with
``A = df/dz`` along the plan (:func:`fixed_torque_jacobian`).  Two simpler
models bracket it: the passive link whose base follows its planned
acceleration exactly, ``K ddtheta = s a_x - c (a_y + g0)`` of (12), which
linearized about the plan gives ``K d'' = (rho + K dtheta^2) d``, i.e. the
inverted pendulum rate ``sqrt(g0 / K)`` at an upright rest; and the frozen
eigenvalues of ``A(t)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import paper
from ..maps import flat as F
from ..planning import LinkState, SingularPlanError, plan_transfer
from ..simulation import initial_state_on_plan, simulate_open_loop, simulate_tracking
from ..util.checks import one_of

__all__ = [
    "CASES", "case", "trajectory", "torque_peaks", "torque_reduction", "open_loop", "goal_errors",
    "fixed_torque_jacobian", "growth_rate", "tracking_from_perturbed", "single_phase_swing_up",
    "single_phase_error", "phase_one_motion", "phase_two_inversion", "torque_map_in_v", "knot_torque_jump",
    "swing_up_min_rho", "PERTURBATION", "RTOLS", "closed_loop_cp_height", "phase_two_travel",
]

CASES = {"fast": paper.INVERTED_FAST, "slow": paper.INVERTED_SLOW, "swing": paper.SWING_UP}
#: Initial error on the passive joint for the stability study (rad).
PERTURBATION = 1e-6
#: Integration tolerances of the open-loop study (atol = rtol).
RTOLS = (1e-6, 1e-8, 1e-10)
#: Output points of the simulations per case (kept small: a right-hand side costs ~2 ms).
_SIM_POINTS = {"fast": 201, "slow": 501, "swing": 161}


def _name(name):
    return one_of("case", name, sorted(CASES))


@lru_cache(maxsize=None)
def case(name):
    """``(plan, arm)`` of a case: ``"fast"``, ``"slow"`` or ``"swing"``."""
    c = CASES[_name(name)]
    return paper.case_plan(c), paper.case_arm(c)


@dataclass(frozen=True)
class Trajectory:
    """A case sampled on a uniform grid.

    ``sample`` is the :class:`planning.PlanSample`; ``q`` (N, 3) the joint
    motion; ``tau`` (N, 2) the nominal torques; ``tau_static`` (N, 2) the
    gravity torques of the arm at rest in the same configurations (what the
    joints would need for an infinitely slow motion); ``cp`` (N, 2) the CP.
    """

    t: np.ndarray
    sample: object
    q: np.ndarray
    tau: np.ndarray
    tau_static: np.ndarray
    cp: np.ndarray


@lru_cache(maxsize=None)
def trajectory(name, n=1001):
    """The case ``name`` sampled at ``n`` uniform times on [0, T] (cached)."""
    plan, arm = case(name)
    t = np.linspace(0.0, plan.T, n)
    s = plan.sample(t)
    q, _, _ = arm.joint_trajectory(plan, t)
    tau = arm.nominal_torques(plan, t)
    return Trajectory(t, s, q, tau, arm.gravity(q)[:, :2], s.flat[:, 0].copy())


def torque_peaks(name):
    """Per active joint, ``(tau at max |tau|, its time)`` over the grid of :func:`trajectory`."""
    tr = trajectory(name)
    out = []
    for j in range(2):
        i = int(np.argmax(np.abs(tr.tau[:, j])))
        out.append((float(tr.tau[i, j]), float(tr.t[i])))
    return tuple(out)


@dataclass(frozen=True)
class TorqueReduction:
    """Peak torques of the fast (T = 1 s) and slow (T = 5 s) inverted transfers.

    ``peak_*``: max |tau_j| per joint (N m); ``dynamic_*``: max |tau_j - tau_static_j|,
    the part not needed to hold the arm against gravity; ``ratio``,
    ``dynamic_ratio``: fast over slow, per joint.  Like with like: ``step_*`` is
    |tau_j - tau_static_j| at t = 0, the step from rest (same pose in both cases, and
    ``v(0)`` scales as ``T^-4``); ``interior_*`` the largest |tau_j - tau_static_j| over
    ``t / T`` in [``INTERIOR``, 1 - ``INTERIOR``], the motion without the steps at its ends.
    """

    peak_fast: tuple
    peak_slow: tuple
    dynamic_fast: tuple
    dynamic_slow: tuple
    step_fast: tuple = ()
    step_slow: tuple = ()
    interior_fast: tuple = ()
    interior_slow: tuple = ()

    #: The ends left out of ``interior_*``, in normalised time.
    INTERIOR = 0.02

    @property
    def ratio(self):
        return tuple(f / s for f, s in zip(self.peak_fast, self.peak_slow))

    @property
    def dynamic_ratio(self):
        return tuple(f / s for f, s in zip(self.dynamic_fast, self.dynamic_slow))

    @property
    def step_ratio(self):
        return tuple(f / s for f, s in zip(self.step_fast, self.step_slow))

    @property
    def interior_ratio(self):
        return tuple(f / s for f, s in zip(self.interior_fast, self.interior_slow))


@lru_cache(maxsize=None)
def torque_reduction():
    """How much smaller the torques of the slow transfer are (Figs. 10 and 12)."""
    def peaks(name):
        tr = trajectory(name)
        dyn = np.abs(tr.tau - tr.tau_static)
        lam = tr.t / tr.t[-1]
        inside = (lam >= TorqueReduction.INTERIOR) & (lam <= 1.0 - TorqueReduction.INTERIOR)
        as_tuple = lambda a: tuple(float(v) for v in a)  # noqa: E731
        return (as_tuple(np.abs(tr.tau).max(axis=0)), as_tuple(dyn.max(axis=0)), as_tuple(dyn[0]),
                as_tuple(dyn[inside].max(axis=0)))
    (pf, df, sf, inf), (ps, ds, ss, ins) = peaks("fast"), peaks("slow")
    return TorqueReduction(pf, ps, df, ds, sf, ss, inf, ins)


# ------------------------------------------------------------------ open loop

@lru_cache(maxsize=None)
def open_loop(name, rtol=1e-10, dq3=0.0):
    """Open-loop replay of the nominal torques on the full arm (``simulate_open_loop``, atol = rtol).

    ``dq3`` is added to the passive joint angle at t = 0 (the rest of the
    initial state is the plan's).
    """
    plan, arm = case(name)
    q0, dq0, _, _ = initial_state_on_plan(arm, plan)
    q0 = q0 + np.array([0.0, 0.0, dq3])
    t = np.linspace(0.0, plan.T, _SIM_POINTS[name])
    return simulate_open_loop(arm, plan, q0, dq0, t_eval=t, rtol=rtol, atol=rtol)


def goal_errors(name, rtols=RTOLS):
    """Per tolerance: ``(status, final state error)``; the error is ``extra["goal_error"]``
    (x, y, theta, dx, dy, dtheta actual minus planned at T), or None when the run stopped early."""
    out = {}
    for r in rtols:
        res = open_loop(name, r)
        out[r] = (res.status, res.extra.get("goal_error"))
    return out


def fixed_torque_jacobian(arm, plan, t, h=1e-6):
    """``A(t) = df/dz`` of the open-loop arm ``z' = (dq, M^-1 (tau(t) - c - g))`` along the plan.

    Central differences of :meth:`Arm3R.forward_dynamics` with the nominal
    torques held at their planned values.

    Returns
    -------
    ndarray, shape (N, 6, 6)
    """
    q, dq, _ = arm.joint_trajectory(plan, t)
    tau = arm.nominal_torques(plan, t)
    z = np.concatenate([q, dq], axis=1)

    def f(zz):
        return np.concatenate([zz[:, 3:], arm.forward_dynamics(zz[:, :3], zz[:, 3:], tau)], axis=1)

    return np.stack([(f(z + h * e) - f(z - h * e)) / (2 * h) for e in np.eye(6)], axis=-1)


@dataclass(frozen=True)
class GrowthRate:
    """Growth of a small passive-joint error in the open-loop replay of a plan.

    Attributes
    ----------
    t : (N,) output times
    measured : (N,) theta of the perturbed run minus theta of the unperturbed run (rad)
    predicted : (N,) theta error of the variational equation dz' = A(t) dz (rad)
    lam_max : (N,) largest real part of the eigenvalues of A(t) (1/s)
    window : (t0, t1) the times of the fit: t >= 1 s while |measured| <= 1e-2 rad
    rate_measured, rate_predicted : slopes of log|error| over the window (1/s)
    rate_pendulum : sqrt(g0 / K), the upright link on a base that follows its plan (1/s)
    """

    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    lam_max: np.ndarray
    window: tuple
    rate_measured: float
    rate_predicted: float
    rate_pendulum: float


@lru_cache(maxsize=None)
def growth_rate(name="slow", dq3=PERTURBATION, rtol=1e-10):
    """Measured vs predicted growth of an initial error ``dq3`` on the passive joint (open loop)."""
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    plan, arm = case(name)
    nominal, perturbed = open_loop(name, rtol), open_loop(name, rtol, dq3)
    n = min(len(nominal.t), len(perturbed.t))
    t = nominal.t[:n]
    measured = perturbed.q[:n].sum(axis=1) - nominal.q[:n].sum(axis=1)
    A = fixed_torque_jacobian(arm, plan, t)
    lam = np.linalg.eigvals(A).real.max(axis=1)
    Ai = CubicSpline(t, A, axis=0)
    d0 = np.zeros(6)
    d0[2] = dq3
    sol = solve_ivp(lambda tt, d: Ai(tt) @ d, (t[0], t[-1]), d0, t_eval=t, rtol=1e-10, atol=1e-14 * dq3)
    predicted = sol.y[0] + sol.y[1] + sol.y[2]
    linear = np.abs(measured) <= 1e-2
    stop = int(np.argmin(linear)) if not linear.all() else len(t)
    window = (t >= 1.0) & (np.arange(len(t)) < stop)
    if window.sum() < 10:
        raise ValueError("too few points in the linear regime to fit a growth rate")

    def slope(e):
        return float(np.polyfit(t[window], np.log(np.abs(e[window])), 1)[0])

    return GrowthRate(t, measured, predicted, lam, (float(t[window][0]), float(t[window][-1])),
                      slope(measured), slope(predicted), math.sqrt(plan.g0 / plan.K))


@lru_cache(maxsize=None)
def tracking_from_perturbed(name="slow", dq3=PERTURBATION, poles=(-2.0, -2.0, -2.0, -2.0)):
    """Closed loop (``simulate_tracking``) from the plan's start with ``dq3`` added to q3."""
    plan, arm = case(name)
    q0, dq0, xi0, eta0 = initial_state_on_plan(arm, plan)
    t = np.linspace(0.0, plan.T, _SIM_POINTS[name])
    return simulate_tracking(arm, plan, q0 + np.array([0.0, 0.0, dq3]), dq0, xi0=xi0, eta0=eta0,
                             poles=poles, t_eval=t)


@lru_cache(maxsize=None)
def closed_loop_cp_height(name="fast"):
    """The CP height of the arm along the closed loop (26) from the plan's exact start.

    The CP is computed from the simulated joint angles (forward kinematics), not from the plan.

    The height is compared with the paper's: the passive joint at ``y_s`` (the case data) and the CP of a
    uniform last link ``2 l3 / 3`` above it, ``y_s + 2 l3 / 3`` (``1 + K`` in the paper), not with the run's
    own start.

    Returns
    -------
    (max |y_cp(t) - (y_s + 2 l3 / 3)|, x_cp(T) - x_cp(0), status) : (float, float, str)
    """
    _, arm = case(name)
    c = CASES[_name(name)]
    height = c.states[0][1] + 2.0 * c.lengths[2] / 3.0
    r = tracking_from_perturbed(name, dq3=0.0)
    x, y, th = arm.forward_kinematics(r.q)
    cx, cy = x + arm.K * np.cos(th), y + arm.K * np.sin(th)
    return float(np.abs(cy - height).max()), float(cx[-1] - cx[0]), r.status


# ------------------------------------------------------------------ swing-up

def _swing_states():
    c = CASES["swing"]
    return [LinkState(px, py, math.radians(th)) for px, py, th in c.states]


@lru_cache(maxsize=None)
def single_phase_swing_up():
    """The swing-up planned in one phase (x_s = x_g), ``check=False``: singular."""
    c = CASES["swing"]
    states = _swing_states()
    return plan_transfer(states[0], states[-1], c.T, K=c.K, g0=c.g0, xi=(c.xi[0], c.xi[-1]),
                         eta=(c.eta[0], c.eta[-1]), check=False)


def single_phase_error():
    """The message of the :class:`SingularPlanError` raised by the checked single-phase plan."""
    c = CASES["swing"]
    states = _swing_states()
    try:
        plan_transfer(states[0], states[-1], c.T, K=c.K, g0=c.g0, xi=(c.xi[0], c.xi[-1]),
                      eta=(c.eta[0], c.eta[-1]))
    except SingularPlanError as e:
        return str(e)
    return ""


@dataclass(frozen=True)
class PhaseOne:
    """Phase I of the swing-up, measured on the grid of :func:`trajectory`.

    Angles in degrees, lengths in m, times in s.  ``early_max``: theta's first
    local maximum (a tiny counterclockwise start); ``theta_min``: the lowest
    theta, reached by a clockwise swing below -90 deg; ``monotone_after``: theta
    only increases from ``t_min`` to T_m (one counterclockwise rotation);
    ``base_rise``/``cp_rise``: max(y) - y(0) of the base of the link / of the
    CP on phase I, with the times of the maxima; ``base_end``: y of the base at T_m.
    """

    theta_start: float
    early_max: float
    t_early_max: float
    theta_min: float
    t_min: float
    monotone_after: bool
    theta_end: float
    base_rise: float
    t_base_rise: float
    base_end: float
    cp_rise: float
    t_cp_rise: float
    link_length: float

    @property
    def oscillation(self):
        """Depth of the clockwise swing below the start, degrees."""
        return self.theta_start - self.theta_min


@lru_cache(maxsize=None)
def phase_one_motion():
    """Measure the description of phase I (Fig. 13, above)."""
    plan, arm = case("swing")
    tr = trajectory("swing")
    tm = plan.times[1]
    m = tr.t < tm
    t, s = tr.t[m], tr.sample
    th = np.degrees(s.theta[m])
    i_min = int(np.argmin(th))
    # first local maximum after the start (theta starts at rest)
    d = np.diff(th)
    i_up = int(np.argmax(d < 0)) if (d < 0).any() else 0
    after = np.diff(th[i_min:])
    y, cpy = s.y[m], tr.cp[m, 1]
    ib, ic = int(np.argmax(y)), int(np.argmax(cpy))
    end = plan.sample([tm])
    return PhaseOne(
        theta_start=float(th[0]), early_max=float(th[i_up]), t_early_max=float(t[i_up]),
        theta_min=float(th[i_min]), t_min=float(t[i_min]), monotone_after=bool(np.all(after > -1e-9)),
        theta_end=float(np.degrees(end.theta[0])), base_rise=float(y[ib] - y[0]), t_base_rise=float(t[ib]),
        base_end=float(end.y[0]), cp_rise=float(cpy[ic] - cpy[0]), t_cp_rise=float(t[ic]),
        link_length=float(arm.lengths[2]))


@dataclass(frozen=True)
class PhaseTwo:
    """The angular velocity around the knot T_m and over phase II (rad/s, rad/s^2, degrees).

    ``dtheta_before``/``dtheta_after``: at T_m -/+ ``delta``; ``dtheta_knot``: at
    T_m (a zero-velocity state); ``ddtheta_left``/``ddtheta_right``: the angular
    acceleration on either side of the knot; ``max_dtheta_phase2``: the largest
    dtheta on (T_m, T] (<= 0: one clockwise swing); ``rotation``: theta(T) - theta(T_m).
    """

    delta: float
    dtheta_before: float
    dtheta_knot: float
    dtheta_after: float
    ddtheta_left: float
    ddtheta_right: float
    max_dtheta_phase2: float
    min_dtheta_phase2: float
    t_min_dtheta: float
    rotation: float


@lru_cache(maxsize=None)
def phase_two_inversion(delta=0.01):
    """Measure "at the beginning of phase II the third link inverts its angular velocity"."""
    plan, _ = case("swing")
    tm = plan.times[1]
    before, knot, after = plan.sample([tm - delta, tm, tm + delta]).dtheta
    left = plan.sample([tm - 1e-9]).ddtheta[0]
    right = plan.sample([tm]).ddtheta[0]
    tr = trajectory("swing")
    m = tr.t > tm
    dth = tr.sample.dtheta[m]
    k = int(np.argmin(dth))
    rot = float(np.degrees(tr.sample.theta[-1] - plan.sample([tm]).theta[0]))
    return PhaseTwo(delta, float(before), float(knot), float(after), float(left), float(right),
                    float(dth.max()), float(dth[k]), float(tr.t[m][k]), rot)


@lru_cache(maxsize=None)
def phase_two_travel(n=4001):
    """Clockwise and counterclockwise angles travelled by the link in phase II of the swing-up (degrees).

    ``int max(-dtheta, 0) dt`` and ``int max(dtheta, 0) dt`` over [T_m, T] (trapezoids on ``n``
    times): the rotation itself, not the difference of the end angles.
    """
    plan, _ = case("swing")
    t = np.linspace(plan.times[1], plan.T, n)
    dth = plan.sample(t).dtheta
    cw, ccw = np.maximum(-dth, 0.0), np.maximum(dth, 0.0)
    area = lambda f: float(np.degrees(np.sum((f[1:] + f[:-1]) * np.diff(t)) / 2))  # noqa: E731
    return area(cw), area(ccw)


def torque_map_in_v(arm, plan, t):
    """At the plan's state at time ``t``, the active torques as an affine function of ``v``.

    The state (x, y, theta, rates, xi, eta) is fixed by the flat coordinates
    up to the 3rd derivative; the 4th, ``v``, enters through the inversion
    (21), the feedback (15), the PFL (10) and the torque map (8), each affine.

    Returns
    -------
    (tau0, G) : ndarray (2,), ndarray (2, 2)
        ``tau(v) = tau0 + G v``.
    """
    s = plan.sample([t])
    K, g0 = plan.K, plan.g0
    q12 = arm.inverse_kinematics(s.x[0], s.y[0], s.theta[0])[:2]

    def tau(v):
        sigma = F.linearizing_control(s.theta[0], s.dtheta[0], s.xi[0], s.eta[0], np.asarray(v, float), K=K, g0=g0)
        ax, ay, _ = F.base_accelerations(s.theta[0], s.dtheta[0], s.xi[0], sigma[1], K=K, g0=g0)
        Fa = arm.pfl_forces_at(s.x[0], s.y[0], s.theta[0], s.dx[0], s.dy[0], s.dtheta[0], ax, ay)
        return arm.joint_torques(q12, Fa)

    tau0 = tau([0.0, 0.0])
    G = np.stack([tau([1.0, 0.0]) - tau0, tau([0.0, 1.0]) - tau0], axis=1)
    return tau0, G


@dataclass(frozen=True)
class KnotJump:
    """Torques on either side of the knot T_m of the swing-up.

    ``tau_left``: nominal torques at T_m - ``eps`` (phase I); ``tau_right``: at T_m
    (phase II); ``jump`` = right - left (N m); ``dflat``: largest jump of the
    derivatives 0-3 of the CP (m, m/s, ...); ``dv``: the jump of the 4th
    derivative (m/s^4); ``predicted``: ``G dv`` with ``G`` from :func:`torque_map_in_v`.
    """

    t: float
    eps: float
    tau_left: np.ndarray
    tau_right: np.ndarray
    jump: np.ndarray
    dflat: float
    dv: np.ndarray
    G: np.ndarray
    predicted: np.ndarray

    @property
    def mismatch(self):
        """Largest |jump - G dv| (N m)."""
        return float(np.abs(self.jump - self.predicted).max())


@lru_cache(maxsize=None)
def knot_torque_jump(eps=1e-9):
    """Measure the torque discontinuity of Fig. 15 and explain it by the 4th derivative."""
    plan, arm = case("swing")
    tm = plan.times[1]
    left, right = arm.nominal_torques(plan, [tm - eps, tm])
    fl, fr = plan.phase_flat(0, [tm])[0], plan.phase_flat(1, [tm])[0]
    dv = fr[4] - fl[4]
    _, G = torque_map_in_v(arm, plan, tm)
    return KnotJump(tm, eps, left, right, right - left, float(np.abs(fr[:4] - fl[:4]).max()), dv, G, G @ dv)


def swing_up_min_rho():
    """``(min |rho|, time)`` of the two-phase swing-up (exact, :meth:`Plan.min_abs_rho`)."""
    plan, _ = case("swing")
    return plan.min_abs_rho()
