"""from_mjcf, check: all joint axes parallel (hinges) or in the plane (slides), so that the motion is planar."""

import pytest

from passive_last_joint import robots


def test_a_hinge_across_the_others_is_refused(xml):
    with pytest.raises(ValueError, match=r"^joint 'j2': its axis is not parallel to 'j1''s: the motion is not planar$"):
        robots.from_mjcf(xml(a2="0 1 1"))


def test_a_slide_along_the_hinges_is_refused(xml):
    with pytest.raises(ValueError, match=r"^joint 'j2': the slide is not in the plane normal to 'j1''s axis"):
        robots.from_mjcf(xml(t2="slide", a2="0 0.1 1", p3="0 0 0"))


def test_reversed_hinges_are_parallel(xml):
    arm = robots.from_mjcf(xml(a2="0 0 -1"))
    assert arm.source.signs == (1.0, -1.0, 1.0)
