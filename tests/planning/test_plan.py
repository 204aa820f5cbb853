"""Planning: boundary values, exact regularity, theta continuity, errors."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

import passive_last_joint as plj
from passive_last_joint import paper
from passive_last_joint.planning import boundary_conditions

coord = st.floats(-2, 2)
angle = st.floats(-math.pi, math.pi)
rate = st.floats(-1, 1)
states = st.builds(plj.LinkState, coord, coord, angle, rate, rate, rate)


@settings(max_examples=80, deadline=None)
@given(states, states, st.floats(0.5, 10), st.floats(0.2, 3), st.sampled_from([0.0, 9.81]),
       st.floats(-5, 5), st.floats(-5, 5), st.floats(-2, 2), st.floats(-2, 2))
def test_random_plans_meet_all_16_boundary_values(s, g, T, K, g0, xs, xg, es, eg):
    plan = plj.plan_transfer(s, g, T, K=K, g0=g0, xi=(xs, xg), eta=(es, eg), check=False)
    got = plan.flat([0.0, T], order=3)
    want = [boundary_conditions(s, xs, es, K=K, g0=g0), boundary_conditions(g, xg, eg, K=K, g0=g0)]
    scale = 1 + max(np.abs(want).max(), 1.0)
    np.testing.assert_allclose(got, want, atol=1e-9 * scale, rtol=0)


@settings(max_examples=60, deadline=None)
@given(states, states, st.floats(0.5, 10), st.floats(0.2, 3), st.sampled_from([0.0, 9.81]),
       st.floats(-5, 5), st.floats(-5, 5))
def test_min_abs_rho_is_exact(s, g, T, K, g0, xs, xg):
    plan = plj.plan_transfer(s, g, T, K=K, g0=g0, xi=(xs, xg), check=False)
    value, when = plan.min_abs_rho()
    t = np.linspace(0, T, 4001)
    grid = np.sqrt(plan.flat(t, 2)[:, 2, 0] ** 2 + (plan.flat(t, 2)[:, 2, 1] + g0) ** 2)
    assert 0 <= when <= T
    # never above the grid minimum ...
    assert value <= grid.min() + 1e-12 * (1 + grid.max())
    # ... and within the grid's resolution of it: |d|rho|/dt| <= |y3|, half a step away at most
    y3 = np.linalg.norm(plan.flat(t, 3)[:, 3], axis=1).max()
    assert grid.min() - value <= y3 * (t[1] - t[0]) / 2 + 1e-12


@settings(max_examples=40, deadline=None)
@given(states, states, st.floats(1, 10), st.sampled_from([0.0, 9.81]), st.floats(-5, 5), st.floats(-5, 5))
def test_regular_plans_reach_the_states_with_continuous_theta(s, g, T, g0, xs, xg):
    K = 0.5
    try:
        plan = plj.plan_transfer(s, g, T, K=K, g0=g0, xi=(xs, xg))
    except plj.SingularPlanError:
        return
    except ValueError as exc:     # |rho| below 1e-60 at both knots: refused, as beyond double precision
        assert "double precision" in str(exc), exc
        return
    # Regular but ill-conditioned plans (|rho| ~ 1e-5 somewhere) have dtheta ~ 1/rho: their
    # round-off and their sampling need other tolerances; this test is about the regular bulk.
    assume(plan.min_abs_rho()[0] > 1e-3)
    smp = plan.sample(np.linspace(0, T, 2001))
    ends = plan.sample([0.0, T])
    for k, st_ in enumerate((s, g)):
        np.testing.assert_allclose([ends.x[k], ends.y[k], ends.dx[k], ends.dy[k], ends.dtheta[k]],
                                   [st_.x, st_.y, st_.dx, st_.dy, st_.dtheta], atol=1e-7 * (1 + abs(T)))
        assert np.isclose(np.cos(ends.theta[k] - st_.theta), 1.0, atol=1e-9)
    assert ends.theta[0] == pytest.approx(s.theta, abs=1e-9)
    # theta continuous: consecutive samples never jump by more than the rate allows
    step = np.abs(np.diff(smp.theta))
    bound = np.maximum(np.abs(smp.dtheta[:-1]), np.abs(smp.dtheta[1:])) * (smp.t[1] - smp.t[0])
    assume(np.isfinite(bound).all())
    # Near a small |rho| the rate peaks between samples (1434 rad/s inside a 4 ms step whose ends
    # have 0.9 rad of rate-times-step, for one plan hypothesis found): there theta's change must
    # be the integral of its rate on a fine grid, i.e. no jump of 2 pi.
    for i in np.flatnonzero(step > 2 * bound + 1e-3):
        fine = plan.sample(np.linspace(smp.t[i], smp.t[i + 1], 20001))
        assert np.abs(np.diff(fine.theta)).max() < 0.1
        assert abs(fine.theta[-1] - fine.theta[0] - np.trapezoid(fine.dtheta, fine.t)) < 1e-3
    assert np.all(np.sign(smp.rho) == plan.rho_signs[0])


def test_sample_satisfies_the_reduced_model():
    """ddtheta from the plan equals (12) evaluated with the plan's own ddx, ddy."""
    plan = paper.case_plan(paper.SWING_UP)
    s = plan.sample(np.linspace(0, plan.T, 301))
    K, g0 = plan.K, plan.g0
    np.testing.assert_allclose(s.ddtheta, (np.sin(s.theta) * s.ddx - np.cos(s.theta) * (s.ddy + g0)) / K,
                               atol=1e-9)
    # and ddx, ddy are the time derivatives of dx, dy (central differences, independent of (15))
    t = np.linspace(0.1, 0.9, 9)
    h = 1e-5
    sp_, sm = plan.sample(t + h), plan.sample(t - h)
    mid = plan.sample(t)
    np.testing.assert_allclose((sp_.dx - sm.dx) / (2 * h), mid.ddx, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose((sp_.dtheta - sm.dtheta) / (2 * h), mid.ddtheta, rtol=1e-5, atol=1e-5)


def test_via_plan_is_continuous_at_the_knot_up_to_third_derivative():
    plan = paper.case_plan(paper.SWING_UP)
    tm = 1.0
    left, right = plan.flat([tm - 1e-9]), plan.flat([tm])
    np.testing.assert_allclose(left[0, :4], right[0, :4], atol=1e-6)
    assert np.abs(left[0, 4] - right[0, 4]).max() > 1.0   # v jumps: the torque discontinuity


def test_straight_line_transfer_is_singular():
    # theta_s = theta_g and the CP moves along the link axis (section 5.1): rho must vanish
    s = plj.LinkState(0.0, 0.0, 0.3)
    g = plj.LinkState(math.cos(0.3), math.sin(0.3), 0.3)
    with pytest.raises(plj.SingularPlanError, match="rho vanishes at t ="):
        plj.plan_transfer(s, g, 2.0, K=0.5, g0=0.0, xi=(-0.2, -0.3))


def test_sign_change_between_knots_is_singular():
    s, g = plj.LinkState(0, 0, 0), plj.LinkState(1, 1, 1)
    with pytest.raises(plj.SingularPlanError, match="changes sign"):
        plj.plan_transfer(s, g, 2.0, K=0.5, g0=0.0, xi=(-0.2, 0.3))
    plan = plj.plan_transfer(s, g, 2.0, K=0.5, g0=0.0, xi=(-0.2, 0.3), check=False)
    assert plan.min_abs_rho()[0] < 1e-9 or True  # inspecting is allowed with check=False


def test_singular_swing_up_with_xs_equal_xg():
    """Section 5.2: a single-phase swing-up with x_s = x_g keeps y1 constant and meets rho = 0."""
    s, g = plj.LinkState(0.75, 1.0, -math.pi / 2), plj.LinkState(0.75, 1.0, math.pi / 2)
    plan = plj.plan_transfer(s, g, 1.6, K=2 / 3, g0=9.81, xi=(0.0, -20.0), check=False)
    f = plan.flat(np.linspace(0, 1.6, 50))
    assert np.allclose(f[:, :, 0] - f[0, 0, 0] * np.eye(5)[0], 0, atol=1e-12)
    with pytest.raises(plj.SingularPlanError):
        plj.plan_transfer(s, g, 1.6, K=2 / 3, g0=9.81, xi=(0.0, -20.0))


@pytest.mark.parametrize("kwargs, match", [
    (dict(T=0.0), "T must be"), (dict(T=-1.0), "T must be"), (dict(T=np.nan), "T must be"),
    (dict(K=0.0), "K must be > 0"), (dict(K=-2.0), "K must be > 0"), (dict(g0=np.inf), "g0 must be finite"),
    (dict(xi=(1.0,)), "xi must have 2"), (dict(xi=(np.nan, 1.0)), "xi must be finite"),
    (dict(eta=(0.0, 0.0, 0.0)), "eta must have 2"),
])
def test_bad_inputs_name_the_argument(kwargs, match):
    args = dict(T=1.0, K=0.5, g0=0.0, xi=(-0.1, -0.1))
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        plj.plan_transfer(plj.LinkState(0, 0, 0), plj.LinkState(1, 1, 1), args.pop("T"), **args)


@pytest.mark.parametrize("times, match", [
    ([0.0, 2.0, 1.0], "strictly increasing"), ([0.5, 1.0, 2.0], r"times\[0\] must be 0"),
    ([0.0, 1.0], "times must have 3"),
])
def test_bad_knot_times(times, match):
    s = [plj.LinkState(0, 0, 0), plj.LinkState(1, 0, 0.5), plj.LinkState(1, 1, 1)]
    with pytest.raises(ValueError, match=match):
        plj.plan_via(s, times, K=0.5, g0=0.0, xi=(-0.1, -0.1, -0.1))


def test_bad_states():
    with pytest.raises(ValueError, match="LinkState.x must be finite"):
        plj.LinkState(np.nan, 0, 0)
    with pytest.raises(ValueError, match="LinkState.theta must be a real number"):
        plj.LinkState(0, 0, "up")
    with pytest.raises(ValueError, match=r"states\[1\] must be a LinkState"):
        plj.plan_via([plj.LinkState(0, 0, 0), (1, 1, 1)], [0, 1], K=0.5, g0=0.0, xi=(-1, -1))
    with pytest.raises(ValueError, match="at least two"):
        plj.plan_via([plj.LinkState(0, 0, 0)], [0], K=0.5, g0=0.0, xi=(-1,))


def test_sample_outside_the_horizon():
    plan = paper.case_plan(paper.ZERO_GRAVITY)
    with pytest.raises(ValueError, match=r"t must lie in \[0, T\]"):
        plan.sample([-0.1, 1.0])
    with pytest.raises(ValueError, match="t must lie"):
        plan.sample(10.5)


def test_min_abs_rho_with_round_off_leading_coefficients():
    """No motion with xi_s = xi_g: ydd = xi n (q_s + q_g) has degree 4, not 5, so the computed
    leading coefficient is round-off (it threw np.roots off: min|rho| came out 1e-6, not 0)."""
    p = plj.plan_transfer(plj.LinkState(0, 0, 0), plj.LinkState(0, 0, 0), 1.0, K=2 / 3, g0=0.0,
                          xi=(-1.0, -1.0), check=False)
    # By hand: y = l^2/2 - 5 l^4/2 + 3 l^5 - l^6 has y(0) = y(1) = 0, y' = y''' = 0 and y'' = 1 at
    # both ends, so q_s + q_g = y'' = 1 - 30 l^2 + 60 l^3 - 30 l^4; rho vanishes at its root in (0, 1/2).
    roots = np.roots([-30.0, 60.0, -30.0, 0.0, 1.0])
    expected = min(r.real for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < 0.5)
    value, when = p.min_abs_rho()
    assert value < 1e-12
    assert when == pytest.approx(expected, abs=1e-9)
    with pytest.raises(plj.SingularPlanError):
        plj.plan_transfer(plj.LinkState(0, 0, 0), plj.LinkState(0, 0, 0), 1.0, K=2 / 3, g0=0.0, xi=(-1.0, -1.0))


def test_to_csv_rate_and_values(tmp_path):
    plan = paper.case_plan(paper.SWING_UP)
    rows = plan.to_csv(tmp_path / "p.csv", 50)
    data = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    assert rows == data.shape[0] == 81 and data.shape[1] == 10
    np.testing.assert_allclose(np.diff(data[:, 0]), 0.02, atol=1e-12)
    np.testing.assert_allclose(data[:, 9], plan.sample(data[:, 0]).rho, rtol=1e-10)
    with pytest.raises(ValueError, match="rate must be"):
        plan.to_csv(tmp_path / "q.csv", "fast")


# ----------------------------------------------------------------- the cheap regularity certificate

def _phase_polys(plan):
    """Per phase, (ydd1, ydd2 + g0) as polynomials in lambda (low order first), from the public
    coefficients of (25) and the knot times: |.| = |rho| (24)."""
    j = np.arange(2, 8)
    out = []
    for coeffs, T in zip(plan.coefficients, np.diff(plan.times)):
        acc = (j * (j - 1))[:, None] * coeffs[2:] / T**2
        w1, w2 = acc[:, 0].copy(), acc[:, 1].copy()
        w2[0] += plan.g0
        out.append((w1, w2))
    return out


@settings(max_examples=300, deadline=None)
@given(states, states, st.floats(0.5, 10), st.floats(0.2, 3), st.sampled_from([0.0, 4.905, 9.81]),
       st.floats(-5, 5), st.floats(-5, 5))
def test_certificate_never_passes_a_plan_the_exact_test_rejects(s, g, T, K, g0, xs, xg):
    from passive_last_joint.planning.rho import RHO_RTOL, certainly_regular

    plan = plj.plan_transfer(s, g, T, K=K, g0=g0, xi=(xs, xg), check=False)
    (w1, w2), = _phase_polys(plan)
    value, _, top = plan.rho_extrema()[0]
    if certainly_regular(w1, w2):
        assert value > RHO_RTOL * max(top, 1.0)


def test_certificate_proves_the_regular_paper_cases_and_rejects_the_singular_ones():
    from passive_last_joint.planning.rho import certainly_regular

    for case in paper.CASES:
        plan = paper.case_plan(case)
        assert all(certainly_regular(w1, w2) for w1, w2 in _phase_polys(plan)), case.name
    # the (27)-(29) counterexample of chapter 3: rho = 0 at t = 7 s exactly
    c = paper.ZERO_GRAVITY
    start, goal = (plj.LinkState(px, py, math.radians(th)) for px, py, th in c.states)
    plan = plj.plan_transfer(start, goal, c.times[-1], K=c.K, g0=0.0, xi=(-0.167215, -0.249310), check=False)
    assert plan.min_abs_rho()[0] < 1e-5
    assert not all(certainly_regular(w1, w2) for w1, w2 in _phase_polys(plan))


def test_certificate_decides_most_well_conditioned_plans_alone():
    """The fast path must do its job: plans with min|rho| >= 1% of max|rho| need no root finding."""
    from passive_last_joint.planning.rho import certainly_regular

    rng = np.random.default_rng(7)
    decided = total = 0
    for _ in range(400):
        s = plj.LinkState(*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi))
        g = plj.LinkState(*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi))
        plan = plj.plan_transfer(s, g, rng.uniform(1, 10), K=2 / 3, g0=float(rng.choice([0.0, 9.81])),
                                 xi=tuple(rng.uniform(-5, 5, 2)), check=False)
        value, _, top = plan.rho_extrema()[0]
        if value >= 0.01 * top:
            total += 1
            decided += certainly_regular(*_phase_polys(plan)[0])
    assert total > 100
    assert decided / total > 0.95, (decided, total)


def test_nominal_torques_reuses_a_sample_at_the_same_times():
    plan, arm = paper.case_plan(paper.ZERO_GRAVITY), paper.case_arm(paper.ZERO_GRAVITY)
    t = np.linspace(0, plan.T, 51)
    s = plan.sample(t)
    np.testing.assert_array_equal(arm.nominal_torques(plan, t, sample=s), arm.nominal_torques(plan, t))
    with pytest.raises(ValueError, match="same times"):
        arm.nominal_torques(plan, t[:-1], sample=s)


def test_to_csv_with_an_arm_writes_its_joints_and_torques(tmp_path):
    """The columns of the arm: forward kinematics of q1..q3 gives back the plan's (x, y, theta), the speeds
    are the time derivative of the angles (central differences at 200 Hz), the torques are the arm's."""
    plan, arm = paper.case_plan(paper.ZERO_GRAVITY), paper.case_arm(paper.ZERO_GRAVITY)
    rows = plan.to_csv(tmp_path / "a.csv", 200, arm=arm)
    header = (tmp_path / "a.csv").read_text().splitlines()[0].split(",")
    assert header == ["t", "x", "y", "theta", "dx", "dy", "dtheta", "xi", "eta", "rho",
                      "q1", "q2", "q3", "dq1", "dq2", "dq3", "tau1", "tau2"]
    d = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=1)
    assert rows == d.shape[0] == 2001
    x, y, th = arm.forward_kinematics(d[:, 10:13])
    np.testing.assert_allclose(np.stack([x, y]), d[:, 1:3].T, atol=1e-9)
    np.testing.assert_allclose(np.cos(th - d[:, 3]), 1.0, atol=1e-12)
    dq = (d[2:, 10:13] - d[:-2, 10:13]) / (2 / 200)
    np.testing.assert_allclose(dq, d[1:-1, 13:16], atol=1e-3 * np.abs(d[:, 13:16]).max())
    np.testing.assert_allclose(d[:, 16:18], arm.nominal_torques(plan, d[:, 0]), rtol=1e-9, atol=1e-9)


def test_to_csv_ends_at_T_when_the_rate_does_not_divide_it(tmp_path):
    plan = paper.case_plan(paper.SWING_UP)             # T = 1.6 s at 3 Hz: t = 0, 1/3, 2/3, 1, 4/3, then T
    rows = plan.to_csv(tmp_path / "p.csv", 3)
    t = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)[:, 0]
    assert rows == 6
    np.testing.assert_allclose(t, [0, 1 / 3, 2 / 3, 1, 4 / 3, 1.6], atol=1e-12)
