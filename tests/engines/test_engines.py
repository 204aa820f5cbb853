"""MuJoCo against the project's own equations: dynamics at random states, open-loop replay,
the digital closed loop against the continuous one as the control rate grows, and bad input."""

import math

import mujoco
import numpy as np
import pytest

from passive_last_joint import Arm3R, paper, robots, simulate_open_loop, simulate_tracking
from passive_last_joint.engines import (MIN_PERIODS, STEP_TOLERANCE, TIMESTEP, convergence_order, mujoco_model,
                                        simulate_open_loop_mujoco, simulate_tracking_mujoco, step_convergence)
from passive_last_joint.simulation import SensorNoise, initial_state_on_plan

ARMS = (Arm3R(), Arm3R(lengths=(1.2, 0.8, 0.6), masses=(3.0, 2.0, 0.7), g0=9.81),
        Arm3R(lengths=(1.5, 1.5, 1.0), masses=(1.0, 1.0, 0.5), g0=4.905, elbow="down"))


def _case(case):
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    return (plan, arm, *initial_state_on_plan(arm, plan))


@pytest.fixture(scope="module")
def cases():
    return {"zero": _case(paper.ZERO_GRAVITY), "fast": _case(paper.INVERTED_FAST),
            "slow": _case(paper.INVERTED_SLOW), "swing": _case(paper.SWING_UP)}


def _random_states(rng, n=20):
    return rng.uniform(-np.pi, np.pi, (n, 3)), rng.normal(0, 2, (n, 3)), rng.normal(0, 5, (n, 3))


# ------------------------------------------------------------------ the model

def test_model_is_the_arm_of_the_conventions():
    arm = ARMS[1]
    m = mujoco_model(arm)
    assert (m.nq, m.nv, m.nu) == (3, 3, 2)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and m.opt.timestep == TIMESTEP
    assert np.array_equal(m.opt.gravity, [0.0, -arm.g0, 0.0])
    assert np.array_equal(m.actuator_trnid[:, 0], [0, 1])                 # motors on q1, q2; none on q3
    assert np.all(m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE)
    assert np.array_equal(m.jnt_axis, np.tile([0.0, 0.0, 1.0], (3, 1)))
    for arr in (m.dof_damping, m.dof_armature, m.dof_frictionloss, m.jnt_stiffness):
        assert not np.any(arr)
    for i, (l, mass) in enumerate(zip(arm.lengths, arm.masses), start=1):
        assert m.body_mass[i] == mass
        assert np.allclose(m.body_ipos[i], [l / 2, 0, 0], rtol=0, atol=1e-15)
        assert math.isclose(m.body_inertia[i][2], mass * l * l / 12, rel_tol=1e-15)
        assert m.body_inertia[i][0] < 1e-8 * m.body_inertia[i][2]        # a thin rod


@pytest.mark.parametrize("arm", ARMS, ids=["zero-g", "gravity", "tilted-down"])
def test_mj_inverse_is_the_arms_inverse_dynamics(arm):
    m = mujoco_model(arm)
    d = mujoco.MjData(m)
    q, dq, ddq = _random_states(np.random.default_rng(13))
    ref = arm.inverse_dynamics(q, dq, ddq)
    for k in range(len(q)):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], dq[k], ddq[k]
        mujoco.mj_inverse(m, d)
        assert np.linalg.norm(d.qfrc_inverse - ref[k]) <= 1e-9 * np.linalg.norm(ref[k])


@pytest.mark.parametrize("arm", ARMS, ids=["zero-g", "gravity", "tilted-down"])
def test_mj_forward_is_the_arms_forward_dynamics(arm):
    m = mujoco_model(arm)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(31)
    q, dq, _ = _random_states(rng)
    tau = rng.normal(0, 20, (len(q), 2))
    ref = arm.forward_dynamics(q, dq, tau)
    for k in range(len(q)):
        d.qpos[:], d.qvel[:], d.ctrl[:] = q[k], dq[k], tau[k]
        mujoco.mj_forward(m, d)
        assert np.linalg.norm(d.qacc - ref[k]) <= 1e-9 * np.linalg.norm(ref[k])


def test_gravity_enters_the_engine():
    """The check above is not blind to gravity: with g0 changed the torques differ."""
    q, dq, ddq = _random_states(np.random.default_rng(5), 1)
    m = mujoco_model(ARMS[1])
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.qacc[:] = q[0], dq[0], ddq[0]
    mujoco.mj_inverse(m, d)
    other = Arm3R(lengths=ARMS[1].lengths, masses=ARMS[1].masses, g0=0.0).inverse_dynamics(q[0], dq[0], ddq[0])
    assert np.linalg.norm(d.qfrc_inverse - other) > 1e-3


# ------------------------------------------------------------------ open loop

@pytest.mark.parametrize("name", ["zero", "fast", "swing"])
def test_open_loop_replay_differs_by_the_midpoint_hold_at_second_order(cases, name):
    """Torques held at the step's midpoint: O(dt^2) from the continuous replay (RK4 adds O(dt^4))."""
    plan, arm, *_ = cases[name]
    steps = (4e-3, 2e-3, 1e-3)
    errors = []
    for h in steps:
        mj = simulate_open_loop_mujoco(arm, plan, timestep=h)
        ref = simulate_open_loop(arm, plan, t_eval=mj.t, rtol=1e-12, atol=1e-12)
        assert mj.status == ref.status == "completed"
        errors.append(float(np.linalg.norm(mj.cp - ref.cp, axis=1).max()))
    assert abs(convergence_order(steps, errors) - 2.0) < 0.05, errors


def test_open_loop_defaults_to_the_plans_start(cases):
    plan, arm, *_ = cases["fast"]
    r = simulate_open_loop_mujoco(arm, plan)
    assert r.ok and r.t[0] == 0 and r.t[-1] == plan.T and r.nfev == len(r.t) - 1
    assert np.abs(r.extra["goal_error"]).max() < 1e-2
    assert np.all(np.isfinite(r.tau)) and r.tau.shape == (len(r.t), 2)


# ------------------------------------------------------------------ closed loop

@pytest.mark.parametrize("name", ["fast", "slow", "swing"])
def test_digital_loop_approaches_the_continuous_one_at_first_order(cases, name):
    """Zero-order hold: the gap to the continuous loop is O(1 / control_rate)."""
    plan, arm, q0, dq0, xi0, eta0 = cases[name]
    rates = (250.0, 500.0, 1000.0, 2000.0)
    gaps = []
    for rate in rates:
        mj = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=rate)
        ref = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, t_eval=mj.t, rtol=1e-11, atol=1e-11)
        assert mj.status == ref.status == "completed"
        gaps.append(float(np.linalg.norm(mj.cp - ref.cp, axis=1).max()))
    assert abs(convergence_order(1 / np.array(rates), gaps) - 1.0) < 0.1, gaps


def test_result_has_the_fields_of_simulate_tracking(cases):
    plan, arm, q0, dq0, xi0, eta0 = cases["fast"]
    mj = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=200)
    ref = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, t_eval=mj.t)
    assert type(mj) is type(ref)
    for name in ("t", "q", "dq", "xi", "eta", "rho", "tau", "cp", "cp_error"):
        a, b = getattr(mj, name), getattr(ref, name)
        assert a.shape == b.shape and np.all(np.isfinite(a)), name
    assert np.allclose(np.diff(mj.t), 1 / 200) and mj.t[-1] == plan.T
    assert mj.extra["control_rate"] == 200 and mj.extra["substeps"] == 5


def test_engine_step_converges_at_the_lowest_rate(cases):
    """TIMESTEP agrees with a 10x finer step to STEP_TOLERANCE; twice TIMESTEP does not (swing-up, 50 Hz)."""
    plan, arm, q0, dq0, xi0, eta0 = cases["swing"]
    (_, coarse, _), (_, chosen, _) = step_convergence(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=50,
                                                      timesteps=(2 * TIMESTEP, TIMESTEP))
    assert chosen <= STEP_TOLERANCE < coarse


def test_engine_step_converges_on_the_zero_gravity_transfer(cases):
    """Where the zero-gravity transfer completes (500 Hz), TIMESTEP is converged too."""
    plan, arm, q0, dq0, xi0, eta0 = cases["zero"]
    ((_, diff, status),) = step_convergence(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500,
                                            timesteps=(TIMESTEP,))
    assert status == "completed" and diff <= 1e-3 * STEP_TOLERANCE


def test_plant_argument_is_the_engines_arm(cases):
    plan, arm, q0, dq0, xi0, eta0 = cases["slow"]
    same = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=200,
                                    plant=Arm3R(arm.lengths, arm.masses, arm.g0))
    base = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=200)
    assert np.array_equal(same.cp, base.cp)
    heavy = Arm3R(arm.lengths, (12.0, 5.0, 1.1), arm.g0)
    mj = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=2000, plant=heavy)
    ref = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, t_eval=mj.t, plant=heavy, rtol=1e-11,
                            atol=1e-11)
    gap = np.abs(mj.cp - ref.cp).max()
    nominal = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=2000)
    assert np.abs(mj.cp - nominal.cp).max() > 20 * gap      # the mismatch moves the CP, the engine follows it


def test_torque_limit_and_noise(cases):
    plan, arm, q0, dq0, xi0, eta0 = cases["fast"]
    free = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500)
    limit = 0.8 * np.abs(free.tau).max(axis=0)
    cut = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500, torque_limit=limit)
    assert cut.extra["saturated"].any() and np.all(np.abs(cut.tau) <= limit)
    assert np.array_equal(cut.tau, np.clip(cut.extra["tau_demanded"], -limit, limit))
    noise = SensorNoise(1e-4, 1e-3, 500, plan.T, seed=1, hold="zoh")
    noisy = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500,
                                     measurement_noise=noise)
    assert noisy.ok and 0 < np.abs(noisy.cp - free.cp).max() < 1e-2


def test_stops_with_a_status_not_nan(cases):
    plan, arm, q0, dq0, xi0, eta0 = cases["zero"]
    r = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=50)
    assert r.status == "singular" and "rho" in r.message and r.t_stop < plan.T
    assert r.t[-1] == r.t_stop and np.sign(r.rho[-1]) != np.sign(r.rho[0])
    for field in (r.t, r.q, r.dq, r.xi, r.eta, r.rho, r.tau, r.cp, r.cp_error):
        assert np.all(np.isfinite(field))
    plan, arm, q0, dq0, xi0, eta0 = cases["fast"]
    r = simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=100, blowup=5.0)
    assert r.status == "diverged" and np.all(np.isfinite(r.q)) and np.abs(r.dq).max() <= 5.0


# ------------------------------------------------------------------ bad input

def test_bad_input_gives_one_line_errors(cases):
    plan, arm, q0, dq0, xi0, eta0 = cases["fast"]
    chain = robots.PlanarChain("RRR", arm.lengths, arm.masses, arm.g0)

    def call(**kw):
        args = dict(arm=arm, plan=plan, q0=q0, dq0=dq0, xi0=xi0, eta0=eta0, control_rate=500)
        args.update(kw)
        simulate_tracking_mujoco(args.pop("arm"), args.pop("plan"), args.pop("q0"), args.pop("dq0"), **args)

    # arm=chain runs (MuJoCo builds any PlanarChain: tests/simulation/test_one_loop.py); a plant of another kind does not
    bad = [(dict(plant=chain), "model's kind"),
           (dict(control_rate="100"), "number"), (dict(control_rate=True), "number"),
           (dict(control_rate=1e9), "at most"), (dict(blowup=0.0), "blowup"), (dict(blowup=float("nan")), "blowup"),
           (dict(control_rate=float("nan")), "finite"), (dict(control_rate=float("inf")), "finite"),
           (dict(control_rate=0.0), "> 0"), (dict(control_rate=-5.0), "> 0"), (dict(control_rate="fast"), "number"),
           (dict(control_rate=MIN_PERIODS / plan.T / 2), "at least"), (dict(q0=q0[:2]), "q0"),
           (dict(q0=np.zeros((3, 1))), "q0")]
    for kwargs, words in bad:
        with pytest.raises(ValueError, match=words) as err:
            call(**kwargs)
        assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="q0"):
        simulate_open_loop_mujoco(arm, plan, q0=[0.0, 1.0])
    with pytest.raises(ValueError, match="timestep"):
        mujoco_model(arm, timestep=0.0)
    call(control_rate=MIN_PERIODS / plan.T)            # the lowest rate allowed runs


def test_convergence_order_fits_and_refuses():
    h = np.array([0.1, 0.05, 0.025])
    assert math.isclose(convergence_order(h, 3 * h**2), 2.0, rel_tol=1e-12)
    for bad in ((h, -h), (h[:1], h[:1]), (h, h[:2])):
        with pytest.raises(ValueError):
            convergence_order(*bad)
