"""Chapter 3: the paper's regularity conditions (27)-(29) against the exact decision, over the task space.

The printed conditions as verdicts (:func:`paper_conditions`), maps of min |rho| over a grid
of compensator values or goal positions (:func:`singularity_map`, :func:`goal_position_map`),
and random task families with the verdicts of the paper, the resultant, the direct common roots
and the exact min |rho| on each (:func:`sample_tasks`, :func:`batch_verdicts`,
:func:`agreement_table`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import sympy as sp
from numpy.polynomial import polynomial as P

from .. import paper
from ..planning import RHO_RTOL, LinkState, boundary_conditions, plan_transfer
from ..planning.resultant import acceleration_polynomials, basis_coefficients, direct_common_roots
from ..planning.rho import min_abs_rho_batch
from ..planning.zero_gravity import cp_geometry, zero_gravity_resultant
from ..util.checks import one_of

__all__ = ["PaperConditions", "paper_conditions", "paper_line_xi_g", "SingularityMap", "singularity_map",
           "goal_position_map", "Task", "FAMILIES", "sample_tasks", "task_verdicts", "batch_verdicts",
           "agreement_table", "straight_line_survey", "opposite_sign_survey"]


class PaperConditions(NamedTuple):
    """Left-hand sides of (27), (28), (29) and the paper's verdict.

    Attributes
    ----------
    c27, c28, c29 : float or sympy expression
    nonzero27, nonzero28, nonzero29 : bool
    regular : bool or None
        The paper's verdict: True if (27) != 0 and ((28) != 0 or (29) != 0);
        False if (27) = 0 while (28) or (29) != 0; None if (28) = (29) = 0
        (where the paper makes no claim).
    """

    c27: object
    c28: object
    c29: object
    nonzero27: bool
    nonzero28: bool
    nonzero29: bool
    regular: object


def paper_conditions(start, goal, T, xi, *, K, rtol=1e-12):
    """Evaluate the printed regularity conditions (27)-(29) for a rest-to-rest task.

    Section 5.1 (zero gravity, ``eta_s = eta_g = 0``), through
    :func:`paper.printed_regularity`.  ``y_{1s}, y_{2s}, ...`` are the
    centre-of-percussion coordinates of the start and goal states.

    Parameters
    ----------
    start, goal : LinkState, or tuples ``(x, y, theta)`` of SymPy numbers for exact work
    T : float or sympy number
    xi : pair ``(xi_s, xi_g)``
    K : float or sympy number
    rtol : float
        With floats, a value counts as zero when ``|c| <= rtol * scale``,
        ``scale`` the sum of the magnitudes of its terms.  With SymPy input the
        test is exact.

    Returns
    -------
    PaperConditions
    """
    exact = not isinstance(start, LinkState)
    if exact:
        (x_s, y_s, th_s), (x_g, y_g, th_g) = start, goal
        cos, sin = sp.cos, sp.sin
    else:
        x_s, y_s, th_s, x_g, y_g, th_g = start.x, start.y, start.theta, goal.x, goal.y, goal.theta
        cos, sin = math.cos, math.sin
    y1s, y2s = x_s + K * cos(th_s), y_s + K * sin(th_s)
    y1g, y2g = x_g + K * cos(th_g), y_g + K * sin(th_g)
    xs, xg = xi
    c27, c28, c29 = paper.printed_regularity(y1s, y2s, y1g, y2g, th_s, th_g, xs, xg, T)
    if exact:
        c27, c28, c29 = (sp.radsimp(sp.expand(c)) for c in (c27, c28, c29))
        nz = [sp.simplify(c) != 0 for c in (c27, c28, c29)]
    else:
        dy1, dy2 = abs(y1g - y1s), abs(y2g - y2s)
        s27 = abs(xg) * T**2 + 10 * (dy1 + dy2)
        s28 = 10 * dy1 + (abs(xs) + abs(xg)) * T**2
        s29 = 10 * dy2 + (abs(xs) + abs(xg)) * T**2
        nz = [abs(float(c)) > rtol * s for c, s in zip((c27, c28, c29), (s27, s28, s29))]
        c27, c28, c29 = float(c27), float(c28), float(c29)
    regular = None if not (nz[1] or nz[2]) else bool(nz[0])
    return PaperConditions(c27, c28, c29, nz[0], nz[1], nz[2], regular)


def paper_line_xi_g(start, goal, T, *, K):
    """The value of ``xi_g`` at which (27) vanishes (for any ``xi_s``), zero gravity.

    (27) is linear in ``xi_g`` and free of ``xi_s``: it vanishes at
    ``xi_g = 10 (D1 sin th_s - D2 cos th_s) / (sin(th_g - th_s) T^2)``.
    Raises ``ValueError`` when ``sin(th_g - th_s) = 0``.
    """
    ys, yg, ns, ng = cp_geometry(start, goal, K)
    D = yg - ys
    s = math.sin(goal.theta - start.theta)
    if abs(s) < 1e-15:
        raise ValueError("theta_g = theta_s (mod pi): (27) does not depend on xi_g")
    return 10 * (D[0] * ns[1] - D[1] * ns[0]) / (s * T**2)


@dataclass(frozen=True)
class SingularityMap:
    """min |rho| of single-phase plans over a 2-D grid.

    Attributes
    ----------
    u, v : ndarray, shape (n,), (m,)
        The grid axes (``xi_s, xi_g`` or ``x_g, y_g``).
    min_abs_rho, t_min, max_abs_rho : ndarray, shape (m, n)
        Row ``j`` is ``v[j]``, column ``i`` is ``u[i]`` (as for ``pcolormesh``).
    same_sign : ndarray of bool, shape (m, n)
        ``rho`` has the same sign at both ends (``xi + g0 sin theta``); where it
        does not, the plan is singular whatever min |rho| says (it would reach
        ``theta_g + pi``).
    names : tuple of str
    """

    u: np.ndarray
    v: np.ndarray
    min_abs_rho: np.ndarray
    t_min: np.ndarray
    max_abs_rho: np.ndarray
    same_sign: np.ndarray
    names: tuple


def _flat(state, xi, eta, K, g0):
    return boundary_conditions(state, xi, eta, K=K, g0=g0)


def singularity_map(start, goal, T, xi_s, xi_g, *, K, g0, eta=(0.0, 0.0)):
    """min |rho| over a grid of compensator values ``(xi_s, xi_g)``, exact per grid point.

    The boundary values are affine in ``xi`` and the septic is linear in them,
    so ``w(lambda) = W_s(xi_s) + W_g(xi_g)`` with one term from each end;
    the grid is built by broadcasting and minimised by
    :func:`min_abs_rho_batch`.  Any gravity, any start and goal states.

    Parameters
    ----------
    start, goal : LinkState
    T : float
    xi_s, xi_g : array_like, shape (n,), (m,)
    K, g0 : float
    eta : pair of float

    Returns
    -------
    SingularityMap
    """
    xi_s = np.asarray(xi_s, dtype=float)
    xi_g = np.asarray(xi_g, dtype=float)
    zero = np.zeros((4, 2))
    bs = np.stack([_flat(start, x, eta[0], K, g0) for x in xi_s])       # (n, 4, 2)
    bg = np.stack([_flat(goal, x, eta[1], K, g0) for x in xi_g])        # (m, 4, 2)
    ws1, ws2 = acceleration_polynomials(bs, zero, T, g0=g0)             # (n, 6): + g0 once
    wg1, wg2 = acceleration_polynomials(zero, bg, T, g0=0.0)            # (m, 6)
    w1 = ws1[None, :, :] + wg1[:, None, :]
    w2 = ws2[None, :, :] + wg2[:, None, :]
    vmin, lmin, vmax = min_abs_rho_batch(w1, w2)
    rs = xi_s + g0 * math.sin(start.theta)
    rg = xi_g + g0 * math.sin(goal.theta)
    same = (rs[None, :] * rg[:, None]) > 0
    return SingularityMap(xi_s, xi_g, vmin, lmin * T, vmax, same, ("xi_s", "xi_g"))


def goal_position_map(start, goal_theta, T, x_g, y_g, *, K, g0, xi, eta=(0.0, 0.0)):
    """min |rho| over a grid of goal positions ``(x_g, y_g)`` (rest goal, orientation fixed).

    Parameters
    ----------
    start : LinkState
    goal_theta : float
        Goal orientation (rad).
    x_g, y_g : array_like, shape (n,), (m,)
    xi, eta : pairs

    Returns
    -------
    SingularityMap
    """
    x_g = np.asarray(x_g, dtype=float)
    y_g = np.asarray(y_g, dtype=float)
    bs = _flat(start, xi[0], eta[0], K, g0)
    g0grid = _flat(LinkState(0.0, 0.0, goal_theta), xi[1], eta[1], K, g0)
    bg = np.broadcast_to(g0grid, (y_g.size, x_g.size, 4, 2)).copy()
    bg[:, :, 0, 0] += x_g[None, :]
    bg[:, :, 0, 1] += y_g[:, None]
    w1, w2 = acceleration_polynomials(bs, bg, T, g0=g0)
    vmin, lmin, vmax = min_abs_rho_batch(w1, w2)
    same = np.full(vmin.shape, (xi[0] + g0 * math.sin(start.theta)) * (xi[1] + g0 * math.sin(goal_theta)) > 0)
    return SingularityMap(x_g, y_g, vmin, lmin * T, vmax, same, ("x_g", "y_g"))


@dataclass(frozen=True)
class Task:
    """A zero-gravity rest-to-rest task with compensator values (section 5.1)."""

    start: LinkState
    goal: LinkState
    T: float
    xi: tuple
    family: str


#: Task families of :func:`sample_tasks`.
FAMILIES = {
    "generic": "random start, goal, T and xi (same sign)",
    "on (27) = 0": "random task, xi_g chosen so that (27) = 0",
    "singular arc": "c parallel to w(lambda0), lambda0 random in (0, 1): rho(lambda0 T) = 0",
    "F = 0, lambda0 outside [0, 1]": "c parallel to w(lambda0), lambda0 real outside [0, 1]",
    "straight line": "theta_g = theta_s (mod pi), D parallel to the link",
}


def _task_from_geometry(rng, ths, thg, D, xi, T, K, family):
    y1 = rng.uniform(-1.0, 1.0, size=2)
    y2 = y1 + D
    s = LinkState(y1[0] - K * math.cos(ths), y1[1] - K * math.sin(ths), ths)
    g = LinkState(y2[0] - K * math.cos(thg), y2[1] - K * math.sin(thg), thg)
    return Task(s, g, float(T), (float(xi[0]), float(xi[1])), family)


def _solve_D_on_curve(ths, thg, xi, T, lam0):
    """D such that c is parallel to w(lam0), given the angles and xi (zero gravity)."""
    B = basis_coefficients()
    p, qs, qg = (P.polyval(lam0, B[k]) for k in range(3))
    ns = np.array([math.cos(ths), math.sin(ths)])
    ng = np.array([math.cos(thg), math.sin(thg)])
    c1 = xi[0] * xi[1] * (ns[0] * ng[1] - ns[1] * ng[0])
    mu = c1 / p
    # c2 = xi_g (ng x D) / T^2 = mu qs ;  c3 = xi_s (D x ns) / T^2 = mu qg
    A = np.array([[-ng[1], ng[0]], [ns[1], -ns[0]]])
    rhs = np.array([mu * qs * T**2 / xi[1], mu * qg * T**2 / xi[0]])
    return np.linalg.solve(A, rhs)


def sample_tasks(family, n, rng, *, K=paper.K_PAPER):
    """Draw ``n`` random tasks of one of the :data:`FAMILIES`.

    All tasks are rest-to-rest in zero gravity with ``eta = 0`` and
    ``xi_s xi_g > 0`` (the paper's necessary condition), ``T`` in [1, 10] s,
    ``|xi|`` in [0.05, 1] m/s^2, CP displacements of at most 5 m.

    Parameters
    ----------
    family : str, a key of :data:`FAMILIES`
    n : int
    rng : numpy.random.Generator

    Returns
    -------
    list of Task
    """
    one_of("family", family, list(FAMILIES))
    out = []
    while len(out) < n:
        T = rng.uniform(1.0, 10.0)
        sign = rng.choice([-1.0, 1.0])
        xi = sign * rng.uniform(0.05, 1.0, size=2)
        ths = rng.uniform(-math.pi, math.pi)
        if family == "generic":
            thg = rng.uniform(-math.pi, math.pi)
            D = rng.uniform(-2.0, 2.0, size=2)
        elif family == "straight line":
            thg = ths + (math.pi if rng.random() < 0.5 else 0.0)
            D = rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 2.0) * np.array([math.cos(ths), math.sin(ths)])
        else:
            thg = ths + rng.choice([-1.0, 1.0]) * rng.uniform(0.2, math.pi - 0.2)
            if family == "on (27) = 0":
                D = rng.uniform(-2.0, 2.0, size=2)
                probe = _task_from_geometry(rng, ths, thg, D, xi, T, K, family)
                xg = paper_line_xi_g(probe.start, probe.goal, T, K=K)
                if not 0.05 <= abs(xg) <= 5.0:
                    continue
                xi = (math.copysign(abs(xi[0]), xg), xg)
            else:
                if family == "singular arc":
                    lam0 = rng.uniform(0.02, 0.98)
                else:
                    lam0 = rng.uniform(-1.0, 0.0) if rng.random() < 0.5 else rng.uniform(1.0, 2.0)
                D = _solve_D_on_curve(ths, thg, xi, T, lam0)
        if np.linalg.norm(D) > 5.0:
            continue
        out.append(_task_from_geometry(rng, ths, thg, D, xi, T, K, family))
    return out


def task_verdicts(task, *, K=paper.K_PAPER, with_plan=True):
    """The verdicts on one task: paper, resultant, direct roots, exact min |rho|.

    Returns
    -------
    dict
        ``paper_regular`` (bool or None), ``resultant_zero`` (bool, from
        :func:`zero_gravity_resultant`),
        ``direct_singular`` (bool: common real root in [0, 1] of the two
        quintics), ``plan_singular`` (bool: ``Plan.min_abs_rho`` <= RHO_RTOL
        times max |rho|; only with ``with_plan``), ``batch_singular`` (the
        same from :func:`min_abs_rho_batch`), ``min_abs_rho``, ``t_min``.
    """
    plan = plan_transfer(task.start, task.goal, task.T, K=K, g0=0.0, xi=task.xi, check=False) \
        if with_plan else None
    bs = boundary_conditions(task.start, task.xi[0], 0.0, K=K, g0=0.0)
    bg = boundary_conditions(task.goal, task.xi[1], 0.0, K=K, g0=0.0)
    w1, w2 = acceleration_polynomials(bs, bg, task.T)
    vmin, lmin, vmax = min_abs_rho_batch(w1, w2)
    out = {
        "paper_regular": paper_conditions(task.start, task.goal, task.T, task.xi, K=K).regular,
        "resultant_zero": zero_gravity_resultant(task.start, task.goal, task.T, task.xi, K=K).vanishes,
        "direct_singular": direct_common_roots(w1, w2).size > 0,
        "batch_singular": bool(vmin <= RHO_RTOL * vmax),
        "min_abs_rho": float(vmin),
        "t_min": float(lmin) * task.T,
    }
    if plan is not None:
        v, tm = plan.min_abs_rho()
        out["plan_singular"] = bool(v <= RHO_RTOL * vmax)
        out["plan_min_abs_rho"] = float(v)
    return out


def batch_verdicts(tasks, *, K=paper.K_PAPER):
    """:func:`task_verdicts` without plans, for many tasks (min |rho| in one batched call).

    Returns
    -------
    list of dict
        Keys ``paper_regular``, ``resultant_zero``, ``direct_singular``,
        ``batch_singular``, ``sign_change``, ``min_abs_rho``, ``t_min``.
    """
    if not tasks:
        return []
    bs = np.stack([boundary_conditions(t.start, t.xi[0], 0.0, K=K, g0=0.0) for t in tasks])
    bg = np.stack([boundary_conditions(t.goal, t.xi[1], 0.0, K=K, g0=0.0) for t in tasks])
    out = []
    by_T = {}
    for k, t in enumerate(tasks):
        by_T.setdefault(t.T, []).append(k)
    W1 = np.empty((len(tasks), 6))
    W2 = np.empty((len(tasks), 6))
    for T, idx in by_T.items():
        W1[idx], W2[idx] = acceleration_polynomials(bs[idx], bg[idx], T)
    vmin, lmin, vmax = min_abs_rho_batch(W1, W2)
    for k, t in enumerate(tasks):
        out.append({
            "paper_regular": paper_conditions(t.start, t.goal, t.T, t.xi, K=K).regular,
            "resultant_zero": zero_gravity_resultant(t.start, t.goal, t.T, t.xi, K=K).vanishes,
            "direct_singular": direct_common_roots(W1[k], W2[k]).size > 0,
            "batch_singular": bool(vmin[k] <= RHO_RTOL * vmax[k]),
            "sign_change": t.xi[0] * t.xi[1] <= 0,
            "min_abs_rho": float(vmin[k]),
            "t_min": float(lmin[k]) * t.T,
        })
    return out


def agreement_table(n_per_family=400, seed=0, *, K=paper.K_PAPER, with_plan=True):
    """Sample each family of :data:`FAMILIES` and count the verdicts.

    Parameters
    ----------
    n_per_family : int
    seed : int
        Seed of ``numpy.random.default_rng``.
    with_plan : bool
        Also build each :class:`planning.Plan` and use ``Plan.min_abs_rho``
        (slower); otherwise min |rho| comes from :func:`min_abs_rho_batch`.

    Returns
    -------
    list of dict
        One row per family: ``family``, ``n``, ``paper_singular`` (paper says
        singular), ``resultant_zero``, ``direct_singular``, ``plan_singular``,
        ``paper_right`` (the paper's verdict equals the direct-root verdict),
        ``resultant_implies`` (resultant nonzero => regular held),
        ``direct_equals_plan`` (direct roots and min |rho| agree).
    """
    rng = np.random.default_rng(seed)
    rows = []
    for fam in FAMILIES:
        tasks = sample_tasks(fam, n_per_family, rng, K=K)
        if with_plan:
            v = [task_verdicts(t, K=K, with_plan=True) for t in tasks]
        else:
            v = batch_verdicts(tasks, K=K)
        truth = np.array([d["direct_singular"] for d in v])
        paper_sing = np.array([d["paper_regular"] is False for d in v])
        res0 = np.array([d["resultant_zero"] for d in v])
        plan_sing = np.array([d.get("plan_singular", d["batch_singular"]) for d in v])
        rows.append({
            "family": fam, "n": len(tasks),
            "paper_singular": int(paper_sing.sum()),
            "resultant_zero": int(res0.sum()),
            "direct_singular": int(truth.sum()),
            "plan_singular": int(plan_sing.sum()),
            "paper_right": int((paper_sing == truth).sum()),
            "resultant_implies": int((res0 | ~truth).sum()),
            "direct_equals_plan": int((truth == plan_sing).sum()),
        })
    return rows


@lru_cache(maxsize=None)
def straight_line_survey(n=200, seed=5, *, K=paper.K_PAPER):
    """How random straight-line tasks are singular, against generic tasks (exact min |rho|, zero gravity).

    Family ``"straight line"`` of :func:`sample_tasks`: ``xi_s xi_g > 0``, so rho = xi has one
    sign at both ends and only a zero inside (0, T) can make a plan singular; half of the tasks
    reverse the link (``theta_g = theta_s + pi``).  The same number of ``"generic"`` tasks shows
    how often a task of that kind is singular when it is not a straight line.

    Returns
    -------
    dict
        ``n``; ``interior_zero`` (exact min |rho| <= RHO_RTOL max |rho| at a time in (0, T));
        ``sign_change`` (``xi_s xi_g <= 0``); ``reversed`` and ``reversed_interior_zero``
        (the tasks that reverse the link); ``generic_singular`` (of ``n`` generic tasks).
    """
    rng = np.random.default_rng(seed)
    tasks = sample_tasks("straight line", n, rng, K=K)
    verdicts = batch_verdicts(tasks, K=K)
    inside = [v["batch_singular"] and 0.0 < v["t_min"] < t.T for t, v in zip(tasks, verdicts)]
    rev = [math.cos(t.goal.theta - t.start.theta) < 0 for t in tasks]
    generic = batch_verdicts(sample_tasks("generic", n, rng, K=K), K=K)
    return {"n": n, "interior_zero": sum(inside), "sign_change": sum(v["sign_change"] for v in verdicts),
            "reversed": sum(rev), "reversed_interior_zero": sum(i and r for i, r in zip(inside, rev)),
            "generic_singular": sum(v["batch_singular"] for v in generic)}


@lru_cache(maxsize=None)
def opposite_sign_survey(n=200, seed=6, *, K=paper.K_PAPER):
    """Random zero-gravity tasks with ``xi_s``, ``xi_g`` of opposite signs: what the sign change of rho does.

    Family ``"generic"`` of :func:`sample_tasks` with the sign of ``xi_g`` flipped.  On each plan
    (``check=False``) rho = xi (g0 = 0) is measured at the ends as the CP acceleration along the
    link, ``ddy . (cos theta, sin theta)``, from the plan's flat outputs; then either |rho| meets 0
    inside (0, T) (exact minimum), or the motion, followed with rho of the start's sign (the
    plan's ``theta``, continuous), ends with the link reversed, ``theta(T) = theta_g + pi``: with
    no zero of rho on the way the goal state is not reached.

    Returns
    -------
    dict
        ``n``; ``opposite_ends`` (rho(0) rho(T) < 0 on the flat outputs); ``zero_inside`` (exact
        min |rho| <= RHO_RTOL max |rho| at a time in (0, T)); ``reversed_end`` (no such zero, and
        theta(T) = theta_g + pi to 1e-9 rad); ``end_error`` (max |rho(0) - xi_s|, |rho(T) - xi_g|).
    """
    rng = np.random.default_rng(seed)
    opposite = crossing = reversed_end = 0
    end_error = 0.0
    for t in sample_tasks("generic", n, rng, K=K):
        xi = (t.xi[0], -t.xi[1])
        plan = plan_transfer(t.start, t.goal, t.T, K=K, g0=0.0, xi=xi, check=False)
        ydd = plan.flat([0.0, t.T], 2)[:, 2]
        r0 = float(ydd[0] @ (math.cos(t.start.theta), math.sin(t.start.theta)))
        r1 = float(ydd[1] @ (math.cos(t.goal.theta), math.sin(t.goal.theta)))
        end_error = max(end_error, abs(r0 - xi[0]), abs(r1 - xi[1]))
        opposite += r0 * r1 < 0
        (value, when, top), = plan.rho_extrema()
        if value <= RHO_RTOL * top and 0.0 < when < t.T:
            crossing += 1
        else:
            off = (float(plan.sample([t.T]).theta[0]) - t.goal.theta) % (2 * math.pi)
            reversed_end += abs(off - math.pi) < 1e-9
    return {"n": n, "opposite_ends": int(opposite), "zero_inside": crossing, "reversed_end": int(reversed_end),
            "end_error": float(end_error)}
