"""Claims on the paper's figures of section 5 (Figs. 4-15): the headline statement of each case."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .. import paper
from ..planning import LinkState, plan_transfer
from .registry import NOT_REPRODUCED, REPRODUCED, Claim, within

__all__ = ["CLAIMS"]


@lru_cache(maxsize=None)
def _case_plan(name):
    return paper.case_plan({c.name: c for c in paper.CASES}[name], check=False)


def _zero_gravity_rho_dip():
    value, when = _case_plan(paper.ZERO_GRAVITY.name).min_abs_rho()
    return value, when


def _judge_rho_dip(value):
    v, when = value
    ok = 5.0 <= when <= 7.0 and v < 0.1
    return (REPRODUCED if ok else NOT_REPRODUCED), f"min |rho| = {v:.4f} m/s^2 at t = {when:.2f} s (|rho| = 0.1 at the ends)"


def _inverted_cp_height():
    plan = _case_plan(paper.INVERTED_FAST.name)
    f = plan.flat(np.linspace(0, plan.T, 1001), 0)
    return float(np.abs(f[:, 0, 1] - f[0, 0, 1]).max())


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


def _swing_up_swing():
    plan = _case_plan(paper.SWING_UP.name)
    s = plan.sample(np.linspace(0, plan.T, 4001))
    ph2 = s.phase == 1
    return float(np.degrees(s.theta[ph2][-1] - s.theta[ph2][0])), float(np.degrees(s.theta[-1]))


def _judge_swing(value):
    swing, final = value
    ok = abs(swing + 270.0) < 1e-6
    return (REPRODUCED if ok else NOT_REPRODUCED), f"phase II rotates theta by {swing:.4f} deg (ends at {final:.1f} deg)"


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


def _knot_continuity():
    plan = _case_plan(paper.SWING_UP.name)
    tm = paper.SWING_UP.times[1]
    left = plan.phase_flat(0, [tm])[0]
    right = plan.phase_flat(1, [tm])[0]
    return float(np.abs(left[:4] - right[:4]).max()), float(np.abs(left[4] - right[4]).max())


def _judge_continuity(value):
    cont, jump = value
    ok = cont < 1e-9 and jump > 1e-3
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"derivatives 0-3 match to {cont:.1e}; the 4th jumps by {jump:.2f} m/s^4")



CLAIMS = (
    Claim("fig4-rho", "Rapid rotation near the CP around t = 6 s, where rho decreases", "sec. 5.1.1, Figs. 4-6",
          _zero_gravity_rho_dip, _judge_rho_dip, REPRODUCED),
    Claim("fig9-cp", "Inverted transfer: the CP is always kept at the same height", "sec. 5.2.1, Fig. 9",
          _inverted_cp_height, within(1e-12, " m"), REPRODUCED),
    Claim("fig11-tilt", "Slow inverted transfer: the third link hardly leaves the vertical", "sec. 5.2.1, Fig. 11",
          _inverted_slow_tilt, _judge_tilt, REPRODUCED),
    Claim("swingup-1phase", "Swing-up with x_s = x_g: y1 stays constant and the plan meets rho = 0",
          "sec. 5.2", _swing_up_single_phase, _judge_single_phase, REPRODUCED),
    Claim("fig13-swing", "Phase II: a large clockwise swing of 270 degrees", "sec. 5.2.1, Fig. 13",
          _swing_up_swing, _judge_swing, REPRODUCED),
    Claim("fig15-knot", "The two-phase plan is continuous up to the 3rd derivative only (torque jump)",
          "sec. 5.2.1, Fig. 15", _knot_continuity, _judge_continuity, REPRODUCED),
)
