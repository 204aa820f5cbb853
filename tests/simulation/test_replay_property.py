"""Over random tasks: the planner either refuses (SingularPlanError) or its nominal torques,
replayed open loop on the full joint-space dynamics, bring the arm to the goal."""

import math

import numpy as np
from hypothesis import HealthCheck, assume, event, given, settings, strategies as st

import passive_last_joint as plj
from passive_last_joint import simulation as sim

ARM = plj.Arm3R(lengths=(2.0, 2.0, 1.0), masses=(4.0, 2.0, 1.0), g0=0.0)


def _reachable(plan, n=400):
    s = plan.sample(np.linspace(0, plan.T, n))
    r = np.hypot(s.x, s.y)
    return bool(np.all((r > 0.6) & (r < 3.6)))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.floats(0.5, 2.0), st.floats(0.5, 2.0), st.floats(-math.pi, math.pi),
       st.floats(0.5, 2.0), st.floats(0.5, 2.0), st.floats(-math.pi, math.pi),
       st.floats(4.0, 10.0), st.floats(-1.0, -0.05), st.floats(-1.0, -0.05))
def test_plan_or_refuse_and_replay_reaches_the_goal(xs, ys, ths, xg, yg, thg, T, xis, xig):
    start, goal = plj.LinkState(xs, ys, ths), plj.LinkState(xg, yg, thg)
    try:
        plan = plj.plan_transfer(start, goal, T, K=ARM.K, g0=0.0, xi=(xis, xig))
    except plj.SingularPlanError:
        event("planner refused: singular")
        return
    value, _ = plan.min_abs_rho()
    assert value > 0
    assume(_reachable(plan))                 # the planned base stays inside the 2R workspace
    # Regular plans close to rho = 0 spin the arm at hundreds of rad/s; there the replay error
    # is rtol times a huge amplification (see the convergence test below), not a wrong torque.
    # dtheta = (R^T y^(3))_2 / rho peaks where |rho| is least, often between grid points: with
    # min |rho| = 7e-6 (start = goal = (1, 1), xi = -1) the link turns at 1.8e5 rad/s there
    # while a 401-point grid shows 4 rad/s. Hence the exact minimum first, then the grid.
    assume(value > 1e-3)
    _, dq, _ = ARM.joint_trajectory(plan, np.linspace(0, T, 401))
    assume(np.abs(dq).max() < 20.0)
    event("regular plan replayed")
    r = sim.simulate_open_loop(ARM, plan, t_eval=[0.0, T], rtol=1e-10, atol=1e-10)
    assert r.ok, r.message
    err = r.extra["goal_error"]
    # position error within integration accuracy, relative to the motion's size
    assert np.abs(err[:2]).max() < 1e-5, err
    assert abs(math.remainder(err[2], 2 * math.pi)) < 1e-5, err


def test_replay_error_of_an_extreme_plan_is_integration_error():
    """A regular plan with joint speeds above 1000 rad/s: the final error falls with the tolerance."""
    plan = plj.plan_transfer(plj.LinkState(1.5, 1.0, -1.625), plj.LinkState(1.5, 1.0, 1.5), 4.0,
                             K=ARM.K, g0=0.0, xi=(-1.0, -1.0))
    errors = [np.abs(sim.simulate_open_loop(ARM, plan, t_eval=[0.0, 4.0], rtol=tol, atol=tol)
                     .extra["goal_error"]).max() for tol in (1e-9, 1e-11)]
    assert errors[1] < errors[0] / 20
