"""One entry point, every engine (issue 19): the plant's truth, agreement of engines, the same refusals.

The CP a run reports is the plant's: checked against the plant's kinematics and K typed here from
the conventions (ARCHITECTURE.md: thin rods, K = 2 l3 / 3, relative angles), not through the
library; under an l3 mismatch it must differ from the model's CP.
"""

import math

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint import engines  # noqa: F401  (registers engine="mujoco")
from passive_last_joint import paper, robots
from passive_last_joint.simulation import STATUSES, SimulationResult, Status, simulate_tracking

ENGINES = ({"engine": "scipy"}, {"engine": "numba"}, {"engine": "mujoco", "control_rate": 200.0},
           {"engine": "scipy", "control_rate": 200.0})
IDS = ("scipy", "numba", "mujoco", "scipy-sampled")


def _case(case):
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    q0, dq0, xi0, eta0 = plj.simulation.initial_state_on_plan(arm, plan)
    return plan, arm, q0, dq0, xi0, eta0


def _cp_by_hand(lengths, q):
    """The CP of a thin-rod 3R arm at relative angles q, K = 2 l3 / 3 (ARCHITECTURE.md), by hand."""
    l1, l2, l3 = lengths
    a1, a12, th = q[:, 0], q[:, 0] + q[:, 1], q.sum(axis=1)
    x = l1 * np.cos(a1) + l2 * np.cos(a12)
    y = l1 * np.sin(a1) + l2 * np.sin(a12)
    K = 2.0 * l3 / 3.0
    return np.stack([x + K * np.cos(th), y + K * np.sin(th)], axis=1), np.stack([x, y, th], axis=1)


@pytest.mark.parametrize("options", ENGINES, ids=IDS)
def test_the_cp_is_the_plants(options):
    """l3 of the plant x1.05: cp is the plant's (its kinematics and K), cp_model the model's; they differ."""
    plan, arm, q0, dq0, xi0, eta0 = _case(paper.INVERTED_SLOW)
    plant = plj.Arm3R(lengths=(arm.lengths[0], arm.lengths[1], 1.05 * arm.lengths[2]), masses=arm.masses,
                      g0=arm.g0)
    r = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, plant=plant, **options)
    assert r.status == "completed", r.message
    cp_plant, base = _cp_by_hand(plant.lengths, r.q)
    cp_model, _ = _cp_by_hand(arm.lengths, r.q)
    np.testing.assert_allclose(r.cp, cp_plant, atol=1e-12)
    np.testing.assert_allclose(r.cp_model, cp_model, atol=1e-12)
    s = plan.sample(r.t)
    np.testing.assert_allclose(r.cp_error, s.flat[:, 0] - cp_plant, atol=1e-12)
    np.testing.assert_allclose(r.pose_error, base - np.stack([s.x, s.y, s.theta], axis=1), atol=1e-12)
    # the controller holds its own (model) CP on the plan; the robot's CP is off by about (K_p - K) = 1/30 m
    late = r.t >= 3.0
    model_late = np.linalg.norm(s.flat[late, 0] - cp_model[late], axis=1).max()
    plant_late = np.linalg.norm(r.cp_error[late], axis=1).max()
    assert plant_late > 3 * model_late
    assert abs(plant_late - 2.0 * 0.05 / 3.0) < 0.2 * 2.0 * 0.05 / 3.0


def test_batch_reports_each_plants_cp():
    plan, arm, q0, dq0, xi0, eta0 = _case(paper.INVERTED_SLOW)
    plants = [plj.Arm3R(lengths=(1.5, 1.5, f), masses=arm.masses, g0=arm.g0) for f in (1.0, 1.02, 0.97)]
    b = plj.simulate_tracking_batch(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, plants=plants)
    assert b.batched and len(b) == 3 and np.all(b.completed)
    for k, p in enumerate(plants):
        cp, _ = _cp_by_hand(p.lengths, b.q[k])
        np.testing.assert_allclose(b.cp[k], cp, atol=1e-12)
    assert np.abs(b.cp[1] - b.cp_model[1]).max() > 1e-3
    np.testing.assert_array_equal(b.cp[0], b.cp_model[0])
    one = b.run(1)
    assert isinstance(one, SimulationResult) and not one.batched and one.status == "completed"
    np.testing.assert_array_equal(one.cp, b.cp[1])


@pytest.mark.parametrize("case", paper.CASES, ids=[c.figures[0] for c in paper.CASES])
def test_numba_single_run_agrees_with_dop853(case):
    """engine='numba' (RK45 pair, compiled) against the default DOP853 run at the same tolerance."""
    plan, arm, q0, dq0, xi0, eta0 = _case(case)
    if case is paper.ZERO_GRAVITY:           # the paper's off-path start of section 5.1.1
        x0, y0, th0 = paper.TRACKING_START
        q0, dq0, xi0, eta0 = arm.inverse_kinematics(x0, y0, math.radians(th0)), np.zeros(3), -0.1, 0.0
    t = np.linspace(0.0, plan.T, 201)
    a = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, t_eval=t)
    b = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, t_eval=t, engine="numba")
    assert a.status == b.status
    assert a.t.shape == b.t.shape
    assert np.linalg.norm(a.cp - b.cp, axis=1).max() < 1e-6
    assert np.isclose(a.stop_time, b.stop_time)


def test_sampled_clock_agrees_on_scipy_and_mujoco():
    """The same digital controller at 1 kHz on two plants: solve_ivp per period and MuJoCo's RK4."""
    plan, arm, q0, dq0, xi0, eta0 = _case(paper.INVERTED_FAST)
    a = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=1000.0)
    b = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=1000.0, engine="mujoco")
    c = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0)                  # continuous
    assert a.status == b.status == "completed"
    np.testing.assert_array_equal(a.t, b.t)
    gap = np.linalg.norm(a.cp - b.cp, axis=1).max()
    assert gap < 1e-5
    # and sampling is not nothing: the held torques move the CP off the continuous loop's by more
    sampled_effect = np.linalg.norm(a.cp[-1] - c.cp[-1])
    assert sampled_effect > 10 * np.linalg.norm(a.cp[-1] - b.cp[-1])


def test_a_chain_runs_on_the_sampled_scipy_clock():
    """An RRR PlanarChain with the 3R arm's parameters: its modular controller on the sampled clock."""
    plan, arm, q0, dq0, xi0, eta0 = _case(paper.INVERTED_FAST)
    chain = robots.PlanarChain("RRR", arm.lengths, arm.masses, arm.g0)
    a = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500.0)
    b = simulate_tracking(chain, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500.0)
    assert a.status == b.status == "completed"
    np.testing.assert_allclose(a.cp, b.cp, atol=1e-8)


def test_a_chain_runs_on_mujoco():
    """An RRR PlanarChain with the 3R arm's parameters on MuJoCo: the model built from the chain's own description."""
    plan, arm, q0, dq0, xi0, eta0 = _case(paper.INVERTED_FAST)
    chain = robots.PlanarChain("RRR", arm.lengths, arm.masses, arm.g0)
    a = simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500.0, engine="mujoco")
    b = simulate_tracking(chain, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500.0, engine="mujoco")
    assert b.status == "completed"
    np.testing.assert_allclose(a.cp, b.cp, atol=1e-8)


BAD = [
    (dict(control_rate=float("nan")), "control_rate"), (dict(control_rate=0.0), "control_rate"),
    (dict(control_rate=-1.0), "control_rate"), (dict(control_rate="100"), "control_rate must be a number"),
    (dict(control_rate=True), "control_rate must be a number"), (dict(control_rate=1e9), "at most"),
    (dict(blowup=0.0), "blowup"), (dict(blowup=-1.0), "blowup"), (dict(blowup=float("nan")), "blowup"),
    (dict(max_nfev=float("inf")), "max_nfev"), (dict(max_nfev=2.5), "max_nfev"), (dict(rtol=None), "rtol"),
    (dict(rho_min=0.0), "rho_min"), (dict(poles=(-1e78,) * 4), "poles"), (dict(xi0="a"), "xi0"),
    (dict(plant=robots.PlanarChain("RRR", (1.5, 1.5, 1.0), (10.0, 5.0, 1.0), 9.81)), "model's kind"),
    (dict(q0=np.array([0.5, 0.0, 0.7])), "singularity"), (dict(engine="ode"), "engine"),
    (dict(measurement_noise=plj.simulation.SensorNoise(0.0, 0.0, 10.0, 0.5, 1)), "shorter than the plan"),
]


@pytest.mark.parametrize("bad, words", BAD, ids=[w for _, w in BAD])
def test_the_same_bad_input_gets_the_same_line_on_every_engine(bad, words):
    plan, arm, q0, dq0, xi0, eta0 = _case(paper.INVERTED_FAST)
    messages = set()
    for options in ENGINES:
        kw = dict(q0=q0, dq0=dq0, xi0=xi0, eta0=eta0, **options)
        kw.update(bad)
        if "control_rate" in bad and options["engine"] != "mujoco":
            kw["engine"] = options["engine"]
        with pytest.raises(ValueError, match=words) as err:
            simulate_tracking(arm, plan, kw.pop("q0"), kw.pop("dq0"), **kw)
        assert "\n" not in str(err.value)
        messages.add(str(err.value))
    assert len(messages) == 1, messages


def test_sensor_noise_is_bounded():
    with pytest.raises(ValueError, match="rate"):
        plj.simulation.SensorNoise(0.01, 0.01, 1e9, 10.0, 1)
    with pytest.raises(ValueError, match="sigma_q"):
        plj.simulation.SensorNoise(float("nan"), 0.01, 100.0, 10.0, 1)
    with pytest.raises(ValueError, match="rate must be a number"):
        plj.simulation.SensorNoise(0.01, 0.01, "100", 10.0, 1)


def test_statuses_are_listed_once():
    assert STATUSES == tuple(s.value for s in Status)
    assert STATUSES[:5] == ("completed", "singular", "elbow singular", "diverged", "stalled")   # the kernel's codes
    assert Status.KINEMATIC_SINGULAR == "kinematic singular"


def test_tracking_gains_refuses_gains_that_overflow():
    with pytest.raises(ValueError, match="not finite"):
        plj.tracking_gains((-1e78,) * 4)
    assert np.all(np.isfinite(plj.tracking_gains((-1e50,) * 4)))


def test_the_gantry_runs_on_mujoco_as_on_scipy():
    """The PPR gantry (two prismatic carriages, under gravity) on MuJoCo and on the scipy plant, both on the sampled clock at
    500 Hz: two engines, one of them independent of the library's dynamics, track the same plan alike."""
    plan = paper.case_plan(paper.INVERTED_FAST)
    gantry = robots.gantry(masses=(10.0, 5.0, 1.0), g0=plan.g0)
    q0, dq0, xi0, eta0 = plj.simulation.initial_state_on_plan(gantry, plan)
    a = simulate_tracking(gantry, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500.0)
    b = simulate_tracking(gantry, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=500.0, engine="mujoco")
    assert a.status == b.status == "completed"
    # the sampled clock costs ~1.5 cm on this fast transfer at 500 Hz (chapter 12); the engines agree far closer
    np.testing.assert_allclose(a.cp, b.cp, atol=1e-4)
    assert np.abs(a.cp - b.cp).max() < 0.01 * np.abs(a.cp_error).max()
