"""General links of a PlanarChain (issue 26): centres of mass (along, across) and barycentral inertias.

Second computations: the rods' own model and the Arm3R (derived with ``LagrangesMethod``) for rod parameters
given explicitly; the parallel-axis theorem for K of a rod with a payload; the same link described with its
centre on its axis and the passive angle shifted, for an off-axis centre; the passive joint's torque along a
plan (zero only when theta is the line to the centre of mass).  MuJoCo's dynamics: tests/engines/test_general_links_on_mujoco.py.
"""

import math

import numpy as np
import pytest

from passive_last_joint import Arm3R, robots
from passive_last_joint.planning import LinkState, plan_transfer

RNG = np.random.default_rng(2026)
CASES = {
    "RRR": ((1.2, 0.8, 0.6), (3.0, 2.0, 0.7), None),
    "PPR": ((0.0, 0.0, 1.0), (10.0, 5.0, 1.0), (0.0, math.pi / 2, 0.0)),
    "RPR": ((1.0, 0.6, 0.8), (2.0, 3.0, 1.5), None),
    "RRRR": ((0.5, 1.5, 1.5, 1.0), (10.0, 10.0, 5.0, 1.0), None),
}


def _rods_given(types, lengths, masses, directions, g0):
    """The chain with the rods' centres and inertias given explicitly (the general model)."""
    centres = tuple((l / 2 if k == "R" else 0.0, 0.0) for k, l in zip(types, lengths))
    inertias = tuple(m * l * l / 12 for m, l in zip(masses, lengths))
    return robots.PlanarChain(types, lengths, masses, g0=g0, directions=directions, centres=centres,
                              inertias=inertias)


def _states(n, k=20):
    return RNG.uniform(-math.pi, math.pi, (k, n)), RNG.normal(0, 2, (k, n))


def _assert_terms_close(a, b, q, dq, tol=1e-12, count=7):
    """``M, c, g, pose, Jt, Jtdot dq`` (and the singularity measure, ``count=7``) agree to ``tol`` relative."""
    for qk, dqk in zip(q, dq):
        for x, y in list(zip(a.dynamics_terms(qk, dqk), b.dynamics_terms(qk, dqk)))[:count]:
            x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
            assert np.linalg.norm(x - y) <= tol * max(np.linalg.norm(y), 1.0)


@pytest.mark.parametrize("types", CASES)
@pytest.mark.parametrize("g0", [0.0, 9.81])
def test_rod_parameters_give_todays_chain(types, g0):
    lengths, masses, directions = CASES[types]
    rods = robots.PlanarChain(types, lengths, masses, g0=g0, directions=directions)
    general = _rods_given(types, lengths, masses, directions, g0)
    assert general.general and not rods.general
    assert general.K == pytest.approx(rods.K, rel=1e-15) and general.theta_offset == 0.0
    q, dq = _states(len(types))
    _assert_terms_close(general, rods, q, dq)


@pytest.mark.parametrize("g0", [0.0, 9.81])
def test_rod_parameters_give_todays_arm3r(g0):
    arm = Arm3R(lengths=(1.5, 1.5, 1.0), masses=(10.0, 5.0, 1.0), g0=g0)
    general = _rods_given("RRR", arm.lengths, arm.masses, None, g0)
    q, dq = _states(3)
    _assert_terms_close(general, arm, q, dq, count=6)    # Arm3R's measure is its own (det J), not sin q2


def test_payload_K_is_the_parallel_axis_theorem():
    """A 1 m, 1 kg rod with 2 kg at its tip: K = I_O / (m d) about the joint, I_O = m l^2 / 3 + M l^2."""
    m, M, l = 1.0, 2.0, 1.0
    d = (m * l / 2 + M * l) / (m + M)
    i_bary = m * l * l / 12 + m * (l / 2 - d) ** 2 + M * (l - d) ** 2
    arm = robots.PlanarChain("RRR", (1.5, 1.5, l), (10.0, 5.0, m + M), centres=((0.75, 0), (0.75, 0), (d, 0)),
                             inertias=(10 * 1.5**2 / 12, 5 * 1.5**2 / 12, i_bary))
    assert arm.K == pytest.approx((m * l * l / 3 + M * l * l) / (m * l / 2 + M * l), rel=1e-14)
    assert arm.K == pytest.approx(14 / 15, rel=1e-14)          # (7/3) / (5/2); 2 l / 3 = 0.667 for the bare rod


def test_centre_on_the_passive_axis_is_refused_in_one_line():
    with pytest.raises(ValueError, match=r"^centres: the last link's centre of mass .* no centre of percussion") as e:
        robots.PlanarChain("RRR", centres=((0.75, 0), (0.75, 0), (0.0, 0.0)))
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("bad, match", [
    (dict(centres=((0.75, 0), (0.75, 0))), "centres must be 3 pairs"),
    (dict(centres=((0.75, 0), (0.75, 0), (math.nan, 0))), "centres must be 3 pairs"),
    (dict(inertias=(1.0, 1.0, -0.1)), "inertias must be 3 finite numbers >= 0"),
    (dict(inertias="abc"), "inertias must be 3 numbers"),
])
def test_bad_links_are_refused_in_one_line(bad, match):
    with pytest.raises(ValueError, match=match):
        robots.PlanarChain("RRR", **bad)


OFF = dict(lengths=(1.2, 0.8, 0.6), masses=(3.0, 2.0, 0.7), g0=9.81)
CENTRES = ((0.5, 0.1), (0.3, -0.05))


@pytest.mark.parametrize("b", [0.12, -0.3])
def test_off_axis_centre_is_the_on_axis_link_turned_by_beta(b):
    """The last link's centre at (a, b) is the link with its centre at (d, 0) whose passive angle is q_n + beta."""
    a = 0.5
    off = robots.PlanarChain("RRR", **OFF, centres=(*CENTRES, (a, b)), inertias=(0.2, 0.1, 0.03))
    on = robots.PlanarChain("RRR", **OFF, centres=(*CENTRES, (math.hypot(a, b), 0.0)), inertias=(0.2, 0.1, 0.03))
    beta = math.atan2(b, a)
    assert off.theta_offset == pytest.approx(beta, rel=1e-15) and off.K == pytest.approx(on.K, rel=1e-15)
    q, dq = _states(3)
    shifted = q + np.array([0.0, 0.0, beta])
    np.testing.assert_allclose(off.mass_matrix(q), on.mass_matrix(shifted), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(off.coriolis(q, dq), on.coriolis(shifted, dq), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(off.gravity(q), on.gravity(shifted), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.stack(off.forward_kinematics(q)), np.stack(on.forward_kinematics(shifted)),
                               atol=1e-12)
    x, y, th = off.forward_kinematics(q[:1])
    np.testing.assert_allclose(np.stack(off.forward_kinematics(off.inverse_kinematics(x, y, th))),
                               np.stack((x, y, th)), atol=1e-12)


@pytest.mark.parametrize("types", ["RRR", "PPR"])
def test_off_axis_last_link_plans_with_zero_passive_torque(types):
    """Along a plan in theta = (link angle + beta), the passive joint needs no torque; without beta it would."""
    lengths, masses, directions = CASES[types]
    arm = robots.PlanarChain(types, lengths, masses, g0=9.81, directions=directions,
                             centres=(*(((l / 2, 0.05) if k == "R" else (0.1, 0.2)) for k, l in
                                        zip(types[:-1], lengths[:-1])), (0.4, 0.15)),
                             inertias=(0.3, 0.2, 0.04))
    start, goal = LinkState(0.5, 1.0, 0.3), LinkState(1.2, 1.2, 1.2)
    plan = plan_transfer(start, goal, 2.0, K=arm.K, g0=arm.g0, xi=(-1.0, -1.0))     # within the RRR's reach
    t = np.linspace(0, plan.T, 101)
    tau = arm.nominal_torques(plan, t)
    assert np.max(np.abs(arm.passive_torque(plan, t))) <= 1e-9 * np.max(np.abs(tau))
    np.testing.assert_allclose(arm.nominal_torques_joint_space(plan, t), tau, rtol=1e-8, atol=1e-8 * np.abs(tau).max())
    # the same centre read as if on the axis (theta without beta) breaks the passive joint's equation
    q, dq, ddq = arm.joint_trajectory(plan, t)
    wrong = arm.inverse_dynamics(q + np.array([0, 0, arm.theta_offset]), dq, ddq)[:, -1]
    assert np.max(np.abs(wrong)) > 1e-3 * np.max(np.abs(tau))
