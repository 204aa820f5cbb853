"""Claims of section 2.1: dynamic feedback linearization vs. differential flatness (chapter 8).

Each entry is a :class:`claims.Claim`; the measurements are the cached
functions of :mod:`studies.flatness` (shared with the chapter, so each runs once per
process).  Thresholds are fixed here, before looking at the numbers: "the same
plan" is agreement to 1e-9, "recovers" is a final CP error below 1e-5 m and a
final angle error below 1e-3 deg, "does not converge" is a final CP error
larger than the initial one.
"""

from __future__ import annotations

from ..studies import flatness as fl
from .registry import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, past, scaled  # noqa: F401

#: Agreement required between point_to_point and plan_transfer.
SAME_PLAN = 1e-9
#: "Recovered": final CP error (m) and final theta error (deg).
RECOVERED_CP, RECOVERED_THETA_DEG = 1e-5, 1e-3
#: The small initial error of the local question: the passive joint turned by this (rad).
SMALL_ERROR = 1e-3


def _planning():
    return fl.compare_with_plan()


def _judge_planning(c):
    ok = c["coefficients"] <= SAME_PLAN and c["states"] <= SAME_PLAN
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"control.flatsys.point_to_point, PolyFamily(8, T), warnings as errors: coefficients within "
        f"{c['coefficients']:.1e} of plan_transfer's, robot + compensator states (its reverse map (23)) within "
        f"{c['states']:.1e} on 201 times (tolerance {SAME_PLAN:g})")


#: "The reconstructed link turns over": a jump of theta between two samples (rad); a smooth motion moves by
#: ~1e-3 rad per sample here.
THETA_JUMP = 1.0


def _singularity():
    return fl.singular_transfer()


def _judge_singularity(v):
    ok = v["theta_jump"] >= THETA_JUMP and v["planner"] == "refused" and v["exact_min_abs_rho"] <= 1e-9 * v["rho_ends"]
    (x0, xg, T, xi) = fl.SINGULAR_TASK
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"a straight-line task ({x0[0]:g}, {x0[1]:g}, {x0[2]:g}) -> ({xg[0]:g}, {xg[1]:g}, {xg[2]:g}), T = {T:g} s, "
        f"xi = ({xi[0]:g}, {xi[1]:g}): control.flatsys.point_to_point plans it with {v['warnings']} warning(s), "
        f"its |rho| falls from {v['rho_ends']:.2f} to {v['min_abs_rho']:.1e} m/s^2 on 4001 times and the state its "
        f"reverse map (23) reconstructs turns the link by {v['theta_jump']:.2f} rad between two samples at "
        f"t = {v['t_jump']:.2f} s; the linearization's planner {v['planner']} it (exact min |rho| = "
        f"{v['exact_min_abs_rho']:.1e}): avoiding rho = 0 is left to the planner in both frameworks")


def _tracking():
    s = fl.section21_comparison()
    return s.summary(s.linearizing), {w: s.summary(r) for w, r in s.pd.items()}, s.summary(s.open_loop)


def _judge_tracking(value):
    lin, pd, ol = value
    recovered = (lin["status"] == "completed" and lin["cp_final"] < RECOVERED_CP
                 and lin["theta_final_deg"] < RECOVERED_THETA_DEG)
    not_converged = all(p["cp_final"] > p["cp_initial"] for p in pd.values())
    verdict = REPRODUCED if (recovered and not_converged) else (PARTLY if recovered else NOT_REPRODUCED)
    pds = "; ".join(f"omega = {w:g}: {p['cp_final']:.2f} m, {p['theta_final_deg']:.0f} deg"
                    for w, p in pd.items())
    return verdict, (
        f"from (0.5, 0.9, 15 deg), CP {lin['cp_initial']:.3f} m off: the linearizing feedback ends "
        f"{lin['cp_final']:.1e} m and {lin['theta_final_deg']:.0e} deg from the plan; nominal torques + joint PD "
        f"end at CP error, theta error {pds}; nominal torques alone {ol['cp_final']:.2f} m, "
        f"{ol['theta_final_deg']:.0f} deg")


def _local():
    s = fl.section21_comparison(q3_offset=SMALL_ERROR)
    return s.summary(s.linearizing), {w: s.summary(r) for w, r in s.pd.items()}


def _judge_local(value):
    lin, pd = value
    decays = lin["cp_final"] < 1e-2 * lin["cp_initial"]
    grows = all(p["cp_final"] > 10 * p["cp_initial"] for p in pd.values())
    verdict = REPRODUCED if (decays and grows) else NOT_REPRODUCED
    pds = ", ".join(f"{p['cp_final'] / p['cp_initial']:.0f}x (omega = {w:g})" for w, p in pd.items())
    return verdict, (
        f"a {SMALL_ERROR:g} rad error on the passive joint at the plan's start: the joint PD around the flat "
        f"feed-forward multiplies the CP error by {pds} over the 10 s, while the linearizing feedback "
        f"divides it by {lin['cp_initial'] / lin['cp_final']:.0e}: the naive design in the original coordinates "
        f"is not even locally stabilizing")


CLAIMS = (
    Claim("flat-planning", "Planning through a flat output gives the same result as inverting the linearizing "
          "coordinates: control.flatsys.point_to_point reproduces plan_transfer", "sec. 2.1",
          _planning, _judge_planning, REPRODUCED, evidence="independent computation",
          mutate=past(SAME_PLAN, "coefficients")),
    Claim("flat-singular", "Singularities of the state transformation affect both techniques and must be "
          "avoided when planning y_d(t)", "sec. 2.1", _singularity, _judge_singularity, REPRODUCED,
          evidence="independent computation", mutate=scaled(1e-3, "theta_jump")),
    Claim("flat-tracking", "Dynamic feedback linearization recovers initial state errors; a flatness "
          "feed-forward with a PD in the original coordinates does not", "sec. 2.1",
          _tracking, _judge_tracking, REPRODUCED, evidence="simulation", mutate=past(RECOVERED_CP, 0, "cp_final")),
    Claim("flat-local", "A flatness-based tracker needs a nonlinear stabilizer in the original coordinates "
          "(often of local validity only)", "sec. 2.1", _local, _judge_local, REPRODUCED, evidence="simulation",
          mutate=scaled(1e4, 0, "cp_final")),
)
