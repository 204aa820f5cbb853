"""Claims of section 5.1.1: the zero-gravity transfer and tracking (chapters 4-5, Figs. 4-8).

Each entry is a :class:`claims.Claim`; the measurement is a library function.
The simulations behind them are cached in :mod:`studies.zero_gravity` (one run per
process, shared with the chapters).
"""

from __future__ import annotations

import numpy as np

from ..studies import zero_gravity as zg
from ..tracking import error_dynamics as ed
from .registry import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, past, scaled  # noqa: F401

# ----------------------------------------------------------------- Figs. 4-6 (the plan)

#: "around t = 6 s": the window the peaks must fall in, the printed number to its last digit (as the 270 degrees of
#: Fig. 13): 6 +- 0.5 s.  Was 5-7 s: a transfer time of 11 s instead of 10 (a mutant of the case data) put every
#: peak at 6.7-6.9 s, inside it (issue 20).
PEAK_WINDOW = (5.5, 6.5)


def _in_window(t):
    return PEAK_WINDOW[0] <= t <= PEAK_WINDOW[1]


def torque_peaks():
    """Peak |tau1|, |tau2| of the nominal torques and their times."""
    m = zg.zero_gravity_nominal()
    return tuple(zg.peak(m.t, m.tau[:, k]) for k in range(2))


def _judge_torque_peaks(value):
    (p1, t1), (p2, t2) = value
    ok = _in_window(t1) and _in_window(t2)
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"max |tau1| = {p1:.1f} N m at t = {t1:.2f} s, max |tau2| = {p2:.1f} N m at t = {t2:.2f} s")


def joint_speed_peaks():
    """Peak |dq_i| along the plan with their times, and the largest |dq_i| outside the window."""
    m = zg.zero_gravity_nominal()
    out = (m.t < PEAK_WINDOW[0]) | (m.t > PEAK_WINDOW[1])
    return tuple((*zg.peak(m.t, m.dq[:, k]), float(np.abs(m.dq[out, k]).max())) for k in range(3))


def _judge_joint_speeds(value):
    ok = all(_in_window(t) for _, t, _ in value)
    text = "; ".join(f"|dq{k + 1}| {p:.2f} rad/s at {t:.2f} s" for k, (p, t, _) in enumerate(value))
    second = ", ".join(f"{o:.2f}" for _, _, o in value)
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"{text} (outside [{PEAK_WINDOW[0]:g}, {PEAK_WINDOW[1]:g}] s at most {second} rad/s, near t = 1.3 s)")


def rotation_about_cp():
    """At the peak of |dtheta|: distance of the instantaneous centre of rotation from the CP, over K."""
    m = zg.zero_gravity_nominal()
    i = int(np.argmax(np.abs(m.sample.dtheta)))
    along, across = zg.rotation_centre(m.sample)
    cp_speed = float(np.hypot(*m.sample.flat[i, 1]))
    return float(np.hypot(along[i], across[i]) / m.plan.K), float(m.t[i]), float(abs(m.sample.dtheta[i])), cp_speed


def _judge_rotation(value):
    ratio, t, w, v = value
    ok = ratio < 0.25 and _in_window(t)
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"at t = {t:.2f} s (|dtheta| = {w:.2f} rad/s, CP speed {v:.2f} m/s) the link turns about a point "
        f"{ratio:.2f} K from its CP (the base is at K)")


def open_loop_goal_error():
    """Final pose error of the open-loop replay of the nominal torques at rtol = atol = 1e-8."""
    r = zg.open_loop(1e-8)
    return (max(r["position"], r["angle"]) if r["status"] == "completed" else float("inf")), r["cp_error"]


def _judge_open_loop(value):
    err, cp = value
    ok = err < 1e-6
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"final pose error {err:.1e} (m, rad), CP within {cp:.1e} m of the plan (rtol = atol = 1e-8; "
        "tolerance 1e-6)")


# ----------------------------------------------------------------- Figs. 7-8 (tracking)

def decay_rate():
    """Exponential rate fitted to the simulated CP errors (cubic times exponential)."""
    c = zg.paper_tracking()
    return ed.decay_fit(c.result.t, c.result.cp_error).rate


def _judge_rate(value):
    ok = abs(value - 2.0) <= 1e-3 * 2.0
    return (REPRODUCED if ok else NOT_REPRODUCED), f"fitted rate {value:.6f} 1/s (prescribed 2, tolerance 0.1 %)"


#: Agreement required between the simulated CP error and the linear prediction (m).
PREDICTION_TOL = 1e-6


def linear_prediction_gap():
    """Max |simulated - predicted| CP error (nonlinear closed loop vs ``ct.initial_response``), and the tube.

    The tube is what the gap implies: every point of the link is within K of its CP, so within
    K + |e(t)| of the desired CP; ``margin`` is the largest excess over K + |e_predicted(t)|.
    """
    c = zg.paper_tracking()
    bound = c.arm.K + np.linalg.norm(c.predicted, axis=1)
    tb = zg.link_tube(c.arm, c.result.q, c.desired.flat[:, 0], bound)
    return c.prediction_error, tb["margin"], float(c.arm.K)


def _judge_prediction(value):
    gap, margin, K = value
    ok = gap <= PREDICTION_TOL
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"{gap:.2e} m (tolerance {PREDICTION_TOL:g} m); so the link stays in the tube of radius K + |e_pred(t)| "
        f"around the desired CP, known before the simulation (K = {K:.4f} m; max (distance - radius) = {margin:.1e} m, "
        f"at most the gap by the triangle inequality)")


def final_pose_error():
    """Final |x - x_d|, |y - y_d|, |theta - theta_d| of the tracking run, and the initial angle error."""
    c = zg.paper_tracking()
    x, y, th = c.arm.forward_kinematics(c.result.q[-1])
    d = c.desired
    err = max(abs(x - d.x[-1]), abs(y - d.y[-1]), abs(th - d.theta[-1]))
    return float(err), float(np.degrees(abs(c.theta[0] - d.theta[0])))


def _judge_final_pose(value):
    err, th0 = value
    ok = err < 1e-4
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"final pose error {err:.1e} (m, rad), tolerance 1e-4; the start is {th0:.0f} deg and 0.1 m off")


def flipped_branch():
    """xi(0) = +0.1: CP error vs prediction, link angle offset at 6 s, how the run ends, reach limit."""
    c = zg.flipped_start()
    r = c.result
    i = int(np.argmin(np.abs(r.t - 6.0)))
    offset = float(np.degrees(c.theta[i] - c.desired.theta[i]))
    t_reach, _ = zg.flipped_reach_time()
    return (c.prediction_error, float(np.linalg.norm(r.cp_error[i])), offset, r.status, float(r.t_stop),
            t_reach)


def _judge_flipped(value):
    gap, e6, offset, status, t_stop, t_reach = value
    cp_ok = gap < 1e-6
    flipped = abs(abs(offset) - 180.0) < 5.0
    verdict = PARTLY if (cp_ok and flipped) else (REPRODUCED if cp_ok else NOT_REPRODUCED)
    return verdict, (
        f"xi(0) = +0.1: the CP error follows the linear prediction (gap {gap:.1e} m, |e| = {e6:.1e} m at 6 s) "
        f"but theta - theta_d = {offset:.1f} deg at 6 s (the other branch of (23)); that branch leaves the "
        f"arm's reach at t = {t_reach:.2f} s and the run ends '{status}' at {t_stop:.3f} s")


CLAIMS = (
    Claim("fig6-torques", "Peak torques around t = 6 s", "sec. 5.1.1, Fig. 6", torque_peaks,
          _judge_torque_peaks, REPRODUCED, evidence="independent computation", mutate=scaled(0.5, 0, 1)),
    Claim("fig5-speeds", "High joint velocities around t = 6 s", "sec. 5.1.1, Fig. 5", joint_speed_peaks,
          _judge_joint_speeds, REPRODUCED, evidence="independent computation", mutate=scaled(0.5, 0, 1)),
    Claim("fig4-cp-rotation", "Around t = 6 s the third link rotates rapidly, approximately around its CP",
          "sec. 5.1.1, Fig. 4", rotation_about_cp, _judge_rotation, REPRODUCED, evidence="independent computation",
          mutate=scaled(2.0, 0)),
    Claim("fn3-open-loop", "The nominal torques, replayed on the robot dynamics, realise the planned motion",
          "sec. 5.1.1, footnote 3", open_loop_goal_error, _judge_open_loop, REPRODUCED, evidence="simulation",
          mutate=past(1e-6, 0)),
    Claim("fig7-rate", "The CP errors decay at the prescribed exponential rate (poles at -2)",
          "sec. 5.1.1, Fig. 7", decay_rate, _judge_rate, REPRODUCED, evidence="simulation", mutate=scaled(1.01)),
    Claim("fig7-linear", "The CP errors obey the linear error dynamics (26): max |simulated - predicted|; hence the "
          "passive link stays in a tube of width 2K around the CP, its motion predictable",
          "sec. 5, (22) and (26); Fig. 7", linear_prediction_gap, _judge_prediction, REPRODUCED,
          evidence="simulation", mutate=past(PREDICTION_TOL, 0)),
    Claim("fig8-converge", "From the off-path start the link converges to the planned motion",
          "sec. 5.1.1, Fig. 8", final_pose_error, _judge_final_pose, REPRODUCED, evidence="simulation",
          mutate=past(1e-4, 0)),
    Claim("global-tracking", "The tracking is globally exponentially convergent (for any initial state with rho != 0)",
          "abstract; sec. 2.1 and 5", flipped_branch, _judge_flipped, PARTLY, evidence="simulation",
          mutate=scaled(0.5, 2)),
)
