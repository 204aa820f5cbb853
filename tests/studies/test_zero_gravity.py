"""The measurements of chapters 4-5 on the zero-gravity case (studies.zero_gravity)."""

from types import SimpleNamespace

import numpy as np
import pytest

from passive_last_joint import tracking
from passive_last_joint.studies import zero_gravity as an


@pytest.fixture(scope="module")
def case(zero_gravity):
    return zero_gravity


def test_designs():
    labels = [d.label for d in an.designs()]
    assert "all at -2 (paper)" in labels and "all at -1" in labels
    for d in an.designs():
        tracking.tracking_gains(d.poles)


# ----------------------------------------------------------------- geometry of the link

def test_rotation_centre():
    # pure rotation about the CP: the centre is the CP; a translation: undefined
    flat = np.zeros((3, 5, 2))
    flat[:, 1] = [[0.0, 0.0], [0.3, 0.0], [0.3, 0.0]]
    s = SimpleNamespace(flat=flat, dtheta=np.array([2.0, 1.0, 0.0]), theta=np.array([0.0, 0.0, 0.0]))
    with np.errstate(invalid="ignore"):
        along, across = an.rotation_centre(s)
    np.testing.assert_allclose([along[0], across[0]], 0.0)
    # CP moving along +x with w = 1: v_p = v_cp + w perp(p - cp) = 0 at p - cp = (0, 0.3)
    np.testing.assert_allclose([along[1], across[1]], [0.0, 0.3])
    assert np.isnan(along[2]) or np.isinf(along[2])


def test_link_tube(case):
    _, arm = case
    q = arm.inverse_kinematics(np.array([1.0, 1.2]), np.array([1.0, 0.5]), np.array([0.3, 2.0]))
    x, y, th = arm.forward_kinematics(q)
    cp = np.stack([x + arm.K * np.cos(th), y + arm.K * np.sin(th)], -1)
    tb = an.link_tube(arm, q, cp, np.full(2, arm.K))
    np.testing.assert_allclose(tb["base"], arm.K)
    assert tb["margin"] == pytest.approx(0.0, abs=1e-12)      # the base is the farthest point, at K
    shifted = an.link_tube(arm, q, cp + [0.1, 0.0], np.full(2, arm.K + 0.1))
    assert shifted["margin"] <= 1e-12


def test_peak():
    t = np.linspace(0, 1, 5)
    assert an.peak(t, [0.0, -3.0, 2.0, 1.0, 0.0]) == (3.0, 0.25)


def test_flipped_branch_leaves_the_reach(case):
    plan, arm = case
    t_reach, radius = an.flipped_reach_time()
    assert 6.2 < t_reach < 6.3
    assert radius.max() > sum(arm.lengths[:2]) > radius[0]
    s = plan.sample(np.linspace(0, plan.T, 2001))     # the planned branch stays well inside
    assert np.hypot(s.x, s.y).max() < sum(arm.lengths[:2]) - 0.3
