"""Section 6: the three conclusions on single- and two-phase plans, searched for counterexamples.

The conclusions are general statements over the task space, so each is tested on random task
families (seeded), for several last links ``K``, by a search over the compensator values
``(xi_s, xi_g)`` with the exact min |rho| (:func:`studies.regularity.singularity_map`), the
best value of each task confirmed by the planner's own check (:func:`planning.plan_transfer`).
Regularity depends on the arm only through ``K`` (and ``g0``): the first links never enter (12).

- :func:`zero_gravity_search`: rest-to-rest on a horizontal plane, single phase.
- :func:`gravity_search`: rest-to-rest under gravity between every kind of rest state.
- :func:`single_phase_swing_up`: an exact single-phase swing-up (``x_s != x_g``).
- :func:`swing_up_cost`: what single-phase swing-ups cost against the two-phase plan: peak torques over
  ``x_g`` and the free ``xi``, and how min |rho| vanishes as ``x_g -> x_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .. import paper
from ..planning import RHO_RTOL, LinkState, SingularPlanError, plan_transfer
from ..planning.resultant import LAM, acceleration_polynomials, basis_quintics, exact_common_roots, plan_regularity
from ..robots.gravity import G
from ..util.cache import disk_cached, lambdify
from .regularity import singularity_map

__all__ = ["XI_MAGNITUDES", "LAST_LINKS", "ZERO_GRAVITY_FAMILIES", "GRAVITY_KINDS", "SearchRow", "best_single_phase",
           "zero_gravity_search", "gravity_search", "SwingUpCounterexample", "single_phase_swing_up", "SWING_OFFSETS",
           "SWING_XI", "SwingUpCost", "swing_up_cost"]

#: |xi| searched at each end (m/s^2), both signs; with gravity also xi = 0.
XI_MAGNITUDES = tuple(float(v) for v in np.geomspace(0.01, 30.0, 8))
#: Last-link lengths l3 searched (m); the paper's is 1.0.  K = 2 l3 / 3.
LAST_LINKS = (0.3, 1.0, 2.5)

ZERO_GRAVITY_FAMILIES = {
    "generic": "random orientations and CP displacement",
    "parallel": "theta_g = theta_s, CP displaced off the link's line",
    "reversed": "theta_g = theta_s + pi, CP displaced off the link's line",
    "rotation in place": "CP at the same point, theta_g - theta_s in (0.1, pi - 0.1)",
    "near straight line": "theta_g - theta_s = +-(1e-3..1e-1), CP along the link's line",
    "straight line": "theta_g = theta_s (mod pi), CP displaced along the link's line",
}

GRAVITY_KINDS = {
    "up -> up": (90.0, 90.0), "down -> down": (-90.0, -90.0),
    "down -> up (swing-up)": (-90.0, 90.0), "up -> down": (90.0, -90.0),
    "rest, not an equilibrium": (None, None),
}


@dataclass(frozen=True)
class SearchRow:
    """One family of a search: how many tasks have a regular single-phase plan.

    ``best_min_rho``: per task, the largest min |rho| over the compensator grid (m/s^2);
    ``planner_ok``: tasks whose best plan also passes :func:`planning.plan_transfer`'s check.
    ``example``: the first task with a regular plan, ``(start, goal, T, xi, min |rho|)``, or the
    first task if none has one.
    """

    family: str
    l3: float
    n: int
    regular: int
    planner_ok: int
    best_min_rho: tuple
    example: tuple


def _xi_grid(g0):
    mags = np.array(XI_MAGNITUDES)
    grid = np.concatenate([-mags[::-1], mags])
    return np.concatenate([grid, [0.0]]) if g0 else grid


def best_single_phase(start, goal, T, *, K, g0):
    """The compensator values of the grid that maximise min |rho| of a single-phase plan.

    Grid points where rho has opposite signs at the ends, or vanishes there, count as singular.

    Returns
    -------
    (xi, min_abs_rho) : (tuple, float)
        ``min_abs_rho`` is 0 when every grid point is singular.
    """
    grid = _xi_grid(g0)
    m = singularity_map(start, goal, T, grid, grid, K=K, g0=g0)
    ok = m.same_sign & (m.min_abs_rho > RHO_RTOL * np.maximum(m.max_abs_rho, 1.0))
    score = np.where(ok, m.min_abs_rho, 0.0)
    j, i = np.unravel_index(int(np.argmax(score)), score.shape)
    return (float(grid[i]), float(grid[j])), float(score[j, i])


def _confirm(start, goal, T, xi, K, g0):
    try:
        plan_transfer(start, goal, T, K=K, g0=g0, xi=xi)
    except SingularPlanError:
        return False
    return True


def _zero_gravity_task(rng, family, K):
    ths = rng.uniform(-math.pi, math.pi)
    ns = np.array([math.cos(ths), math.sin(ths)])
    perp = np.array([-ns[1], ns[0]])
    d = rng.uniform(0.2, 2.0) * rng.choice([-1.0, 1.0])
    if family == "generic":
        thg, D = rng.uniform(-math.pi, math.pi), rng.uniform(-2.0, 2.0, size=2)
    elif family in ("parallel", "reversed"):
        thg = ths + (math.pi if family == "reversed" else 0.0)
        D = d * ns + rng.uniform(0.05, 1.0) * rng.choice([-1.0, 1.0]) * perp
    elif family == "rotation in place":
        thg, D = ths + rng.choice([-1.0, 1.0]) * rng.uniform(0.1, math.pi - 0.1), np.zeros(2)
    elif family == "near straight line":
        thg = ths + rng.choice([0.0, math.pi]) + rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-3, -1)
        D = d * ns
    else:
        thg, D = ths + rng.choice([0.0, math.pi]), d * ns
    cs = rng.uniform(-1.0, 1.0, size=2)
    cg = cs + D
    start = LinkState(cs[0] - K * math.cos(ths), cs[1] - K * math.sin(ths), ths)
    goal = LinkState(cg[0] - K * math.cos(thg), cg[1] - K * math.sin(thg), thg)
    return start, goal, float(rng.uniform(1.0, 10.0))


def _search(tasks, family, l3, K, g0):
    best, confirmed, regular_example, singular_example = [], 0, None, None
    for start, goal, T in tasks:
        xi, v = best_single_phase(start, goal, T, K=K, g0=g0)
        best.append(v)
        record = (start.as_tuple(), goal.as_tuple(), T, xi, v)
        if v > 0:
            confirmed += _confirm(start, goal, T, xi, K, g0)
            regular_example = regular_example or record
        else:
            singular_example = singular_example or record
    regular = sum(v > 0 for v in best)
    example = regular_example if regular else singular_example
    return SearchRow(family, l3, len(tasks), int(regular), int(confirmed), tuple(best), example)


def _search_kinds(rng, kinds, make_task, n, g0):
    """``n`` tasks ``make_task(rng, kind, K)`` per kind and per l3 of :data:`LAST_LINKS`, searched."""
    rows = []
    for l3 in LAST_LINKS:
        K = 2.0 * l3 / 3.0
        for kind in kinds:
            tasks = [make_task(rng, kind, K) for _ in range(n)]
            rows.append(_search(tasks, kind, l3, K, g0))
    return rows


@disk_cached
def zero_gravity_search(n=12, seed=6):
    """Rest-to-rest tasks on a horizontal plane, single phase: is there always a regular plan?

    ``n`` tasks per family of :data:`ZERO_GRAVITY_FAMILIES` and per l3 of :data:`LAST_LINKS`.

    Returns
    -------
    list of SearchRow
    """
    return _search_kinds(np.random.default_rng(seed), ZERO_GRAVITY_FAMILIES, _zero_gravity_task, n, 0.0)


def _gravity_task(rng, kind, K):
    ths, thg = GRAVITY_KINDS[kind]
    ths = math.radians(ths) if ths is not None else rng.uniform(-math.pi, math.pi)
    thg = math.radians(thg) if thg is not None else rng.uniform(-math.pi, math.pi)
    if kind == "rest, not an equilibrium":   # keep away from the vertical
        ths, thg = (a if abs(math.cos(a)) > 0.1 else a + 0.3 for a in (ths, thg))
    s = rng.uniform(-1.0, 1.0, size=2)
    dx = rng.uniform(0.1, 1.5) * rng.choice([-1.0, 1.0])
    g = s + np.array([dx, rng.uniform(-1.0, 1.0)])
    return LinkState(s[0], s[1], ths), LinkState(g[0], g[1], thg), float(rng.uniform(1.0, 5.0))


@disk_cached
def gravity_search(n=12, seed=7, g0=G):
    """Rest-to-rest tasks under gravity, single phase, per kind of start and goal (:data:`GRAVITY_KINDS`).

    Start and goal are at rest (zero velocity); ``x_s != x_g`` always.  ``n`` tasks per kind
    and per l3 of :data:`LAST_LINKS`.

    Returns
    -------
    list of SearchRow
    """
    return _search_kinds(np.random.default_rng(seed), GRAVITY_KINDS, _gravity_task, n, g0)


@dataclass(frozen=True)
class SwingUpCounterexample:
    """A single-phase swing-up, decided exactly and replayed on the paper's arm.

    ``gcd_degree``, ``roots_in_interval``: of ``gcd(ydd1, ydd2 + g0)`` over Q (g0 = 981/100);
    ``exact_vs_plan``: the largest difference between the exact quintics and those of the float
    plan (m/s^2, coefficients in lambda); ``rho_ends``: rho at start and goal;
    ``min_abs_rho, t_min``: the plan's exact minimum;
    ``theta_range``: min and max of theta (deg); ``open_loop_status``, ``goal_error``: the
    nominal torques replayed on the swing-up arm of section 5.2.1 (final error, max abs).
    """

    start: tuple
    goal: tuple
    T: float
    xi: tuple
    gcd_degree: int
    roots_in_interval: int
    exact_vs_plan: float
    rho_ends: tuple
    min_abs_rho: float
    t_min: float
    theta_range: tuple
    open_loop_status: str
    goal_error: float


@disk_cached
def single_phase_swing_up(x_goal=1.25):
    """The paper's swing-up (hanging at (0.75, 1) to inverted, T = 1.6 s, xi = (0, -20)) with x_g != x_s, one phase.

    At rest in a vertical equilibrium ``ydd = rho (cos, sin) - g0 e2`` and ``y^[3] = 0``, so the
    accelerations are ``w = p D / T^2 + q_s ydd_s + q_g ydd_g + (0, g0)`` with the quintics of
    :func:`planning.resultant.basis_quintics`; their gcd is computed over Q.
    """
    from ..simulation import simulate_open_loop

    c = paper.SWING_UP
    (xs, ys, ths), (_, yg, thg) = c.states[0], c.states[-1]
    T, xi = c.T, (c.xi[0], c.xi[-1])
    K, g0 = sp.Rational(2, 3), sp.Rational(981, 100)
    p, qs, qg = basis_quintics()
    q = sp.nsimplify
    D = (q(x_goal) - q(xs), (q(yg) + K) - (q(ys) - K))                  # CP: y -/+ K at -/+ 90 deg
    rho_s, rho_g = q(xi[0]) - g0, q(xi[1]) + g0
    ydd_s, ydd_g = (0, -rho_s - g0), (0, rho_g - g0)
    Tq = q(T)
    w1 = sp.expand(p * D[0] / Tq**2)
    w2 = sp.expand(p * D[1] / Tq**2 + qs * ydd_s[1] + qg * ydd_g[1] + g0)
    ex = exact_common_roots(w1, w2, LAM)
    start, goal = LinkState(xs, ys, math.radians(ths)), LinkState(x_goal, yg, math.radians(thg))
    plan = plan_transfer(start, goal, T, K=c.K, g0=c.g0, xi=xi)
    reg = plan_regularity(plan)
    exact = np.array([[float(sp.Poly(w, LAM).coeff_monomial(LAM**j)) for j in range(6)] for w in (w1, w2)])
    mismatch = float(np.abs(np.array(acceleration_polynomials(plan)) - exact).max())
    th = np.degrees(plan.sample(np.linspace(0, T, 801)).theta)
    r = simulate_open_loop(paper.case_arm(c), plan, rtol=1e-10, atol=1e-10)
    err = float(np.abs(r.extra["goal_error"]).max()) if r.status == "completed" else float("inf")
    return SwingUpCounterexample(start.as_tuple(), goal.as_tuple(), T, xi, int(ex.gcd.degree()), ex.n_in_interval,
                                 mismatch, (float(rho_s), float(rho_g)), reg.min_abs_rho, reg.t_min,
                                 (float(th.min()), float(th.max())), r.status, err)


#: x_g - x_s of the single-phase swing-ups of :func:`swing_up_cost` (m); the xi grid is searched at the positive ones.
SWING_OFFSETS = (-1.0, -0.5, -0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
#: The compensator values searched, ``(xi_s values, xi_g values)`` (m/s^2): at the hanging start rho_s = xi_s - g0,
#: at the inverted goal rho_g = xi_g + g0; both signs of rho are represented (pairs of opposite signs are refused).
SWING_XI = ((-20.0, -10.0, 0.0, 5.0, 15.0, 30.0), (-40.0, -30.0, -20.0, -12.0, 0.0, 20.0))


@dataclass(frozen=True)
class SwingUpCost:
    """Single-phase swing-ups of the paper's arm (hanging at (0.75, 1) to inverted at (0.75 + d, 1), T = 1.6 s).

    ``two_phase_peak``: max |tau_1|, max |tau_2| of the paper's two-phase plan (N m), at ``two_phase_t``;
    per offset ``d`` of :data:`SWING_OFFSETS`: ``paper_xi_peak`` (max |tau| over both joints with the paper's
    ``xi = (0, -20)``), ``paper_xi_min_rho`` (its exact min |rho|, m/s^2); per positive offset (``grid_offsets``):
    ``best_peak`` (the smallest max |tau| over the regular plans of the grid :data:`SWING_XI`; inf if none),
    ``best_xi``, ``best_min_rho``, ``n_regular`` (of ``n_grid``).  ``lambda0``: the root in (0, 1) of
    ``ydd2 + g0``, which does not depend on ``x_g``; ``predicted_slope = |p(lambda0)| / T^2``: the first-order
    prediction ``min |rho| ~ predicted_slope |d|`` as ``d -> 0`` (``ydd1 = p d / T^2``).
    """

    offsets: tuple
    two_phase_peak: tuple
    two_phase_t: tuple
    paper_xi_peak: tuple
    paper_xi_min_rho: tuple
    grid_offsets: tuple
    best_peak: tuple
    best_xi: tuple
    best_min_rho: tuple
    n_regular: tuple
    n_grid: int
    lambda0: float
    predicted_slope: float


def _peak_torque(arm, plan, t):
    """max |tau| of the plan's nominal torques on ``t`` (both joints), or inf when the base leaves the reach."""
    try:
        return float(np.abs(arm.nominal_torques(plan, t)).max())
    except ValueError:                                     # (x, y) out of reach of the first two links
        return math.inf


@disk_cached
def swing_up_cost(n=401):
    """What single-phase swing-ups to ``x_g != x_s`` cost, against the paper's two-phase plan.

    Every plan is checked by the planner (:func:`planning.plan_transfer`, exact regularity); its torques are the
    nominal torques of the swing-up arm of 5.2.1 on ``n`` times.  The two-phase plan is :func:`paper.case_plan`
    of :data:`paper.SWING_UP`, measured the same way (and on both sides of its knot).

    Returns
    -------
    SwingUpCost
    """
    c = paper.SWING_UP
    arm = paper.case_arm(c)
    (xs, ys, ths), (_, yg, thg) = c.states[0], c.states[-1]
    start = LinkState(xs, ys, math.radians(ths))
    t = np.linspace(0.0, c.T, n)
    two = paper.case_plan(c)
    tt = np.union1d(t, [c.times[1] - 1e-9, c.times[1] + 1e-9])
    tau2 = np.abs(arm.nominal_torques(two, tt))
    two_peak = tuple(float(v) for v in tau2.max(axis=0))
    two_t = tuple(float(tt[i]) for i in tau2.argmax(axis=0))

    def plan(d, xi):
        try:
            return plan_transfer(start, LinkState(xs + d, yg, math.radians(thg)), c.T, K=c.K, g0=c.g0, xi=xi)
        except SingularPlanError:
            return None

    paper_xi = (c.xi[0], c.xi[-1])
    paper_peak, paper_rho = [], []
    for d in SWING_OFFSETS:
        p = plan(d, paper_xi)
        paper_peak.append(_peak_torque(arm, p, t) if p else math.inf)
        paper_rho.append(p.min_abs_rho()[0] if p else 0.0)
    grid = [(a, b) for a in SWING_XI[0] for b in SWING_XI[1]]
    pos = tuple(d for d in SWING_OFFSETS if d > 0)
    best, best_xi, best_rho, n_reg = [], [], [], []
    for d in pos:
        rows = [(p, xi) for xi in grid for p in (plan(d, xi),) if p is not None]
        costs = [(_peak_torque(arm, p, t), xi, p.min_abs_rho()[0]) for p, xi in rows]
        k = min(range(len(costs)), key=lambda i: costs[i][0]) if costs else None
        best.append(costs[k][0] if costs else math.inf)
        best_xi.append(costs[k][1] if costs else (math.nan, math.nan))
        best_rho.append(costs[k][2] if costs else 0.0)
        n_reg.append(len(rows))

    # ydd2 + g0 of the paper's xi: it does not depend on x_g (the CP's height changes by 2K whatever x_g)
    p_, qs, qg = basis_quintics()
    K, g0 = c.K, c.g0
    rho_s, rho_g = paper_xi[0] - g0, paper_xi[1] + g0
    w2 = sp.Poly(sp.expand(p_ * 2 * K / c.T**2 + qs * (-rho_s - g0) + qg * (rho_g - g0) + g0), LAM)
    roots = [r.real for r in np.roots([float(v) for v in w2.all_coeffs()]) if abs(r.imag) < 1e-12 and 0 < r.real < 1]
    pl = lambdify(LAM, p_)
    k0 = min(range(len(roots)), key=lambda i: abs(pl(roots[i])))
    return SwingUpCost(SWING_OFFSETS, two_peak, two_t, tuple(paper_peak), tuple(float(v) for v in paper_rho), pos,
                       tuple(best), tuple(best_xi), tuple(float(v) for v in best_rho), tuple(n_reg), len(grid),
                       float(roots[k0]), float(abs(pl(roots[k0]))) / c.T**2)
