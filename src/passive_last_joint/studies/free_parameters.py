"""Chapter 9: the paper's choices of the free parameters against the optimum, time scaling, a via point.

The optimiser is :mod:`optimize`; here it runs on the paper's cases (cached on disk).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import paper
from ..optimize import optimize_plan, optimize_time_scaled, plan_metrics
from ..planning import LinkState, SingularPlanError, plan_transfer, plan_via
from ..planning.time_scaling import plan_time_scaled
from ..util.cache import disk_cached
from ..util.checks import one_of

__all__ = ["CASE_NAMES", "case_optimum", "Wandering", "wandering", "time_scaling_comparison", "time_scaled_optimum",
           "STRAIGHT_LINE", "STRAIGHT_VIA", "STRAIGHT_XI", "straight_line_study"]


#: The paper's cases by short name.
CASE_NAMES = {"zero": "ZERO_GRAVITY", "fast": "INVERTED_FAST", "slow": "INVERTED_SLOW", "swing": "SWING_UP"}


@lru_cache(maxsize=None)
@disk_cached
def case_optimum(name, objective="peak"):
    """:func:`optimize_plan` of a paper case (``"zero"``, ``"fast"``, ``"slow"``, ``"swing"``) over its
    ``xi`` and ``eta`` with the defaults (margin = the paper plan's min |rho|), cached."""
    one_of("name", name, sorted(CASE_NAMES))
    case = getattr(paper, CASE_NAMES[name])
    return optimize_plan(paper.case_plan(case), paper.case_arm(case), objective=objective)


@dataclass(frozen=True)
class Wandering:
    """How much a plan wanders: CP path and link rotation, on a grid of ``n`` times.

    ``cp_length``: length of the CP path (m, polyline); ``cp_deviation``: largest distance of the CP
    from the start-goal chord (m); ``theta_net``: theta(T) - theta(0); ``theta_range``: max - min of
    theta; ``theta_variation``: int |dtheta| dt (all rad); ``max_dtheta`` (rad/s).
    """

    cp_length: float
    cp_deviation: float
    theta_net: float
    theta_range: float
    theta_variation: float
    max_dtheta: float


def wandering(plan, n=4001):
    """:class:`Wandering` of a plan (``Plan`` or ``TimeScaledPlan``)."""
    t = np.linspace(0.0, plan.T, n)
    s = plan.sample(t)
    cp = s.flat[:, 0]
    chord = cp[-1] - cp[0]
    normal = np.array([-chord[1], chord[0]]) / np.hypot(*chord)
    return Wandering(
        cp_length=float(np.hypot(*np.diff(cp, axis=0).T).sum()),
        cp_deviation=float(np.abs((cp - cp[0]) @ normal).max()),
        theta_net=float(s.theta[-1] - s.theta[0]), theta_range=float(s.theta.max() - s.theta.min()),
        theta_variation=float(np.trapezoid(np.abs(s.dtheta), t)), max_dtheta=float(np.abs(s.dtheta).max()))


@lru_cache(maxsize=None)
def time_scaling_comparison():
    """The zero-gravity task of section 5.1.1: septic (25) vs cubic path + septic timing law, same xi, eta.

    Returns
    -------
    dict
        ``"septic"``, ``"scaled"``: plans; ``"metrics"``, ``"wandering"``: dicts of PlanMetrics and
        Wandering for both; ``"inverted_difference"``: largest difference of the flat coordinates
        (orders 0-4) of the two planners on the inverted transfer with xi = eta = 0 (T = 1 s).
    """
    c = paper.ZERO_GRAVITY
    septic = paper.case_plan(c)
    arm = paper.case_arm(c)
    start, goal = septic.states
    scaled = plan_time_scaled(start, goal, c.T, K=c.K, g0=c.g0, xi=c.xi, eta=c.eta)
    ci = paper.INVERTED_FAST
    inv = paper.case_plan(ci)
    inv_scaled = plan_time_scaled(*inv.states, ci.T, K=ci.K, g0=ci.g0, xi=ci.xi, eta=ci.eta)
    tt = np.linspace(0.0, ci.T, 401)
    return {"septic": septic, "scaled": scaled,
            "metrics": {"septic": plan_metrics(septic, arm), "scaled": plan_metrics(scaled, arm)},
            "wandering": {"septic": wandering(septic), "scaled": wandering(scaled)},
            "inverted_difference": float(np.abs(inv.flat(tt, 4) - inv_scaled.flat(tt, 4)).max())}


@lru_cache(maxsize=None)
@disk_cached
def time_scaled_optimum(objective="peak"):
    """:func:`optimize_time_scaled` on the zero-gravity task (tangents, xi, eta free; grid 101, 50
    iterations; margin: the time-scaled plan's min |rho| at the paper's xi), cached."""
    c = paper.ZERO_GRAVITY
    plan = paper.case_plan(c)
    return optimize_time_scaled(*plan.states, c.T, paper.case_arm(c), xi=c.xi, eta=c.eta, objective=objective,
                                n_grid=101, maxiter=50)


#: The straight-line task of chapter 9: the link along the x axis, moved by 1 m along it, g0 = 0.
STRAIGHT_LINE = ((0.5, 1.0, 0.0), (1.5, 1.0, 0.0), 10.0)


#: Via state (x, y, theta) at T/2 (at rest) and the compensator value at every knot.
STRAIGHT_VIA = (1.0, 1.3, 0.3)


STRAIGHT_XI = -0.1


@lru_cache(maxsize=None)
def straight_line_study(optimize=False):
    """The straight-line transfer: single phase (singular) vs two phases through :data:`STRAIGHT_VIA`.

    Returns
    -------
    dict
        ``"error"``: the SingularPlanError message of the single-phase plan; ``"single_min_rho"``:
        its exact min |rho| (``check=False``); ``"via"``: the two-phase Plan; ``"metrics"``: its
        PlanMetrics on the zero-gravity arm of section 5.1.1; with ``optimize=True`` also
        ``"optimum"``: :func:`optimize_plan` over xi, eta and the via state (grid 101, 40 iterations).
    """
    arm = paper.case_arm(paper.ZERO_GRAVITY)
    (s, g, T) = STRAIGHT_LINE
    start, goal = LinkState(*s), LinkState(*g)
    try:
        plan_transfer(start, goal, T, K=arm.K, g0=0.0, xi=(STRAIGHT_XI, STRAIGHT_XI))
        error = ""
    except SingularPlanError as exc:
        error = str(exc)
    single = plan_transfer(start, goal, T, K=arm.K, g0=0.0, xi=(STRAIGHT_XI, STRAIGHT_XI), check=False)
    via = plan_via([start, LinkState(*STRAIGHT_VIA), goal], [0.0, T / 2, T], K=arm.K, g0=0.0,
                   xi=(STRAIGHT_XI,) * 3)
    out = {"error": error, "single_min_rho": single.min_abs_rho(), "single": single, "via": via,
           "metrics": plan_metrics(via, arm)}
    if optimize:
        out["optimum"] = optimize_plan(via, arm, free=("xi", "eta", "via"), n_grid=101, maxiter=40)
    return out
