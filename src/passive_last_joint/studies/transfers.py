"""Transfers the paper states but does not compute, run in closed loop on the full arm.

- :func:`moving_transfers`: plans between *moving* states (abstract, sec. 5: "an arbitrary initial robot
  state" to "a desired final state"), with and without gravity, tracked by ``simulate_tracking``; the
  arm's final state (forward kinematics and joint velocities) against the goal state asked for.
- :func:`reset_swing_up`: a swing-up whose compensator state is reset at the intermediate knot (sec. 6:
  "resetting the compensator state"), each phase tracked in closed loop from where the arm is, the
  second with the new compensator value.

Only the public ``simulate_tracking`` and the arm's kinematics are used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import paper
from ..planning import LinkState, plan_transfer
from ..simulation import simulate_tracking
from ..util.cache import disk_cached

__all__ = ["MOVING_TASKS", "MovingRun", "moving_transfers", "RESET_XI", "ResetRun", "reset_swing_up"]

#: Moving start and goal states ``(x, y, theta_deg, dx, dy, dtheta)``, T, xi, and the paper's case whose arm runs it.
MOVING_TASKS = {
    "zero gravity": ((0.5, 1.0, 0.0, 0.1, -0.05, 0.2), (1.5, 2.0, 45.0, -0.05, 0.1, -0.2), 5.0, (-0.3, -0.3),
                     paper.ZERO_GRAVITY),
    "inverted, under gravity": ((0.75, 1.0, 100.0, 0.3, 0.0, 0.2), (1.75, 1.1, 80.0, 0.2, 0.1, -0.1), 2.0,
                                (0.0, 0.0), paper.INVERTED_FAST),
}


def _state(s):
    x, y, th, dx, dy, dth = s
    return LinkState(x, y, math.radians(th), dx, dy, dth)


def _link_state(arm, q, dq):
    """``(x, y, theta, dx, dy, dtheta)`` of the arm's last link from joint angles and rates."""
    x, y, th = (float(np.ravel(v)[0]) for v in arm.forward_kinematics(np.atleast_2d(q)))
    v = np.ravel(arm.task_velocity(np.atleast_2d(q), np.atleast_2d(dq)))
    return np.array([x, y, th, *v[:3]])


def _state_error(a, b):
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d[2] = math.remainder(d[2], 2 * math.pi)
    return float(np.abs(d).max())


@dataclass(frozen=True)
class MovingRun:
    """One moving-state transfer in closed loop.

    ``start``, ``goal``: the states asked for; ``min_abs_rho``: the plan's exact minimum; ``status``;
    ``start_error``: the arm's state at t = 0 (from the joint state the controller starts in) against
    ``start``; ``goal_error``: the arm's state at T against ``goal`` (max abs, m, rad, m/s, rad/s);
    ``cp_error``: max CP error along the run (m).
    """

    start: tuple
    goal: tuple
    T: float
    min_abs_rho: float
    status: str
    start_error: float
    goal_error: float
    cp_error: float


@disk_cached
def moving_transfers():
    """Each task of :data:`MOVING_TASKS` planned (checked) and tracked on its case's arm from the plan's start.

    Returns
    -------
    dict
        name -> :class:`MovingRun`.
    """
    out = {}
    for name, (s, g, T, xi, case) in MOVING_TASKS.items():
        start, goal = _state(s), _state(g)
        plan = plan_transfer(start, goal, T, K=case.K, g0=case.g0, xi=xi)
        arm = paper.case_arm(case)
        q, dq, _ = arm.joint_trajectory(plan, [0.0])
        r = simulate_tracking(arm, plan, q[0], dq[0], xi0=xi[0], eta0=0.0, t_eval=np.linspace(0.0, T, 201))
        done = r.status == "completed"
        out[name] = MovingRun(start.as_tuple(), goal.as_tuple(), T, float(plan.min_abs_rho()[0]), r.status,
                              _state_error(_link_state(arm, q[0], dq[0]), start.as_tuple()),
                              _state_error(_link_state(arm, r.q[-1], r.dq[-1]), goal.as_tuple()) if done
                              else math.inf, float(np.abs(r.cp_error).max()))
    return out


#: The compensator value xi at the knot of the swing-up: phase I ends with the paper's -10 (rho < 0), phase II
#: starts after the reset with +10 (rho > 0) and ends with xi_g = 0 (rho_g = +g0).
RESET_XI = (-10.0, 10.0, 0.0)


@dataclass(frozen=True)
class ResetRun:
    """The swing-up with a compensator reset at the knot, run phase by phase in closed loop.

    ``min_abs_rho``: per phase (exact); ``rho_knot``: rho just before and after the knot (the reset changes its
    sign); ``status``: per phase; ``knot_error``: the arm's state at the knot against the horizontal rest state;
    ``cp_error_after_reset``: the CP error at the start of phase II (m); ``goal_error``: the arm's state at T
    against the inverted rest goal; ``cp_error``: max CP error over both phases (m); ``without_reset``: the status
    and goal error of phase II started from the same arm state with the compensator *not* reset (the old xi).
    """

    xi: tuple
    min_abs_rho: tuple
    rho_knot: tuple
    status: tuple
    knot_error: float
    cp_error_after_reset: float
    goal_error: float
    cp_error: float
    without_reset: tuple


@disk_cached
def reset_swing_up():
    """The paper's swing-up with its phase II replaced by one that starts from a reset compensator (:data:`RESET_XI`).

    Phase I is the paper's (hanging to horizontal, ``xi = (0, -10)``, 1 s); phase II goes from the horizontal
    rest to the inverted rest in 0.6 s with ``xi = (+10, 0)``.  Phase I is tracked from its exact start; phase II
    from the arm's state at the end of phase I, with the compensator reset to ``xi = +10, eta = 0``.

    Returns
    -------
    ResetRun
    """
    c = paper.SWING_UP
    states = [LinkState(px, py, math.radians(th)) for px, py, th in c.states]
    (t0, tm, T), arm = c.times, paper.case_arm(c)
    plans = (plan_transfer(states[0], states[1], tm - t0, K=c.K, g0=c.g0, xi=(c.xi[0], RESET_XI[0])),
             plan_transfer(states[1], states[2], T - tm, K=c.K, g0=c.g0, xi=RESET_XI[1:]))
    q, dq, _ = arm.joint_trajectory(plans[0], [0.0])
    q, dq = q[0], dq[0]
    runs = []
    for plan, xi0 in zip(plans, (c.xi[0], RESET_XI[1])):
        r = simulate_tracking(arm, plan, q, dq, xi0=xi0, eta0=0.0, t_eval=np.linspace(0.0, plan.T, 201))
        runs.append(r)
        if r.status != "completed":
            break
        q, dq = r.q[-1], r.dq[-1]
    status = tuple(r.status for r in runs)
    if len(runs) == 2:
        r = simulate_tracking(arm, plans[1], runs[0].q[-1], runs[0].dq[-1], xi0=RESET_XI[0], eta0=0.0,
                              t_eval=np.linspace(0.0, plans[1].T, 201))
        err = (_state_error(_link_state(arm, r.q[-1], r.dq[-1]), states[2].as_tuple()) if r.status == "completed"
               else math.inf)
        without = (r.status, err, float(math.degrees(abs(math.remainder(
            float(np.sum(r.q[-1])) - states[2].theta, 2 * math.pi)))))
    else:
        without = ("not run", math.inf, math.nan)
    done = len(runs) == 2 and all(s == "completed" for s in status)
    knot = _state_error(_link_state(arm, runs[0].q[-1], runs[0].dq[-1]), states[1].as_tuple())
    goal = _state_error(_link_state(arm, runs[1].q[-1], runs[1].dq[-1]), states[2].as_tuple()) if done else math.inf
    return ResetRun(RESET_XI, tuple(float(p.min_abs_rho()[0]) for p in plans),
                    (float(plans[0].sample([plans[0].T]).rho[0]), float(plans[1].sample([0.0]).rho[0])), status,
                    knot, float(np.abs(runs[-1].cp_error[0]).max()) if done else math.inf, goal,
                    float(max(np.abs(r.cp_error).max() for r in runs)), without)
