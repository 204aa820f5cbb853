"""Claims on the paper's figures of section 5 (Figs. 4-15): the headline statement of each case."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .. import paper
from ..planning import LinkState, plan_transfer
from ..studies import gravity as gravity_study
from .registry import NOT_REPRODUCED, REPRODUCED, Claim, past, scaled

__all__ = ["CLAIMS"]


@lru_cache(maxsize=None)
def _case_plan(name):
    return paper.case_plan({c.name: c for c in paper.CASES}[name], check=False)


#: "A decrease of the regularity index": min |rho| at most this fraction of |rho| at the ends.
RHO_DECREASE = 0.5
#: "Corresponding to a rapid rotation": the dip within this time of the peak of |dtheta| (s).
RHO_DIP_NEAR = 0.1


def _zero_gravity_rho_dip():
    """Exact min |rho|, its time, |rho| at the ends, and the time of the peak of |dtheta| (4001 times)."""
    plan = _case_plan(paper.ZERO_GRAVITY.name)
    value, when = plan.min_abs_rho()
    s = plan.sample(np.linspace(0.0, plan.T, 4001))
    ends = float(min(abs(s.rho[0]), abs(s.rho[-1])))
    return value, when, ends, float(s.t[np.argmax(np.abs(s.dtheta))])


def _judge_rho_dip(value):
    v, when, ends, t_rotation = value
    ok = v <= RHO_DECREASE * ends and abs(when - t_rotation) <= RHO_DIP_NEAR
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"|rho| falls from {ends:.2f} m/s^2 at the ends to {v:.4f} at t = {when:.2f} s ({100 * (1 - v / ends):.0f} % "
        f"lower; a decrease means at least {100 * (1 - RHO_DECREASE):.0f} %), {abs(when - t_rotation):.3f} s from the "
        f"peak of |dtheta| at t = {t_rotation:.2f} s (within {RHO_DIP_NEAR:g} s)")


#: CP height: the closed loop keeps it to this (m).
CP_HEIGHT_TOL = 1e-6


def _inverted_cp_height():
    return gravity_study.closed_loop_cp_height("fast")


def _judge_cp_height(value):
    dev, travel, status = value
    ok = status == "completed" and dev <= CP_HEIGHT_TOL
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"closed loop (26) on the arm from the plan's start, CP from the simulated joint angles: its height stays "
        f"within {dev:.1e} m of y = 1 + K while it travels {travel:.2f} m ({status}; tolerance {CP_HEIGHT_TOL:g} m)")


def _inverted_slow_tilt():
    out = []
    for case in (paper.INVERTED_FAST, paper.INVERTED_SLOW):
        plan = _case_plan(case.name)
        s = plan.sample(np.linspace(0, plan.T, 2001))
        out.append(float(np.degrees(np.abs(s.theta - np.pi / 2).max())))
    return tuple(out)


def _judge_tilt(value):
    fast, slow = value
    ok = slow < 5.0 and slow < fast / 5
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"max |theta - 90 deg| = {slow:.2f} deg at T = 5 s vs {fast:.1f} deg at T = 1 s")


#: The paper prints 270 degrees: agreement to its last digit.
SWING_TOL_DEG = 0.5


def _swing_up_swing():
    return gravity_study.phase_two_travel()


def _judge_swing(value):
    cw, ccw = value
    ok = abs(cw - 270.0) <= SWING_TOL_DEG and ccw <= SWING_TOL_DEG
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"phase II: the link travels {cw:.3f} deg clockwise and {ccw:.3f} deg counterclockwise (integral of "
        f"max(-dtheta, 0) and max(dtheta, 0); tolerance {SWING_TOL_DEG:g} deg)")


def _swing_up_single_phase():
    c = paper.SWING_UP
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in (c.states[0], c.states[-1]))
    plan = plan_transfer(s, g, c.T, K=c.K, g0=c.g0, xi=(c.xi[0], c.xi[-1]), check=False)
    f = plan.flat(np.linspace(0, c.T, 2001), 4)
    return float(np.abs(f[:, 1:, 0]).max()), plan.min_abs_rho()


def _judge_single_phase(value):
    y1_motion, (rho_min, when) = value
    ok = y1_motion < 1e-12 and rho_min < 1e-9
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"max |y1 derivatives| = {y1_motion:.1e}; rho = {rho_min:.1e} at t = {when:.3f} s")


#: "Continuous up to the 3rd derivative": both phases meet the printed knot vector to this (m/s^k).
KNOT_TOL = 1e-9
#: "Only": the 4th derivative jumps by at least this fraction of its largest |y^[4]| over the plan.
KNOT_JUMP = 0.01


#: The intermediate state of the swing-up as printed in 5.2.1: (x_m, y_m, theta_m) = (0.75, 1, 0 deg) at rest,
#: T_m = 1 s, xi_m = -10 m/s^2, eta_m = 0; K = 2/3 (l3 = 1 m, 5.1.1); g0 = 9.81 m/s^2 (gravity: the paper's
#: vertical plane, psi = 0; it prints no value).  The paper's numbers, not the case data: a mistyped knot, or
#: another gravity, in ``paper.SWING_UP`` is then told from them (issue 20).
PRINTED_KNOT = {"x": 0.75, "y": 1.0, "theta": 0.0, "T_m": 1.0, "xi": -10.0, "eta": 0.0, "K": 2.0 / 3.0,
                "g0": paper.G}


def _knot_continuity():
    """Both phases at the knot T_m against the boundary vector printed for the intermediate state (sec. 5.2,
    ``paper.printed_boundary_conditions("intermediate_theta0")`` at the knot state printed in 5.2.1,
    :data:`PRINTED_KNOT`), and the jump of the 4th derivative there against the largest |y^[4]| of the plan
    (4001 times)."""
    import sympy as sp

    from ..derivation import linearization as S

    c, k = paper.SWING_UP, PRINTED_KNOT
    plan = _case_plan(c.name)
    tm, th = k["T_m"], k["theta"]
    printed = paper.printed_boundary_conditions("intermediate_theta0").subs(
        {S.x: k["x"], S.y: k["y"], S.dx: 0, S.dy: 0, S.dtheta: 0, S.xi: k["xi"], S.eta: k["eta"], S.K: k["K"],
         S.g0: k["g0"]})
    printed = np.array(printed.evalf(), dtype=float)
    left = plan.phase_flat(0, [tm])[0]
    right = plan.phase_flat(1, [tm])[0]
    cont = max(float(np.abs(left[:4] - printed).max()), float(np.abs(right[:4] - printed).max()))
    d4 = plan.flat(np.linspace(0.0, plan.T, 4001), 4)[:, 4]
    return cont, float(np.abs(left[4] - right[4]).max()), float(np.abs(d4).max()), float(th)


def _judge_continuity(value):
    cont, jump, d4_max, th = value
    ok = cont < KNOT_TOL and jump >= KNOT_JUMP * d4_max
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"at the knot (theta = {th:g} deg, at rest) both phases meet the printed boundary vector of the "
        f"intermediate state in derivatives 0-3 to {cont:.1e} (tolerance {KNOT_TOL:g}); the 4th jumps by "
        f"{jump:.2f} m/s^4 = {100 * jump / d4_max:.0f} % of the plan's largest |y^[4]| = {d4_max:.0f} m/s^4 "
        f"(a jump means at least {100 * KNOT_JUMP:g} %)")


CLAIMS = (
    Claim("fig4-rho", "Rapid rotation near the CP around t = 6 s, where rho decreases", "sec. 5.1.1, Figs. 4-6",
          _zero_gravity_rho_dip, _judge_rho_dip, REPRODUCED, evidence="independent computation", mutate=scaled(4.0, 0)),
    Claim("fig9-cp", "Inverted transfer: the CP is always kept at the same height", "sec. 5.2.1, Fig. 9",
          _inverted_cp_height, _judge_cp_height, REPRODUCED, evidence="simulation", mutate=past(CP_HEIGHT_TOL, 0)),
    Claim("fig11-tilt", "Slow inverted transfer: the third link hardly leaves the vertical", "sec. 5.2.1, Fig. 11",
          _inverted_slow_tilt, _judge_tilt, REPRODUCED, evidence="independent computation", mutate=scaled(10.0, 1)),
    Claim("swingup-1phase", "Swing-up with x_s = x_g: y1 stays constant and the plan meets rho = 0",
          "sec. 5.2", _swing_up_single_phase, _judge_single_phase, REPRODUCED, evidence="independent computation",
          mutate=past(1e-9, 1, 0)),
    Claim("fig13-swing", "Phase II: a large clockwise swing of 270 degrees", "sec. 5.2.1, Fig. 13",
          _swing_up_swing, _judge_swing, REPRODUCED, evidence="consistency", mutate=scaled(1.1, 0)),
    Claim("fig15-knot", "The two-phase plan is continuous up to the 3rd derivative only (torque jump)",
          "sec. 5.2.1, Fig. 15", _knot_continuity, _judge_continuity, REPRODUCED, evidence="independent computation",
          mutate=past(KNOT_TOL, 0)),
)
