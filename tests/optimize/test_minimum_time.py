"""Minimum-time transfers (issue 22): feasibility on a dense grid, the error paths, a brute-force search over T,
the gap bound, the bound on rho at a state, and the OCP's dynamics against the arm's.

Independent routes: the plan's public sampling (theta unwrapped) with ``Arm3R.nominal_torques`` on dense
grids, fresh plans from ``plan_transfer`` on a scan of durations, random torques in the box, and the
CasADi transcription against the lambdified SymPy model.
"""

import math

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint import optimize as O, paper
from passive_last_joint.optimize import minimum_time as MT
from passive_last_joint.optimize.feasibility import torques_from_flat

ZG, FAST = paper.ZERO_GRAVITY, paper.INVERTED_FAST


def _dense_ratio(arm, plan, L, n=20001):
    t = np.linspace(0.0, plan.T, n)
    tau = arm.nominal_torques(plan, t)
    return float(np.max(np.abs(tau).max(axis=0) / np.asarray(L)))


@pytest.fixture(scope="module")
def zero():
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    m = O.plan_metrics(plan, arm)
    L, margin = m.peak_tau, 0.5 * m.min_abs_rho[0]
    r = O.minimum_time_transfer(arm, plan.states[0], plan.states[1], times=plan.times, xi=plan.xi, eta=plan.eta,
                                torque_limit=L, rho_margin=margin, maxiter=30)
    return plan, arm, L, margin, r


def test_septic_is_feasible_on_a_dense_grid_and_faster_than_time_scaling(zero):
    plan, arm, L, margin, r = zero
    assert _dense_ratio(arm, r.plan, L) <= 1.0
    assert r.plan.min_abs_rho()[0] >= margin
    assert np.all(np.array(r.torque_bound) <= np.array(L))
    base = O.time_scaled_minimum(arm, plan, L, margin)
    assert r.T < 0.8 * base.T
    # the plan is tight: 1 % shorter (exact time scaling) breaks a limit
    shorter = MT.rescale(r.plan, 0.99 * r.T)
    assert _dense_ratio(arm, shorter, L) > 1.0


def test_zero_gravity_time_scaling_is_exact(zero):
    plan, arm, L, _, _ = zero
    t = np.linspace(0.0, 1.0, 501)
    tau1 = arm.nominal_torques(plan, t * plan.T)
    q = MT.rescale(plan, 2.5 * plan.T)
    tau2 = arm.nominal_torques(q, t * q.T)
    assert np.allclose(tau2 * 2.5**2, tau1, rtol=1e-9, atol=1e-9 * np.abs(tau1).max())


def _brute_force_T(arm, plan, L, margin, Ts):
    """Shortest T of the scan at which a fresh plan_transfer of the same states and xi, eta meets the limits on a
    dense grid and the margin exactly."""
    for T in Ts:
        try:
            p = plj.plan_transfer(*plan.states, T, K=plan.K, g0=plan.g0, xi=plan.xi, eta=plan.eta)
        except plj.SingularPlanError:
            continue
        if p.min_abs_rho()[0] >= margin and _dense_ratio(arm, p, L, 4001) <= 1.0:
            return T
    return None


def test_time_scaled_septic_under_gravity_agrees_with_a_brute_force_search_over_T():
    plan, arm = paper.case_plan(FAST), paper.case_arm(FAST)
    L = (0.7 * 729.46, 0.7 * 106.43)
    r = O.time_scaled_minimum(arm, plan, L, 4.9)
    Ts = np.arange(0.5, 3.0, 0.002)
    brute = _brute_force_T(arm, plan, L, 4.9, Ts)
    assert brute is not None
    assert abs(r.T - brute) / brute < 0.01
    assert r.T >= brute - 0.002 - 1e-9          # ours is verified with a bound: never shorter than the scan


def test_zero_gravity_closed_form_agrees_with_a_brute_force_search_over_T(zero):
    plan, arm, L, margin, _ = zero
    L2 = (0.5 * L[0], 0.5 * L[1])
    r = O.time_scaled_minimum(arm, plan, L2, margin * 0.1)
    Ts = np.arange(10.0, 20.0, 0.01)
    scans = []
    for T in Ts:
        p = MT.rescale(plan, T)
        if _dense_ratio(arm, p, L2, 4001) <= 1.0:
            scans.append(T)
            break
    assert scans and abs(r.T - scans[0]) / scans[0] < 0.01
    assert abs(r.T - plan.T * math.sqrt(2.0)) / r.T < 1e-3


def test_optimised_septic_agrees_with_a_brute_force_search_over_T(zero):
    """From a near-optimal shape (zero gravity: xi T^2, eta T^3 at the knots from a coarse-to-fine grid search over
    shapes, 4.857 s) the optimiser's T* is within 1 % of a brute-force scan over T of fresh plan_transfer plans of
    that shape (dense grid, exact rho): it neither stops short of the limits nor steps past them."""
    plan, arm, L, margin, _ = zero
    xi, eta = np.array([-2.96, -35.2]), np.array([-44.4, -337.0])          # at T = 1
    r = O.minimum_time_transfer(arm, plan.states[0], plan.states[1], times=(0.0, 1.0), xi=xi, eta=eta,
                                torque_limit=L, rho_margin=margin)
    Ts = np.arange(4.5, 5.5, 0.002)
    brute = None
    for T in Ts:
        p = plj.plan_transfer(*plan.states, T, K=plan.K, g0=0.0, xi=xi / T**2, eta=eta / T**3)
        if p.min_abs_rho()[0] >= margin and _dense_ratio(arm, p, L, 4001) <= 1.0:
            brute = T
            break
    assert brute is not None
    assert abs(r.T - brute) / brute < 0.01


def test_multi_start_septic_is_no_slower_than_the_single_start_and_mains():
    """Zero gravity: the nine starts of the septic end at least as short as the paper's shape alone, and no longer
    than main's septic optimiser (forward differences on whole plans, another route: 5.3026 s)."""
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    m = O.plan_metrics(plan, arm)
    L, margin = m.peak_tau, 0.5 * m.min_abs_rho[0]
    kw = dict(times=plan.times, xi=plan.xi, eta=plan.eta, torque_limit=L, rho_margin=margin)
    one = O.minimum_time_transfer(arm, plan.states[0], plan.states[1], **kw)
    many = O.minimum_time_transfer(arm, plan.states[0], plan.states[1], starts=1 + len(MT.START_ETA), **kw)
    assert many.T <= one.T
    assert many.T <= 5.3026
    assert _dense_ratio(arm, many.plan, L) <= 1.0 and many.plan.min_abs_rho()[0] >= margin


def test_gap_bound_covers_the_gaps():
    for case in (ZG, FAST, paper.SWING_UP):
        plan, arm = paper.case_plan(case), paper.case_arm(case)
        t = np.linspace(0.0, plan.T, 40001)
        dense = np.abs(arm.nominal_torques(plan, t)).max(axis=0)
        for n in (101, 501):
            peak, bound, _ = MT.torque_bound(arm, plan, n_check=n)
            assert np.all(bound >= dense), (case.name, n, bound, dense)
            assert np.all(peak <= dense * (1 + 1e-12))
    # a grid that does not resolve tau'' (41 points on the 10 s zero-gravity plan, whose link spins) is not covered
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    assert MT.torque_bound(arm, plan, n_check=41)[1][0] < 78.99


def test_rest_rho_bound_is_the_largest_rho_of_the_torque_box():
    arm = paper.case_arm(FAST)
    s = plj.LinkState(0.75, 1.0, math.pi / 2)
    L = np.array([300.0, 80.0])
    bound = MT.rest_rho_bound(arm, s, L)
    rng = np.random.default_rng(1)
    q = arm.inverse_kinematics(s.x, s.y, s.theta)
    values = []
    for tau in rng.uniform(-1, 1, (400, 2)) * L:
        ddq = arm.forward_dynamics(q, np.zeros(3), tau)
        # the CP acceleration by finite differences of the CP position along q + ddq h^2 / 2
        h = 1e-4
        cp = lambda qq: np.array([*arm.joint_points(qq)[2]]) + arm.K * np.array(  # noqa: E731
            [math.cos(qq.sum()), math.sin(qq.sum())])
        acc = (cp(q + 0.5 * ddq * h * h) - cp(q)) * 2 / h**2
        values.append(math.cos(s.theta) * acc[0] + math.sin(s.theta) * (acc[1] + arm.g0))
    assert max(abs(v) for v in values) <= bound * (1 + 1e-4)
    assert max(abs(v) for v in values) > 0.8 * bound


@pytest.mark.parametrize("limit", [math.inf, math.nan, -1.0, 0.0, "x"])
def test_bad_torque_limit(limit):
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    with pytest.raises(ValueError, match="torque_limit") as err:
        O.minimum_time_transfer(arm, *plan.states, xi=plan.xi, torque_limit=limit, rho_margin=0.01)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("margin", [math.inf, math.nan, -1.0, 0.0])
def test_bad_margin(margin):
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    with pytest.raises(ValueError, match="rho_margin"):
        O.minimum_time_transfer(arm, *plan.states, xi=plan.xi, torque_limit=50.0, rho_margin=margin)


def test_limit_below_the_static_torque():
    plan, arm = paper.case_plan(FAST), paper.case_arm(FAST)
    with pytest.raises(ValueError, match="static torque") as err:
        O.minimum_time_transfer(arm, *plan.states, xi=plan.xi, torque_limit=(500.0, 40.0), rho_margin=1.0)
    msg = str(err.value)
    assert "\n" not in msg and "50.33" in msg


def test_margin_above_what_any_plan_can_have():
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    bound = min(MT.rest_rho_bound(arm, s, (79.0, 18.1)) for s in plan.states)
    with pytest.raises(ValueError, match="above what any plan can have"):
        O.minimum_time_transfer(arm, *plan.states, xi=plan.xi, torque_limit=(79.0, 18.1), rho_margin=1.01 * bound)


def test_bad_starts():
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    for starts in (0, 1.5, 2 + len(MT.START_ETA)):
        with pytest.raises(ValueError, match="starts"):
            O.minimum_time_transfer(arm, *plan.states, xi=plan.xi, torque_limit=50.0, rho_margin=0.01, starts=starts)


@pytest.mark.parametrize("headroom", [math.nan, -0.1, 1.0, "x"])
def test_bad_headroom(headroom):
    plan, arm = paper.case_plan(ZG), paper.case_arm(ZG)
    with pytest.raises(ValueError, match="headroom") as err:
        O.minimum_time_transfer(arm, *plan.states, xi=plan.xi, torque_limit=50.0, rho_margin=0.01, headroom=headroom)
    assert "\n" not in str(err.value)


def test_headroom_is_left_to_the_feedback(zero):
    """A plan with headroom h keeps |tau| <= (1 - h) L on a dense grid (it is refused at L (1 - h) without it); the
    time-scaled zero-gravity minimum lengthens by exactly 1 / sqrt(1 - h) (torques scale as 1 / T^2)."""
    plan, arm, L, margin, _ = zero
    h = 0.2
    a = O.time_scaled_minimum(arm, plan, L, 0.1 * margin)
    b = O.time_scaled_minimum(arm, plan, L, 0.1 * margin, headroom=h)
    assert b.headroom == h and b.torque_limit == tuple(L)
    assert abs(b.T / a.T - 1 / math.sqrt(1 - h)) < 1e-6
    assert _dense_ratio(arm, b.plan, (1 - h) * np.asarray(L)) <= 1.0
    assert _dense_ratio(arm, a.plan, (1 - h) * np.asarray(L)) > 1.0
    r = O.minimum_time_transfer(arm, plan.states[0], plan.states[1], times=plan.times, xi=plan.xi, eta=plan.eta,
                                torque_limit=L, rho_margin=margin, headroom=h, maxiter=30)
    assert np.all(np.array(r.torque_bound) <= (1 - h) * np.asarray(L))
    assert _dense_ratio(arm, r.plan, (1 - h) * np.asarray(L)) <= 1.0


def test_verify_refuses_a_plan_over_the_limit(zero):
    plan, arm, L, margin, r = zero
    ok, *_ , why = MT.verify(arm, MT.rescale(r.plan, 0.98 * r.T), L, margin)
    assert not ok and "torque bound" in why


def test_ocp_dynamics_agree_with_the_arm():
    pytest.importorskip("casadi")
    from passive_last_joint.optimize.ocp import arm_dynamics
    rng = np.random.default_rng(3)
    for case in (ZG, FAST, paper.SWING_UP):
        arm = paper.case_arm(case)
        f, cp, acc = arm_dynamics(arm)
        for _ in range(5):
            q, dq, tau = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3), rng.uniform(-50, 50, 2)
            mine = np.asarray(acc(np.concatenate([q, dq]), tau)).ravel()
            assert np.allclose(mine, arm.forward_dynamics(q, dq, tau), rtol=1e-10, atol=1e-10)
            x, y, th = arm.forward_kinematics(q)
            assert np.allclose(np.asarray(cp(q)).ravel(), [x + arm.K * math.cos(th), y + arm.K * math.sin(th)])


def _program(case, knots):
    from passive_last_joint.optimize.flat_program import FlatProgram
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    refined, new = MT._refine(plan, knots)
    fixed = [k for k in range(len(refined.states)) if k not in new]
    sign0 = math.copysign(1.0, plan.xi[0] + plan.g0 * math.sin(plan.states[0].theta))
    m = O.plan_metrics(plan, arm)
    return refined, FlatProgram(arm, refined, fixed, True, m.peak_tau, 0.5 * m.min_abs_rho[0], 0.01, sign0, 21)


@pytest.mark.parametrize("case", [ZG, paper.SWING_UP])
def test_flat_program_reproduces_the_plan_and_its_torques(case):
    """The program's flat output on its grid is the plan's (Plan.phase_flat), its torques Arm3R.nominal_torques of the
    plan it builds (the public route, theta unwrapped)."""
    refined, prog = _program(case, 2)
    z = prog.z0
    flat, _ = prog.flat(z)
    p = prog.plan(z)
    tau, _ = torques_from_flat(paper.case_arm(case), flat, prog.sign0)
    for i in range(prog.P):
        sl = slice(prog.offsets[i], prog.offsets[i + 1])
        t = np.clip(p.times[i] + prog.lams[i] * (p.times[i + 1] - p.times[i]), p.times[i], p.times[i + 1])
        ref = p.phase_flat(i, t, 4)
        assert np.allclose(flat[sl], ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
        inner = slice(1, -1)              # the knots themselves belong to the next phase in Plan.sample
        tau_ref = paper.case_arm(case).nominal_torques(p, t[inner])
        assert np.allclose(tau[sl][inner], tau_ref, rtol=1e-8, atol=1e-8 * np.abs(tau_ref).max())


def test_flat_program_jacobian_agrees_with_central_differences():
    _, prog = _program(paper.SWING_UP, 1)
    z = prog.z0
    g, J = prog.constraints(z, prog.L, jac=True)
    for i in range(z.size):
        h = 1e-6 * max(1.0, abs(z[i]))
        up, dn = z.copy(), z.copy()
        up[i] += h
        dn[i] -= h
        col = (prog.constraints(up, prog.L) - prog.constraints(dn, prog.L)) / (2 * h)
        assert np.allclose(J[:, i], col, rtol=1e-3, atol=1e-3 * max(1.0, np.abs(col).max())), i
