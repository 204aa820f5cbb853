"""Claims of section 6 (conclusions) and 6.1 (extensions), tested as general statements.

The conclusions are searched for counterexamples over random task families and last links
(:mod:`studies.conclusions`); the remarks of 6.1 are decided symbolically where a small check
decides them (:mod:`derivation.structure`).  :data:`NOT_TESTED` lists the remark no small
check decides, with the reason.
"""

from __future__ import annotations

import sympy as sp

from ..derivation import structure as st
from ..studies import conclusions as cs
from .registry import NOT_REPRODUCED, REPRODUCED, Claim

__all__ = ["CLAIMS", "NOT_TESTED"]

#: Remarks of section 6.1 with no claim: (where, statement, why not tested).
NOT_TESTED = (
    ("sec. 6.1", "With the last n - 2 joints passive, each of the last n - 3 links hinged at the CP of the "
     "previous one, the CP of the last link is still a linearizing output",
     "a linearization with two degrees of underactuation needs a dynamic extension of higher order "
     "(De Luca and Iannitti 2001); no small symbolic check decides it, and the library plans one passive joint"),
    ("sec. 6.1", "With the second joint passive, reconfiguration may be performed by feedback "
     "(Spong 1998; De Luca, Mattone and Oriolo 2000)",
     "those feedback laws are other papers' results; only the part 'the planning method does not apply' "
     "is checked (claim sec6.1-second-passive)"),
    ("sec. 3.1", "B_a hat of (10) is always nonsingular, being the Schur complement of the diagonal element b_nn of "
     "the positive definite inertia matrix",
     "a theorem of linear algebra (a Schur complement of a positive definite matrix is positive definite); the "
     "library's (10) computes B_a hat as that Schur complement (robots.base.pfl_forces), so a numeric check would "
     "restate it, and (10)'s torques are checked against inverse dynamics (claims robots-eq11, fig10-torques)"),
    ("sec. 6.1", "The addition of intermediate configurations as via points may yield more natural trajectories",
     "the paper states no measure of 'natural'; the project's measure of the wandering of the septics is judged "
     "for time scaling (claim time-scaling), and via points are checked only for singularity avoidance "
     "(claims via-straight-line, swingup-regular, sec6-reset)"),
)


def _rows(rows):
    return {(r.family, r.l3): r for r in rows}


def _fmt_task(ex):
    (xs, ys, ths, *_), (xg, yg, thg, *_), T, xi, v = ex
    return (f"({xs:.3f}, {ys:.3f}, {ths:.3f}) -> ({xg:.3f}, {yg:.3f}, {thg:.3f}), T = {T:.2f} s, "
            f"xi = ({xi[0]:g}, {xi[1]:g}): min |rho| = {v:.3g}")


def _judge_zero_gravity(rows):
    other = [r for (f, _), r in rows.items() if f != "straight line"]
    lines = [r for (f, _), r in rows.items() if f == "straight line"]
    fails = [r for r in other if r.regular < r.n or r.planner_ok < r.n]
    ok = not fails and all(r.regular == 0 for r in lines)
    n_other, n_line = sum(r.n for r in other), sum(r.n for r in lines)
    worst = min(min(r.best_min_rho) for r in other)
    text = (f"{n_other} tasks off straight lines ({len(cs.ZERO_GRAVITY_FAMILIES) - 1} families incl. parallel, "
            f"reversed, rotation in place, within 1e-3 rad of a line; l3 = {', '.join(map(str, cs.LAST_LINKS))} m): "
            f"{n_other - sum(r.n - r.regular for r in other)} have a regular single-phase plan (best min |rho| >= "
            f"{worst:.3g} m/s^2, all confirmed by the planner); {n_line} straight lines: "
            f"{sum(r.regular for r in lines)} regular for any xi of the grid")
    if fails:
        text += "; counterexample: " + _fmt_task(fails[0].example)
    return (REPRODUCED if ok else NOT_REPRODUCED), text


def _break_counts(rows):
    """One task of each family loses its regular plan."""
    return {k: r.__class__(**{**r.__dict__, "regular": max(r.regular - 1, 0) if r.family != "straight line"
                              else r.regular + 1}) for k, r in rows.items()}


def _judge_gravity(rows):
    eq = [r for (f, _), r in rows.items() if f in ("up -> up", "down -> down")]
    other = [r for (f, _), r in rows.items() if f not in ("up -> up", "down -> down")]
    found = sum(r.regular for r in other)
    holds = found == 0
    eq_ok = all(r.regular == r.n for r in eq)
    verdict = REPRODUCED if holds and eq_ok else NOT_REPRODUCED
    by_kind = {}
    for r in other:
        a, b = by_kind.get(r.family, (0, 0))
        by_kind[r.family] = (a + r.regular, b + r.n)
    return verdict, (
        f"single-phase rest-to-rest, g0 = 9.81, x_s != x_g: between two upward or two downward equilibria "
        f"{sum(r.regular for r in eq)} of {sum(r.n for r in eq)} regular, as the paper says; but also "
        + ", ".join(f"{k}: {a} of {b}" for k, (a, b) in by_kind.items())
        + " (each confirmed by the planner's check); e.g. " + _fmt_task(other[0].example))


def _cost_text(k):
    """What the single-phase swing-ups of :func:`studies.conclusions.swing_up_cost` cost, in words."""
    pos = [i for i, d in enumerate(k.offsets) if d > 0]
    paper_peaks = [k.paper_xi_peak[i] for i in pos]
    small = min(range(len(k.offsets)), key=lambda i: abs(k.offsets[i]))
    return (f"in practice a single phase is expensive: with the paper's xi its peak torque is "
            f"{min(paper_peaks):.0f} to {max(paper_peaks):.0f} N m for x_g - x_s in "
            f"[{min(k.grid_offsets):g}, {max(k.grid_offsets):g}] m, and the best of {k.n_grid} (xi_s, xi_g) pairs "
            f"needs {k.best_peak[-1]:.0f} N m at {k.grid_offsets[-1]:g} m and {k.best_peak[0]:.0f} N m at "
            f"{k.grid_offsets[0]:g} m, against {k.two_phase_peak[0]:.0f} N m (|tau1|, at t = {k.two_phase_t[0]:g} s; "
            f"|tau2| {k.two_phase_peak[1]:.0f}) for the two-phase plan; and min |rho| vanishes as x_g -> x_s, "
            f"{k.paper_xi_min_rho[small] / abs(k.offsets[small]):.3f} |x_g - x_s| m/s^2 at "
            f"|x_g - x_s| = {abs(k.offsets[small]):g} m (claim sec6-swing-cost)")


def _judge_swing(value):
    c, rows, cost = value
    swing = [r for (f, _), r in rows.items() if f == "down -> up (swing-up)"]
    exact = c.gcd_degree == 0 and c.rho_ends[0] * c.rho_ends[1] > 0 and c.exact_vs_plan < 1e-9
    ok = not exact and all(r.regular == 0 for r in swing)
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"one phase, hanging ({c.start[0]}, {c.start[1]}) -> inverted ({c.goal[0]}, {c.goal[1]}), T = {c.T} s, "
        f"xi = ({c.xi[0]:g}, {c.xi[1]:g}) (the paper's swing-up with x_g moved by 0.5 m): gcd(ydd1, ydd2 + g0) "
        f"over Q has degree {c.gcd_degree} (the exact quintics are the plan's to {c.exact_vs_plan:.0e}), "
        f"rho = ({c.rho_ends[0]:.2f}, {c.rho_ends[1]:.2f}) at the ends, so it "
        f"is regular (min |rho| = {c.min_abs_rho:.3f} m/s^2 at t = {c.t_min:.3f} s); theta goes from "
        f"{c.theta_range[0]:.0f} to {c.theta_range[1]:.0f} deg; the nominal torques replayed on the arm of "
        f"5.2.1: {c.open_loop_status}, goal error {c.goal_error:.1e}; random search: "
        f"{sum(r.regular for r in swing)} of {sum(r.n for r in swing)} swing-ups with x_s != x_g have a "
        f"regular single phase. Only x_s = x_g forces two phases (claim swingup-1phase): false as a mathematical "
        f"statement; but " + _cost_text(cost))


def _break_gravity(rows):
    """The counterexamples removed: no regular single phase except between like equilibria."""
    return {k: r if r.family in ("up -> up", "down -> down") else r.__class__(**{**r.__dict__, "regular": 0})
            for k, r in rows.items()}


def _swing():
    return cs.single_phase_swing_up(), _rows(cs.gravity_search()), cs.swing_up_cost()


def _break_swing(value):
    c, rows, cost = value
    return c.__class__(**{**c.__dict__, "gcd_degree": 1}), {
        k: r.__class__(**{**r.__dict__, "regular": 0}) for k, r in rows.items()}, cost


#: The first-order prediction of min |rho| ~ |p(lambda0)| |x_g - x_s| / T^2 must hold to this at the smallest offsets.
SLOPE_RTOL = 0.01


def _judge_cost(k):
    ratio = min(k.best_peak) / k.two_phase_peak[0]
    small = sorted(range(len(k.offsets)), key=lambda i: abs(k.offsets[i]))[:2]
    slopes = [k.paper_xi_min_rho[i] / abs(k.offsets[i]) for i in small]
    linear = all(abs(v / k.predicted_slope - 1) <= SLOPE_RTOL for v in slopes)
    ok = ratio > 1.0 and linear
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"paper's arm and T = 1.6 s, hanging at x_s = 0.75 m to inverted at x_g: over x_g - x_s in "
        f"[{min(k.grid_offsets):g}, {max(k.grid_offsets):g}] m and {k.n_grid} (xi_s, xi_g) pairs, the cheapest "
        f"regular single phase needs {min(k.best_peak):.0f} N m (at x_g - x_s = "
        f"{k.grid_offsets[k.best_peak.index(min(k.best_peak))]:g} m, xi = "
        f"{k.best_xi[k.best_peak.index(min(k.best_peak))]}), {ratio:.1f} times the two-phase plan's "
        f"{k.two_phase_peak[0]:.0f} N m (re-measured); with the paper's xi, min |rho| / |x_g - x_s| = "
        f"{', '.join(f'{v:.4f}' for v in slopes)} m/s^2 per m at x_g - x_s = "
        f"{', '.join(f'{k.offsets[i]:+g}' for i in small)} m against |p(lambda0)| / T^2 = "
        f"{k.predicted_slope:.4f} from the first-order analysis (ydd1 = p (x_g - x_s) / T^2, lambda0 = "
        f"{k.lambda0:.4f} the root of ydd2 + g0, which x_g does not move; tolerance {100 * SLOPE_RTOL:g} %): "
        f"min |rho| vanishes linearly as x_g -> x_s")


def _break_cost(k):
    """The single-phase plans made cheaper than the two-phase one."""
    return k.__class__(**{**k.__dict__, "best_peak": tuple(v * 1e-3 for v in k.best_peak)})


def _intermediate():
    return st.frozen_distal_joint_residual()


def _judge_residual(r):
    ok = r == 0
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        "link 3 passive with joint 4 active and held at phi: Lagrange's equation for theta minus "
        f"I_O theta'' + M (c x (a + g0 e2)) of the composite body = {r}: the passive equation of (7) with "
        "K = I_O / (M |c|), so (12)-(24) apply to the composite last link")


def _first():
    return st.first_joint_passive()


def _judge_first(v):
    ok = v["dT_dq1"] == 0 and v["dV_dq1"] != 0 and v["curl"] != 0 and v["frobenius"] != 0
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"3R chain, first joint passive: dT/dq1 = {v['dT_dq1']} (q1 cyclic: with g0 = 0 its momentum "
        f"p1 = sum_j M_1j dq_j is a first integral, a velocity constraint); the form sum_j M_1j dq_j has "
        f"curl {v['curl']} != 0 and omega . curl omega = {v['frobenius']} != 0, so p1 = c integrates no "
        f"further to a holonomic constraint, not even from rest (c = 0): partially integrable; under gravity "
        f"dV/dq1 != 0 and the integral is lost")


def _judge_second(ranks):
    ok = all(v == 1 for v in ranks.values())
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"with the second joint passive, the Jacobian of its axis w.r.t. the one active joint has rank "
        f"{ranks['R']} (R) and {ranks['P']} (P) < 2: no independent F_x, F_y at the passive joint, so (10)-(12) "
        f"and the CP linearization do not apply (the feedback methods cited are not tested)")


CLAIMS = (
    Claim("sec6-zero-gravity", "On a horizontal plane every rest-to-rest reconfiguration can be executed with a "
          "single-phase trajectory, except straight-line transfers", "sec. 6", lambda: _rows(cs.zero_gravity_search()),
          _judge_zero_gravity, REPRODUCED, evidence="independent computation", mutate=_break_counts),
    Claim("sec6-gravity", "Under gravity a single-phase rest-to-rest plan is possible only between two upward or "
          "two downward equilibria", "sec. 6", lambda: _rows(cs.gravity_search()), _judge_gravity, NOT_REPRODUCED,
          errata="Single-phase plans under gravity", evidence="independent computation",
          mutate=_break_gravity),
    Claim("sec6-swing-two-phase", "Swing-up maneuvers must be accomplished through a two-phase trajectory", "sec. 6",
          _swing, _judge_swing, NOT_REPRODUCED, errata="Single-phase plans under gravity", evidence="derivation",
          mutate=_break_swing),
    Claim("sec6-swing-cost", "What a single-phase swing-up with x_g != x_s costs: far more torque than the "
          "two-phase plan, and a min |rho| that vanishes linearly as x_g -> x_s", "sec. 6 (the cost of the "
          "counterexample)", cs.swing_up_cost, _judge_cost, REPRODUCED, evidence="independent computation",
          mutate=_break_cost),
    Claim("sec6.1-intermediate", "An intermediate passive joint preceded by two active joints: freezing the distal "
          "active joints recovers the paper's case", "sec. 6.1", _intermediate, _judge_residual, REPRODUCED,
          evidence="derivation", mutate=lambda r: r + sp.Symbol("phi") / 1000),
    Claim("sec6.1-first-passive", "With the first joint passive the dynamic equation is (at least partially) "
          "integrable in the absence of gravity", "sec. 6.1", _first, _judge_first, REPRODUCED,
          evidence="derivation", mutate=lambda v: {**v, "dT_dq1": v["dT_dq1"] + sp.Symbol("q2") / 1000}),
    Claim("sec6.1-second-passive", "With the second joint passive the method does not apply (as for the 2R or PR "
          "underactuated robot)", "sec. 6.1", st.base_dof_after_one_joint, _judge_second, REPRODUCED,
          evidence="consistency", mutate=lambda r: {k: v + 1 for k, v in r.items()}),
)
