"""from_mjcf, check: the plane of motion (normal to the hinges) and gravity in it are found, and stated."""

import math

import pytest

from passive_last_joint import robots


def test_a_vertical_plane_gets_the_full_gravity(xml):
    """Hinges along y, gravity -z: the x-z plane is vertical, g0 = 9.81 and nothing dropped."""
    arm = robots.from_mjcf(xml(a1="0 1 0", a2="0 1 0", a3="0 1 0", gravity="0 0 -9.81"))
    assert arm.g0 == 9.81 and arm.source.notes == ()


def test_gravity_along_the_hinges_is_stated_not_silently_dropped(xml):
    """A horizontal plane (hinges along z, gravity -z): g0 = 0, and a note says that gravity is not used."""
    arm = robots.from_mjcf(xml(gravity="0 0 -9.81"))
    assert arm.g0 == 0.0
    assert arm.source.notes == ("gravity -9.81 m/s^2 along the joint axes does no work on the planar motion: not used",)


def test_a_tilted_plane_keeps_the_component_in_the_plane(xml):
    """Gravity (0, -3, -4) on hinges along z: g0 = 3 (the paper's 9.81 cos psi with 3 = 5 cos psi)."""
    arm = robots.from_mjcf(xml(gravity="0 -3 -4"))
    assert arm.g0 == pytest.approx(3.0, rel=1e-15) and "-4" in arm.source.notes[0]


def test_without_gravity_x_points_from_joint_1_to_joint_2(xml):
    arm = robots.from_mjcf(xml(gravity="0 0 0", p2="0.6 0.8 0"))
    assert arm.g0 == 0.0 and arm.source.notes == ()
    assert arm.source.q_ref[0] == 0.0                       # link 1 lies along the library's x at qpos0
    assert math.isclose(arm.lengths[0], 1.0, rel_tol=1e-14)
