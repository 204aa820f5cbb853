"""The closed loop on MuJoCo runs the user's own file (issue 26): the same motion as the model regenerated from the
parameters read from it, for the example arm as MJCF and as URDF, and for a file whose joints the map turns
(reversed axes, references, gears, a plane other than x-y)."""

import dataclasses

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint import robots
from passive_last_joint.engines import simulate_tracking_mujoco

START, GOAL = plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, np.radians(45.0))


def _loop(arm, plan, q0):
    return simulate_tracking_mujoco(arm, plan, q0, xi0=-0.1, control_rate=1000.0)   # chapter 12: the rate it needs


@pytest.mark.parametrize("kind", ["mjcf", "urdf"])
def test_the_file_and_the_regenerated_model_give_the_same_motion(kind):
    path = robots.example_arm(kind)
    arm = robots.from_mjcf(path) if kind == "mjcf" else robots.from_urdf(path, passive="wrist")
    plan = plj.plan_transfer(START, GOAL, 10.0, K=arm.K, g0=arm.g0, xi=(-0.1, -0.1))
    q0 = arm.inverse_kinematics(0.5, 0.9, np.radians(15.0))
    own = _loop(arm, plan, q0)
    regenerated = _loop(dataclasses.replace(arm, source=None), plan, q0)
    assert own.status == regenerated.status == "completed"
    assert own.extra["model"] == "file" and "model" not in regenerated.extra
    assert np.max(np.abs(own.q - regenerated.q)) < 1e-9
    assert np.max(np.abs(own.cp - regenerated.cp)) < 1e-9
    assert np.max(np.abs(own.cp_error[-1])) < 1e-3


def test_a_turned_file_gives_the_same_motion(xml):
    """Joint 1 reversed, joint 2 with a reference angle and a gear, the arm in a vertical x-z plane with gravity."""
    text = xml(a1="0 -1 0", a2="0 1 0", a3="0 1 0", gravity="0 0 -9.81", p2="1 0 0", p3="0.8 0 0", x2='ref="10"',
               actuators='<motor joint="j1" gear="-3"/><motor joint="j2" gear="2"/>')
    arm = robots.from_mjcf(text)
    assert arm.g0 == 9.81
    start, goal = plj.LinkState(0.6, 0.9, np.radians(60.0)), plj.LinkState(1.0, 0.7, np.radians(80.0))
    plan = plj.plan_transfer(start, goal, 2.0, K=arm.K, g0=arm.g0, xi=(-1.0, -1.0))
    q0 = arm.inverse_kinematics(0.6, 0.88, np.radians(62.0))
    own = simulate_tracking_mujoco(arm, plan, q0, xi0=-1.0, control_rate=200.0)
    regenerated = simulate_tracking_mujoco(dataclasses.replace(arm, source=None), plan, q0, xi0=-1.0,
                                           control_rate=200.0)
    assert own.status == regenerated.status == "completed"
    assert np.max(np.abs(own.q - regenerated.q)) < 1e-9
