"""from_mjcf, check: only plain motors on joints are read (gear allowed); others are refused."""

import pytest

from passive_last_joint import robots


@pytest.mark.parametrize("actuators, message", [
    ('<position name="p" joint="j1" kp="10"/><motor joint="j2"/>', r"^actuator 'p': only plain motors are read"),
    ('<motor name="m" joint="j1" ctrlrange="-1 1" ctrllimited="true"/><motor joint="j2"/>',
     r"^actuator 'm': only plain motors are read"),
    ('<motor name="m1" joint="j1"/><motor name="m1b" joint="j1"/><motor joint="j2"/>',
     r"^joint 'j1': more than one actuator$"),
])
def test_other_actuators_are_refused(xml, actuators, message):
    with pytest.raises(ValueError, match=message):
        robots.from_mjcf(xml(actuators=actuators))


def test_gears_are_read(xml):
    arm = robots.from_mjcf(xml(actuators='<motor joint="j1" gear="50"/><motor joint="j2" gear="-2"/>'))
    assert [g for _, g in arm.source.actuators] == [50.0, -2.0]
