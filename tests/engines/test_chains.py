"""MuJoCo models of every arm (the 3R arm, the PPR gantry, the 4R arm, other R/P chains) against the library's
own equations, the open-loop replay on a chain, and the engine's bounds on its input."""

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.interpolate import make_interp_spline

from passive_last_joint import Arm3R, paper, robots
from passive_last_joint.engines import (SPARE_INERTIA, convergence_order, mjcf, mujoco_model,
                                        simulate_open_loop_mujoco, simulate_tracking_mujoco)
from passive_last_joint.engines.model import engine_warnings
from passive_last_joint.robots.arm3r import ARM_RANGE
from passive_last_joint.simulation import initial_state_on_plan
from passive_last_joint.util.checks import MAX_STEPS

G = paper.G
ARMS = {
    "3R": Arm3R(lengths=(1.2, 0.8, 0.6), masses=(3.0, 2.0, 0.7), g0=G),
    "gantry": robots.gantry(g0=G),
    "gantry, tilted axes": robots.PlanarChain("PPR", (0.3, 0.7, 1.0), (2.0, 3.0, 1.5), g0=4.0,
                                              directions=(0.4, 2.0, 0.0)),
    "4R": robots.arm_4r(g0=G),
    "RPR": robots.PlanarChain("RPR", (1.0, 0.6, 0.8), (2.0, 3.0, 1.5), g0=G),
    "PRR": robots.PlanarChain("PRR", (0.5, 1.0, 0.8), (2.0, 3.0, 1.5), g0=G, directions=(0.7, 0.0, 0.0)),
    "3R of 1 cm and 10 g": Arm3R(lengths=(0.01,) * 3, masses=(0.01,) * 3, g0=G),
    "3R of 10 nm and 1 t": Arm3R(lengths=(1e-8,) * 3, masses=(1e3,) * 3, g0=G),    # centres within 1e-6 m
}


def _types(arm):
    return "RRR" if isinstance(arm, Arm3R) else arm.types


def _random_states(arm, seed, n=30):
    """Revolute angles in [-pi, pi], slider positions in [-2, 2] m, rates and accelerations normal."""
    rng = np.random.default_rng(seed)
    span = np.array([math.pi if k == "R" else 2.0 for k in _types(arm)])
    k = arm.n_joints
    return rng.uniform(-1, 1, (n, k)) * span, rng.normal(0, 2, (n, k)), rng.normal(0, 5, (n, k))


def _inverse_gap(model, arm, q, dq, ddq):
    """Largest ``|mj_inverse - arm.inverse_dynamics| / |arm.inverse_dynamics|`` over the states."""
    d = mujoco.MjData(model)
    ref = arm.inverse_dynamics(q, dq, ddq)
    worst = 0.0
    with engine_warnings():                   # no MUJOCO_LOG.TXT (an extreme arm's factorization may warn)
        for k in range(len(q)):
            d.qpos[:], d.qvel[:], d.qacc[:] = q[k], dq[k], ddq[k]
            mujoco.mj_inverse(model, d)
            worst = max(worst, float(np.linalg.norm(d.qfrc_inverse - ref[k]) / np.linalg.norm(ref[k])))
    return worst


# ------------------------------------------------------------------ the model

@pytest.mark.parametrize("name", ARMS)
def test_model_is_the_chain_of_the_conventions(name):
    arm = ARMS[name]
    types = _types(arm)
    n = arm.n_joints
    m = mujoco_model(arm)
    assert (m.nq, m.nv, m.nu) == (n, n, n - 1)
    assert np.array_equal(m.actuator_trnid[:, 0], np.arange(n - 1))        # a motor per active joint, none on q_n
    assert np.array_equal(m.opt.gravity, [0.0, -arm.g0, 0.0])
    directions = (0.0,) * n if isinstance(arm, Arm3R) else arm.directions
    turned = False
    for i, (kind, l, mass, alpha) in enumerate(zip(types, arm.lengths, arm.masses, directions)):
        turned = turned or kind == "R"
        if kind == "R":
            assert m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
            assert np.array_equal(m.jnt_axis[i], [0.0, 0.0, 1.0])
            assert np.allclose(m.body_ipos[i + 1], [l / 2, 0, 0], rtol=0, atol=1e-15)
        else:
            assert m.jnt_type[i] == mujoco.mjtJoint.mjJNT_SLIDE
            assert np.allclose(m.jnt_axis[i], [math.cos(alpha), math.sin(alpha), 0.0], rtol=0, atol=1e-15)
            assert np.array_equal(m.body_ipos[i + 1], [0.0, 0.0, 0.0])        # the carriage at the slider's end
        assert m.body_mass[i + 1] == mass
        if turned:                                                           # I_zz enters the motion: the rod's
            assert math.isclose(m.body_inertia[i + 1][2], mass * l * l / 12, rel_tol=1e-15)
    for arr in (m.dof_damping, m.dof_armature, m.dof_frictionloss, m.jnt_stiffness):
        assert not np.any(arr)


@pytest.mark.parametrize("name", ARMS)
def test_mj_inverse_is_the_chains_inverse_dynamics(name):
    """An independent-engine check: MuJoCo's recursive Newton-Euler ``mj_inverse`` on the MJCF that
    ``mujoco_model`` writes from the chain's description (joint kinds, directions, lengths, masses, the rods'
    inertias), against the library's ``M(q) ddq + c(q, dq) + g(q)`` derived by Lagrange's method with
    ``sympy.physics.mechanics`` (``derivation.chain``, ``derivation.arm3r``): two codes that share only the
    arm's parameters, at 30 random states, to 1e-9 relative."""
    arm = ARMS[name]
    assert _inverse_gap(mujoco_model(arm), arm, *_random_states(arm, seed=13)) <= 1e-9


@pytest.mark.parametrize("name", ARMS)
def test_mj_forward_is_the_chains_forward_dynamics(name):
    arm = ARMS[name]
    m = mujoco_model(arm)
    d = mujoco.MjData(m)
    q, dq, _ = _random_states(arm, seed=31)
    scale = max(m * l * l for m, l in zip(arm.masses, arm.lengths))        # torques of the arm's size
    tau = np.random.default_rng(7).normal(0, 20 * scale, (len(q), arm.n_joints - 1))
    if isinstance(arm, Arm3R) and arm.lengths[0] < 1e-6:
        arm = Arm3R(arm.lengths, arm.masses, 0.0)       # g / l would exceed MuJoCo's mjMAXVAL = 1e10 in qacc
        m = mujoco_model(arm)
        d = mujoco.MjData(m)
    ref = arm.forward_dynamics(q, dq, tau)
    for k in range(len(q)):
        d.qpos[:], d.qvel[:], d.ctrl[:] = q[k], dq[k], tau[k]
        mujoco.mj_forward(m, d)
        assert np.linalg.norm(d.qacc - ref[k]) <= 1e-9 * np.linalg.norm(ref[k])


def _perturbed(arm, field, i, factor=1.0, shift=0.0):
    values = list(getattr(arm, field))
    values[i] = values[i] * factor + shift
    return robots.PlanarChain(arm.types, **{**dict(lengths=arm.lengths, masses=arm.masses,
                                                   directions=arm.directions), field: tuple(values)}, g0=arm.g0)


@pytest.mark.parametrize("name, field, i, factor, shift", [
    ("gantry", "masses", 1, 1 + 1e-6, 0.0),              # the carriage's mass
    ("gantry, tilted axes", "directions", 1, 1.0, 1e-6),  # a slide's axis turned by 1 urad
    ("4R", "lengths", 0, 1 + 1e-6, 0.0),                  # the first link's length
    ("RPR", "lengths", 1, 1 + 1e-6, 0.0),                 # the carriage's length: its I_zz, turned by joint 1
    ("PRR", "directions", 0, 1.0, 1e-6),
])
def test_the_dynamics_check_sees_a_parameter_off_by_1e_6(name, field, i, factor, shift):
    """The 1e-9 check above can fail: MuJoCo's model of a chain with one parameter moved by 1e-6 misses the
    chain's inverse dynamics by more than 1e-9 (a wrong inertia, axis or length in the MJCF would)."""
    arm = ARMS[name]
    other = mujoco_model(_perturbed(arm, field, i, factor, shift))
    assert _inverse_gap(other, arm, *_random_states(arm, seed=13)) > 1e-8


def test_arm3r_model_text_is_the_chain_builders():
    """The 3R arm and its ``"RRR"`` chain get the same bodies, joints and motors (only the model's name differs)."""
    arm = Arm3R(lengths=(1.2, 0.8, 0.6), masses=(3.0, 2.0, 0.7), g0=G)
    chain = robots.PlanarChain.from_arm3r(arm)
    assert mjcf(arm).replace('model="arm3r_', 'model="rrr_') == mjcf(chain)


# ------------------------------------------------------------------ MuJoCo's floor

def test_small_links_build_with_the_rods_dynamics():
    """1 cm, 10 g links: the rods' axial inertia (8e-17 kg m^2) is below mjMINVAL, which MuJoCo refuses; it does
    not enter the motion and is replaced (mj_inverse above holds to 1e-9 on this arm)."""
    arm = ARMS["3R of 1 cm and 10 g"]
    m = mujoco_model(arm)
    inertia = 0.01 * 0.01**2 / 12
    assert np.allclose(m.body_inertia[1:], inertia, rtol=1e-15, atol=0)
    gantry = mujoco_model(robots.gantry())                     # carriages of length 0, never turned
    assert np.array_equal(gantry.body_inertia[1], [SPARE_INERTIA] * 3)


@pytest.mark.parametrize("arm, words", [
    (Arm3R(lengths=(1e-8, 1.0, 1.0)), "link 1: its inertia about the joint axis"),
    (Arm3R(masses=(1.0, 1e-16, 1.0)), "masses: link 2"),
    (robots.PlanarChain("RPR", (1.0, 0.0, 0.8), (2.0, 3.0, 1.5)), "link 2: its inertia"),   # a turned point mass
    (robots.PlanarChain("RRR", (1e200, 1.0, 1.0), (1e200, 1.0, 1.0)), "overflows"),
    (Arm3R(lengths=(1e38, 1e31, 1e17), masses=(1e46, 1e43, 1e25)), "singular to double precision"),
])
def test_links_mujoco_cannot_hold_are_refused_in_one_line(arm, words):
    with pytest.raises(ValueError, match=words) as err:
        mujoco_model(arm)
    assert "\n" not in str(err.value)


_EXPONENT = st.floats(math.log10(ARM_RANGE[0]), math.log10(ARM_RANGE[1]))


@settings(max_examples=100, deadline=None)
@given(st.tuples(_EXPONENT, _EXPONENT, _EXPONENT), st.tuples(_EXPONENT, _EXPONENT, _EXPONENT))
def test_every_arm3r_builds_with_its_dynamics_or_is_refused_in_one_line(length_exponents, mass_exponents):
    """Over the whole range Arm3R accepts, 1e-50 to 1e50 m and kg per link: a model whose mj_inverse is the arm's
    inverse dynamics to 1e-9 at a state, and whose mj_forward satisfies the arm's equation to 1e-9 (unless MuJoCo
    itself flags a pivot or a control beyond its range), or one line naming MuJoCo's mjMINVAL or its singular
    factorization."""
    arm = Arm3R(lengths=tuple(10.0**e for e in length_exponents), masses=tuple(10.0**e for e in mass_exponents),
                g0=G)
    try:
        model = mujoco_model(arm)
    except ValueError as err:
        assert "\n" not in str(err) and ("mjMINVAL" in str(err) or "singular to double precision" in str(err))
        return
    q, dq, ddq = np.array([[0.3, -1.0, 0.5]]), np.array([[0.1, 0.2, -0.3]]), np.array([[1.0, -2.0, 0.5]])
    assert _inverse_gap(model, arm, q, dq, ddq) <= 1e-9
    # forward, as a backward error (an arm of links 1 m and 1e4 m has M of condition ~1e8, so its accelerations
    # are only that well determined): the library's equation, M qacc + c + g = tau, holds for MuJoCo's qacc
    free = Arm3R(arm.lengths, arm.masses, 0.0)          # accelerations O(1), within MuJoCo's mjMAXVAL
    model, tau = mujoco_model(free), free.inverse_dynamics(q, dq, ddq)[0, :2]
    d = mujoco.MjData(model)
    if np.abs(tau).max() > mujoco.mjMAXVAL:
        return                                          # a control MuJoCo zeroes: the replay refuses it
    with engine_warnings():
        d.qpos[:], d.qvel[:], d.ctrl[:] = q[0], dq[0], tau
        mujoco.mj_forward(model, d)
    if d.warning[int(mujoco.mjtWarning.mjWARN_INERTIA)].number:
        return                                          # MuJoCo flags its own LDL pivot below mjMINVAL
    M = free.mass_matrix(q[0])
    residual = free.inverse_dynamics(q[0], dq[0], d.qacc) - np.append(tau, 0.0)
    scale = np.abs(M).max() * np.abs(d.qacc).max() + np.abs(free.coriolis(q[0], dq[0])).max() + np.abs(tau).max()
    assert np.abs(residual).max() <= 1e-9 * scale


def test_torques_beyond_mujocos_range_are_refused_before_the_run():
    """MuJoCo zeroes a control above mjMAXVAL = 1e10: the replay refuses such a plan instead of running it."""
    plan = paper.case_plan(paper.ZERO_GRAVITY)
    heavy = Arm3R(paper.LENGTHS, (1e10, 1e10, 1e10), 0.0)
    with pytest.raises(ValueError, match="mjMAXVAL") as err:
        simulate_open_loop_mujoco(heavy, plan)
    assert "\n" not in str(err.value)


def test_other_arms_are_refused_in_one_line():
    class Other(robots.PassiveLastJointArm):
        n_joints = 3

    with pytest.raises(ValueError, match="Arm3R or a PlanarChain") as err:
        mujoco_model(Other())
    assert "\n" not in str(err.value)


# ------------------------------------------------------------------ bounded input

@pytest.mark.parametrize("bad, words", [
    (0, "> 0"), (0.0, "> 0"), (-1e-3, "> 0"), (math.nan, "finite"), (math.inf, "finite"), ("0.001", "number"),
    (True, "number"), (None, "number"), ([1e-3], "number"), ("x" * 100_000, "number")])
def test_bad_timesteps_get_one_line_naming_it(bad, words):
    plan, arm = paper.case_plan(paper.INVERTED_FAST), paper.case_arm(paper.INVERTED_FAST)
    q0, dq0, xi0, eta0 = initial_state_on_plan(arm, plan)
    calls = [lambda: mujoco_model(ARMS["gantry"], bad), lambda: simulate_open_loop_mujoco(arm, plan, timestep=bad)]
    if bad is not None:      # simulate_tracking's timestep=None is the engine's own step (engines.TIMESTEP)
        calls.append(lambda: simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=100,
                                                      timestep=bad))
    for call in calls:
        with pytest.raises(ValueError, match=words) as err:
            call()
        assert "\n" not in str(err.value) and str(err.value).startswith("timestep") and len(str(err.value)) < 200


@pytest.mark.parametrize("timestep", [1e-300, 1e-9, 0.999e-6])
def test_timesteps_needing_too_many_steps_are_refused_before_the_model_is_built(timestep, monkeypatch):
    plan, arm = paper.case_plan(paper.INVERTED_FAST), paper.case_arm(paper.INVERTED_FAST)   # T = 1 s
    import passive_last_joint.engines.replay as replay

    def never(*args, **kwargs):
        raise AssertionError("the model was built or a torque computed")

    monkeypatch.setattr(replay, "mujoco_model", never)
    monkeypatch.setattr(replay, "nominal_torque_function", never)       # nor a torque computed
    with pytest.raises(ValueError, match=f"at most {MAX_STEPS}") as err:
        simulate_open_loop_mujoco(arm, plan, timestep=timestep)
    assert "\n" not in str(err.value) and str(err.value).startswith("timestep")
    q0, dq0, xi0, eta0 = initial_state_on_plan(arm, plan)
    with pytest.raises(ValueError, match=f"at most {MAX_STEPS}") as err:    # the digital loop, per control period
        simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=100, timestep=1e-300)
    assert "\n" not in str(err.value) and str(err.value).startswith("timestep")


# ------------------------------------------------------------------ open loop on a chain

def _scipy_open_loop(arm, plan):
    """The continuous open loop of ``arm``: DOP853 on ``arm.forward_dynamics`` driven by its nominal torques.

    The torques come from a degree-7 spline through 2001 exact values per phase (the exact route costs ~10 ms
    per call); the spline is checked against the exact torques at 40 random times to 1e-10 relative.
    Returns a function ``t -> (q, dq)`` (dense output).
    """
    q0, dq0, _, _ = initial_state_on_plan(arm, plan)
    z, pieces, rng = np.concatenate([q0, dq0]), [], np.random.default_rng(3)
    for a, b in zip(plan.times[:-1], plan.times[1:]):
        grid = np.linspace(a, b, 2001)
        spline = make_interp_spline(grid, arm.nominal_torques(plan, grid), k=7)
        probe = rng.uniform(a, b, 40)
        exact = arm.nominal_torques(plan, probe)
        assert np.abs(spline(probe) - exact).max() <= 1e-10 * np.abs(exact).max()

        def rhs(t, z, spline=spline):
            return np.concatenate([z[3:], arm.forward_dynamics(z[:3], z[3:], spline(t))])

        sol = solve_ivp(rhs, (a, b), z, method="DOP853", rtol=1e-11, atol=1e-11, dense_output=True)
        assert sol.success
        pieces.append(sol.sol)
        z = sol.y[:, -1]
    starts = np.asarray(plan.times[:-1])
    return lambda t: np.array([pieces[int(np.searchsorted(starts, s, "right") - 1)](s) for s in t])


@pytest.mark.parametrize("case", [paper.ZERO_GRAVITY, paper.INVERTED_FAST], ids=["zero-g", "inverted-fast"])
def test_gantry_replay_differs_from_scipy_by_the_midpoint_hold_at_second_order(case):
    """MuJoCo's replay of the gantry's nominal torques against scipy's integration of the chain's own dynamics:
    the gap is the midpoint hold's O(dt^2) (RK4 adds O(dt^4)), so the fitted order is 2."""
    plan = paper.case_plan(case)
    arm = robots.gantry(g0=plan.g0)
    reference = _scipy_open_loop(arm, plan)
    steps, gaps = (4e-3, 2e-3, 1e-3), []
    for h in steps:
        mj = simulate_open_loop_mujoco(arm, plan, timestep=h)
        assert mj.status == "completed" and mj.t[-1] == plan.T and mj.tau.shape == (len(mj.t), 2)
        gaps.append(float(np.abs(np.hstack([mj.q, mj.dq]) - reference(mj.t)).max()))
    assert abs(convergence_order(steps, gaps) - 2.0) < 0.05, gaps
    assert np.abs(mj.extra["goal_error"]).max() < 1e-2


def test_replay_of_a_chain_stops_at_its_singularity():
    """Started stretched (sin q2 = 1e-8), the RRR chain stops at the first step as the 3R arm does."""
    plan, arm = paper.case_plan(paper.ZERO_GRAVITY), paper.case_arm(paper.ZERO_GRAVITY)
    q0, dq0, _, _ = initial_state_on_plan(arm, plan)
    q0 = np.array([q0[0], 1e-8, q0[2]])
    runs = [simulate_open_loop_mujoco(a, plan, q0, np.zeros(3)) for a in (arm, robots.PlanarChain.from_arm3r(arm))]
    for r in runs:
        assert r.status == "elbow singular" and len(r.t) == 2 and r.t_stop == r.t[-1] and r.tau.shape == (2, 2)
    assert "elbow" in runs[0].message and "kinematic singularity" in runs[1].message
    assert np.allclose(runs[0].q, runs[1].q, rtol=0, atol=1e-12)


def test_replay_refuses_chains_of_more_than_three_joints_in_one_line():
    plan = paper.case_plan(paper.INVERTED_SLOW)
    with pytest.raises(ValueError, match="3 joints") as err:
        simulate_open_loop_mujoco(robots.arm_4r(g0=plan.g0), plan)
    assert "\n" not in str(err.value)
