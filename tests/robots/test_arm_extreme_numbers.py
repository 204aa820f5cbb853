"""Arm3R over the full range of finite lengths and masses: finite torques or one-line ValueError, no warning."""

from __future__ import annotations

import math
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import passive_last_joint as plj
from passive_last_joint.robots.arm3r import ARM_RANGE

ANY = st.floats(min_value=5e-324, allow_infinity=False)
LENGTH = st.one_of(ANY, st.floats(0.3, 3.0), st.floats(0.3, 3.0))
MASS = st.one_of(ANY, st.floats(0.1, 20.0), st.floats(0.1, 20.0))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.tuples(LENGTH, LENGTH, LENGTH), st.tuples(MASS, MASS, MASS), st.sampled_from([0.0, 9.81]))
def test_arm_lengths_and_masses_over_all_finite_doubles(lengths, masses, g0):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            arm = plj.Arm3R(lengths=lengths, masses=masses, g0=g0)
            plan = plj.plan_transfer(plj.LinkState(1.2, 0.8, math.radians(-60.0)),
                                     plj.LinkState(1.8, 1.0, math.radians(-30.0)), 5.0, K=arm.K, g0=g0,
                                     xi=(-12.0, -12.0))
            t = np.linspace(0.0, plan.T, 11)
            tau = arm.nominal_torques(plan, t)
            q, dq, _ = arm.joint_trajectory(plan, t)
        except ValueError as exc:
            assert str(exc) and "\n" not in str(exc)
            if not all(ARM_RANGE[0] <= v <= ARM_RANGE[1] for v in (*lengths, *masses)):
                assert "outside" in str(exc)
            return
    assert np.all(np.isfinite(tau)) and np.all(np.isfinite(q)) and np.all(np.isfinite(dq))
