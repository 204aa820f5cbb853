"""The paper's torque route (23) -> (21) -> (15) -> (10) -> (8) along real plans, against
joint-space inverse dynamics (6) of the mechanics-derived 3R model."""

import numpy as np
import pytest



def _second_derivative_fd(f, t, h):
    return (f(t + h) - 2 * f(t) + f(t - h)) / h**2


def test_pfl_route_equals_joint_space_inverse_dynamics(paper_case):
    case, plan, arm = paper_case
    # avoid the interior knot of the swing-up, where v (and the torque) jumps
    t = np.linspace(0.0, plan.T, 401)
    t = t[np.all(np.abs(t[:, None] - np.array(case.times[1:-1])[None, :]) > 1e-6, axis=1)] if len(case.times) > 2 else t
    tau = arm.nominal_torques(plan, t)
    q, dq, ddq = arm.joint_trajectory(plan, t)
    full = arm.inverse_dynamics(q, dq, ddq)
    scale = 1.0 + np.abs(full).max()
    np.testing.assert_allclose(tau, full[:, :2], atol=1e-9 * scale, rtol=0)
    assert np.abs(full[:, 2]).max() < 1e-9 * scale


def test_joint_accelerations_are_the_derivatives_of_the_joint_path(zero_gravity_plan, zero_gravity_arm):
    """ddq of joint_trajectory against central differences of the IK positions (independent of (15))."""
    plan, arm = zero_gravity_plan, zero_gravity_arm
    t = np.linspace(0.5, 9.5, 19)
    h = 1e-4
    qf = lambda tt: arm.joint_trajectory(plan, tt)[0]
    _, dq, ddq = arm.joint_trajectory(plan, t)
    np.testing.assert_allclose((qf(t + h) - qf(t - h)) / (2 * h), dq, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(_second_derivative_fd(qf, t, h), ddq, rtol=1e-4, atol=1e-4)


def test_wrong_arm_for_the_plan(zero_gravity_plan, swing_up_arm):
    plan = zero_gravity_plan
    arm = swing_up_arm   # g0 = 9.81: another plane
    with pytest.raises(ValueError, match="g0"):
        arm.nominal_torques(plan, [0.0, 1.0])


def test_nominal_torques_equal_the_pfl_route_step_by_step(paper_case):
    """nominal_torques ((7) with the plan's accelerations, then (8)) against the PFL (10) then (8),
    evaluated step by step (task-space model, Schur complement, J^T)."""
    case, plan, arm = paper_case
    t = np.linspace(0.0, plan.T, 301)
    t = t[np.all(np.abs(t[:, None] - np.array(case.times[1:-1])[None, :]) > 1e-6, axis=1)] if len(case.times) > 2 else t
    s = plan.sample(t)
    q = arm.inverse_kinematics(s.x, s.y, s.theta)
    pfl = arm.joint_torques(q, arm.pfl_forces_at(s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.ddx, s.ddy))
    tau = arm.nominal_torques(plan, t)
    np.testing.assert_allclose(tau, pfl, atol=1e-9 * (1.0 + np.abs(pfl).max()), rtol=0)
