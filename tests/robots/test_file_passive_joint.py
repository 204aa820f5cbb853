"""from_mjcf, check: exactly one passive joint, the last, revolute; ``passive`` names it when nothing tells."""

import pytest

from passive_last_joint import robots

NONE = ""
ALL = '<motor joint="j1"/><motor joint="j2"/><motor joint="j3"/>'


@pytest.mark.parametrize("changes, message", [
    (dict(actuators=ALL), r"^every joint has an actuator: the arm has no passive joint$"),
    (dict(actuators='<motor joint="j1"/>'), r"^joints 'j2', 'j3' have no actuator: more than one passive joint"),
    (dict(actuators='<motor joint="j1"/><motor joint="j3"/>'),
     r"^joint 'j2': the passive joint must be the last of the chain \(the last is 'j3'\)$"),
    (dict(t3="slide", a3="1 0 0"), r"^joint 'j3': the passive joint must be revolute \(a hinge\), it is a slide$"),
    (dict(actuators=NONE), r"^passive: the file has no actuators to tell which joint is passive; name it"),
])
def test_the_passive_joint_is_found_or_refused(xml, changes, message):
    with pytest.raises(ValueError, match=message):
        robots.from_mjcf(xml(**changes))


def test_passive_names_it_when_the_file_has_no_actuators(xml):
    arm = robots.from_mjcf(xml(actuators=NONE), passive="j3")
    assert arm.source.actuators is None and arm.n_joints == 3


@pytest.mark.parametrize("passive, message", [
    ("j9", r"^passive: no joint 'j9' in the file \(joints: j1, j2, j3\)$"),
    ("j2", r"^passive: joint 'j2' has an actuator, 'm2'$"),
])
def test_a_wrong_name_is_refused(xml, passive, message):
    with pytest.raises(ValueError, match=message):
        robots.from_mjcf(xml(), passive=passive)


def test_a_name_that_agrees_with_the_actuators_is_accepted(xml):
    assert robots.from_mjcf(xml(), passive="j3") == robots.from_mjcf(xml())
