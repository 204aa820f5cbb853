"""control.flatsys formulations and the section 2.1 comparison (chapter 8), against independent computations."""

import math
import warnings

import numpy as np
import pytest

from passive_last_joint import paper
from passive_last_joint.maps import flat as F
from passive_last_joint.planning import LinkState, plan_transfer
from passive_last_joint.simulation import initial_state_on_plan
from passive_last_joint.studies import flatness as fl
from passive_last_joint.tracking import error_dynamics as an


@pytest.fixture(scope="module")
def case(zero_gravity):
    return zero_gravity     # (plan, arm) of section 5.1.1


def test_extended_reverse_matches_arm_kinematics():
    # a joint state of the arm, and a compensator; the CP flag from the forward map, back through (23)
    arm = paper.case_arm(paper.ZERO_GRAVITY)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = arm.inverse_kinematics(0.8 + 0.6 * rng.random(), 0.8 + 0.6 * rng.random(), rng.uniform(-3, 3))
        dq = rng.normal(size=3)
        xi, eta, sigma = rng.uniform(-2, -0.5), rng.normal(), rng.normal(size=2)
        x, y, th = arm.forward_kinematics(q)
        dx, dy, dth = arm.task_velocity(q, dq)
        sys = fl.extended_flat_system(arm.K, 0.0, np.sign(xi))
        state, u = sys.reverse(sys.forward([x, y, th, dx, dy, dth, xi, eta], sigma))
        expected = [x, y, th, dx, dy, dth, xi, eta]
        state[2] = th + math.remainder(state[2] - th, 2 * math.pi)
        np.testing.assert_allclose(state, expected, atol=1e-10)
        np.testing.assert_allclose(u, sigma, atol=1e-9)
        # the CP of the flag is the point K along the last link of the arm
        cp = sys.forward(expected, sigma)
        np.testing.assert_allclose([cp[0][0], cp[1][0]], [x + arm.K * np.cos(th), y + arm.K * np.sin(th)],
                                   atol=1e-12)


@pytest.mark.parametrize("g0", [0.0, 9.81])
def test_extended_flag_is_a_flag_of_its_update_function(g0):
    # d/dt of flag entry k along the FlatSystem's own dynamics is entry k + 1 (central differences)
    sys = fl.extended_flat_system(2 / 3, g0, 1.0)
    x = np.array([0.7, 1.1, 0.9, 0.2, -0.3, 0.5, 1.5, 0.4])
    u = np.array([0.3, -0.7])
    h = 1e-5
    f = lambda z: np.stack(sys.forward(z, u), axis=-1)                 # (5, 2)
    rate = sys.updfcn(0.0, x, u, {})
    numeric = (f(x + h * rate) - f(x - h * rate)) / (2 * h)
    np.testing.assert_allclose(numeric[:4], f(x)[1:], rtol=1e-7, atol=1e-7)


def test_point_to_point_equals_plan_transfer():
    c = fl.compare_with_plan()
    assert c["coefficients"] < 1e-9 and c["states"] < 1e-9 and c["ends"] < 1e-9
    assert fl.zero_gravity_point_to_point().warnings == ()


def test_point_to_point_under_gravity():
    # another case than the one the module caches: the fast inverted transfer of 5.2.1 (g0 = 9.81)
    cs = paper.INVERTED_FAST
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in cs.states)
    plan = plan_transfer(s, g, cs.T, K=cs.K, g0=cs.g0, xi=cs.xi, eta=cs.eta)
    sys = fl.boundary_flat_system(cs.K, cs.g0, plan.rho_signs[0])
    sol = fl.point_to_point_transfer(sys, cs.T, s.as_tuple(), (cs.xi[0], cs.eta[0]), g.as_tuple(),
                                     (cs.xi[1], cs.eta[1]))
    np.testing.assert_allclose(sol.coefficients, plan.coefficients[0], atol=1e-9)
    xs, us = sol.trajectory.eval([0.3, 0.7])
    smp = plan.sample([0.3, 0.7])
    np.testing.assert_allclose(xs[2], smp.theta, atol=1e-9)
    np.testing.assert_allclose(us[0], smp.xi, atol=1e-9)


def test_strict_turns_the_basis_warning_into_an_error(case):
    plan, _ = case
    cs = paper.ZERO_GRAVITY
    sys = fl.boundary_flat_system(cs.K, cs.g0, plan.rho_signs[0], derivatives=5)
    args = (sys, cs.T, plan.states[0].as_tuple(), (cs.xi[0], 0.0), plan.states[1].as_tuple(), (cs.xi[1], 0.0))
    with pytest.raises(UserWarning, match="basis too small"):
        fl.point_to_point_transfer(*args)
    with warnings.catch_warnings():
        warnings.simplefilter("error")        # strict=False records, it does not leak the warning
        loose = fl.point_to_point_transfer(*args, strict=False)
    assert loose.warnings == ("basis too small; solution may not exist",)


def test_pitfalls(case):
    plan, _ = case
    p = {x.label: x for x in fl.pitfalls()}
    assert p["right"].outcome == "silent" and p["right"].coefficient_difference < 1e-9
    assert p["too-few-derivatives"].outcome == "silent" and p["too-few-derivatives"].boundary_error > 1e-3
    assert p["too-many-derivatives"].outcome == "warning" and p["too-many-derivatives"].boundary_error > 1e-3
    assert p["extended-8"].outcome == "error" and "too small" in p["extended-8"].message
    for label in ("basis-too-big", "extended-10"):     # meets (25)'s boundary data, but is another curve
        assert p[label].outcome == "silent" and p[label].boundary_error < 1e-9
        assert p[label].cp_path_difference > 1e-3


def test_basis_too_big_gives_the_minimum_norm_coefficients(case):
    # both the septic (padded with zeros) and the PolyFamily(10) answer meet the 16 conditions;
    # point_to_point's lstsq picks the one of least Euclidean norm, per output
    plan, _ = case
    cs = paper.ZERO_GRAVITY
    sys = fl.boundary_flat_system(cs.K, cs.g0, plan.rho_signs[0])
    sol = fl.point_to_point_transfer(sys, cs.T, plan.states[0].as_tuple(), (cs.xi[0], 0.0),
                                     plan.states[1].as_tuple(), (cs.xi[1], 0.0), ncoefs=10)
    ours = np.vstack([plan.coefficients[0], np.zeros((2, 2))])
    assert np.all(np.linalg.norm(sol.coefficients, axis=0) < np.linalg.norm(ours, axis=0))
    # the difference lies in the null space of the boundary conditions: a degree-9 polynomial in lambda
    # with derivatives 0..3 zero at 0 and 1, i.e. lambda^4 (1 - lambda)^4 (c0 + c1 lambda)
    diff = np.polynomial.Polynomial(sol.coefficients[:, 0] - ours[:, 0])
    quotient, rest = divmod(diff, np.polynomial.Polynomial([0, 0, 0, 0, 1]) * np.polynomial.Polynomial([1, -1]) ** 4)
    assert np.abs(rest.coef).max() < 1e-8 * np.abs(diff.coef).max()


def test_extended_system_imposes_the_fourth_derivative(case):
    plan, _ = case
    cs = paper.ZERO_GRAVITY
    sys = fl.extended_flat_system(cs.K, cs.g0, plan.rho_signs[0])
    x0 = (*plan.states[0].as_tuple(), cs.xi[0], 0.0)
    xf = (*plan.states[1].as_tuple(), cs.xi[1], 0.0)
    with pytest.raises(ValueError, match="basis set is too small"):
        fl.point_to_point_transfer(sys, cs.T, x0, (0.0, 0.0), xf, (0.0, 0.0), ncoefs=8)
    sol = fl.point_to_point_transfer(sys, cs.T, x0, (0.0, 0.0), xf, (0.0, 0.0), ncoefs=10)
    f = sol.flat([0.0, cs.T], 4)
    np.testing.assert_allclose(f[:, 4], 0.0, atol=1e-9)                 # sigma = 0 at rest means v = 0
    np.testing.assert_allclose(f[:, :4], plan.flat([0.0, cs.T], 3), atol=1e-9)
    assert np.abs(plan.flat([0.0, cs.T], 4)[:, 4]).max() > 1e-3          # which the septic does not have


def test_desired_joints_match_joint_trajectory(case):
    plan, arm = case
    f = fl.desired_joint_function(arm, plan)
    t = np.array([0.0, 2.5, 5.9, 6.1, 10.0])
    q, dq, _ = arm.joint_trajectory(plan, t)
    mine = np.array([f(tk) for tk in t])
    np.testing.assert_allclose(np.angle(np.exp(1j * (mine[:, :2] - q[:, :2]))), 0.0, atol=1e-10)
    np.testing.assert_allclose(mine[:, 2:], dq[:, :2], atol=1e-9)


def test_pd_from_the_plan_start_follows_the_plan(case):
    plan, arm = case
    q0, dq0, _, _ = initial_state_on_plan(arm, plan)
    kp, kd = fl.pd_gains(arm, q0, 10.0)
    r = fl.simulate_feedforward_pd(arm, plan, q0, dq0, kp=kp, kd=kd, t_eval=np.linspace(0, plan.T, 21))
    assert r.status == "completed"
    assert np.abs(r.cp_error).max() < 1e-6


def test_pd_gains_give_the_requested_joint_poles(case):
    _, arm = case
    q = arm.inverse_kinematics(0.5, 0.9, math.radians(15))
    kp, kd = fl.pd_gains(arm, q, 2.0)
    m = np.diag(arm.mass_matrix(q))[:2]
    for i in range(2):
        np.testing.assert_allclose(np.roots([m[i], kd[i], kp[i]]), [-2.0, -2.0], atol=1e-6)


def test_pd_small_errors_respond_linearly(case):
    # the growth of a small error is a property of the linearization: doubling it doubles the CP error
    plan, arm = case
    q0, _, _, _ = initial_state_on_plan(arm, plan)
    kp, kd = fl.pd_gains(arm, q0, 2.0)
    t = np.linspace(0.0, plan.T, 11)
    final = [np.linalg.norm(fl.simulate_feedforward_pd(arm, plan, q0 + [0, 0, d], kp=kp, kd=kd, t_eval=t, rtol=1e-10,
                                                       atol=1e-12).cp_error[-1]) for d in (1e-6, 2e-6)]
    assert final[0] > 1e-5                                  # it grows (> 10 x the 6.7e-7 m at the start) ...
    assert final[1] / final[0] == pytest.approx(2.0, rel=1e-2)   # ... linearly


def test_section21_runs_share_the_start():
    s = fl.section21_comparison()
    x, y, th = s.arm.forward_kinematics(s.q0)
    np.testing.assert_allclose([x, y, np.degrees(th)], paper.TRACKING_START, atol=1e-12)
    for _, r in s.runs():
        np.testing.assert_allclose(r.q[0], s.q0, atol=1e-12)
        np.testing.assert_allclose(r.cp_error[0], s.linearizing.cp_error[0], atol=1e-12)
    # linearizing run: the linear error dynamics predict its end (chapter 5), independent of this module
    e0 = an.initial_error(s.plan, x, y, th, xi0=-0.1)
    pred = an.predicted_error(paper.TRACKING_GAINS, e0, s.linearizing.t)
    np.testing.assert_allclose(s.linearizing.cp_error, pred, atol=1e-6)


def test_claims_verdicts():
    from passive_last_joint.claims.flatness import CLAIMS

    assert len({c.id for c in CLAIMS}) == len(CLAIMS)
    for c in CLAIMS:
        verdict, text = c.judge(c.measure())
        assert verdict == c.expected, (c.id, text)


def test_stiff_pd_approaches_the_variational_equation(case):
    # a PD of infinite stiffness puts the base exactly on the plan; the link then obeys the variational
    # equation of (12), integrated independently of the arm model
    plan, arm = case
    q0, _, _, _ = initial_state_on_plan(arm, plan)
    _, pred = fl.passive_link_variation(1e-6, n=11)
    err = {}
    for w in (2.0, 10.0):
        kp, kd = fl.pd_gains(arm, q0, w)
        r = fl.simulate_feedforward_pd(arm, plan, q0 + [0, 0, 1e-6], kp=kp, kd=kd, t_eval=np.linspace(0, plan.T, 11),
                                       rtol=1e-9, atol=1e-12)
        err[w] = (r.q.sum(axis=1) - plan.sample(r.t).theta)[-1]
    assert pred[-1] > 100 * 1e-6                               # the error grows by two orders of magnitude
    assert abs(err[10.0] - pred[-1]) < abs(err[2.0] - pred[-1])
    assert err[10.0] == pytest.approx(pred[-1], rel=0.06)


def test_a_straight_line_is_singular_for_both_techniques():
    v = fl.singular_transfer()
    # rho = |ydd| = |ydd1| on the line: it starts at 0.1 and must cross 0 to reach the goal
    assert v["rho_ends"] == pytest.approx(0.1, rel=1e-9)
    assert v["exact_min_abs_rho"] < 1e-12 and v["planner"] == "refused"
    assert v["theta_jump"] == pytest.approx(np.pi, abs=1e-3)     # the reconstructed link turns over
