"""The batch on the generic arms (issue 19): a PPR gantry and a 4R arm run the one scipy loop once per plant.

Each run of the batch must be the single ``simulate_tracking(method="RK45")`` run of its plant (the same
loop at the same tolerance), with the kernel's batch conventions: a leading run axis, the statuses of
:data:`simulation.STATUSES`, a stopped run frozen at its stop; plants of another kind and engines that
cannot run the arm get one line.
"""

from dataclasses import replace

import numpy as np
import pytest

from passive_last_joint import robots
from passive_last_joint.simulation import STATUSES, defaults, initial_state_on_plan, simulate_tracking
from passive_last_joint.simulation import simulate_tracking_batch
from passive_last_joint.studies import other_robots

FIELDS = ("q", "dq", "xi", "eta", "rho", "tau", "cp", "cp_error", "pose_error", "cp_model")


def _setup(name):
    plan, arm = other_robots.case(name)
    q0, dq0, xi0, eta0 = initial_state_on_plan(arm, plan)
    n = arm.n_joints
    plants = [arm, replace(arm, masses=tuple(1.1 * m for m in arm.masses)),
              replace(arm, lengths=arm.lengths[:-1] + (1.02 * arm.lengths[-1],))]
    offsets = np.zeros((3, n))
    offsets[1:, -1] = (0.02, -0.03)                 # off-path starts of the passive joint
    return plan, arm, plants, q0 + offsets, dq0, xi0, eta0


def _single(arm, plan, q0, dq0, xi0, eta0, plant, t, **kw):
    return simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, plant=plant, t_eval=t, method="RK45",
                             rtol=defaults.BATCH_RTOL, atol=defaults.BATCH_ATOL, **kw)


def _assert_run_is_single(batch, k, single):
    run = batch.run(k)
    assert run.status == single.status and run.message == single.message and run.nfev == single.nfev
    np.testing.assert_array_equal(run.t, single.t)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(run, name), getattr(single, name), err_msg=name)


@pytest.mark.parametrize("name", ["gantry", "4r"])
def test_each_run_of_a_chain_batch_is_its_single_run(name):
    plan, arm, plants, q0, dq0, xi0, eta0 = _setup(name)
    t = np.linspace(0.0, plan.T, 41)
    batch = simulate_tracking_batch(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, plants=plants, t_eval=t)
    n = arm.n_joints
    assert batch.q.shape == (3, t.size, n) and batch.tau.shape == (3, t.size, n - 1)
    assert batch.cp.shape == (3, t.size, 2)
    assert set(batch.status) <= set(STATUSES)
    for k, plant in enumerate(plants):
        _assert_run_is_single(batch, k, _single(arm, plan, q0[k], dq0, xi0, eta0, plant, t))
    # the plants differ, so do their runs: the batch did not run one plant three times
    assert np.abs(batch.q[1] - batch.q[0]).max() > 1e-4 and np.abs(batch.cp[2] - batch.cp[0]).max() > 1e-4
    if n > 3:
        assert batch.extra["joint_error"].shape == (3, t.size, n - 3)


def test_a_stopped_chain_run_is_frozen_at_its_stop():
    plan, arm, plants, q0, dq0, xi0, eta0 = _setup("gantry")
    t = np.linspace(0.0, plan.T, 41)
    batch = simulate_tracking_batch(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, plants=plants, t_eval=t, max_nfev=120)
    assert set(batch.status) == {"stalled"}
    for k, plant in enumerate(plants):
        _assert_run_is_single(batch, k, _single(arm, plan, q0[k], dq0, xi0, eta0, plant, t, max_nfev=120))
        later = t > batch.stop_time[k]
        assert later.sum() >= 2
        assert np.all(batch.q[k, later] == batch.q[k, later][0]) and np.all(batch.cp[k, later] == batch.cp[k, later][0])


def test_a_chain_batch_refuses_in_one_line():
    plan, arm, plants, q0, dq0, xi0, eta0 = _setup("gantry")
    kw = dict(xi0=xi0, eta0=eta0)
    cases = [(dict(plants=plants, engine="numba"), "engine='numba' runs the generated loop of an Arm3R"),
             (dict(plants=plants, engine="numpy"), "engine='numpy' runs the generated loop of an Arm3R"),
             (dict(plants=[robots.Arm3R()]), "plants must all be PlanarChain"),
             (dict(plants=[robots.arm_4r()]), "model's"),
             (dict(plants=arm), "sequence of PlanarChain"),
             (dict(plants=[]), "empty"),
             (dict(plants=plants, q0=np.zeros((3, 4))), "q0 must have shape")]
    for options, words in cases:
        args = dict(kw, **options)
        start = args.pop("q0", q0)
        with pytest.raises(ValueError, match=words) as err:
            simulate_tracking_batch(arm, plan, start, dq0, **args)
        assert "\n" not in str(err.value)
