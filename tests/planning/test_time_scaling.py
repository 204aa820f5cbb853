"""Time scaling (section 6.1, chapter 9): a cubic CP path p(s) and a septic timing law s(t).

Moved from tests/optimize (they test planning.time_scaling, and the mutation run of planning/ uses
tests/planning as its killing suite), with checks against independent computations: numpy's
polynomial composition and derivatives, central finite differences of the planner's own output,
the closed-form CP acceleration A = R(theta) (xi, -g0 cos theta) of a rest state, a polyline's
length, and joint-space inverse dynamics of joint motion differentiated numerically.
"""

import math

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint import paper
from passive_last_joint.planning import boundary_conditions
from passive_last_joint.planning.time_scaling import (chain_rule, end_directions, hermite_coefficients,
                                                      plan_time_scaled)

ZG = paper.ZERO_GRAVITY
START, GOAL = plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4)
# In gravity a vertical link (cos theta = 0) lets eta e be parallel to A at the ends.
G_START, G_GOAL = plj.LinkState(0.5, 1.0, math.pi / 2), plj.LinkState(1.5, 1.4, math.pi / 2)
G_XI, G_ETA = (-2.0, -3.0), (0.4, -0.3)
P = np.polynomial.Polynomial


@pytest.fixture(scope="module")
def gravity_plan():
    return plan_time_scaled(G_START, G_GOAL, 4.0, K=ZG.K, g0=9.81, xi=G_XI, eta=G_ETA)


def _cp(state, K):
    return np.array([state.x + K * math.cos(state.theta), state.y + K * math.sin(state.theta)])


def test_chain_rule_matches_sympy():
    import sympy as sp
    d, p, s = chain_rule()
    assert sp.expand(d[1] - (p[2] * s[1] ** 2 + p[1] * s[2])) == 0
    assert sp.expand(d[3] - (p[4] * s[1] ** 4 + 6 * p[3] * s[1] ** 2 * s[2] + p[2] * (3 * s[2] ** 2 + 4 * s[1] * s[3])
                             + p[1] * s[4])) == 0


@pytest.mark.parametrize("xi, eta", [((-0.1, -0.1), (0.0, 0.0)), ((0.3, 0.2), (0.05, -0.02))])
def test_time_scaled_meets_boundary_states(xi, eta):
    p = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=xi, eta=eta)
    f = p.flat([0.0, 10.0], 3)
    for k, (st, a, b) in enumerate(zip((START, GOAL), xi, eta)):
        assert np.abs(f[k] - boundary_conditions(st, a, b, K=ZG.K, g0=0.0)).max() < 1e-12
    s = p.sample([0.0, 10.0])
    for k, st in enumerate((START, GOAL)):
        got = np.array([s.x[k], s.y[k], math.remainder(s.theta[k] - st.theta, 2 * math.pi) + st.theta,
                        s.dx[k], s.dy[k], s.dtheta[k], s.xi[k], s.eta[k]])
        assert np.abs(got - np.array([*st.as_tuple(), xi[k], eta[k]])).max() < 1e-10
    # the CP trajectory is the composition p(s(t)): compare with numpy polynomial composition
    P = np.polynomial.Polynomial
    s_l = P(p.timing_coefficients)
    for i in range(2):
        y = sum(c * s_l**j for j, c in enumerate(p.path_coefficients[:, i]))
        lam = np.linspace(0, 1, 11)
        for k in range(5):
            ref = y.deriv(k)(lam) / p.T**k if k else y(lam)
            # the power-basis composition (degree 21) is the less accurate side: up to ~1e-7 near lambda = 1
            assert np.abs(p.flat(lam * p.T, 4)[:, k, i] - ref).max() < 1e-6 * (1 + np.abs(ref).max())


def test_time_scaled_torques_equal_joint_space_inverse_dynamics(zero_gravity_arm):
    arm = zero_gravity_arm
    p = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    t = np.linspace(0.0, p.T, 20001)
    s = p.sample(t)
    q = arm.inverse_kinematics(s.x, s.y, s.theta)
    q[:, 0] = np.unwrap(q[:, 0])
    q[:, 2] = np.asarray(s.theta) - q[:, 0] - q[:, 1]
    dq = np.gradient(q, t, axis=0, edge_order=2)
    ddq = np.gradient(dq, t, axis=0, edge_order=2)
    tau = arm.inverse_dynamics(q, dq, ddq)[5:-5]
    nominal = arm.nominal_torques(p, t)[5:-5]
    scale = np.abs(nominal).max()
    assert np.abs(tau[:, :2] - nominal).max() < 1e-4 * scale
    assert np.abs(tau[:, 2]).max() < 1e-4 * scale          # the passive joint needs no torque


def test_time_scaled_min_rho_is_exact():
    p = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    v, when = p.min_abs_rho()
    t = np.linspace(0, p.T, 200001)
    grid = np.abs(p.sample(t).rho)
    assert grid.min() >= v * (1 - 1e-9) and grid.min() - v < 1e-6
    assert abs(t[np.argmin(grid)] - when) < 1e-3


def test_inverted_transfer_septic_is_time_scaled_straight_line():
    c = paper.INVERTED_FAST
    sep = paper.case_plan(c)
    ts = plan_time_scaled(*sep.states, c.T, K=c.K, g0=c.g0, xi=c.xi, eta=c.eta)
    t = np.linspace(0, c.T, 301)
    assert np.abs(sep.flat(t, 4) - ts.flat(t, 4)).max() < 1e-9
    assert np.ptp(ts.path(np.linspace(0, 1, 11), 0)[:, 0, 1]) < 1e-12     # horizontal straight CP path


def test_plan_time_scaled_bad_input():
    with pytest.raises(ValueError, match="rest state"):
        plan_time_scaled(plj.LinkState(0.5, 1.0, 0.0, dx=0.1), GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    with pytest.raises(ValueError, match="tangents"):
        plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1), tangents=(1.0, 0.0))
    with pytest.raises(ValueError, match="T must"):
        plan_time_scaled(START, GOAL, -1.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    with pytest.raises(ValueError, match="parallel"):   # gravity, horizontal link: eta must be 0
        plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=9.81, xi=(-12.0, -12.0), eta=(1.0, 0.0))
    with pytest.raises(plj.SingularPlanError):
        plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, 0.1))


# ------------------------------------------------------------------ independent checks

def test_hermite_coefficients_meet_their_four_conditions():
    rng = np.random.default_rng(3)
    p0, m0, p1, m1 = rng.normal(size=(4, 2))
    c = hermite_coefficients(p0, m0, p1, m1)
    assert c.shape == (4, 2)
    for i in range(2):
        poly = P(c[:, i])
        assert np.allclose([poly(0), poly.deriv()(0), poly(1), poly.deriv()(1)],
                           [p0[i], m0[i], p1[i], m1[i]], atol=1e-14)


@pytest.mark.parametrize("order", [0, 1, 2, 3, 4, 5])
def test_path_derivatives_are_numpys(order, gravity_plan):
    s = np.linspace(0.0, 1.0, 7)
    got = gravity_plan.path(s, order)
    assert got.shape == (7, order + 1, 2)
    for i in range(2):
        poly = P(gravity_plan.path_coefficients[:, i])
        for k in range(order + 1):
            assert np.abs(got[:, k, i] - poly.deriv(k)(s)).max() < 1e-12 * (1 + np.abs(poly.coef).max())


def test_gravity_plan_meets_its_boundary_states(gravity_plan):
    p = gravity_plan
    f = p.flat([0.0, p.T], 3)
    for k, (st, a, b) in enumerate(zip((G_START, G_GOAL), G_XI, G_ETA)):
        assert np.abs(f[k] - boundary_conditions(st, a, b, K=ZG.K, g0=9.81)).max() < 1e-10
    s = p.sample([0.0, p.T])
    for k, st in enumerate((G_START, G_GOAL)):
        got = np.array([s.x[k], s.y[k], s.theta[k], s.dx[k], s.dy[k], s.dtheta[k], s.xi[k], s.eta[k]])
        assert np.abs(got - np.array([*st.as_tuple(), G_XI[k], G_ETA[k]])).max() < 1e-9
    # rho = xi + g0 sin(theta) (20) along the plan, of one sign
    t = np.linspace(0.0, p.T, 101)
    s = p.sample(t)
    assert np.abs(s.rho - (s.xi + 9.81 * np.sin(s.theta))).max() < 1e-9 * 9.81
    assert np.all(np.sign(s.rho) == p.sign)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_flat_derivatives_are_finite_differences_of_the_lower_order(order, gravity_plan):
    p, h = gravity_plan, 1e-4
    t = np.linspace(0.3, p.T - 0.3, 9)
    lo = lambda tt: p.flat(tt, order - 1)[:, order - 1]
    fd = (lo(t - 2 * h) - 8 * lo(t - h) + 8 * lo(t + h) - lo(t + 2 * h)) / (12 * h)
    got = p.flat(t, order)[:, order]
    assert np.abs(got - fd).max() < 1e-6 * (1 + np.abs(got).max())


def test_timing_law_is_a_rest_to_rest_septic_from_0_to_1(gravity_plan):
    p = gravity_plan
    s = p.timing([0.0, p.T], 4)
    assert s.shape == (2, 5)
    assert np.allclose(s[:, :2], [[0.0, 0.0], [1.0, 0.0]], atol=1e-12)
    # s'' at the ends: |A| / alpha (start, along +u) and -|A| / alpha (goal, the tangent is -u)
    A = [np.hypot(*boundary_conditions(st, a, b, K=ZG.K, g0=9.81)[2]) for st, a, b in
         zip((G_START, G_GOAL), G_XI, G_ETA)]
    assert s[0, 2] == pytest.approx(A[0] / p.tangents[0], rel=1e-10)
    assert s[1, 2] == pytest.approx(-A[1] / p.tangents[1], rel=1e-10)
    # s(t) against numpy's derivatives of its coefficients in lambda
    lam = np.linspace(0.0, 1.0, 11)
    got = p.timing(lam * p.T, 4)
    poly = P(p.timing_coefficients)
    for k in range(5):
        assert np.abs(got[:, k] - poly.deriv(k)(lam) / p.T**k).max() < 1e-10 * (1 + np.abs(got[:, k]).max())


def test_end_directions_follow_the_cp_acceleration_of_a_rest_state():
    # A = R(theta) (xi, -g0 cos theta) at rest (module notes): start along +A, goal along -A.
    for g0, (st0, st1), xi, eta in [(0.0, (START, GOAL), (-0.1, -0.3), (0.0, 0.0)),
                                    (9.81, (G_START, G_GOAL), G_XI, G_ETA),
                                    (9.81, (START, GOAL), (-12.0, -11.0), (0.0, 0.0))]:
        out = end_directions(st0, st1, K=ZG.K, g0=g0, xi=xi, eta=eta)
        for end, (st, a, b) in enumerate(zip((st0, st1), xi, eta)):
            c, s = math.cos(st.theta), math.sin(st.theta)
            A = np.array([c * a + s * g0 * c, s * a - c * g0 * c])
            u, a2, a3 = out[end]
            sign = 1.0 if end == 0 else -1.0
            assert np.allclose(u, sign * A / np.hypot(*A), atol=1e-12)
            assert a2 == pytest.approx(np.hypot(*A), rel=1e-12)
            J = b * np.array([c, s])     # the CP jerk eta e at rest
            assert a3 == pytest.approx(sign * float(J @ (A / np.hypot(*A))), abs=1e-12)


def test_end_directions_without_acceleration():
    # g0 = 0, xi = 0: A = 0 at both ends; with eta != 0 the path leaves along the jerk eta e,
    # with eta = 0 along the chord between the two CPs.
    out = end_directions(START, GOAL, K=ZG.K, g0=0.0, xi=(0.0, 0.0), eta=(0.5, -0.2))
    for end, (st, b) in enumerate(zip((START, GOAL), (0.5, -0.2))):
        e = np.array([math.cos(st.theta), math.sin(st.theta)])
        u, a2, a3 = out[end]
        assert np.allclose(u, np.sign(b) * e, atol=1e-12) and a2 == 0.0 and a3 == pytest.approx(abs(b))
    chord = _cp(GOAL, ZG.K) - _cp(START, ZG.K)
    for u, a2, a3 in end_directions(START, GOAL, K=ZG.K, g0=0.0, xi=(0.0, 0.0)):
        assert np.allclose(u, chord / np.hypot(*chord), atol=1e-12) and a2 == 0.0 and a3 == 0.0
    with pytest.raises(ValueError, match="same centre of percussion"):
        end_directions(START, START, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))


def test_tangents_are_the_lengths_of_the_path_derivative_at_the_ends():
    d = float(np.hypot(*(_cp(GOAL, ZG.K) - _cp(START, ZG.K))))
    default = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    assert default.tangents == pytest.approx((d, d), rel=1e-14)
    p = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1), tangents=(0.7, 1.9))
    assert p.times == (0.0, 10.0) and p.states == (START, GOAL) and p.n_phases == 1
    d1 = p.path(np.array([0.0, 1.0]), 1)[:, 1]
    assert np.hypot(*d1.T) == pytest.approx([0.7, 1.9], rel=1e-12)
    assert np.allclose(p.path(np.array([0.0, 1.0]), 0)[:, 0], [_cp(START, ZG.K), _cp(GOAL, ZG.K)], atol=1e-14)


def test_path_length_is_the_polylines(gravity_plan):
    pts = gravity_plan.path(np.linspace(0.0, 1.0, 200001), 0)[:, 0]
    assert gravity_plan.path_length() == pytest.approx(np.hypot(*np.diff(pts, axis=0).T).sum(), rel=1e-9)


def test_min_speed_parameter_is_the_minimum_of_the_numerical_ds_dt(gravity_plan):
    p = gravity_plan
    t = np.linspace(0.0, p.T, 2001)
    s = p.timing(t, 0)[:, 0]
    ds = np.gradient(s, t, edge_order=2)
    assert p.min_speed_parameter() == pytest.approx(ds.min(), abs=1e-5 * np.abs(ds).max())
    p2 = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1), tangents=(0.2, 0.2))
    assert p2.min_speed_parameter() < 0          # short tangents, s'' = |A| / alpha large: the CP overshoots and backs up


def test_gravity_min_rho_is_exact_and_reported(gravity_plan):
    p = gravity_plan
    v, when = p.min_abs_rho()
    t = np.linspace(0, p.T, 40001)
    grid = np.abs(p.sample(t).rho)
    assert grid.min() >= v * (1 - 1e-9) and grid.min() - v < 1e-6 * grid.max()
    assert abs(t[np.argmin(grid)] - when) < 2e-3
    assert f"min|rho|={v:.4g}" in repr(p) and "T=4 s" in repr(p)


def test_sample_refuses_times_off_the_plan_in_one_line(gravity_plan):
    for bad in ([[0.0, 1.0]], [np.nan]):
        with pytest.raises(ValueError, match=r"^t must be a finite scalar or 1-D array$"):
            gravity_plan.sample(bad)
    for bad, got in (([-0.1], r"\[-0\.1, -0\.1\]"), ([1.0, 4.1], r"\[1, 4\.1\]")):
        with pytest.raises(ValueError, match=r"^t must lie in \[0, T\] = \[0, 4\] s, got " + got + "$"):
            gravity_plan.sample(bad)
    assert gravity_plan.sample(gravity_plan.T * (1 + 1e-13)).t.size == 1


def test_singular_ends_are_refused():
    with pytest.raises(plj.SingularPlanError, match="is 0 at an end"):
        plan_time_scaled(G_START, G_GOAL, 4.0, K=ZG.K, g0=9.81, xi=(-9.81, -3.0))
    with pytest.raises(plj.SingularPlanError, match="opposite signs"):
        plan_time_scaled(G_START, G_GOAL, 4.0, K=ZG.K, g0=9.81, xi=(-2.0, -11.0))
    p = plan_time_scaled(G_START, G_GOAL, 4.0, K=ZG.K, g0=9.81, xi=(-2.0, -11.0), check=False)
    assert p.sign == 1.0


def test_plan_time_scaled_names_the_state_it_refuses():
    with pytest.raises(ValueError, match=r"^start must be a LinkState, got tuple"):
        plan_time_scaled((0.5, 1.0, 0.0), GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    with pytest.raises(ValueError, match=r"^goal must be a LinkState, got NoneType"):
        plan_time_scaled(START, None, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    with pytest.raises(ValueError, match=r"^start must be a rest state \(dx = dy = dtheta = 0\).* got rates "
                                         r"\(0\.0, 0\.0, 0\.2\)"):
        plan_time_scaled(plj.LinkState(0.5, 1.0, 0.0, dtheta=0.2), GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    with pytest.raises(ValueError, match=r"^goal must be a rest state"):
        plan_time_scaled(START, plj.LinkState(1.5, 2.0, 0.0, dy=-0.1), 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))


@pytest.mark.parametrize("T, tangents", [(10.0, (0.2, 0.2)), (10.0, (0.02, 3.0)), (1.2, (0.003, 3.0))])
def test_min_speed_parameter_is_the_exact_minimum_to_the_grids_resolution(T, tangents):
    # short tangents: s overshoots 1 and backs up (at t = 0.77 s for T = 1.2 s); the exact minimum of ds/dt (a degree-6 polynomial) is
    # at a root of d2s/dt2 or an end, and a uniform grid of 2001 points over [0, T] is within
    # h^2 max|d3s/dt3| / 8 of it
    p = plan_time_scaled(START, GOAL, T, K=ZG.K, g0=0.0, xi=(-0.1, -0.1), tangents=tangents)
    s = P(p.timing_coefficients)
    r = s.deriv(2).roots()
    lam = np.concatenate([[0.0, 1.0], np.real(r[(abs(r.imag) < 1e-9) & (r.real >= 0) & (r.real <= 1)])])
    exact = float(min(s.deriv(1)(lam))) / T
    bound = (T / 2000) ** 2 / 8 * float(np.abs(s.deriv(3)(np.linspace(0, 1, 100001))).max()) / T**3
    got = p.min_speed_parameter()
    assert exact < 0 and exact - 1e-12 <= got <= exact + bound


def test_plan_time_scaled_names_a_bad_vector():
    for kwargs, name in (({"xi": (-0.1,)}, "xi"), ({"xi": (-0.1, -0.1), "eta": (0.0, 0.0, 0.0)}, "eta"),
                         ({"xi": (-0.1, -0.1), "tangents": (1.0,)}, "tangents")):
        with pytest.raises(ValueError, match=rf"^{name} must have 2 values"):
            plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, **kwargs)


def test_singular_ends_in_gravity_off_the_vertical():
    # goal at theta = pi/4 in gravity: rho_g = xi_g + g0 sin(pi/4) (20), zero for xi_g = -g0 sin(pi/4)
    g0 = 9.81
    xi_g = -g0 * math.sin(GOAL.theta)
    with pytest.raises(plj.SingularPlanError, match=r"^rho = xi \+ g0 sin\(theta\) is 0 at an end: choose xi so "
                                                    r"that rho != 0$"):
        plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=g0, xi=(-1.0, xi_g))
    r1 = -3.0 + g0 * math.sin(GOAL.theta)            # > 0, while rho_s = -1 + g0 sin(0) = -1 < 0
    with pytest.raises(plj.SingularPlanError, match=rf"^rho has opposite signs at the ends \(-1, {r1:.4g}\): choose "
                                                    r"xi so that xi \+ g0 sin\(theta\) has one sign$"):
        plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=g0, xi=(-1.0, -3.0))


def test_rho_of_one_at_the_ends_is_regular_and_the_sign_comes_from_the_start():
    p = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(1.0, 1.0))
    assert p.sign == 1.0 and p.min_abs_rho()[0] > 0
    # unchecked: the sign is rho's at the start, or at the goal where rho_s = 0
    assert plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(1.0, -1.0), check=False).sign == 1.0
    assert plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(0.0, -1.0), check=False).sign == -1.0



def test_theta_is_continuous_from_the_start_states_value():
    # a start angle outside (-pi, pi] (theta is unwrapped along a plan from the start state's value, the
    # convention of ARCHITECTURE): theta(0) is that value, theta(T) the goal's modulo 2 pi (the path decides the turn),
    # and theta(t) - theta(0) is the integral of dtheta (trapezoid on a fine grid, independent of unwrapping)
    # two turns above its wrapped value 2.0, the goal a turn below its wrapped 0.5: a reference branch off by
    # a turn, or by more than pi, shows at t = 0
    start = plj.LinkState(0.5, 1.0, 4 * math.pi + 2.0)
    goal = plj.LinkState(1.5, 2.0, 0.5 - 2 * math.pi)
    p = plan_time_scaled(start, goal, 10.0, K=ZG.K, g0=0.0, xi=(-0.3, -0.3))
    t = np.linspace(0.0, p.T, 20001)
    s = p.sample(t)
    assert s.theta[0] == pytest.approx(start.theta, abs=1e-12)
    assert math.remainder(s.theta[-1] - goal.theta, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (s.dtheta[1:] + s.dtheta[:-1]) * np.diff(t))])
    assert np.abs(s.theta - s.theta[0] - integral).max() < 1e-3      # trapezoid error 2e-4; a wrap would be 2 pi
    # sampled alone, a late time gives the same branch as on the grid
    assert p.sample([7.3]).theta[0] == pytest.approx(float(np.interp(7.3, t, s.theta)), abs=1e-6)


def test_end_directions_refuse_a_jerk_off_the_acceleration_naming_the_end():
    # in gravity with a horizontal link A = R(theta) (xi, -g0 cos theta) is not along e: eta e cannot be met
    g0, K = 9.81, ZG.K
    for start, goal, eta, end, st, b, xi in (
            (START, G_GOAL, (0.5, 0.0), "start", START, 0.5, -12.0),
            (G_START, GOAL, (0.0, -0.7), "goal", GOAL, -0.7, -12.0)):
        c, s = math.cos(st.theta), math.sin(st.theta)
        A = (c * xi + s * g0 * c, s * xi - c * g0 * c)
        J = (b * c, b * s)
        with pytest.raises(ValueError) as exc:
            end_directions(start, goal, K=K, g0=g0, xi=(xi, xi), eta=eta)
        assert str(exc.value) == (
            f"at the {end} the CP jerk eta e = ({J[0]:.3g}, {J[1]:.3g}) is not parallel to the CP acceleration "
            f"({A[0]:.3g}, {A[1]:.3g}): a time-scaled path cannot meet both; choose eta = 0 there (or a vertical "
            f"link in gravity)")
    with pytest.raises(ValueError, match=r"^start and goal have the same centre of percussion: no path to "
                                         r"time-scale$"):
        end_directions(START, START, K=K, g0=0.0, xi=(-0.1, -0.1))


def test_an_acceleration_below_1e_9_of_the_scale_counts_as_zero():
    # |A| = 1e-9 against a scale 1 + max|xi, eta| = 101: zero, so the path leaves along the jerk eta e
    # (+e for eta > 0), not along A (-e for xi < 0)
    out = end_directions(START, GOAL, K=ZG.K, g0=0.0, xi=(-1e-9, -1e-9), eta=(100.0, 100.0))
    for (u, a2, a3), st in zip(out, (START, GOAL)):
        e = np.array([math.cos(st.theta), math.sin(st.theta)])
        assert np.allclose(u, e, atol=1e-12) and a2 == 0.0 and a3 == pytest.approx(100.0)


def test_sample_carries_the_flat_output_and_the_compensator_input(gravity_plan):
    # flat is flat(t, 4); phase is the (integer) index 0 of the single phase; sigma = (sigma1, sigma2) of (21):
    # sigma1 = d(eta)/dt (the compensator's second integrator) and sigma2 the transverse CP-free input of (15),
    # (ddx, ddy) = R(theta) (xi + K dtheta^2, sigma2): both checked by central differences of the sample itself
    p, h = gravity_plan, 1e-5
    t = np.linspace(0.5, p.T - 0.5, 7)
    s, sp, sm = p.sample(t), p.sample(t + h), p.sample(t - h)
    assert np.array_equal(s.flat, p.flat(t, 4))
    assert s.phase.dtype.kind == "i" and not s.phase.any()
    assert np.allclose(s.sigma[:, 0], (sp.eta - sm.eta) / (2 * h), rtol=1e-5, atol=1e-5)
    ax, ay = (sp.dx - sm.dx) / (2 * h), (sp.dy - sm.dy) / (2 * h)
    assert np.allclose(s.sigma[:, 1], -np.sin(s.theta) * ax + np.cos(s.theta) * ay, rtol=1e-5, atol=1e-5)


def test_default_orders_and_shapes(gravity_plan):
    # timing: derivatives 0..4, path: 0..3, flat: 0..4 unless asked otherwise; shape (N, order + 1[, 2])
    p, t = gravity_plan, np.array([0.0, 1.0, 2.0])
    assert p.timing(t).shape == (3, 5) and p.timing(t, 1).shape == (3, 2)
    assert p.path(t / p.T).shape == (3, 4, 2) and p.path(t / p.T, 1).shape == (3, 2, 2)
    assert p.flat(t).shape == (3, 5, 2) and p.flat(t, 2).shape == (3, 3, 2)


def test_min_abs_rho_at_the_start_with_a_jerk_there():
    # eta_s != 0: d(rho^2)/dt != 0 at t = 0, so the minimum at the start is found only as an end point:
    # |rho(0)| = |xi_s + g0 sin(theta_s)| = |-3 + 9.81| (20)
    p = plan_time_scaled(G_START, G_GOAL, 4.0, K=ZG.K, g0=9.81, xi=(-3.0, -2.0), eta=(0.4, -0.3))
    v, when = p.min_abs_rho()
    assert when == 0.0 and v == pytest.approx(9.81 - 3.0, rel=1e-12)
    grid = np.abs(p.sample(np.linspace(0.0, p.T, 4001)).rho)
    assert grid.min() >= v * (1 - 1e-12)


def test_repr_names_both_tangents_and_the_minimum():
    p = plan_time_scaled(START, GOAL, 10.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1), tangents=(0.7, 1.9))
    v, when = p.min_abs_rho()
    assert repr(p) == (f"TimeScaledPlan(T=10 s, K={ZG.K:g}, g0=0, tangents=(0.7, 1.9) m, min|rho|={v:.4g} "
                       f"at t={when:.4g} s)")


def test_a_straight_time_scaled_path_meets_rho_zero_inside():
    # chapter 9: both links along the chord in zero gravity, so the CP path is the straight chord and its
    # acceleration p' s'' along it must change sign on the way: rho = |ydd| vanishes inside, not at the ends
    start, goal = plj.LinkState(0.0, 0.0, 0.0), plj.LinkState(1.0, 0.0, 0.0)
    p = plan_time_scaled(start, goal, 2.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1), check=False)
    v, when = p.min_abs_rho()
    assert v < 1e-12 and 0.1 < when < 1.9
    assert np.ptp(p.path(np.linspace(0, 1, 11), 0)[:, 0, 1]) == 0.0          # the path is the x axis
    with pytest.raises(plj.SingularPlanError) as exc:
        plan_time_scaled(start, goal, 2.0, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    assert str(exc.value) == (f"rho vanishes at t = {when:.6g} s on the time-scaled path (min |rho| = {v:.3g}): "
                              f"change the tangents or xi")


def test_end_direction_tolerances_are_relative_to_the_problems_scale():
    # an acceleration of 1.5e-9 at unit scale (1 + |g0| + max |xi, eta| = 1) is one: the path leaves along it
    out = end_directions(START, GOAL, K=ZG.K, g0=0.0, xi=(-1.5e-9, -1.5e-9))
    assert np.allclose(out[0][0], [-1.0, 0.0], atol=1e-12) and out[0][1] == pytest.approx(1.5e-9)
    # a jerk of 1e-9 at scale 101 is not: with no acceleration either, the start leaves along the chord
    chord = _cp(GOAL, ZG.K) - _cp(START, ZG.K)
    out = end_directions(START, GOAL, K=ZG.K, g0=0.0, xi=(0.0, 0.0), eta=(1e-9, 100.0))
    assert np.allclose(out[0][0], chord / np.hypot(*chord), atol=1e-12) and out[0][2] == 0.0
    # a link 1e-11 rad off the vertical in gravity (a rounded vertical state) still takes a jerk along it:
    # its cross term with A, ~5e-8, is below 1e-9 of the scale 1 + 9.81 + 100
    tilted = plj.LinkState(0.5, 1.0, math.pi / 2 + 1e-11)
    (u, a2, a3), _ = end_directions(tilted, G_GOAL, K=ZG.K, g0=9.81, xi=(-2.0, -3.0), eta=(100.0, 0.0))
    assert np.allclose(u, [0.0, -1.0], atol=1e-9) and a3 == pytest.approx(-100.0, rel=1e-9)
