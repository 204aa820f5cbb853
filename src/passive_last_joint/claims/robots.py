"""Claims of section 3 for other robots: a PPR gantry, a 4R arm, a tilted plane, an arm read from a file with a
payload on its last link (chapter "Other robots"; the payload: :mod:`studies.payload`, issue 26).

The paper states its model and method for any ``(n-1) X_a - R_u`` planar robot
(section 3, "active joints of any type"; section 3.1 and footnote 2 for
``n > 3``; ``g0 = 9.81 cos(psi)`` for a tilted plane) but shows results for a
3R arm only.  Each entry is a :class:`claims.Claim` measured on
:mod:`studies.other_robots` (cached, so the chapter that glues these numbers and plots the
same runs pays once).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .. import paper, robots
from ..studies import other_robots as orb
from ..studies import payload as pay
from ..derivation import tilted_plane
from ..util.cache import lambdify
from .registry import Claim, REPRODUCED, NOT_REPRODUCED, past

#: Tolerances: torque-route agreement (N m or N), passive torque (N m), prediction of the error (m).
ROUTE_TOL = 1e-8
PASSIVE_TOL = 1e-9
PREDICTION_TOL = 1e-6


def _states(arm, rng, count):
    """Random joint states of ``arm`` away from its kinematic singularities."""
    q = rng.uniform(-np.pi, np.pi, size=(count, arm.n_joints))
    if arm.types[-3:-1] == "PP":
        q[:, :-1] = rng.uniform(-2.0, 2.0, size=(count, arm.n_joints - 1))
    else:
        q[:, -2] = rng.choice([-1, 1], count) * rng.uniform(0.3, 2.8, count)
    return q, rng.normal(size=(count, arm.n_joints))


@lru_cache(maxsize=None)
def _arms():
    """Gantry, 4R and tilted 3R (as a chain), all under gravity so that every term is exercised."""
    return (robots.gantry(g0=paper.G), robots.arm_4r(g0=paper.G), orb.case("tilted")[1])


@lru_cache(maxsize=None)
def structure_of_eq7():
    """Largest deviation from the partitioned form (7) in ``q' = (q_1..q_{n-3}, x, y, theta)``.

    Checked at random states: the last column of ``B`` is ``(0, ..., -m d s, m d c, I + m d^2)``,
    the last entries of ``c'`` and ``g'`` are 0 and ``g0 m d c``, and ``B_a`` does not change
    with the passive joint (it depends on ``q_a`` only).  Returns ``{types: deviation}``.
    """
    rng = np.random.default_rng(2002)
    out = {}
    for arm in _arms()[:2]:
        n = arm.n_joints
        q, dq = _states(arm, rng, 16)
        B, c, g = arm.task_space_terms(q, dq)
        th = arm.forward_kinematics(q)[2]
        m, l = arm.masses[-1], arm.lengths[-1]
        d, inertia = l / 2, m * l * l / 12
        col = np.zeros((len(q), n))
        col[:, -3], col[:, -2], col[:, -1] = -m * d * np.sin(th), m * d * np.cos(th), inertia + m * d * d
        q2 = q.copy()
        q2[:, -1] += rng.uniform(-np.pi, np.pi, len(q))
        Ba_moved = arm.task_space_terms(q2, dq)[0][:, :-1, :-1]
        dev = max(np.abs(B[:, :, -1] - col).max(), np.abs(c[:, -1]).max(),
                  np.abs(g[:, -1] - arm.g0 * m * d * np.cos(th)).max(), np.abs(Ba_moved - B[:, :-1, :-1]).max())
        out[arm.types] = float(dev)
    return out


def _judge_structure(value):
    worst = max(value.values())
    ok = worst < 1e-10
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        "largest deviation from the form (7) at 16 random states: "
        + ", ".join(f"{k} {v:.1e}" for k, v in value.items())
        + " (last row of B, c_n = 0, g_n = g0 m d cos(theta), B_a independent of the passive joint)")


@lru_cache(maxsize=None)
def reduced_model_eq11():
    """Under the PFL (10) + (8), the full dynamics give ``ddq_a = a`` and eq. (11) for theta, on every arm.

    Random states and accelerations ``a``; the torques go through the joint-space forward
    dynamics, the resulting task accelerations ``Jt ddq + Jtdot dq`` are compared with
    ``(a, (s a_x - c (a_y + g0)) / K)``.  Returns ``{types: max error}``.
    """
    rng = np.random.default_rng(11)
    out = {}
    for arm in _arms():
        n = arm.n_joints
        q, dq = _states(arm, rng, 16)
        a = rng.normal(scale=3.0, size=(len(q), n - 1))
        tau = arm.torques_from_forces(q, arm.pfl_forces(q, dq, a))
        ddq = arm.forward_dynamics(q, dq, tau)
        acc = np.einsum("...ij,...j->...i", arm.task_jacobian(q), ddq) + arm.jdot_dq(q, dq)
        th = arm.forward_kinematics(q)[2]
        ddth = (np.sin(th) * a[:, -2] - np.cos(th) * (a[:, -1] + arm.g0)) / arm.K
        key = f"{arm.types} (g0 = {arm.g0:g})"
        out[key] = float(max(np.abs(acc[:, :-1] - a).max(), np.abs(acc[:, -1] - ddth).max()))
    return out


def _judge_eq11(value):
    ok = max(value.values()) < 1e-10
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        "max |task acceleration - (a, (s a_x - c (a_y + g0)) / K)| at 16 random states and inputs: "
        + ", ".join(f"{k} {v:.1e}" for k, v in value.items()) + " (rad/s^2, m/s^2)")


def _nominal(name):
    def measure():
        run = orb.nominal(name)
        return run.route_difference, run.max_passive, np.abs(run.tau).max(axis=0)
    return measure


def _judge_nominal(unit):
    def judge(value):
        diff, passive, peaks = value
        ok = diff < ROUTE_TOL and passive < PASSIVE_TOL
        return (REPRODUCED if ok else NOT_REPRODUCED), (
            f"PFL (10) + (8) vs joint-space inverse dynamics: max difference {diff:.1e}; passive torque "
            f"max {passive:.1e} N m; peak |tau| = " + ", ".join(f"{p:.1f}" for p in peaks) + f" {unit}")
    return judge


def _redundant():
    run = orb.nominal("4r")
    _, arm = orb.case("4r")
    qr = arm.redundant_reference(run.t)[0][:, 0]
    return (float(np.abs(run.q[:, 0] - qr).max()), float(np.degrees(run.q[-1, 0] - run.q[0, 0])),
            run.route_difference, run.max_passive)


def _judge_redundant(value):
    dev, turn, diff, passive = value
    ok = diff < ROUTE_TOL and passive < PASSIVE_TOL        # joint 1's own trajectory is imposed: not judged
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"joint 1 follows its own rest-to-rest trajectory ({turn:.1f} deg, deviation {dev:.0e} rad, imposed by "
        f"construction, not judged) while the last link follows the plan: torques by (10) + (8), with a_1 "
        f"entering (10), = inverse dynamics to {diff:.1e} N m (tolerance {ROUTE_TOL:g}), passive torque "
        f"{passive:.1e} N m")


def _tracking(name):
    def measure():
        run = orb.tracking(name)
        r = run.result
        joint = None
        if "joint_error" in r.extra:
            joint = (float(np.abs(r.extra["joint_error"][0]).max()), float(np.abs(r.extra["joint_error"][-1]).max()),
                     run.joint_prediction_gap)
        return r.status, run.initial_error, run.final_error, run.prediction_gap, joint
    return measure


def _judge_tracking(value):
    status, e0, e_end, gap, joint = value
    ok = status == "completed" and gap < PREDICTION_TOL and e_end < 0.2 * e0
    text = (f"{status}; CP error {e0:.3f} m at t = 0, {e_end:.1e} m at T; simulated - (s+2)^4 prediction: "
            f"{gap:.1e} m")
    if joint is not None:
        j0, j_end, j_gap = joint
        ok = ok and j_gap < PREDICTION_TOL
        text += (f"; joint-1 error {np.degrees(j0):.0f} deg -> {np.degrees(j_end):.1e} deg at T, simulated - "
                 f"(s+2)^2 prediction: {j_gap:.1e} rad")
    return (REPRODUCED if ok else NOT_REPRODUCED), text


#: Agreement of ``robots.g0_tilted`` with the gravity derived from the tilted plane's geometry (m/s^2).
G0_TOL = 1e-12


def _tilted_g0():
    """``robots.g0_tilted`` against the in-plane gravity derived by rotating the plane (91 angles in [0, 90] deg)."""
    derived = lambdify(tilted_plane.psi, tilted_plane.in_plane_gravity().subs(tilted_plane.g, robots.G))
    angles = np.linspace(0.0, 90.0, 91)
    diff = max(abs(robots.g0_tilted(a, degrees=True) - float(derived(np.radians(a)))) for a in angles)
    return float(diff), robots.g0_tilted(orb.TILT_DEG, degrees=True), robots.g0_tilted(90.0, degrees=True)


def _judge_tilted_g0(value):
    diff, g60, g90 = value
    ok = diff <= G0_TOL and g90 == 0.0
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"g0_tilted(psi) within {diff:.1e} m/s^2 of the gravity along the tilted plane derived from its rotation "
        f"about the x axis, at 91 angles in [0, 90] deg (tolerance {G0_TOL:g}); g0(60 deg) = {g60!r}, "
        f"g0(90 deg) = {g90!r} (exact)")


#: Agreement of the three K of the payload arm (relative), and the least shift from the rod's 2 l / 3 (m).
K_TOL = 1e-9
K_SHIFT = 0.1
#: Largest final CP error of the payload arm's closed loop on MuJoCo (m).
PAYLOAD_FINAL_TOL = 1e-3


def _payload_K():
    st = pay.study()
    k = st.K_closed
    return (abs(st.arm.K - k) / k, abs(st.urdf_arm.K - k) / k, float(np.abs(st.K_mujoco - k).max() / k), k, st.rod.K)


def _judge_payload_K(value):
    lib, urdf, mj, k, rod = value
    ok = max(lib, urdf, mj) <= K_TOL and k - rod > K_SHIFT
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"K = (I + m d^2) / (m d) = {k:.6f} m for the last link with its 1 kg payload (closed form of the file's "
        f"parts), against 2 l / 3 = {rod:.6f} m of the rod; read from the MJCF {lib:.0e}, from the URDF {urdf:.0e}, "
        f"measured by MuJoCo on the file's own model from (11) {mj:.0e} (relative)")


def _payload_plan():
    st = pay.study()
    p = st.passive
    return (p["payload"], p["equal-K rod"], p["rod"], *st.min_rho)


def _judge_payload_plan(value):
    payload, equal, rod, rho_p, rho_r = value
    ok = payload <= PASSIVE_TOL and equal <= PASSIVE_TOL and rod > 1e3 * PASSIVE_TOL and rho_p > 0 and rho_r > 0
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"along the payload arm's plan the passive torque is {payload:.0e} N m for the payload arm and {equal:.0e} "
        f"N m for a rod arm of the same K (other last link and masses), {rod:.2f} N m for the rod arm of the same "
        f"lengths (K = 2 l / 3); both plans regular, min |rho| {rho_p:.4f} and {rho_r:.4f} m/s^2")


def _payload_tracking():
    st = pay.study()
    r, m = st.tracking, st.mismatch
    return (r.status, float(np.hypot(*r.cp_error[0])), float(np.hypot(*r.cp_error[-1])), m.status)


def _judge_payload_tracking(value):
    status, e0, e_end, mismatch = value
    ok = status == "completed" and e_end < PAYLOAD_FINAL_TOL and e_end < 0.2 * e0
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"on MuJoCo from the file at {pay.CONTROL_RATE:.0f} Hz: {status}, CP error {e0:.3f} m at t = 0, {e_end:.1e} m "
        f"at T (tolerance {PAYLOAD_FINAL_TOL:g}); the rod arm's model driving the same plant: {mismatch}")


CLAIMS = (
    Claim("robots-eq7", "In q' = (q_1..q_{n-3}, x, y, theta) the dynamics of any (n-1)X_a-R_u robot take the "
          "partitioned form (7): a PPR gantry and a 4R arm", "sec. 3, eq. (7)", structure_of_eq7,
          _judge_structure, REPRODUCED, evidence="independent computation", mutate=past(1e-10, "PPR")),
    Claim("robots-eq11", "The PFL (10) reduces any such arm to (11): ddq_a = a and K ddtheta = s a_x - "
          "c (a_y + g0), whatever the active joints", "sec. 3.1, eqs. (10)-(11)", reduced_model_eq11, _judge_eq11,
          REPRODUCED, evidence="independent computation", mutate=past(1e-10, "PPR (g0 = 9.81)")),
    Claim("robots-gantry", "The method holds for a PPR gantry: the plan of sec. 5.1.1 is executed with forces "
          "from (10) and (8) equal to joint-space inverse dynamics, passive torque ~0", "sec. 3, sec. 1 (Imura "
          "et al. 1996)", _nominal("gantry"), _judge_nominal("N"), REPRODUCED, evidence="independent computation",
          mutate=past(ROUTE_TOL, 0)),
    Claim("robots-gantry-tracking", "Tracking on the gantry from the off-path start of sec. 5.1.1: the CP error "
          "decays as (s+2)^4 predicts", "sec. 5, eq. (26)", _tracking("gantry"), _judge_tracking, REPRODUCED,
          evidence="simulation", mutate=past(PREDICTION_TOL, 3)),
    Claim("robots-4r", "4R arm with one redundant joint planned independently: q1 follows its own trajectory, "
          "the accelerations a_1 enter (10) as footnote 2 says", "sec. 3.1, footnote 2", _redundant,
          _judge_redundant, REPRODUCED, evidence="independent computation", mutate=past(ROUTE_TOL, 2)),
    Claim("robots-4r-tracking", "Tracking on the 4R under gravity (slow inverted transfer): CP error as "
          "(s+2)^4 predicts, joint 1 recovers its own trajectory", "sec. 3.1, sec. 5", _tracking("4r"),
          _judge_tracking, REPRODUCED, evidence="simulation", mutate=past(PREDICTION_TOL, 3)),
    Claim("robots-tilted-g0", "A plane tilted by psi has g0 = 9.81 cos(psi); psi = 90 deg is zero gravity",
          "sec. 3, after (7)", _tilted_g0, _judge_tilted_g0, REPRODUCED, evidence="derivation",
          mutate=past(G0_TOL, 0)),
    Claim("robots-tilted", "3R arm on a plane tilted by psi = 60 deg: an inverted transfer with torques from "
          "(10) and (8) = inverse dynamics, passive torque ~0", "sec. 3, sec. 5.2", _nominal("tilted"),
          _judge_nominal("N m"), REPRODUCED, evidence="independent computation", mutate=past(ROUTE_TOL, 0)),
    Claim("robots-tilted-tracking", "Tracking on the tilted plane: the CP error decays as (s+2)^4 predicts",
          "sec. 5, eq. (26)", _tracking("tilted"), _judge_tracking, REPRODUCED, evidence="simulation",
          mutate=past(PREDICTION_TOL, 3)),
    Claim("robots-payload-K", "With a payload at the tip of the last link the centre of percussion moves from "
          "2 l / 3 to K = (I_n + m_n d_n^2) / (m_n d_n) of the general link", "sec. 3, eq. (11)", _payload_K,
          _judge_payload_K, REPRODUCED, evidence="independent computation", mutate=past(K_TOL, 2)),
    Claim("robots-payload-plan", "The plan depends on the last link only through K: its link motion needs no "
          "passive torque on any arm of the same K, and does on the rod arm of the same lengths",
          "sec. 3.1, eq. (11)", _payload_plan, _judge_payload_plan, REPRODUCED, evidence="independent computation",
          mutate=past(PASSIVE_TOL, 1)),
    Claim("robots-payload-tracking", "Tracking the payload arm read from its MJCF file, on MuJoCo with the file's "
          "own model: the CP error converges", "sec. 5, eq. (26)", _payload_tracking, _judge_payload_tracking,
          REPRODUCED, evidence="simulation", mutate=past(PAYLOAD_FINAL_TOL, 2)),
)
