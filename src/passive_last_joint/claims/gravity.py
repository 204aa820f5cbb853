"""Claims of section 5.2.1: inverted transfers and swing-up (chapters 6-7, Figs. 9-15).

Each entry is a :class:`claims.Claim`; the measurement is a function of
:mod:`studies.gravity` (cached, so the chapters that glue these results and plot
the same runs pay for them once).  Already covered by the core claims and not
repeated here: ``fig9-cp``, ``fig11-tilt``, ``swingup-1phase``,
``fig13-swing``, ``fig15-knot``.
"""

from __future__ import annotations

import numpy as np

from ..studies import gravity as gc
from .registry import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, past, scaled  # noqa: F401

#: "Slight" upward motion: at most this fraction of the last link's length.
SLIGHT = 0.25


def _reduced():
    return gc.torque_reduction()


#: "Quite reduced" by a 5 times slower transfer: at least the factor 5^2 of its accelerations.
REDUCED = 25.0


def _judge_reduced(r):
    ok = min(r.interior_ratio) >= REDUCED          # the steps scale as T^-4 by construction: not judged
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"like with like, beyond the static gravity torques: the peaks inside the motion "
        f"(t / T in [{r.INTERIOR:g}, {1 - r.INTERIOR:g}]) {r.interior_fast[0]:.0f}, {r.interior_fast[1]:.1f} N m at "
        f"T = 1 s vs {r.interior_slow[0]:.2f}, {r.interior_slow[1]:.2f} N m at T = 5 s (ratios "
        f"{r.interior_ratio[0]:.0f}, {r.interior_ratio[1]:.0f}; at least 5^2 = {REDUCED:g} required); the steps "
        f"at t = 0 {r.step_fast[0]:.0f}, {r.step_fast[1]:.1f} vs {r.step_slow[0]:.2f}, {r.step_slow[1]:.2f} N m "
        f"(ratios {r.step_ratio[0]:.0f}, {r.step_ratio[1]:.0f}: the same rest pose and v(0) ~ T^-4 make them 5^4 "
        f"= 625 by scaling, not judged); total peaks {r.peak_fast[0]:.0f}, {r.peak_fast[1]:.0f} vs "
        f"{r.peak_slow[0]:.1f}, {r.peak_slow[1]:.1f} N m")


def _growth():
    g = gc.growth_rate("slow")
    return g.rate_measured, g.rate_predicted, g.rate_pendulum, float(np.abs(g.measured).max())


def _judge_growth(value):
    measured, predicted, pendulum, final = value
    ok = abs(measured - predicted) <= 0.05 * predicted and final > 1e3 * gc.PERTURBATION
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"a {gc.PERTURBATION:.0e} rad error on q3 grows at {measured:.3f} 1/s (variational equation of the "
        f"arm under fixed torques: {predicted:.3f} 1/s; link on a prescribed base sqrt(g0/K) = {pendulum:.3f} 1/s) "
        f"and reaches {final:.1f} rad: the link falls")


def _tracking():
    r = gc.tracking_from_perturbed("slow")
    plan, _ = gc.case("slow")
    th_err = np.abs(r.q.sum(axis=1) - plan.sample(r.t).theta)
    return r.status, float(np.abs(r.cp_error).max()), float(th_err[-1])


def _judge_tracking(value):
    status, cp_err, th_end = value
    ok = status == "completed" and cp_err < 1e-5 and th_end < gc.PERTURBATION
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"from the same perturbed start, poles at -2: {status}, max CP error {cp_err:.1e} m, "
        f"theta error at T {th_end:.1e} rad")


def _oscillation():
    return gc.phase_one_motion()


def _judge_oscillation(p):
    ok = p.theta_min < p.theta_start - 1.0 and p.oscillation < 45.0 and p.monotone_after and abs(p.theta_end) < 1e-9
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"theta: {p.theta_start:.0f} -> {p.early_max:.2f} deg (t = {p.t_early_max:.3f} s) -> {p.theta_min:.1f} deg "
        f"(t = {p.t_min:.2f} s, a {p.oscillation:.1f} deg clockwise swing), then increases monotonically to "
        f"{p.theta_end:.0f} deg at T_m")


def _judge_upward(p):
    rise = p.base_rise / p.link_length
    if p.base_rise <= 0:
        verdict = NOT_REPRODUCED
    else:
        verdict = REPRODUCED if rise <= SLIGHT else PARTLY
    return verdict, (
        f"during the counterclockwise rotation the base of the link rises by {p.base_rise:.2f} m "
        f"({100 * rise:.0f} % of l3, at t = {p.t_base_rise:.2f} s) and returns to y = {p.base_end:.2f} m at T_m; "
        f"the CP rises by {p.cp_rise:.3f} m = K, as the boundary conditions impose: upward, but not 'slight'")


def _invert():
    return gc.phase_two_inversion()


def _judge_invert(p):
    ok = p.dtheta_before > 0 and p.dtheta_after < 0 and p.max_dtheta_phase2 <= 1e-9
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"dtheta = {p.dtheta_before:+.2f} rad/s at T_m - {p.delta:g} s, 0 at T_m, {p.dtheta_after:+.2f} rad/s "
        f"at T_m + {p.delta:g} s, then <= 0 on all of phase II (down to {p.min_dtheta_phase2:.1f} rad/s at "
        f"t = {p.t_min_dtheta:.2f} s): one clockwise swing, theta changes by {p.rotation:.0f} deg")


def _jump():
    return gc.knot_torque_jump()


def _judge_jump(k):
    ok = np.abs(k.jump).min() > 1.0 and k.mismatch < 1e-6 * np.abs(k.jump).max() + 1e-5 and k.dflat < 1e-9
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"at t = {k.t:g} s tau1 jumps {k.tau_left[0]:.1f} -> {k.tau_right[0]:.1f} N m ({k.jump[0]:+.1f}), "
        f"tau2 {k.tau_left[1]:.1f} -> {k.tau_right[1]:.1f} N m ({k.jump[1]:+.1f}); the jump of the 4th CP "
        f"derivative ({k.dv[0]:.0f}, {k.dv[1]:.0f}) m/s^4 through the affine map tau(v) predicts it to "
        f"{k.mismatch:.1e} N m")


def _judge_regular(value):
    v, when = value
    ok = v > 1.0
    return (REPRODUCED if ok else NOT_REPRODUCED), f"min |rho| = {v:.3f} m/s^2 at t = {when:.3f} s (exact)"


CLAIMS = (
    Claim("fig12-reduced", "Slow inverted transfer (T = 5 s): the necessary torques are quite reduced",
          "sec. 5.2.1, Figs. 10 and 12", _reduced, _judge_reduced, REPRODUCED, evidence="independent computation",
          mutate=scaled(10.0, "interior_slow")),
    Claim("inverted-open-loop", "Nominal torques alone realize the motion only in nominal conditions: the slow "
          "inverted transfer is open-loop unstable, at the rate of its linearization",
          "sec. 5 (tracking), Figs. 11-12", _growth, _judge_growth, REPRODUCED, evidence="simulation",
          mutate=scaled(1.1, 0)),
    Claim("inverted-tracking", "Feedback (26) removes an initial state error: the slow inverted transfer is "
          "tracked from a perturbed start", "sec. 5 (tracking), Figs. 11-12", _tracking, _judge_tracking,
          REPRODUCED, evidence="simulation", mutate=past(1e-5, 1)),
    Claim("fig13-oscillation", "Swing-up phase I: an initial small oscillation before the counterclockwise "
          "rotation to the horizontal", "sec. 5.2.1, Fig. 13", _oscillation, _judge_oscillation, REPRODUCED,
          evidence="independent computation", mutate=scaled(3.0, "theta_min")),
    Claim("fig13-upward", "Swing-up phase I: the rotation to the horizontal is obtained with a slight upward "
          "motion", "sec. 5.2.1, Fig. 13", _oscillation, _judge_upward, PARTLY, evidence="independent computation",
          mutate=scaled(0.5, "base_rise")),
    Claim("fig13-invert", "Swing-up phase II: the third link inverts its angular velocity at the start and "
          "swings clockwise", "sec. 5.2.1, Fig. 13", _invert, _judge_invert, REPRODUCED,
          evidence="independent computation", mutate=scaled(-1.0, "dtheta_after")),
    Claim("fig15-jump", "The nominal torques jump at the phase transition, because the 4th CP derivative does",
          "sec. 5.2.1, Fig. 15", _jump, _judge_jump, REPRODUCED, evidence="independent computation",
          mutate=scaled(1e-3, "jump")),
    Claim("swingup-regular", "The two-phase swing-up through the horizontal state avoids rho = 0",
          "sec. 5.2 and 5.2.1", gc.swing_up_min_rho, _judge_regular, REPRODUCED, evidence="independent computation",
          mutate=scaled(0.1, 0)),
)
