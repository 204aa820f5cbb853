"""Tests of passive_last_joint.robots: the arm abstraction, the generic planar chain, tracking on any arm.

Expected values come from independent sources: Arm3R (derived with
``LagrangesMethod``) for the generic "RRR" chain (Hessian of the kinetic energy
and Christoffel symbols), the PPR gantry's Lagrangian written by hand, a
recursive Newton-Euler for revolute chains written here in NumPy, finite
differences, and the fused closed loop of ``simulate_tracking``.
"""

import math

import numpy as np
import pytest

from passive_last_joint import paper, robots as R
from passive_last_joint.claims import robots as claims_robots
from passive_last_joint.derivation.chain import derive_chain_model
from passive_last_joint.robots import Arm3R
from passive_last_joint.simulation import simulate_tracking_arm
from passive_last_joint.studies import other_robots as OR
from passive_last_joint.planning import LinkState, plan_transfer

RNG = np.random.default_rng(20020502)


# ---------------------------------------------------------------------------
# Independent references
# ---------------------------------------------------------------------------

def gantry_by_hand(arm, q, dq):
    """M, c, g of the PPR gantry from its Lagrangian, written by hand (one state).

    T = (m1 + m2 + m3) dx^2 / 2 + (m2 + m3) dy^2 / 2 + m3 d (-s dx + c dy) dth + (I3 + m3 d^2) dth^2 / 2,
    V = (m2 + m3) g0 y + m3 g0 d s  (the bridge moves along x only: its height is constant).
    """
    m1, m2, m3 = arm.masses
    l3 = arm.lengths[2]
    d, inertia = l3 / 2, m3 * l3**2 / 12
    _, _, th = q
    s, c = math.sin(th), math.cos(th)
    M = np.array([[m1 + m2 + m3, 0.0, -m3 * d * s], [0.0, m2 + m3, m3 * d * c],
                  [-m3 * d * s, m3 * d * c, inertia + m3 * d * d]])
    cor = np.array([-m3 * d * c * dq[2] ** 2, -m3 * d * s * dq[2] ** 2, 0.0])
    grav = np.array([0.0, (m2 + m3) * arm.g0, m3 * d * arm.g0 * c])
    return M, cor, grav


def newton_euler_revolute(lengths, masses, g0, q, dq, ddq):
    """Recursive Newton-Euler for a planar chain of revolute thin rods (one state, any length)."""
    n = len(lengths)
    phi, om, al = np.cumsum(q), np.cumsum(dq), np.cumsum(ddq)
    e = [np.array([math.cos(p), math.sin(p)]) for p in phi]
    nn = [np.array([-math.sin(p), math.cos(p)]) for p in phi]
    a_joint = np.array([0.0, g0])            # gravity as an upward base acceleration
    a_com = []
    for i in range(n):
        a_com.append(a_joint + al[i] * lengths[i] / 2 * nn[i] - om[i] ** 2 * lengths[i] / 2 * e[i])
        a_joint = a_joint + al[i] * lengths[i] * nn[i] - om[i] ** 2 * lengths[i] * e[i]

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    f_next, tau_next, tau = np.zeros(2), 0.0, np.zeros(n)
    for i in reversed(range(n)):
        inertia = masses[i] * lengths[i] ** 2 / 12
        f = masses[i] * a_com[i] + f_next
        tau[i] = (tau_next + cross(lengths[i] * e[i], f_next) + cross(lengths[i] / 2 * e[i], masses[i] * a_com[i])
                  + inertia * al[i])
        f_next, tau_next = f, tau[i]
    return tau


def states(n, count=6):
    q = RNG.uniform(-math.pi, math.pi, (count, n))
    return q, RNG.normal(size=(count, n)), RNG.normal(size=(count, n))


ARM3R = [Arm3R(g0=9.81), Arm3R(lengths=(1.2, 0.8, 0.6), masses=(2.0, 3.0, 0.7), g0=4.2, elbow="down")]


# ---------------------------------------------------------------------------
# The generic chain "RRR" is Arm3R
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("arm", ARM3R)
def test_rrr_chain_reproduces_arm3r(arm):
    ch = R.PlanarChain.from_arm3r(arm)
    q, dq, ddq = states(3)
    for a, b in [(ch.mass_matrix(q), arm.mass_matrix(q)), (ch.coriolis(q, dq), arm.coriolis(q, dq)),
                 (ch.gravity(q), arm.gravity(q)), (ch.jacobian(q), arm.jacobian(q)),
                 (ch.jdot_dq(q, dq), arm.jdot_dq(q, dq)), (ch.energy(q, dq), arm.energy(q, dq)),
                 (np.array(ch.forward_kinematics(q)), np.array(arm.forward_kinematics(q))),
                 (ch.inverse_dynamics(q, dq, ddq), arm.inverse_dynamics(q, dq, ddq))]:
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10)
    x, y, th = RNG.uniform(0.4, 1.5, 5), RNG.uniform(0.4, 1.5, 5), RNG.uniform(-3, 3, 5)
    np.testing.assert_allclose(ch.inverse_kinematics(x, y, th), arm.inverse_kinematics(x, y, th), atol=1e-12)


def test_rrr_chain_model_is_arm3r_model_symbolically():
    """The two derivations (Hessian + Christoffel vs LagrangesMethod) agree exactly."""
    import sympy as sp
    from passive_last_joint.derivation.arm3r import derive_arm_model

    a, m = derive_arm_model(), derive_chain_model("RRR")
    sub = dict(zip((*m.q, *m.dq, *m.lengths, *m.masses, m.g0), (*a.q, *a.dq, *a.lengths, *a.masses, a.g0)))
    for ours, theirs in ((m.M, a.M), (m.c, a.c), (m.g, a.g)):
        assert (ours.xreplace(sub) - theirs).applyfunc(sp.expand) == sp.zeros(*theirs.shape)


@pytest.mark.parametrize("case", [paper.ZERO_GRAVITY, paper.INVERTED_SLOW])
def test_rrr_chain_nominal_torques_equal_arm3r(case):
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    ch = R.PlanarChain.from_arm3r(arm)
    t = np.linspace(0, plan.T, 201)
    ref = arm.nominal_torques(plan, t)
    np.testing.assert_allclose(ch.nominal_torques(plan, t), ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    np.testing.assert_allclose(ch.joint_trajectory(plan, t)[0], arm.joint_trajectory(plan, t)[0], atol=1e-12)


def test_arm3r_is_a_passive_last_joint_arm():
    arm = Arm3R(g0=9.81)
    assert isinstance(arm, R.PassiveLastJointArm) and arm.n_joints == 3 and arm.n_active == 2
    plan = paper.case_plan(paper.INVERTED_SLOW)
    t = np.linspace(0, plan.T, 51)
    # the generic routes of the base class on Arm3R
    np.testing.assert_allclose(arm.nominal_torques_joint_space(plan, t), arm.nominal_torques(plan, t), atol=1e-9)
    assert np.abs(arm.passive_torque(plan, t)).max() < 1e-9
    q, dq, _ = arm.joint_trajectory(plan, t)
    a = np.stack([plan.sample(t).ddx, plan.sample(t).ddy], -1)
    generic = R.PassiveLastJointArm.torques_from_forces(arm, q, R.PassiveLastJointArm.pfl_forces(arm, q, dq, a))
    np.testing.assert_allclose(generic, arm.nominal_torques(plan, t), atol=1e-9)


# ---------------------------------------------------------------------------
# The gantry and the 4R against hand / Newton-Euler references
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("g0", [0.0, 9.81])
def test_gantry_matches_hand_lagrangian(g0):
    arm = R.gantry(masses=(7.0, 3.0, 1.3), l3=0.9, g0=g0)
    q, dq, _ = states(3)
    for qk, dqk in zip(q, dq):
        M, c, g = gantry_by_hand(arm, qk, dqk)
        np.testing.assert_allclose(arm.mass_matrix(qk), M, atol=1e-12)
        np.testing.assert_allclose(arm.coriolis(qk, dqk), c, atol=1e-12)
        np.testing.assert_allclose(arm.gravity(qk), g, atol=1e-12)
        x, y, th = arm.forward_kinematics(qk)
        assert (float(x), float(y), float(th)) == pytest.approx(tuple(qk), abs=1e-15)
    assert arm.K == pytest.approx(0.6)


@pytest.mark.parametrize("g0", [0.0, 9.81])
def test_4r_matches_newton_euler(g0):
    arm = R.arm_4r(lengths=(0.7, 1.1, 0.9, 0.8), masses=(3.0, 2.0, 1.5, 0.6), g0=g0)
    q, dq, ddq = states(4)
    for k in range(len(q)):
        ref = newton_euler_revolute(arm.lengths, arm.masses, g0, q[k], dq[k], ddq[k])
        np.testing.assert_allclose(arm.inverse_dynamics(q[k], dq[k], ddq[k]), ref, atol=1e-11)


def test_forward_dynamics_inverts_inverse_dynamics():
    for arm in (R.gantry(g0=9.81), R.arm_4r(g0=9.81)):
        q, dq, ddq = states(arm.n_joints)
        tau = arm.inverse_dynamics(q, dq, ddq)
        np.testing.assert_allclose(arm.forward_dynamics(q, dq, tau), ddq, atol=1e-10)


def test_task_jacobian_and_jdot_by_finite_differences():
    arm = R.arm_4r(g0=9.81)
    q, dq, _ = states(4, 1)
    q, dq = q[0], dq[0]
    h = 1e-6

    def task(qq):
        x, y, th = arm.forward_kinematics(qq)
        return np.array([qq[0], float(x), float(y), float(th)])

    J_fd = np.array([(task(q + h * e) - task(q - h * e)) / (2 * h) for e in np.eye(4)]).T
    np.testing.assert_allclose(arm.task_jacobian(q), J_fd, atol=1e-8)
    Jdot_fd = (arm.task_jacobian(q + h * dq) - arm.task_jacobian(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(arm.jdot_dq(q, dq), Jdot_fd @ dq, atol=1e-7)


# ---------------------------------------------------------------------------
# Kinematics
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("elbow", ["up", "down"])
def test_fk_of_ik_round_trip(elbow):
    arm = R.arm_4r(g0=9.81, elbow=elbow)
    x, y, th = RNG.uniform(0.5, 1.8, 20), RNG.uniform(0.3, 1.5, 20), RNG.uniform(-6, 6, 20)
    qr = RNG.uniform(-0.5, 0.5, (20, 1))
    q = arm.inverse_kinematics(x, y, th, redundant=qr)
    np.testing.assert_allclose(np.array(arm.forward_kinematics(q)), np.array([x, y, th]), atol=1e-12)
    np.testing.assert_array_equal(q[:, 0], qr[:, 0])
    assert np.all(q[:, 2] < 0) if elbow == "up" else np.all(q[:, 2] > 0)
    g = R.gantry()
    qg = g.inverse_kinematics(x, y, th)
    np.testing.assert_allclose(qg, np.stack([x, y, th], -1), atol=1e-15)
    # a tilted PP pair
    skew = R.PlanarChain("PPR", lengths=(0.0, 0.0, 1.0), masses=(1.0, 1.0, 1.0), directions=(0.3, 1.4, 0.0))
    np.testing.assert_allclose(np.array(skew.forward_kinematics(skew.inverse_kinematics(x, y, th))),
                               np.array([x, y, th]), atol=1e-12)


def test_joint_motion_inverts_task_motion():
    arm = R.arm_4r(g0=9.81)
    red = (np.array([0.2]), np.array([0.3]), np.array([-0.4]))
    q, dq, ddq = arm.joint_motion(1.2, 0.8, 1.0, 0.1, -0.2, 0.5, 0.3, 0.4, -0.6, redundant=red)
    acc = arm.task_jacobian(q) @ ddq + arm.jdot_dq(q, dq)
    np.testing.assert_allclose(arm.task_jacobian(q) @ dq, [0.3, 0.1, -0.2, 0.5], atol=1e-12)
    np.testing.assert_allclose(acc, [-0.4, 0.3, 0.4, -0.6], atol=1e-12)


# ---------------------------------------------------------------------------
# Along plans: the paper's route (10) + (8) = inverse dynamics, passive torque ~0
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(OR.CASES))
def test_cases_nominal_torques_and_passive_torque(name):
    run = OR.nominal(name)
    scale = np.abs(run.tau).max()
    assert run.route_difference < 1e-10 * scale
    assert run.max_passive < 1e-9
    plan, arm = OR.case(name)
    # the motion is the plan's: forward kinematics of the joint motion
    x, y, th = arm.forward_kinematics(run.q)
    np.testing.assert_allclose(np.stack([x, y, th]), np.stack([run.sample.x, run.sample.y, run.sample.theta]),
                               atol=1e-10)


def test_4r_redundant_joint_follows_its_own_trajectory():
    plan, arm = OR.case("4r")
    run = OR.nominal("4r")
    q1, dq1, ddq1 = (v[:, 0] for v in arm.redundant_reference(run.t))
    np.testing.assert_allclose(run.q[:, 0], q1, atol=1e-14)
    np.testing.assert_allclose(run.dq[:, 0], dq1, atol=1e-12)
    np.testing.assert_allclose(run.ddq[:, 0], ddq1, atol=1e-10)
    assert q1[0] == 0.0 and q1[-1] == pytest.approx(math.radians(OR.Q1_GOAL_DEG), abs=1e-15)


def test_rest_to_rest_derivatives():
    traj = R.RestToRest((0.1, -0.2), (0.5, 0.4), 3.0)
    t = np.linspace(0.01, 2.99, 40)
    h = 1e-5
    q, dq, ddq = traj(t)
    np.testing.assert_allclose(dq, (traj(t + h)[0] - traj(t - h)[0]) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(ddq, (traj(t + h)[1] - traj(t - h)[1]) / (2 * h), atol=1e-7)
    ends = traj([0.0, 3.0, 4.0])
    np.testing.assert_allclose(ends[0], [[0.1, -0.2], [0.5, 0.4], [0.5, 0.4]], atol=1e-15)
    assert np.abs(ends[1]).max() == 0 and np.abs(ends[2]).max() == 0


def test_same_plan_different_arms():
    """Only K and g0 matter to the plan: one plan drives the gantry, the 3R and the 4R (zero gravity)."""
    plan = paper.case_plan(paper.ZERO_GRAVITY)
    t = np.linspace(0, plan.T, 101)
    for arm in (R.gantry(), R.PlanarChain.from_arm3r(paper.case_arm(paper.ZERO_GRAVITY)), R.arm_4r()):
        assert np.abs(arm.passive_torque(plan, t)).max() < 1e-9


def test_g0_tilted():
    assert R.g0_tilted(90, degrees=True) == 0.0
    assert R.g0_tilted(math.pi / 2) == 0.0
    assert R.g0_tilted(60, degrees=True) == 4.905
    assert R.g0_tilted(0.0) == 9.81
    assert R.g0_tilted(45, degrees=True) == pytest.approx(9.81 / math.sqrt(2), rel=1e-15)


# ---------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, words", [
    (dict(types="RRP"), "passive"),
    (dict(types="RR", lengths=(1, 1), masses=(1, 1)), "at least 3"),
    (dict(types="RXR"), "'R' or 'P'"),
    (dict(lengths=(1.0, 1.0)), "3 finite numbers"),
    (dict(lengths=(1.0, -1.0, 1.0)), "joint(s) [2]"),
    (dict(masses=(1.0, 0.0, 1.0)), "masses must be > 0"),
    (dict(g0=float("nan")), "g0"),
    (dict(elbow="left"), "elbow"),
    (dict(types="PPR", lengths=(0, 0, 1), directions=(0.0, math.pi, 0.0)), "parallel"),
    (dict(types="RRRR", lengths=(1, 1, 1, 1), masses=(1, 1, 1, 1), independent=(0.1, 0.2)), "1 finite"),
    (dict(types="RRRR", lengths=(1, 1, 1, 1), masses=(1, 1, 1, 1), independent=R.RestToRest((0, 0), (1, 1), 1)),
     "redundant"),
    (dict(independent=(0.1,)), "no redundant joint"),
])
def test_constructor_validation(kwargs, words):
    with pytest.raises(ValueError, match=None) as err:
        R.PlanarChain(**kwargs)
    assert words in str(err.value)


def test_other_bad_input():
    arm = R.arm_4r()
    with pytest.raises(ValueError, match="out of reach"):
        arm.inverse_kinematics(5.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="shape"):
        arm.mass_matrix([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="'RR' or 'PP'"):
        R.PlanarChain("RPR", lengths=(1, 0, 1), masses=(1, 1, 1)).inverse_kinematics(1, 1, 0)
    with pytest.raises(ValueError, match="psi"):
        R.g0_tilted(120, degrees=True)
    with pytest.raises(ValueError, match="RestToRest.T"):
        R.RestToRest((0,), (1,), 0.0)
    with pytest.raises(ValueError, match="kinematic singularity"):
        arm.joint_motion(0.5 + 3.0, 0.0, 0.0, redundant=(np.zeros(1), np.zeros(1), np.zeros(1)))
    plan = paper.case_plan(paper.ZERO_GRAVITY)
    with pytest.raises(ValueError, match="plan.g0"):
        R.gantry(g0=9.81).nominal_torques(plan, [0.0])
    g = R.gantry()
    with pytest.raises(ValueError, match="q0 must have 3"):
        simulate_tracking_arm(g, plan, [0.5, 1.0], xi0=-0.1)
    with pytest.raises(ValueError, match="singular"):
        simulate_tracking_arm(g, plan, [0.5, 1.0, 0.0], xi0=0.0)
    with pytest.raises(ValueError, match="PassiveLastJointArm"):
        simulate_tracking_arm(object(), plan, [0.5, 1.0, 0.0], xi0=-0.1)


# ---------------------------------------------------------------------------
# Closed loop
# ---------------------------------------------------------------------------

def test_generic_tracking_equals_simulate_tracking_on_arm3r():
    from passive_last_joint.simulation import simulate_tracking

    case = paper.INVERTED_FAST
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    q0 = arm.inverse_kinematics(0.75, 0.97, math.radians(93.0))
    t = np.linspace(0, plan.T, 51)
    ref = simulate_tracking(arm, plan, q0, xi0=0.0, t_eval=t)
    for model in (R.PlanarChain.from_arm3r(arm), arm):        # the chain, and Arm3R through the base class
        res = simulate_tracking_arm(model, plan, q0, xi0=0.0, t_eval=t)
        assert res.status == ref.status == "completed"
        np.testing.assert_allclose(res.q, ref.q, atol=1e-7)
        np.testing.assert_allclose(res.cp_error, ref.cp_error, atol=1e-7)
        np.testing.assert_allclose(res.tau, ref.tau, atol=1e-6 * np.abs(ref.tau).max())
        np.testing.assert_allclose(res.xi, ref.xi, atol=1e-7)


@pytest.mark.parametrize("name", sorted(OR.CASES))
def test_tracking_follows_the_linear_error_dynamics(name):
    run = OR.tracking(name)
    assert run.result.status == "completed"
    assert run.initial_error > 0.05
    assert run.prediction_gap < 1e-6
    if name == "4r":
        assert run.joint_prediction_gap < 1e-6
        assert abs(run.result.extra["joint_error"][0, 0]) == pytest.approx(math.radians(OR.Q1_START_ERROR_DEG))


def test_tracking_plant_and_torque_limit_plumbing():
    """A separate plant object with the model's parameters changes nothing; a limit clips and is recorded."""
    plan = plan_transfer(LinkState(0.5, 1.0, 0.0), LinkState(0.8, 1.2, 0.3), 3.0, K=2 / 3, g0=0.0, xi=(-0.5, -0.5))
    model, t = R.gantry(), np.linspace(0, 3, 31)
    q0 = [0.5, 0.98, 0.05]
    ref = simulate_tracking_arm(model, plan, q0, xi0=-0.5, t_eval=t)
    same = simulate_tracking_arm(model, plan, q0, xi0=-0.5, t_eval=t, plant=R.gantry(), torque_limit=1e4)
    assert ref.status == same.status == "completed"
    np.testing.assert_allclose(same.q, ref.q, atol=1e-12)
    assert not same.extra["saturated"].any()
    clipped = simulate_tracking_arm(model, plan, q0, xi0=-0.5, t_eval=t, torque_limit=(300.0, 100.0))
    assert clipped.extra["saturated"].any() and np.all(np.abs(clipped.tau) <= [300.0, 100.0])
    assert clipped.status in ("completed", "singular", "diverged", "stalled")


# ---------------------------------------------------------------------------
# Claims and figures
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("claim", claims_robots.CLAIMS, ids=lambda c: c.id)
def test_claims(claim):
    verdict, text = claim.judge(claim.measure())
    assert verdict == claim.expected, text


def test_robot_snapshots_draw_every_arm():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from passive_last_joint import plotting

    for name in sorted(OR.CASES):
        _, arm = OR.case(name)
        fig = plotting.robot_snapshots(arm, OR.nominal(name).q, n=5, cp=OR.nominal(name).sample.flat[:, 0])
        assert len(fig.axes[0].lines) > 5
        plt.close(fig)
    fig = plotting.robot_snapshots(Arm3R(), np.zeros((3, 3)), n=2)
    plt.close(fig)


def test_measurement_noise_is_plumbed():
    """Zero noise changes nothing, a bad noise shape is refused."""
    _, arm = OR.case("gantry")
    q0 = arm.inverse_kinematics(0.5, 1.0, 0.0)
    t = np.linspace(0, 2, 11)
    short = plan_transfer(LinkState(0.5, 1.0, 0.0), LinkState(0.6, 1.1, 0.2), 2.0, K=arm.K, g0=0.0, xi=(-0.5, -0.5))
    ref = simulate_tracking_arm(arm, short, q0, xi0=-0.5, t_eval=t)
    zero = simulate_tracking_arm(arm, short, q0, xi0=-0.5, t_eval=t, measurement_noise=lambda tt: np.zeros(6))
    np.testing.assert_allclose(zero.q, ref.q, atol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        simulate_tracking_arm(arm, short, q0, xi0=-0.5, measurement_noise=lambda tt: np.zeros(4))


def test_to_csv_with_a_4r_arm_labels_every_joint(tmp_path):
    """The CSV export names the columns after the arm's joints (4 joints, 3 active torques)."""
    import csv

    plan, arm = OR.case("4r")
    path = tmp_path / "plan.csv"
    rows = plan.to_csv(path, 20.0, arm=arm)
    with open(path) as fh:
        header = next(csv.reader(fh))
    assert header[-11:] == ["q1", "q2", "q3", "q4", "dq1", "dq2", "dq3", "dq4", "tau1", "tau2", "tau3"]
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (rows, len(header))
    # the torques against the joint-space route (inverse dynamics), not the CSV's own
    expected = arm.nominal_torques_joint_space(plan, data[:, 0])
    np.testing.assert_allclose(data[:, -3:], expected, rtol=1e-8, atol=1e-8 * (1 + np.abs(expected).max()))


def test_simulate_tracking_dispatches_other_arms_to_the_generic_loop():
    import passive_last_joint as plj

    plan, arm = OR.case("gantry")
    s0 = plan.sample([0.0])
    q0 = arm.inverse_kinematics(s0.x[0], s0.y[0], s0.theta[0])
    t = np.linspace(0, 1, 11)
    a = plj.simulate_tracking(arm, plan, q0, xi0=plan.xi[0], t_eval=t)
    b = simulate_tracking_arm(arm, plan, q0, None, xi0=plan.xi[0], t_eval=t)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.status == "completed"
    assert np.abs(a.cp_error).max() < 1e-6


@pytest.mark.parametrize("make", [R.gantry, R.arm_4r, lambda: R.PlanarChain.from_arm3r(Arm3R()), Arm3R],
                         ids=["gantry", "4r", "rrr", "arm3r"])
def test_dynamics_terms_carry_the_singularity_measure_of_the_state(make):
    """The closed loop's one evaluation of a state: its last entry is singularity_measure there, bit for bit
    (the RR chains' sin q_{n-1}, the gantry's det Jt), also at a stretched arm where it vanishes."""
    arm = make()
    rng = np.random.default_rng(7)
    n = arm.n_joints
    states = [rng.normal(size=n) * 2 for _ in range(200)] + [np.r_[np.full(n - 2, 0.3), 0.0, 0.2]]
    for q in states:
        dq = rng.normal(size=n)
        terms = arm.dynamics_terms(q, dq)
        assert len(terms) == 7 and isinstance(terms[6], float)
        assert terms[6] == float(arm.singularity_measure(q)), q
    if arm.n_joints > 3 or isinstance(arm, R.PlanarChain) and arm.types[-3:-1] == "RR":
        assert arm.dynamics_terms(states[-1], np.zeros(n))[6] == 0.0
