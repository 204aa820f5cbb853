"""Claims of sections 5, 5.1 and 5.2 on boundary conditions and regularity (chapter 3).

Each entry is a :class:`claims.Claim`; the measurement is a library function
(:mod:`planning`, :mod:`studies.regularity`).  The counterexamples to (27)-(29) are
the ones derived exactly in chapter 3 (over Q(sqrt 2)) on the paper's own
task of section 5.1.1; here they are re-measured in floating point.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .. import paper
from ..derivation import boundary
from ..derivation import linearization as S
from ..planning import LinkState, plan_transfer
from ..studies import regularity as study
from .registry import Claim, NOT_REPRODUCED, PARTLY, REPRODUCED, past, plus_small_term, scaled, symbolic_identity

# The paper's task of 5.1.1 and the compensator choices of chapter 3 (exact values there):
#   B: ydd1 = ydd2 = 0 at t = 7 s, yet (27)-(29) all hold;  C: (27) = 0, (28) != 0, yet regular.
_XI_B = (-1372 / 8205, -(378 * math.sqrt(2) + 252) / 3155)
_XI_C = (-0.1, -(math.sqrt(2) / 10 + 1 / 15))


def _task():
    """The rest-to-rest task of section 5.1.1."""
    c = paper.ZERO_GRAVITY
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in c.states)
    return s, g, c.T


@lru_cache(maxsize=None)
def _counterexamples():

    start, goal, T = _task()
    out = {}
    for name, xi in (("B", _XI_B), ("C", _XI_C)):
        pc = study.paper_conditions(start, goal, T, xi, K=paper.K_PAPER)
        plan = plan_transfer(start, goal, T, K=paper.K_PAPER, g0=0.0, xi=xi, check=False)
        out[name] = (pc, plan.min_abs_rho())
    return out


def _judge_27(value):
    (pcB, (vB, tB)), (pcC, (vC, _)) = value["B"], value["C"]
    wrong_regular = pcB.regular is True and vB < 1e-9
    wrong_singular = pcC.regular is False and vC > 1e-3
    verdict = NOT_REPRODUCED if (wrong_regular and wrong_singular) else REPRODUCED
    return verdict, (f"task of 5.1.1: xi = ({_XI_B[0]:.6f}, {_XI_B[1]:.6f}) meets (27)-(29) yet rho = "
                     f"{vB:.1e} at t = {tB:.3f} s; xi = ({_XI_C[0]:.1f}, {_XI_C[1]:.6f}) makes (27) = "
                     f"{pcC.c27:.1e} yet min |rho| = {vC:.4f}")


def _straight_lines():
    return study.straight_line_survey()


#: The contrast: at most this fraction of generic tasks (same sampler, not on a line) may be singular, so that
#: "always singular" says something about straight lines, not about the sampler.
GENERIC_SINGULAR = 0.05


def _judge_straight(v):
    n = v["n"]
    ok = v["interior_zero"] == n and v["sign_change"] == 0 and v["generic_singular"] <= GENERIC_SINGULAR * n
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"{v['interior_zero']} of {n} random straight-line tasks singular by a zero of rho inside (0, T) "
        f"({v['reversed_interior_zero']} of the {v['reversed']} that reverse the link), with xi_s xi_g > 0 on all "
        f"({v['sign_change']} sign changes at the ends); {v['generic_singular']} of {n} generic tasks singular "
        f"(at most {100 * GENERIC_SINGULAR:g} % allowed)")


def _boundary_conditions():
    import sympy as sp


    checks = (("rest_zero_gravity", S.theta, False, 0), ("inverted", sp.pi / 2, False, S.g0),
              ("hanging", -sp.pi / 2, False, S.g0), ("intermediate_theta0", 0, True, S.g0))
    out = {}
    for kind, theta, moving, g0 in checks:
        rates = (S.dx, S.dy, S.dtheta) if moving else (0, 0, 0)
        derived = boundary.derived_boundary_conditions(S.x, S.y, theta, *rates, g0=g0)
        printed = paper.printed_boundary_conditions(kind).subs(S.theta, theta)
        out[kind] = sp.expand(derived - printed)
    return out


def _y1_constant():

    c = paper.SWING_UP
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in (c.states[0], c.states[-1]))
    plan = plan_transfer(s, g, c.T, K=c.K, g0=c.g0, xi=(c.xi[0], c.xi[-1]), check=False)
    y1 = plan.flat(np.linspace(0, c.T, 501), 0)[:, 0, 0]
    return float(y1.min()), float(y1.max())


def _judge_y1(value):
    lo, hi = value
    constant = hi - lo < 1e-12
    verdict = PARTLY if constant and abs(lo) > 1e-6 else (REPRODUCED if constant and abs(lo) < 1e-12 else NOT_REPRODUCED)
    return verdict, f"y1(t) in [{lo:.12g}, {hi:.12g}] m: constant = x_s, not 0"


def _same_sign():
    return study.opposite_sign_survey()


def _judge_same_sign(v):
    n = v["n"]
    ok = v["zero_inside"] + v["reversed_end"] == n        # the end values of rho are the inputs: not judged
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"{n} random tasks with xi_s xi_g < 0: rho = xi_s at t = 0 and xi_g at T on the planned CP "
        f"(to {v['end_error']:.0e}), opposite on {v['opposite_ends']}; {v['zero_inside']} plans meet rho = 0 inside "
        f"(0, T), the other {v['reversed_end']} keep |rho| > 0 and, followed with rho of one sign, end with the "
        f"link reversed (theta(T) = theta_g + 180 deg): the goal is reached only through rho = 0")


def _choice_28_29():
    """The printed (28), (29) as functions of (xi_s, xi_g): the squared norms of their Jacobian's two columns."""
    import sympy as sp

    y1s, y2s, y1g, y2g, ths, thg, xs, xg = sp.symbols("y1s y2s y1g y2g theta_s theta_g xi_s xi_g", real=True)
    T = sp.Symbol("T", positive=True)
    _, c28, c29 = paper.printed_regularity(y1s, y2s, y1g, y2g, ths, thg, xs, xg, T)
    J = sp.Matrix([c28, c29]).jacobian([xs, xg])
    task = {y1s, y2s, y1g, y2g, ths, thg, xs, xg}
    return {"columns": tuple(sp.simplify(J[:, k].dot(J[:, k])) for k in range(2)), "task": task,
            "affine": all(sp.diff(e, v, 2) == 0 for e in (c28, c29) for v in (xs, xg))}


def _judge_choice(v):
    cols = v["columns"]
    ok = v["affine"] and all(c != 0 and not (getattr(c, "free_symbols", set()) & v["task"]) for c in cols)
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"the printed (28), (29) are affine in (xi_s, xi_g) with Jacobian columns of squared norm "
        f"{', '.join(str(c) for c in cols)}, nonzero for every task: the map has rank >= 1, so both vanish at "
        f"most on a line of the (xi_s, xi_g) plane, and every open quadrant (xi_s xi_g > 0) holds choices with "
        f"(28) != 0 or (29) != 0")


CLAIMS = (
    Claim("bc-5.1-5.2", "Boundary vectors of the flat output for rest states (5.1), inverted and hanging "
          "equilibria and the intermediate state at theta = 0 (5.2)", "secs. 5.1, 5.2",
          _boundary_conditions, symbolic_identity, REPRODUCED, evidence="derivation", mutate=plus_small_term),
    Claim("xi-same-sign", "With g0 = 0, xi_s and xi_g must be nonzero and of the same sign", "sec. 5.1",
          _same_sign, _judge_same_sign, REPRODUCED, evidence="consistency",
          mutate=scaled(0.9, "reversed_end")),
    Claim("eq27-29", "The plan is regular iff (27) != 0, provided (28) != 0 or (29) != 0 (from the resultant)",
          "sec. 5.1, eqs. (27)-(29)", _counterexamples, _judge_27, NOT_REPRODUCED,
          errata="Regularity conditions (27)-(29)", evidence="independent computation",
          mutate=past(1e-9, "B", 1, 0)),
    Claim("eq28-29-choice", "One of (28), (29) can always be satisfied by a choice of (xi_s, xi_g)",
          "sec. 5.1, eqs. (28)-(29)", _choice_28_29, _judge_choice, REPRODUCED, evidence="derivation",
          mutate=lambda v: {**v, "columns": (0, v["columns"][1])}),
    Claim("straight-line", "Straight-line transfers are always singular", "sec. 5.1", _straight_lines,
          _judge_straight, REPRODUCED, evidence="independent computation", mutate=scaled(0.9, "interior_zero")),
    Claim("swingup-y1", "With x_s = x_g the interpolation gives y1(t) = 0", "sec. 5.2", _y1_constant, _judge_y1,
          PARTLY, errata="Swing-up with x_s = x_g", evidence="independent computation", mutate=scaled(1.01, 1)),
)
