"""Claims beyond the paper, from its section 6.1 (chapter 9): choosing the free parameters.

Section 6.1 suggests that (a) the free design choices leave room for torque
minimisation, (b) separating the path from the timing law avoids the
"wandering" of the seventh-degree time polynomials, and (c) via points give
singularity avoidance.  Each entry is a :class:`claims.Claim`; the
measurements are cached functions of :mod:`studies.free_parameters` that chapter 9 uses too.
``[Re]`` means the suggestion holds in the numbers.
"""

from __future__ import annotations

import math

from ..studies import free_parameters as O
from .registry import Claim, NOT_REPRODUCED, PARTLY, REPRODUCED, past, scaled  # noqa: F401

#: An optimisation "improves" the paper's choice when the fine-grid peak drops by at least this fraction.
GAIN = 0.10
#: Relative change below which two wandering measures count as equal.
SAME = 0.10


def _judge_optimum(r):
    a, b = r.start_metrics, r.metrics
    ok = (1 - b.peak / a.peak >= GAIN and r.margins["rho"] >= -1e-8 * r.rho_margin and r.margins["sin_q2"] >= 0
          and r.margins["rho_sign"] > 0)
    par = ", ".join(f"{k} = {v:.3g}" for k, v in r.parameters.items())
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"peak |tau1|, |tau2| {a.peak_tau[0]:.1f}, {a.peak_tau[1]:.1f} -> {b.peak_tau[0]:.1f}, {b.peak_tau[1]:.1f} N m "
        f"({100 * (1 - b.peak / a.peak):.0f} % lower, fine grid of {b.n}); int tau^2 {a.squared:.0f} -> "
        f"{b.squared:.0f} N^2 m^2 s; min |rho| {a.min_abs_rho[0]:.4g} -> {b.min_abs_rho[0]:.4g} m/s^2 (margin "
        f"{r.rho_margin:.4g}); optimum {par}; {r.nfev} plans")


def _zero():
    return O.case_optimum("zero", "peak")


def _fast():
    return O.case_optimum("fast", "peak")


def _wander():
    return O.time_scaling_comparison()


def _judge_wander(c):
    w, m = c["wandering"], c["metrics"]
    ws, wt = w["septic"], w["scaled"]
    less = lambda a, b: b < (1 - SAME) * a  # noqa: E731
    reduced = [less(ws.cp_length, wt.cp_length), less(ws.theta_variation, wt.theta_variation),
               less(ws.max_dtheta, wt.max_dtheta), less(m["septic"].peak, m["scaled"].peak)]
    verdict = REPRODUCED if all(reduced) else (PARTLY if any(reduced) else NOT_REPRODUCED)
    return verdict, (
        f"zero-gravity task, same xi = -0.1: CP path {ws.cp_length:.3f} m (septic) vs {wt.cp_length:.3f} m (cubic path "
        f"+ timing law); theta turns by {math.degrees(ws.theta_net):.0f} vs {math.degrees(wt.theta_net):.0f} deg, "
        f"max |dtheta| {ws.max_dtheta:.2f} vs {wt.max_dtheta:.2f} rad/s; peak torque {m['septic'].peak:.1f} vs "
        f"{m['scaled'].peak:.1f} N m; min |rho| {m['septic'].min_abs_rho[0]:.4f} vs {m['scaled'].min_abs_rho[0]:.4f}; "
        f"inverted transfer (xi = eta = 0): the septic already is a time-scaled straight path "
        f"(difference {c['inverted_difference']:.0e})")


def _via():
    return O.straight_line_study()


def _judge_via(s):
    v, when = s["via"].min_abs_rho()
    ok = s["error"].startswith("rho vanishes") and s["single_min_rho"][0] < 1e-12 and v > 1e-3
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"straight line (0.5, 1, 0 deg) -> (1.5, 1, 0 deg), T = 10 s, xi = -0.1: single phase raises "
        f"SingularPlanError (rho = {s['single_min_rho'][0]:.0e} at t = {s['single_min_rho'][1]:.2f} s); through the "
        f"rest state (1.0, 1.3, {math.degrees(O.STRAIGHT_VIA[2]):.1f} deg) at 5 s: regular, min |rho| = {v:.4f} m/s^2 "
        f"at t = {when:.2f} s, peak torques {s['metrics'].peak_tau[0]:.0f}, {s['metrics'].peak_tau[1]:.0f} N m")


CLAIMS = (
    Claim("opt-zero-gravity", "The free compensator values (xi, eta at start and goal) leave room for torque "
          "minimization: zero-gravity transfer of 5.1.1", "sec. 6.1 (beyond the paper)", _zero, _judge_optimum,
          REPRODUCED, evidence="independent computation", mutate=scaled(5.0, "metrics", "peak")),
    Claim("opt-inverted", "The same for the fast transfer between inverted equilibria (T = 1 s)",
          "sec. 6.1 (beyond the paper)", _fast, _judge_optimum, REPRODUCED, evidence="independent computation",
          mutate=scaled(5.0, "metrics", "peak")),
    Claim("time-scaling", "Separating path (low order, directional end conditions) from the timing law reduces "
          "the wandering of the 7th-degree time polynomials", "sec. 6.1 (beyond the paper)", _wander,
          _judge_wander, NOT_REPRODUCED, evidence="independent computation",
          mutate=scaled(0.5, "wandering", "scaled", "cp_length")),
    Claim("via-straight-line", "An intermediate state off the line makes a straight-line transfer regular",
          "secs. 5.1 and 6.1 (beyond the paper)", _via, _judge_via, REPRODUCED, evidence="independent computation",
          mutate=past(1e-12, "single_min_rho", 0)),
)
