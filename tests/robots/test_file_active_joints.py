"""from_mjcf, check: at least two active joints before the passive one."""

import pytest

from passive_last_joint import robots

TWO = """<mujoco><worldbody><body name="b1"><joint name="j1" type="hinge" axis="0 0 1"/>
<inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>
<body name="b2" pos="1 0 0"><joint name="j2" type="hinge" axis="0 0 1"/>
<inertial pos="0.5 0 0" mass="1" diaginertia="0.1 0.1 0.1"/></body></body></worldbody>
<actuator><motor joint="j1"/></actuator></mujoco>"""


def test_one_active_joint_is_refused():
    with pytest.raises(ValueError, match=r"^joint 'j2': at least two active joints must come before the passive "
                                         r"one, the file has 1$"):
        robots.from_mjcf(TWO)


def test_a_file_without_joints_is_refused():
    with pytest.raises(ValueError, match=r"^the file has no joints$"):
        robots.from_mjcf('<mujoco><worldbody><body><geom size="0.1"/></body></worldbody></mujoco>')
