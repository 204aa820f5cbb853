"""Fast scalar evaluation of a plan at one time, for the simulations' right-hand sides; the start on a plan.

The flat coordinates 0..4 (:func:`desired_flat_function`), the planned joint motion of an
:class:`robots.Arm3R` (:func:`planned_joint_motion_function`) and its nominal torques
(:func:`nominal_torque_function`): the routes of :class:`planning.Plan` and
:class:`robots.Arm3R` without per-call array overhead (the tests compare them).
"""

from __future__ import annotations

import numpy as np

from ..maps.generated import open_loop_functions
from ..maps.septic import FALLING

__all__ = ["plan_arrays", "flat_at", "desired_flat_function", "planned_joint_motion_function",
           "nominal_torque_function", "initial_state_on_plan"]


def initial_state_on_plan(arm, plan):
    """Joint state ``(q0, dq0)`` and compensator ``(xi0, eta0)`` of the plan at t = 0."""
    q, dq, _ = arm.joint_trajectory(plan, [0.0])
    return q[0], dq[0], plan.xi[0], plan.eta[0]


def plan_arrays(plan):
    """The plan's phases as arrays: knots, matrices ``D`` (phases, 10, 8) taking the powers of lambda to the
    flat coordinates 0..4 (ordered as :func:`desired_flat_function`), phase starts and durations."""
    D = np.zeros((plan.n_phases, 10, 8))
    for k in range(plan.n_phases):
        a = plan.coefficients[k]                     # (8, 2) in lambda
        T = plan.times[k + 1] - plan.times[k]
        for order in range(5):
            for i in range(2):
                D[k, 2 * order + i, : 8 - order] = a[order:, i] * FALLING[order, order:] / T**order
    knots = np.asarray(plan.times, dtype=float)
    return knots, D, knots[:-1].copy(), np.diff(knots)


def desired_flat_function(plan):
    """Fast scalar evaluation of a plan's flat coordinates 0..4 at one time.

    Returns
    -------
    callable ``f(t) -> ndarray (10,)`` ordered ``(y_01, y_02, y'_1, y'_2, ..., y''''_2)``;
    an interior knot belongs to the later phase, as in :meth:`planning.Plan.flat`.
    """
    _, D, starts, durations = plan_arrays(plan)
    mats, starts, durations, T = list(D), starts.tolist(), durations.tolist(), plan.T

    def f(t):
        return flat_at(t, mats, starts, durations, T)

    return f


_POWERS = np.arange(8)


def flat_at(t, mats, starts, durations, T):
    """The flat coordinates 0..4 at time ``t`` from the arrays of :func:`plan_arrays` (``mats`` = ``D``).

    ``t`` is clipped to ``[0, T]``; an interior knot belongs to the later phase.
    """
    k = len(starts) - 1
    while k > 0 and t < starts[k]:
        k -= 1
    lam = (min(max(t, 0.0), T) - starts[k]) / durations[k]
    return mats[k] @ (lam ** _POWERS)


def planned_joint_motion_function(arm, plan):
    """Fast scalar joint motion of ``plan`` for ``arm`` at one time.

    (23), (21) and (15) from the plan's flat coordinates, then the arm's inverse
    kinematics and joint rates (:meth:`robots.Arm3R.joint_state_scalar`) -- the route of
    :meth:`robots.Arm3R.joint_trajectory` without per-call array overhead.

    Returns
    -------
    callable ``f(t) -> (q1, q2, q3, dq1, dq2, dq3, ax, ay)``
        with ``(ax, ay)`` the planned base accelerations (15).
    """
    flat_to_motion, _, _ = open_loop_functions()
    desired = desired_flat_function(plan)
    signs = plan.rho_signs
    starts = plan.times[:-1]
    joint_state = arm.joint_state_scalar

    def f(t):
        k = len(starts) - 1
        while k > 0 and t < starts[k]:
            k -= 1
        x, y, th, dx, dy, dth, ax, ay = flat_to_motion(*desired(t).tolist(), signs[k], plan.K, plan.g0)
        return (*joint_state(x, y, th, dx, dy, dth), ax, ay)

    return f


def nominal_torque_function(arm, plan):
    """Fast scalar nominal torques of ``plan`` for ``arm`` at one time (open-loop replay).

    :func:`planned_joint_motion_function`, then the PFL (10) and the map (8), without
    per-call array overhead (:meth:`robots.Arm3R.nominal_torques` gives the same torques).

    Returns
    -------
    callable ``f(t) -> (tau1, tau2)``
    """
    _, pfl, _ = open_loop_functions()
    motion = planned_joint_motion_function(arm, plan)
    params = (*arm.lengths, *arm.masses, arm.g0)

    def f(t):
        return pfl(*motion(t), *params)

    return f
