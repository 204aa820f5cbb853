"""Every arm honours the interface of :class:`robots.PassiveLastJointArm`: same method names, same parameters.

A subclass may add optional parameters after the base's, never rename, reorder or drop one:
code written against the base class (the generic closed loop, the claims of chapter 11) must
run on any arm.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from passive_last_joint.robots import Arm3R, PassiveLastJointArm, PlanarChain


def _methods(cls):
    return {name: f for name, f in vars(cls).items() if callable(f) and not name.startswith("_")}


@pytest.mark.parametrize("cls", [Arm3R, PlanarChain])
def test_overrides_keep_the_base_signature(cls):
    base = _methods(PassiveLastJointArm)
    for name, f in _methods(cls).items():
        if name not in base:
            continue
        want = list(inspect.signature(base[name]).parameters.values())
        have = list(inspect.signature(f).parameters.values())
        assert [p.name for p in have[:len(want)]] == [p.name for p in want], f"{cls.__name__}.{name}"
        assert all(p.default is not inspect.Parameter.empty or p.kind is p.VAR_KEYWORD for p in have[len(want):]), \
            f"{cls.__name__}.{name} adds a required parameter"


def test_arm3r_pfl_forces_by_the_base_route_equal_the_printed_form():
    """(10) from joint states (generic Schur complement) and from the link's state (the paper's printed B_hat)."""
    arm = Arm3R(g0=9.81)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 3)
        q[1] = rng.uniform(0.3, 2.8) * -1.0          # the arm's "up" branch, away from sin q2 = 0
        dq = rng.normal(size=3)
        a = rng.normal(size=2)
        x, y, th = (float(v) for v in arm.forward_kinematics(q))
        dx, dy, dth = (float(v) for v in arm.task_velocity(q, dq))
        generic = arm.pfl_forces(q, dq, a)
        printed = arm.pfl_forces_at(x, y, th, dx, dy, dth, a[0], a[1])
        np.testing.assert_allclose(generic, printed, rtol=1e-10, atol=1e-9)
