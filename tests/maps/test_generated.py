"""The generated closed loop equals the modular composition of the library's pieces."""

import numpy as np
import pytest

from passive_last_joint import paper
from passive_last_joint.maps import flat as F
from passive_last_joint.maps.generated import closed_loop_function, controller_function
from passive_last_joint.robots import Arm3R
from passive_last_joint.simulation.reference import desired_flat_function
from passive_last_joint.tracking import tracking_gains


def _modular(arm, plan, gains, t, q, dq, xi, eta, plant):
    """(13)-(19) -> (26) -> (21) -> (15) -> (10) -> (8) -> forward dynamics, one numpy call at a time."""
    x, y, th = arm.forward_kinematics(q)
    dx, dy, dth = arm.task_velocity(q, dq)
    actual = F.flat_from_state(x, y, th, dx, dy, dth, xi, eta, K=plan.K, g0=plan.g0)
    desired = plan.flat([t], 4)[0]
    v = desired[4] + np.tensordot(gains, (desired[:4] - actual)[::-1], axes=1)
    sigma = F.linearizing_control(th, dth, xi, eta, v, K=plan.K, g0=plan.g0)
    ax, ay, _ = F.base_accelerations(th, dth, xi, sigma[1], K=plan.K, g0=plan.g0)
    tau = arm.joint_torques(q[:2], arm.pfl_forces_at(x, y, th, dx, dy, dth, ax, ay))
    return plant.forward_dynamics(q, dq, tau), sigma, tau


@pytest.mark.parametrize("case", [paper.ZERO_GRAVITY, paper.SWING_UP], ids=lambda c: c.name)
@pytest.mark.parametrize("mismatch", [False, True])
def test_fused_equals_modular(case, mismatch):
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    plant = Arm3R(lengths=arm.lengths, masses=tuple(1.2 * m for m in arm.masses), g0=arm.g0) if mismatch else arm
    loop, desired = closed_loop_function(), desired_flat_function(plan)
    gains = tracking_gains((-1, -2, -3, -4))
    rng = np.random.default_rng(7)
    for t in rng.uniform(0, plan.T, 4):
        s = plan.sample([t])
        q = arm.inverse_kinematics(s.x[0], s.y[0], s.theta[0]) + rng.normal(scale=0.05, size=3)
        dq = rng.normal(size=3)
        xi, eta = 1.1 * s.xi[0], 0.2
        out = loop(*q, *dq, xi, eta, *desired(t), *gains, plan.K, *arm.lengths, *arm.masses, arm.g0,
                   *plant.lengths, *plant.masses, plant.g0)
        ddq, sigma, tau = _modular(arm, plan, gains, t, q, dq, xi, eta, plant)
        scale = 1 + np.abs(tau).max()
        np.testing.assert_allclose(out[3:6], ddq, atol=1e-9 * scale)
        np.testing.assert_allclose(out[8:10], tau, atol=1e-9 * scale)
        assert out[7] == pytest.approx(sigma[0], abs=1e-9 * scale)
        assert out[10] == pytest.approx(xi + plan.g0 * np.sin(q.sum()), abs=1e-12)


@pytest.mark.parametrize("case", [paper.ZERO_GRAVITY, paper.SWING_UP], ids=lambda c: c.name)
def test_controller_alone_equals_the_modular_controller(case):
    """The digital controller's generated function: (sigma1, tau, rho) of the modular route."""
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    ctrl, desired = controller_function(), desired_flat_function(plan)
    gains = tracking_gains((-2, -2, -2, -2))
    rng = np.random.default_rng(11)
    for t in rng.uniform(0, plan.T, 4):
        s = plan.sample([t])
        q = arm.inverse_kinematics(s.x[0], s.y[0], s.theta[0]) + rng.normal(scale=0.05, size=3)
        dq, xi, eta = rng.normal(size=3), 0.9 * s.xi[0], -0.1
        sigma1, tau1, tau2, rho = ctrl(*q, *dq, xi, eta, *desired(t), *gains, plan.K, *arm.lengths, *arm.masses,
                                       arm.g0)
        _, sigma, tau = _modular(arm, plan, gains, t, q, dq, xi, eta, arm)
        scale = 1 + np.abs(tau).max()
        np.testing.assert_allclose([tau1, tau2], tau, atol=1e-9 * scale)
        assert sigma1 == pytest.approx(sigma[0], abs=1e-9 * scale)
        assert rho == pytest.approx(xi + plan.g0 * np.sin(q.sum()), abs=1e-12)


def test_desired_flat_function_matches_plan_flat():
    plan = paper.case_plan(paper.SWING_UP)
    f = desired_flat_function(plan)
    for t in (0.0, 0.5, 1.0 - 1e-9, 1.0, 1.3, plan.T):
        np.testing.assert_allclose(f(t), plan.flat([t], 4)[0].ravel(), atol=1e-9)
