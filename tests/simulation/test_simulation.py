"""Full-arm simulation: open loop replays the plan; closed loop follows the linear error
dynamics predicted independently (matrix exponential of the error chain); singular runs stop."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

import passive_last_joint as plj
from passive_last_joint import paper, simulation as sim
from passive_last_joint.maps import flat as F


def test_open_loop_reaches_the_goal(zero_gravity):
    plan, arm = zero_gravity
    r = sim.simulate_open_loop(arm, plan, t_eval=np.linspace(0, plan.T, 11), rtol=1e-10, atol=1e-10)
    assert r.ok
    assert np.abs(r.extra["goal_error"]).max() < 1e-6
    assert np.abs(r.cp_error).max() < 1e-6


def test_tracking_error_follows_the_linear_prediction(zero_gravity):
    """The CP error of the nonlinear closed loop equals exp(A_e t) e(0) of the chain with gains (26)."""
    plan, arm = zero_gravity
    x0, y0, th0 = paper.TRACKING_START
    q0 = arm.inverse_kinematics(x0, y0, math.radians(th0))
    t = np.linspace(0, 3.0, 31)
    r = sim.simulate_tracking(arm, plan, q0,
                              xi0=-0.1, t_eval=t, rtol=1e-10, atol=1e-10)
    assert r.ok, r.message
    # initial error in the flat coordinates, from the state (independent of the simulation)
    actual0 = F.flat_from_state(x0, y0, math.radians(th0), 0, 0, 0, -0.1, 0.0, K=plan.K, g0=plan.g0)
    e0 = plan.flat([0.0], 3)[0] - actual0                        # (4, 2): e, e', e'', e'''
    f3, f2, f1, f0 = 8.0, 24.0, 32.0, 16.0                       # the paper's gains
    Ae = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [-f0, -f1, -f2, -f3]])
    pred = np.stack([(expm(Ae * tk) @ e0)[0] for tk in t])
    np.testing.assert_allclose(r.cp_error, pred, atol=1e-7)
    assert np.abs(pred).max() > 1e-2   # the check is not vacuous


def test_tracking_from_the_plan_start_stays_on_the_plan(zero_gravity):
    plan, arm = zero_gravity
    q0, dq0, xi0, eta0 = sim.initial_state_on_plan(arm, plan)
    r = sim.simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, t_eval=np.linspace(0, 4, 9))
    assert r.ok
    assert np.abs(r.cp_error).max() < 1e-7


def test_singularity_stops_with_a_status():
    """Tracking the singular single-phase swing-up (x_s = x_g, section 5.2) stops where rho vanishes."""
    c = paper.SWING_UP
    s, g = (plj.LinkState(px, py, math.radians(th)) for px, py, th in (c.states[0], c.states[-1]))
    plan = plj.plan_transfer(s, g, c.T, K=c.K, g0=c.g0, xi=(c.xi[0], c.xi[-1]), check=False)
    arm = paper.case_arm(c)
    _, t_singular = plan.min_abs_rho()
    q0, dq0, xi0, eta0 = sim.initial_state_on_plan(arm, plan)
    r = sim.simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, rho_min=1e-2)
    assert r.status == "singular", r.message
    assert 0 < r.t_stop < t_singular
    assert "t = " in r.message
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.tau))
    assert abs(r.rho[-1]) == pytest.approx(1e-2, rel=1e-3)


def test_evaluation_budget_stops_with_a_status(zero_gravity):
    plan, arm = zero_gravity
    q0, dq0, xi0, eta0 = sim.initial_state_on_plan(arm, plan)
    r = sim.simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, max_nfev=100)
    assert r.status == "stalled" and "right-hand-side evaluations" in r.message
    assert 0 < r.t_stop < plan.T


def test_bad_inputs(zero_gravity):
    plan, arm = zero_gravity
    q0, *_ = sim.initial_state_on_plan(arm, plan)
    with pytest.raises(ValueError, match="q0 must have 3 values"):
        sim.simulate_tracking(arm, plan, q0[:2], xi0=-0.1)
    with pytest.raises(ValueError, match="rtol"):
        sim.simulate_tracking(arm, plan, q0, xi0=-0.1, rtol=0)
    with pytest.raises(ValueError, match="xi0 gives rho"):
        sim.simulate_tracking(arm, plan, q0, xi0=0.0)
    with pytest.raises(ValueError, match="t_eval"):
        sim.simulate_tracking(arm, plan, q0, xi0=-0.1, t_eval=[0, 20])
    with pytest.raises(ValueError, match="g0"):
        sim.simulate_tracking(paper.case_arm(paper.SWING_UP), plan, q0, xi0=-0.1)


def test_torque_limit_saturates_and_is_recorded(zero_gravity):
    plan, arm = zero_gravity
    x0, y0, th0 = paper.TRACKING_START
    q0 = arm.inverse_kinematics(x0, y0, math.radians(th0))
    t = np.linspace(0, 3, 61)
    free = sim.simulate_tracking(arm, plan, q0, xi0=-0.1, t_eval=t, rtol=1e-8, atol=1e-8)
    limit = 0.9 * np.abs(free.tau).max(axis=0)
    r = sim.simulate_tracking(arm, plan, q0, xi0=-0.1, t_eval=t, rtol=1e-8, atol=1e-8, torque_limit=limit)
    # Clipping breaks the linearization: here xi drifts through zero and the run stops singular
    # (rho = xi is only 0.1 on this plan) -- with a status, finite values and the record.
    assert r.status in ("completed", "singular"), r.message
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.tau))
    sat = r.extra["saturated"]
    assert sat.shape == r.tau.shape and sat.any() and r.extra["saturated_times"].size > 0
    assert np.all(np.abs(r.tau) <= limit + 1e-12)
    assert np.all(np.abs(r.extra["tau_demanded"])[sat] > np.broadcast_to(limit, sat.shape)[sat])
    n = len(r.t)
    assert np.abs(r.q - free.q[:n]).max() > 1e-6      # the limit acted on the plant
    with pytest.raises(ValueError, match="torque_limit"):
        sim.simulate_tracking(arm, plan, q0, xi0=-0.1, torque_limit=(-1.0, 2.0))


def test_stalled_run_keeps_the_last_state(zero_gravity):
    plan, arm = zero_gravity
    q0, dq0, xi0, eta0 = sim.initial_state_on_plan(arm, plan)
    r = sim.simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, max_nfev=40, t_eval=[0.0, 5.0])
    assert r.status == "stalled"
    assert r.t.size >= 2 and r.t[-1] == pytest.approx(r.t_stop)
    assert np.all(np.isfinite(r.q[-1]))
