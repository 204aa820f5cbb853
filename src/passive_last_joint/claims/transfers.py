"""Claims on transfers the paper states but does not compute: moving states, a compensator reset at a knot.

Measured in closed loop on the full arm by :mod:`studies.transfers`.
"""

from __future__ import annotations

import dataclasses
import math

from ..studies import transfers as tr
from .registry import NOT_REPRODUCED, REPRODUCED, Claim

__all__ = ["CLAIMS", "GOAL_TOL"]

#: "Executed": the arm ends this close to the state asked for, and the CP error stays below it (m, rad, m/s, rad/s).
GOAL_TOL = 1e-6


def _fmt(s):
    x, y, th, dx, dy, dth = s
    return f"({x:g}, {y:g}, {math.degrees(th):.0f} deg; {dx:g}, {dy:g} m/s, {dth:g} rad/s)"


def _judge_moving(runs):
    ok = all(r.status == "completed" and r.goal_error <= GOAL_TOL and r.cp_error <= GOAL_TOL for r in runs.values())
    return (REPRODUCED if ok else NOT_REPRODUCED), "; ".join(
        f"{name}: {_fmt(r.start)} -> {_fmt(r.goal)} in {r.T:g} s (exact min |rho| = {r.min_abs_rho:.3f} m/s^2), "
        f"closed loop on the arm {r.status}, max CP error {r.cp_error:.1e} m, the arm's final state (forward "
        f"kinematics and joint rates) within {r.goal_error:.1e} of the moving goal" for name, r in runs.items()) + (
        f" (tolerance {GOAL_TOL:g})")


def _break_moving(runs):
    return {k: dataclasses.replace(r, goal_error=r.goal_error + 10 * GOAL_TOL) for k, r in runs.items()}


def _judge_reset(r):
    reset = r.rho_knot[0] * r.rho_knot[1] < 0
    ok = (reset and r.status == ("completed", "completed") and max(r.knot_error, r.cp_error_after_reset,
                                                                     r.goal_error) <= GOAL_TOL
          and r.without_reset[1] > 1e3 * GOAL_TOL)
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"the paper's phase I (xi 0 -> {r.xi[0]:g}), then at the horizontal rest state the compensator reset to "
        f"xi = {r.xi[1]:g} (rho {r.rho_knot[0]:.1f} -> {r.rho_knot[1]:+.1f}: with a continuous compensator rho "
        f"would have to pass 0 to change sign) and phase II to the inverted rest with xi_g = {r.xi[2]:g}; exact min |rho| "
        f"{r.min_abs_rho[0]:.2f}, {r.min_abs_rho[1]:.2f} m/s^2 per phase; each phase tracked in closed loop on the "
        f"swing-up arm ({', '.join(r.status)}): the arm at the knot within {r.knot_error:.1e} of the horizontal "
        f"rest, CP error after the reset {r.cp_error_after_reset:.1e} m, at the goal within {r.goal_error:.1e} "
        f"(max CP error {r.cp_error:.1e} m; tolerance {GOAL_TOL:g}); without the reset (phase II started with "
        f"xi = {r.xi[0]:g}) the loop {r.without_reset[0]} {r.without_reset[1]:.2f} from the goal, theta off by "
        f"{r.without_reset[2]:.0f} deg")


CLAIMS = (
    Claim("transfer-moving", "Planning joins arbitrary robot states, not only rest states: transfers between moving "
          "states (nonzero velocities and dtheta), executed in closed loop on the full arm", "abstract; sec. 5",
          tr.moving_transfers, _judge_moving, REPRODUCED, evidence="simulation", mutate=_break_moving),
    Claim("sec6-reset", "The singularity can be avoided by resetting the compensator state at an intermediate "
          "point: a plan whose compensator jumps at a knot runs through the closed loop", "sec. 6",
          tr.reset_swing_up, _judge_reset, REPRODUCED, evidence="simulation",
          mutate=lambda r: dataclasses.replace(r, goal_error=r.goal_error + 10 * GOAL_TOL)),
)
