"""Section 5.2.1 measurements (chapters 6-7): inverted transfers and swing-up.

Each test checks a measurement of :mod:`gravity_cases` against an independent
route (closed-form consequences of the boundary conditions, the library's own
torque route, a nonlinear simulation) rather than against stored numbers.
"""

import math

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint.studies import gravity as gc


@pytest.mark.parametrize("name", ["fast", "slow"])
def test_inverted_plan_is_level_regular_and_leans_into_the_acceleration(name):
    plan, _ = gc.case(name)
    s = gc.trajectory(name).sample
    assert np.abs(s.flat[:, 0, 1] - s.flat[0, 0, 1]).max() < 1e-12      # y2 constant: CP level
    assert np.abs(s.flat[:, 1:, 1]).max() < 1e-9
    assert np.all(np.abs(s.rho) >= plan.g0 - 1e-9)                        # rho^2 = ydd1^2 + g0^2
    assert plan.min_abs_rho()[0] == pytest.approx(plan.g0, abs=1e-9)
    tilt = s.theta - np.pi / 2
    np.testing.assert_allclose(tilt, -np.arctan(s.flat[:, 2, 0] / plan.g0), atol=1e-9)


def test_slow_transfer_needs_less_torque_and_is_quasi_static():
    red = gc.torque_reduction()
    assert all(r > 1.5 for r in red.ratio)
    assert all(r > 25 for r in red.dynamic_ratio)          # more than the T^2 = 25 of a time scaling
    slow = gc.trajectory("slow")
    assert np.abs(slow.tau - slow.tau_static).max() < 0.06 * np.abs(slow.tau).max()
    for name in ("fast", "slow"):
        tr = gc.trajectory(name)
        for j, (value, when) in enumerate(gc.torque_peaks(name)):
            assert abs(value) == pytest.approx(np.abs(tr.tau[:, j]).max())
            assert 0.0 <= when <= tr.t[-1]


@pytest.mark.parametrize("name", ["fast", "slow", "swing"])
def test_torque_is_affine_in_v_and_matches_the_nominal_torques(name):
    plan, arm = gc.case(name)
    for t in np.linspace(0.05, plan.T - 0.05, 4):
        tau0, G = gc.torque_map_in_v(arm, plan, t)
        v = plan.flat([t], 4)[0, 4]
        np.testing.assert_allclose(tau0 + G @ v, arm.nominal_torques(plan, [t])[0], rtol=1e-9, atol=1e-9)
        # only the component of v normal to the link reaches the torques
        theta = plan.sample([t]).theta[0]
        along = np.array([math.cos(theta), math.sin(theta)])
        assert np.abs(G @ along).max() < 1e-9 * max(1.0, np.abs(G).max())


def test_fast_open_loop_reaches_the_goal():
    status, err = gc.goal_errors("fast", (1e-10,))[1e-10]
    assert status == "completed" and np.abs(err).max() < 1e-9


def test_slow_open_loop_error_grows_at_the_rate_of_the_linearization():
    g = gc.growth_rate("slow")
    assert g.rate_measured == pytest.approx(g.rate_predicted, rel=0.02)
    assert g.lam_max.min() <= g.rate_measured <= g.lam_max.max()
    assert g.rate_pendulum == pytest.approx(math.sqrt(9.81 / (2 / 3)))
    assert g.rate_measured > 1.03 * g.rate_pendulum                     # the base is not prescribed
    assert np.abs(g.measured).max() > 1.0                               # the link falls
    lin = (g.t >= g.window[0]) & (g.t <= g.window[1])
    np.testing.assert_allclose(g.measured[lin], g.predicted[lin], rtol=0.05)


def test_fixed_torque_jacobian_structure():
    plan, arm = gc.case("slow")
    A = gc.fixed_torque_jacobian(arm, plan, [0.0, 2.5])
    assert A.shape == (2, 6, 6)
    np.testing.assert_allclose(A[:, :3, :3], 0.0, atol=1e-8)
    np.testing.assert_allclose(A[:, :3, 3:], np.broadcast_to(np.eye(3), (2, 3, 3)), atol=1e-8)


def test_closed_loop_removes_the_perturbation():
    r = gc.tracking_from_perturbed("slow")
    plan, _ = gc.case("slow")
    assert r.ok
    err = np.abs(r.q.sum(axis=1) - plan.sample(r.t).theta)
    assert err[0] == pytest.approx(gc.PERTURBATION, rel=1e-6)
    assert err[-1] < 0.1 * gc.PERTURBATION and np.abs(r.cp_error).max() < 1e-5


def test_single_phase_swing_up_is_singular():
    plan = gc.single_phase_swing_up()
    s = plan.sample(np.linspace(0, plan.T, 801))
    assert np.abs(s.flat[:, 0, 0] - 0.75).max() < 1e-12
    assert np.abs(np.cos(s.theta)).max() < 1e-9                          # always vertical
    value, when = plan.min_abs_rho()
    assert value < 1e-9 and 1.3 < when < 1.5
    msg = gc.single_phase_error()
    assert "rho vanishes at t = " in msg and f"{when:.4f}"[:5] in msg
    start, goal = plan.states
    with pytest.raises(plj.SingularPlanError, match="rho vanishes"):
        plj.plan_transfer(start, goal, plan.T, K=plan.K, g0=plan.g0, xi=plan.xi)
    two_phase, _ = gc.case("swing")          # planned with check=True: regular
    assert two_phase.n_phases == 2


def test_swing_up_phases_as_described():
    p1 = gc.phase_one_motion()
    assert p1.theta_min < -90 - 10 and p1.oscillation < 45 and p1.monotone_after
    assert 0 < p1.t_min < 1.0 and p1.theta_end == pytest.approx(0.0, abs=1e-9)
    assert p1.base_rise > 0.2 and p1.base_end == pytest.approx(1.0)
    assert p1.cp_rise == pytest.approx(2 / 3, abs=1e-4)                 # y_m - (y_s - K) = K
    p2 = gc.phase_two_inversion()
    assert p2.dtheta_before > 0 > p2.dtheta_after and abs(p2.dtheta_knot) < 1e-9
    assert p2.max_dtheta_phase2 <= 1e-9 and p2.rotation == pytest.approx(-270.0, abs=1e-6)
    assert gc.swing_up_min_rho()[0] > 5.0


def test_knot_jump_is_the_jump_of_the_fourth_derivative():
    k = gc.knot_torque_jump()
    assert k.dflat < 1e-9
    assert np.abs(k.jump).min() > 100.0
    assert k.mismatch < 1e-5
    plan, arm = gc.case("swing")
    tau0, G = gc.torque_map_in_v(arm, plan, k.t)
    v_left = plan.phase_flat(0, [k.t])[0, 4]
    np.testing.assert_allclose(tau0 + G @ v_left, k.tau_left, atol=1e-5)   # the left limit
    p2 = gc.phase_two_inversion()
    rho_m = plan.xi[1]                                                      # theta_m = 0
    assert p2.ddtheta_right - p2.ddtheta_left == pytest.approx(k.dv[1] / rho_m, rel=1e-6)


def test_bad_case_name():
    with pytest.raises(ValueError, match="case must be one of"):
        gc.case("medium")


def test_closed_loop_keeps_the_cp_level_while_it_travels():
    dev, travel, status = gc.closed_loop_cp_height("fast")
    c = gc.CASES["fast"]
    assert status == "completed" and dev < 1e-6
    assert travel == pytest.approx(c.states[1][0] - c.states[0][0], abs=1e-6)


def test_phase_two_travel_adds_up_to_the_change_of_theta():
    plan, _ = gc.case("swing")
    cw, ccw = gc.phase_two_travel()
    th = plan.sample([plan.times[1], plan.T]).theta
    assert ccw - cw == pytest.approx(math.degrees(th[1] - th[0]), abs=1e-3)   # an independent route: end angles
    assert ccw < 1e-6


def test_torque_steps_at_the_start_scale_as_T_to_the_minus_4():
    """At rest, theta = 90 deg, xi = eta = 0: the torque beyond the static one is linear in v(0) ~ T^-4."""
    red = gc.torque_reduction()
    T_fast, T_slow = gc.CASES["fast"].T, gc.CASES["slow"].T
    for r in red.step_ratio:
        assert r == pytest.approx((T_slow / T_fast) ** 4, rel=1e-6)
    assert all(f <= d + 1e-9 for f, d in zip(red.interior_fast, red.dynamic_fast))
