"""The minimum-time chapter (issue 22): three transfers of the paper under torque limits, three methods, the OCP.

Cases (``"zero"``, ``"fast"``, ``"swing"``): the zero-gravity transfer of 5.1.1, the inverted transfer of
5.2.1 (from the T = 1 s plan) and the two-phase swing-up through its intermediate state.  The torque
limits are the peak torques of the paper's own plan of each case (:func:`case`): motors just
strong enough for what the paper does, so the question is how much faster the same motors allow.
The margin on ``|rho|`` is half the paper plan's own ``min |rho|``.

Methods: ``"time-scaled"`` (the paper's shape, only ``T`` varies), ``"septic"`` (free ``xi``, ``eta``
and knot times, :func:`optimize.minimum_time_transfer`), ``"spline"`` (also :data:`KNOTS` free intermediate
flat states per phase).  The anchor: :func:`optimize.ocp.minimum_time_ocp` (CasADi, IPOPT), not told about
``rho``, and told about it at its nodes.  Each minimum-time plan is run on MuJoCo with the motors
clamped at the limits.  Everything expensive is cached on disk.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from .. import paper
from ..engines import simulate_tracking_mujoco
from ..optimize import minimum_time_transfer, plan_metrics, time_scaled_minimum
from ..optimize.minimum_time import rescale, verify
from ..simulation import initial_state_on_plan
from ..util.cache import disk_cached
from ..util.checks import one_of

__all__ = ["CASES", "METHODS", "SCALES", "HEADROOM", "STARTS", "KNOTS", "KNOT_COUNTS", "SPLINE_MAXITER", "CONTROL_RATE",
           "case", "planned_limits", "solve",
           "pareto", "ocp_comparison", "mujoco_check", "ocp_guess", "knots_convergence"]

CASES = {"zero": "zero-gravity transfer (5.1.1)", "fast": "inverted transfer (5.2.1)",
         "swing": "two-phase swing-up (5.2.1)"}
METHODS = ("time-scaled", "septic", "spline")
#: Torque limits of the Pareto curves, as multiples of the paper plan's peaks (three points: under gravity each
#: one is a septic and a spline solve per case).
SCALES = (0.5, 1.0, 2.0)
#: Free interior knots per phase of the richer output (:func:`knots_convergence` measures 0, 1 and 3).
KNOTS = 3
#: SLSQP iterations of the richer output per run (restarted up to 4 times where its line search stops).
SPLINE_MAXITER = 100
#: Interior knots per phase of :func:`knots_convergence` (0 and :data:`KNOTS` are the chapter's septic and spline).
KNOT_COUNTS = (0, 1, 3)
#: Control rate of the MuJoCo runs (Hz).  The minimum-time motions are several times faster than the paper's
#: and the digital controller's error grows with the rate of change of the torques (chapter 12): at 1 kHz the
#: swing-up's septic ends 15 cm off its goal (with the clamps), at 20 kHz 2 mm.
CONTROL_RATE = 20000.0
#: Fraction of each torque limit the plans leave to the tracking feedback (``headroom`` of
#: :func:`optimize.minimum_time_transfer`); the MuJoCo runs clamp the motors at the full limits.  A plan that
#: uses the whole limit leaves the feedback nothing: the swing-up's spline then ends 1.79 m off its goal, at the
#: clamp 49 % of the time.  :func:`mujoco_check` reports what the feedback took (its largest share of a limit): with
#: 10 % kept, at most 2.0 % on the six plans, none at the clamp, final CP errors 0.12-3.4 mm.  The headroom costs
#: 5-6 % of T* (torques scale roughly as 1 / T^2: ``1 / sqrt(0.9) = 1.054``).
HEADROOM = 0.10
#: Starting shapes of the septic per case (``starts`` of :func:`optimize.minimum_time_transfer`: the paper's and
#: all of ``START_ETA``); the spline starts from the paper shape's septic.  The inverted transfer needs no more
#: than the paper's own shape (1.0498 s from one start and from nine, with the headroom); the zero-gravity
#: transfer does (6.66 s from one, 4.94 s from nine, without headroom), and so does the swing-up, where the paper's
#: shape alone finds no plan within (1 - HEADROOM) of its peaks.
STARTS = {"zero": 9, "fast": 1, "swing": 9}
_SOURCE = {"zero": paper.ZERO_GRAVITY, "fast": paper.INVERTED_FAST, "swing": paper.SWING_UP}


@dataclass(frozen=True)
class Case:
    """A case: the paper's plan and arm, the torque limits (its peaks, N m) and the rho margin (m/s^2)."""

    name: str
    plan: object
    arm: object
    torque_limit: tuple
    rho_margin: float


@lru_cache(maxsize=None)
def case(name):
    """The :class:`Case` ``name``."""
    one_of("case", name, tuple(CASES))
    c = _SOURCE[name]
    plan, arm = paper.case_plan(c), paper.case_arm(c)
    m = plan_metrics(plan, arm)
    return Case(name, plan, arm, tuple(float(v) for v in m.peak_tau), 0.5 * float(m.min_abs_rho[0]))


def _run(c, method, scale, headroom=HEADROOM, knots=KNOTS):
    """One solve; the richer output from one start (the paper shape's septic, as with every start count), then the
    shorter of it and the septic of :data:`STARTS` starts, ``(result, extra CPU seconds)``: the septic's seconds
    when its plan is the one returned (it was solved once, by :func:`solve`)."""
    L = tuple(scale * v for v in c.torque_limit)
    p = c.plan
    if method == "time-scaled":
        return time_scaled_minimum(c.arm, p, L, c.rho_margin, headroom=headroom), 0.0
    spline = method == "spline"
    try:
        r = minimum_time_transfer(c.arm, p.states[0], p.states[-1], via=p.states[1:-1], times=p.times, xi=p.xi,
                                  eta=p.eta, torque_limit=L, rho_margin=c.rho_margin, headroom=headroom,
                                  starts=1 if spline else STARTS[c.name], knots=knots if spline else 0,
                                  **({"maxiter": SPLINE_MAXITER} if spline else {}))
    except ValueError:
        if not spline:
            raise
        r = None
    if not spline:
        return r, 0.0
    septic, sec = solve(c.name, "septic", scale, headroom)
    if r is None or septic.T < r.T:
        return replace(septic, method="spline"), sec
    return r, 0.0


@lru_cache(maxsize=None)
@disk_cached
def solve(name, method, scale=1.0, headroom=HEADROOM):
    """``(MinimumTimeResult, seconds)`` of ``method`` on case ``name`` with the limits times ``scale``, planned with
    ``headroom`` of each limit left to the feedback; the seconds are the CPU time of the solve (``process_time``:
    on a shared machine the wall time measures the load as much as the solve)."""
    one_of("method", method, METHODS)
    c = case(name)
    t0 = time.process_time()
    r, extra = _run(c, method, scale, headroom)
    return r, time.process_time() - t0 + extra


@lru_cache(maxsize=None)
def pareto(name):
    """``{method: [T* for each of SCALES]}``, NaN where the method finds no plan (the time-scaled shape in zero
    gravity, when the margin fails at the duration the torques allow).

    Under zero gravity the optimal shape does not depend on a common factor ``s`` of the limits (time
    scaling maps the problem at ``s`` onto the one at 1): each point is the optimum at ``s = 1`` rescaled
    by ``1 / sqrt(s)`` and verified, or solved afresh when the margin fails at that duration.
    """
    c = case(name)
    out = {}
    for method in METHODS:
        Ts = []
        for s in SCALES:
            try:
                Ts.append(_rescaled(c, method, s) if c.arm.g0 == 0.0 and s != 1.0 else solve(name, method, s)[0].T)
            except ValueError:       # this method has no plan within these limits and the margin
                Ts.append(math.nan)
        out[method] = Ts
    return out


@lru_cache(maxsize=None)
@disk_cached
def knots_convergence(name):
    """T* (s) and CPU time of the solve (s) of the richer output against the number of free interior knots per phase
    (:data:`KNOT_COUNTS`; 0 is the septic, :data:`KNOTS` the chapter's spline), limits 1x: ``{knots: (T, s)}``."""
    c = case(name)
    out = {}
    for k in KNOT_COUNTS:
        if k in (0, KNOTS):
            r, sec = solve(name, "septic" if k == 0 else "spline")
            out[k] = (r.T, sec)
            continue
        t0 = time.process_time()
        r, extra = _run(c, "spline", 1.0, HEADROOM, knots=k)
        out[k] = (r.T, time.process_time() - t0 + extra)
    return out


def _rescaled(c, method, s):
    r = solve(c.name, method, 1.0)[0]
    q = rescale(r.plan, r.plan.T / math.sqrt(s))
    if verify(c.arm, q, tuple((1 - r.headroom) * s * v for v in c.torque_limit), c.rho_margin)[0]:
        return q.T
    return solve(c.name, method, s)[0].T


def planned_limits(c):
    """The limits the plans of case ``c`` are made against, ``(1 - HEADROOM) L``: the OCP gets the same (N m)."""
    return tuple((1 - HEADROOM) * v for v in c.torque_limit)


def ocp_guess(name):
    """The OCP's start: the joint trajectory and torques of the paper's plan time-scaled to the full limits (only a
    guess: under gravity the paper's swing-up meets ``(1 - HEADROOM)`` of its own peaks at no duration)."""
    c = case(name)
    p = solve(name, "time-scaled", 1.0, 0.0)[0].plan
    t = np.linspace(0.0, p.T, 401)
    q, dq, _ = c.arm.joint_trajectory(p, t)
    tau = c.arm.nominal_torques(p, t)
    return t, np.hstack([q, dq]), tau


@lru_cache(maxsize=None)
@disk_cached
def ocp_comparison(name, N=60):
    """The OCP next to ours on case ``name`` (limits: the paper's peaks less the headroom, as ours), in one run.

    Returns
    -------
    dict
        ``"free"``, ``"rho"``: OcpResult of the OCP without and with ``rho`` at its nodes; ``"rho_free"``,
        ``"rho_nodes"``: ``rho`` along each; ``"crosses"``: whether each crosses 0; ``"seconds"``: CPU times of the
        solves ``"free"``, ``"rho"`` (measured here) and ``"septic"``, ``"spline"`` (those of :func:`solve`, which
        this calls first, so that a cold run measures all four in one process); ``"ours"``: T* of septic and
        spline.
    """
    from ..optimize.ocp import crosses_zero, minimum_time_ocp, ocp_rho
    c = case(name)
    ours, sec = {}, {}
    for method in ("septic", "spline"):
        r, sec[method] = solve(name, method)
        ours[method] = r.T
    t, x, tau = ocp_guess(name)
    sign = math.copysign(1.0, c.plan.xi[0] + c.arm.g0 * math.sin(c.plan.states[0].theta))
    out = {}
    for key, margin in (("free", None), ("rho", c.rho_margin)):
        t0 = time.process_time()
        out[key] = minimum_time_ocp(c.arm, x[0], x[-1], planned_limits(c), guess_t=t, guess_x=x, guess_u=tau, N=N,
                                    rho_margin=margin, rho_sign=sign)
        sec[key] = time.process_time() - t0
    rho = {k: ocp_rho(c.arm, out[k]) for k in ("free", "rho")}
    return {**out, "rho_free": rho["free"], "rho_nodes": rho["rho"],
            "crosses": {k: crosses_zero(v) for k, v in rho.items()}, "seconds": sec, "ours": ours}


@lru_cache(maxsize=None)
@disk_cached
def mujoco_check(name, method, headroom=HEADROOM):
    """The minimum-time plan of ``method`` (limits 1x, planned with ``headroom``) tracked on MuJoCo with the motors
    clamped at the full limits.

    Returns ``(SimulationResult, final CP error in m, fraction of samples saturated, feedback share)``: the
    feedback share is ``max_t max_j |tau_demanded_j - tau_nominal_j| / L_j``, the part of a limit the controller
    asked for on top of the plan's own torque (the headroom it needed).
    """
    c = case(name)
    plan = solve(name, method, 1.0, headroom)[0].plan
    q0, dq0, xi0, eta0 = initial_state_on_plan(c.arm, plan)
    r = simulate_tracking_mujoco(c.arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=CONTROL_RATE,
                                 torque_limit=c.torque_limit)
    err = float(np.hypot(*r.cp_error[-1]))
    sat = r.extra.get("saturated")
    demanded = r.extra.get("tau_demanded")
    ok = r.t <= plan.T
    share = float(np.max(np.abs(demanded[ok] - c.arm.nominal_torques(plan, r.t[ok])) / np.asarray(c.torque_limit)))
    return r, err, float(np.mean(sat.any(axis=1))) if sat is not None and sat.size else 0.0, share
