"""Section 6: the counterexample searches, checked on tasks whose answer is known by hand."""

import math

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint.planning.resultant import acceleration_polynomials
from passive_last_joint.studies import conclusions as cs

K = 2 / 3
G = 9.81


def test_reversed_task_singular_for_equal_xi_regular_for_others():
    """theta_g = theta_s + pi, CP moved off the line: ydd(T/2) = -7/16 (xi_s n_s + xi_g n_g) = 0 for xi_s = xi_g."""
    s = plj.LinkState(0.0, 0.0, 0.3)
    cp_s = np.array([K * math.cos(0.3), K * math.sin(0.3)])
    cp_g = cp_s + np.array([0.5, 0.9])
    th = 0.3 + math.pi
    g = plj.LinkState(cp_g[0] - K * math.cos(th), cp_g[1] - K * math.sin(th), th)
    with pytest.raises(plj.SingularPlanError):
        plj.plan_transfer(s, g, 4.0, K=K, g0=0.0, xi=(-0.5, -0.5))
    xi, v = cs.best_single_phase(s, g, 4.0, K=K, g0=0.0)
    assert v > 0 and xi[0] != xi[1] and xi[0] * xi[1] > 0
    plj.plan_transfer(s, g, 4.0, K=K, g0=0.0, xi=xi)


def test_straight_line_has_no_regular_xi():
    s = plj.LinkState(0.0, 0.0, 0.4)
    g = plj.LinkState(1.2 * math.cos(0.4), 1.2 * math.sin(0.4), 0.4)
    assert cs.best_single_phase(s, g, 3.0, K=K, g0=0.0)[1] == 0.0


def test_zero_gravity_search_small():
    rows = cs.zero_gravity_search(n=2, seed=1)
    assert len(rows) == len(cs.LAST_LINKS) * len(cs.ZERO_GRAVITY_FAMILIES)
    for r in rows:
        if r.family == "straight line":
            assert r.regular == 0
        else:
            assert r.regular == r.planner_ok == r.n


def test_gravity_search_finds_single_phase_swing_ups():
    rows = cs.gravity_search(n=2, seed=1)
    swing = [r for r in rows if r.family == "down -> up (swing-up)"]
    assert all(r.regular == r.planner_ok == r.n for r in swing)


def test_single_phase_swing_up_by_hand():
    """ydd1 = D1 p / T^2 vanishes at 0, 1/2, 1; there ydd2 + g0 = g0, 35/4 + g0, -20 + g0 (by hand)."""
    c = cs.single_phase_swing_up()
    assert c.gcd_degree == 0 and c.roots_in_interval == 0
    assert c.rho_ends == pytest.approx((-G, -20 + G))
    plan = plj.plan_transfer(plj.LinkState(*c.start[:3]), plj.LinkState(*c.goal[:3]), c.T, K=K, g0=G, xi=c.xi)
    w1, w2 = acceleration_polynomials(plan)
    lam = np.array([0.0, 0.5, 1.0])
    assert np.polynomial.polynomial.polyval(lam, w1) == pytest.approx([0, 0, 0], abs=1e-9)
    assert np.polynomial.polynomial.polyval(lam, w2) == pytest.approx([G, 35 / 4 + G, -20 + G], rel=1e-9)
    assert c.theta_range[1] == pytest.approx(90.0, abs=1e-6) and c.theta_range[0] < -90.0
    assert c.open_loop_status == "completed" and c.goal_error < 1e-6


def test_half_turn_in_place_is_singular_for_every_xi():
    """D = 0, theta_g = theta_s + pi: every term of ydd is parallel to the link, from xi_s n to -xi_g n."""
    s = plj.LinkState(0.0, 0.0, 0.5)
    cp = np.array([K * math.cos(0.5), K * math.sin(0.5)])
    th = 0.5 + math.pi
    g = plj.LinkState(cp[0] - K * math.cos(th), cp[1] - K * math.sin(th), th)
    assert cs.best_single_phase(s, g, 2.0, K=K, g0=0.0)[1] == 0.0


def test_swing_up_cost_against_the_singular_single_phase_and_the_two_phase_plan():
    k = cs.swing_up_cost()
    # lambda0 is where the single phase with x_g = x_s meets rho = 0 (claim swingup-1phase: t = 1.398 s of 1.6 s)
    x_same = plj.plan_transfer(plj.LinkState(0.75, 1.0, -math.pi / 2), plj.LinkState(0.75, 1.0, math.pi / 2), 1.6,
                               K=2 / 3, g0=9.81, xi=(0.0, -20.0), check=False)
    assert k.lambda0 == pytest.approx(x_same.min_abs_rho()[1] / 1.6, abs=1e-6)
    # min |rho| is linear in |x_g - x_s| near 0, and symmetric in its sign (ydd1 = p d / T^2 enters squared)
    small = [i for i, d in enumerate(k.offsets) if abs(d) == min(abs(v) for v in k.offsets)]
    assert len(small) == 2
    for i in small:
        assert k.paper_xi_min_rho[i] == pytest.approx(k.predicted_slope * abs(k.offsets[i]), rel=1e-3)
    # the two-phase plan's largest torque is tau1 at its end (the Errata), the same as the study's own trajectory
    assert k.two_phase_t[0] == pytest.approx(1.6)
    assert all(n > 0 for n in k.n_regular) and min(k.best_peak) > k.two_phase_peak[0]
