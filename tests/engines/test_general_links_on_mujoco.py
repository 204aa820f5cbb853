"""General links (issue 26) against MuJoCo: mj_inverse and mj_forward of the generated MJCF at random states.

MuJoCo computes the dynamics of the same parameters by its own recursive algorithms (composite rigid body,
RNE), so agreement to 1e-9 relative tests the derivation of centres (along, across) and inertias of
:mod:`derivation.chain`, and the MJCF that :func:`engines.mjcf` writes for them.
"""

import math

import mujoco
import numpy as np
import pytest

from passive_last_joint import robots
from passive_last_joint.engines import mujoco_model
from passive_last_joint.engines.model import engine_warnings

ARMS = {
    "RRR, payload and off-axis": dict(types="RRR", lengths=(1.2, 0.8, 0.6), masses=(3.0, 2.0, 2.7),
                                      centres=((0.5, 0.1), (0.3, -0.05), (0.5, 0.12)), inertias=(0.2, 0.1, 0.08)),
    "PPR, carriages off their sliders": dict(types="PPR", lengths=(0.0, 0.0, 1.0), masses=(10.0, 5.0, 1.0),
                                             directions=(0.3, 1.9, 0.0),
                                             centres=((0.2, -0.1), (0.05, 0.3), (0.4, -0.2)), inertias=(0, 0, 0.05)),
    "RPR": dict(types="RPR", lengths=(1.0, 0.6, 0.8), masses=(2.0, 3.0, 1.5),
                centres=((0.3, 0.2), (0.1, 0.1), (0.7, 0.0)), inertias=(0.3, 0.05, 0.02)),
    "RRRR, point-like payload": dict(types="RRRR", lengths=(0.5, 1.5, 1.5, 1.0), masses=(10.0, 10.0, 5.0, 3.0),
                                     centres=((0.25, 0.0), (0.7, 0.05), (0.8, 0.0), (0.95, 0.02)),
                                     inertias=(0.2, 1.9, 0.9, 1e-4)),
}


def _arm(name, g0):
    return robots.PlanarChain(**ARMS[name], g0=g0)


def _states(arm, seed, n=30):
    rng = np.random.default_rng(seed)
    span = np.array([math.pi if k == "R" else 2.0 for k in arm.types])
    k = arm.n_joints
    return rng.uniform(-1, 1, (n, k)) * span, rng.normal(0, 2, (n, k)), rng.normal(0, 5, (n, k))


@pytest.mark.parametrize("g0", [0.0, 9.81])
@pytest.mark.parametrize("name", ARMS)
def test_mj_inverse_is_the_general_chains_inverse_dynamics(name, g0):
    arm = _arm(name, g0)
    model = mujoco_model(arm)
    d = mujoco.MjData(model)
    q, dq, ddq = _states(arm, 11)
    ref = arm.inverse_dynamics(q, dq, ddq)
    with engine_warnings():
        for k in range(len(q)):
            d.qpos[:], d.qvel[:], d.qacc[:] = q[k], dq[k], ddq[k]
            mujoco.mj_inverse(model, d)
            assert np.linalg.norm(d.qfrc_inverse - ref[k]) <= 1e-9 * np.linalg.norm(ref[k])


@pytest.mark.parametrize("g0", [0.0, 9.81])
@pytest.mark.parametrize("name", ARMS)
def test_mj_forward_is_the_general_chains_forward_dynamics(name, g0):
    arm = _arm(name, g0)
    model = mujoco_model(arm)
    d = mujoco.MjData(model)
    q, dq, _ = _states(arm, 12)
    tau = np.random.default_rng(13).normal(0, 20, (len(q), arm.n_joints - 1))
    ref = arm.forward_dynamics(q, dq, tau)
    with engine_warnings():
        for k in range(len(q)):
            d.qpos[:], d.qvel[:], d.ctrl[:] = q[k], dq[k], tau[k]
            mujoco.mj_forward(model, d)
            assert np.linalg.norm(d.qacc - ref[k]) <= 1e-9 * np.linalg.norm(ref[k])


def test_the_last_links_pose_is_mujocos_centre_line():
    """theta (the line from the passive joint to the centre of mass) from MuJoCo's own frames: xanchor, xipos."""
    arm = _arm("RRR, payload and off-axis", 9.81)
    model = mujoco_model(arm)
    d = mujoco.MjData(model)
    q, _, _ = _states(arm, 14, n=10)
    x, y, th = arm.forward_kinematics(q)
    for k in range(len(q)):
        d.qpos[:] = q[k]
        mujoco.mj_kinematics(model, d)
        base, centre = d.xanchor[-1][:2], d.xipos[-1][:2]
        np.testing.assert_allclose(base, (x[k], y[k]), atol=1e-12)
        along = centre - base
        assert math.isclose(math.atan2(along[1], along[0]), math.remainder(th[k], 2 * math.pi), abs_tol=1e-12)

