"""from_mjcf, check: one serial chain of hinge and slide joints, one joint per body."""

import pytest

from passive_last_joint import robots


def test_a_ball_joint_is_refused(xml):
    with pytest.raises(ValueError, match=r"^joint 'j2': only hinge and slide joints make a planar chain$"):
        robots.from_mjcf(xml(t2="ball", a2="0 0 1"))


def test_two_joints_on_one_body_are_refused(xml):
    with pytest.raises(ValueError, match=r"^body 'b2': 2 joints on one body; give each joint a body$"):
        robots.from_mjcf(xml(x2='/><joint name="j2b" type="hinge" axis="0 0 1"'))


def test_a_branch_is_refused(xml):
    world = ('<body name="other" pos="3 0 0"><joint name="k" type="hinge" axis="0 0 1"/>'
             '<inertial pos="0.1 0 0" mass="1" diaginertia="0.1 0.1 0.1"/></body>')
    with pytest.raises(ValueError, match=r"^body 'other': the jointed bodies do not form one serial chain"):
        robots.from_mjcf(xml(world=world))


def test_a_slide_must_carry_the_next_joint_on_its_axis(xml):
    with pytest.raises(ValueError, match=r"^joint 'j3': it lies 0.2 m off the axis of the slide 'j2'"):
        robots.from_mjcf(xml(t2="slide", a2="1 0 0", p3="0.5 0.2 0"))
    arm = robots.from_mjcf(xml(t2="slide", a2="1 0 0", p3="0.5 0 0"))
    assert arm.types == "RPR" and arm.source.q_ref[1] == pytest.approx(0.5, rel=1e-15)
