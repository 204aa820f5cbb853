"""What the optimiser measures on a plan: peak and squared torques, min |rho|, distance from the elbow singularity."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..robots import Arm3R

__all__ = ["PlanMetrics", "plan_metrics"]


def _grid(plan, n):
    """``n`` uniform times on [0, T] plus the left limits at interior knots (sorted)."""
    t = np.linspace(0.0, plan.T, n)
    knots = np.asarray(plan.times[1:-1], dtype=float)
    if knots.size:
        t = np.sort(np.concatenate([t, knots - 1e-9 * plan.T, knots]))
    return t


def _sin2_q2(arm, x, y):
    c2 = arm.cos_q2(x, y)
    return 1.0 - c2 * c2


def _torques(arm, sample):
    """Active torques by the paper's route (10) then (8), from an existing sample (as ``nominal_torques``)."""
    q = arm.inverse_kinematics(sample.x, sample.y, sample.theta)
    F = arm.pfl_forces_at(sample.x, sample.y, sample.theta, sample.dx, sample.dy, sample.dtheta, sample.ddx,
                          sample.ddy)
    return arm.joint_torques(q[..., :2], F)


def _knot_rho(plan):
    return np.array([a + plan.g0 * math.sin(s.theta) for s, a in zip(plan.states, plan.xi)])


@dataclass(frozen=True)
class PlanMetrics:
    """Torque and regularity figures of a plan on an arm, on a grid of ``n`` times (plus knot left limits).

    Attributes
    ----------
    peak_tau : (float, float)
        ``max |tau_1|``, ``max |tau_2|`` (N m).
    peak_time : (float, float)
        Where they occur (s).
    peak : float
        The larger of the two.
    squared : float
        ``int (tau_1^2 + tau_2^2) dt`` (N^2 m^2 s), trapezoid rule.
    min_abs_rho : (float, float)
        Exact ``min |rho|`` (m/s^2) and its time.
    min_sin_q2 : float
        ``min |sin q2|`` on the grid (1 = elbow at right angle, 0 = singular).
    max_joint_speed : (float, float, float)
        ``max |dq_i|`` on the grid (rad/s).
    theta_range : (float, float)
        Minimum and maximum of theta (rad).
    n : int
    """

    peak_tau: tuple
    peak_time: tuple
    peak: float
    squared: float
    min_abs_rho: tuple
    min_sin_q2: float
    max_joint_speed: tuple
    theta_range: tuple
    n: int


def plan_metrics(plan, arm, n=4001):
    """Measure a plan on an arm: peak and squared torques, min |rho|, distance from the elbow singularity.

    Parameters
    ----------
    plan : Plan or TimeScaledPlan
    arm : Arm3R
        Must match ``plan.K`` and ``plan.g0``.
    n : int
        Uniform grid points on [0, T] (the left limits at interior knots are added).

    Returns
    -------
    PlanMetrics

    Raises
    ------
    ValueError
        Unreachable poses or an elbow singularity on the grid (from the arm).
    """
    if int(n) != n or n < 3:
        raise ValueError(f"n must be an integer >= 3, got {n!r}")
    _check_arm(plan, arm)
    t = _grid(plan, int(n))
    s = plan.sample(t)
    tau = _torques(arm, s)
    _, dq, _ = arm.joint_motion(s.x, s.y, s.theta, s.dx, s.dy, s.dtheta)
    i = np.argmax(np.abs(tau), axis=0)
    peak_tau = tuple(float(abs(tau[i[j], j])) for j in range(2))
    return PlanMetrics(
        peak_tau=peak_tau, peak_time=tuple(float(t[k]) for k in i), peak=max(peak_tau),
        squared=float(np.trapezoid((tau**2).sum(axis=1), t)), min_abs_rho=plan.min_abs_rho(),
        min_sin_q2=float(np.sqrt(max(_sin2_q2(arm, s.x, s.y).min(), 0.0))),
        max_joint_speed=tuple(float(v) for v in np.abs(dq).max(axis=0)),
        theta_range=(float(s.theta.min()), float(s.theta.max())), n=int(n))


def _check_arm(plan, arm):
    if not isinstance(arm, Arm3R):
        raise ValueError(f"arm must be an Arm3R, got {type(arm).__name__}")
    arm.check_plan(plan)
