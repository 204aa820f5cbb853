"""Minimum-time transfers under torque limits, through the flat output (issue 22).

:func:`minimum_time_transfer` finds the shortest duration ``T`` of a transfer of an
:class:`robots.Arm3R` between two states such that, along the whole motion, the active torques
stay within ``|tau_j| <= L_j`` and the regularity index stays away from the singularity,
``|rho| >= rho_margin``.  The decision variables are ``T`` and the free choices of the flat
output: the compensator values ``xi``, ``eta`` at the knots, the knot times, and, for the richer
output (``knots > 0``), whole intermediate flat states: the CP then is a piecewise septic, a
spline of class C^3 with ``knots`` free interior knots per phase (position, rates, ``xi``,
``eta`` and time of each knot free), whose fourth derivative, and so the torque, is continuous
on each piece.

How each constraint is checked:

* **rho margin, exactly:** ``min |rho|`` of every polynomial piece by the planner's exact test
  (:meth:`planning.Plan.rho_extrema`, the roots of a degree-9 polynomial), and the same sign
  of ``rho`` at every knot.
* **torque limit, on a grid with a gap bound:** ``|tau(t)| <= max(|tau_k|, |tau_{k+1}|) +
  GAP_SAFETY h^2 / 8 max |tau''|`` between grid points ``h`` apart, with ``tau''`` from the second
  differences of the grid (:func:`feasibility.torque_bound`, where the bound and its limits are
  stated); the result's ``torque_bound`` is that bound on ``n_check`` points per piece.
* **feasibility, afterwards:** SLSQP works on a coarse grid (``n_grid`` points per piece); the
  fine grid then checks its result, and where the bound exceeds a limit those points join the
  coarse grid, the limit is tightened by the excess and SLSQP runs again (an exchange method for
  the semi-infinite program, :data:`ROUNDS` at most).  In zero gravity each result is fitted to
  the limits exactly, ``T -> T sqrt(max bound / L)`` (time scaling ``T -> c T`` scales every
  torque by ``1 / c^2``).  The plan returned is re-planned with the planner's own check and
  verified (:func:`feasibility.verify`: bound, exact ``min |rho|``, ``|sin q2| >= sin_q2_min``);
  a plan that fails is never returned.

The optimiser is SLSQP on ``T`` (objective) and the shape parameters, posed by
:class:`flat_program.FlatProgram`: the flat output on the grid is linear in the knots' flat data, so
its Jacobian is exact, and the torques' derivatives in the flat output come from one vectorised
evaluation on the grid (21 torque maps per Jacobian, whatever the number of variables).  The start
is the fixed shape time-scaled to its own minimum time (:func:`time_scaled_minimum`: closed form in
zero gravity, a scan and bisection over ``T`` under gravity), so the result is never slower than
that baseline; the spline starts from the septic's result with ``knots`` knots sampled on it.
Under zero gravity the shape is parametrised by ``xi T^2``, ``eta T^3`` and the flat data times
``T^j``, which makes ``T`` and the shape independent (the structure of time scaling).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..planning import LinkState, Plan, plan_via
from ..robots import Arm3R
from ..util.checks import positive
from .flat_program import FlatProgram
from .feasibility import (GAP_SAFETY, _check_task, check_limits, rest_rho_bound,
                          static_torques, torque_bound, verify)

__all__ = ["GAP_SAFETY", "START_ETA", "MinimumTimeResult", "minimum_time_transfer", "planned_limits", "rescale", "rest_rho_bound",
           "static_torques", "time_scaled_minimum", "torque_bound", "verify"]

#: The optimiser works against ``L (1 - SLACK)``: room for the gap bound of the verification.
SLACK = 2e-3


@dataclass(frozen=True)
class MinimumTimeResult:
    """A minimum-time plan and its verification.

    Attributes
    ----------
    plan : Plan
        Checked by the planner (``check=True``).
    T : float
        Its duration (s).
    method : str
        ``"time-scaled"`` (the given shape, only ``T`` varies), ``"septic"`` (free ``xi``, ``eta``,
        knot times of the given knots) or ``"spline"`` (also free intermediate flat states).
    torque_limit : (float, float)
        The motors' limits ``L`` (N m).
    rho_margin : float
    peak : (float, float)
        ``max |tau_j|`` on the fine grid (N m).
    torque_bound : (float, float)
        ``max |tau_j|`` over the whole motion, bounded: fine grid plus the gap bound (<= ``(1 - headroom) L``).
    min_abs_rho : (float, float)
        Exact ``min |rho|`` (m/s^2) and its time (>= the margin).
    min_sin_q2 : float
    nfev, nit : int
        Plans evaluated; SLSQP iterations (0 for ``"time-scaled"``).
    n_check : int
        Fine-grid points per polynomial piece.
    parameters : dict
        ``T``, knot times, ``xi``, ``eta`` of the result.
    headroom : float
        The fraction of each limit left to the feedback: the plan keeps ``|tau_j| <= (1 - headroom) L_j``.
    """

    plan: object
    T: float
    method: str
    torque_limit: tuple
    rho_margin: float
    peak: tuple
    torque_bound: tuple
    min_abs_rho: tuple
    min_sin_q2: float
    nfev: int
    nit: int
    n_check: int
    parameters: dict = field(default_factory=dict)
    headroom: float = 0.0


def planned_limits(torque_limit, headroom):
    """``(L, (1 - headroom) L)``: the motors' limits and the limits the plan is made against.

    A plan that uses the whole limit leaves the tracking feedback no torque to correct with once the motors
    are clamped at ``L``: ``headroom`` in ``[0, 1)`` is the fraction of each limit kept for it.
    """
    L = check_limits(torque_limit)
    try:
        h = float(headroom)
    except (TypeError, ValueError):
        raise ValueError(f"headroom must be a number in [0, 1), got {headroom!r}") from None
    if not 0.0 <= h < 1.0:
        raise ValueError(f"headroom must be in [0, 1) (the fraction of the limit kept for the feedback), got "
                         f"{headroom!r}")
    return L, (1.0 - h) * L


#: Constraint violation (relative) the optimiser's end point may have: the verification's stretch removes it.
NEAR = 1e-3


def _stretch(arm, plan, shape_build, L, margin, sin_q2_min, n_check, homogeneous):
    """Lengthen ``T`` until the verification passes (exact factor in zero gravity); the verified plan."""
    for _ in range(40):
        ok, peak, bound, rho, smin, why = verify(arm, plan, L, margin, sin_q2_min=sin_q2_min, n_check=n_check)
        if ok:
            return plan, peak, bound, rho, smin
        if homogeneous and "rho" in why:
            break                      # rho ~ 1 / T^2 in zero gravity: a longer T only lowers it
        over = float(np.max(bound / L))
        if homogeneous and over > 1:
            factor = math.sqrt(over) * (1 + 1e-9)
        else:
            factor = 1.0 + min(max(2e-3, 0.5 * (over - 1)), 0.02)
        plan = shape_build(plan.T * factor)
    raise ValueError(f"no verified plan found: {why}")


# ----------------------------------------------------------------------------- the fixed shape: time scaling

def rescale(plan, T, homogeneous=None):
    """The plan's shape over duration ``T`` (unchecked): knot times scaled; in zero gravity (``homogeneous``, the
    default when ``plan.g0 == 0``) also ``xi``, ``eta``, rates as ``1/c^2``, ``1/c^3``, ``1/c`` with ``c = T / plan.T``:
    an exact time scaling of the flat output, under which every torque scales by ``1/c^2``."""
    homogeneous = plan.g0 == 0.0 if homogeneous is None else homogeneous
    c = T / plan.T
    if homogeneous:
        states = [LinkState(s.x, s.y, s.theta, s.dx / c, s.dy / c, s.dtheta / c) for s in plan.states]
        xi, eta = [a / c**2 for a in plan.xi], [b / c**3 for b in plan.eta]
    else:
        states, xi, eta = plan.states, plan.xi, plan.eta
    return plan_via(states, [t * c for t in plan.times], K=plan.K, g0=plan.g0, xi=xi, eta=eta, check=False)


def time_scaled_minimum(arm, plan, torque_limit, rho_margin, *, headroom=0.0, sin_q2_min=0.1, n_check=2001,
                        T_range=(0.05, 20.0), n_scan=80):
    """The shortest duration of a plan's own shape within the limits: the time-scaling baseline.

    In zero gravity ``T -> c T`` (with ``xi / c^2``, ``eta / c^3``) scales every torque and ``rho`` by
    ``1 / c^2`` exactly: ``T* = T sqrt(max_j bound_j / L_j)`` in closed form, feasible when ``min |rho|`` at
    ``T*`` is above the margin (``rho`` falls as ``T`` grows, so no longer duration helps then).  Under
    gravity (states, ``xi``, ``eta`` kept) the torques are not homogeneous in ``T``: the shortest feasible
    ``T`` is found by a scan of ``n_scan`` durations ``T_range`` times the plan's (geometric) and bisection.
    The limits are ``(1 - headroom) torque_limit`` (:func:`planned_limits`).

    Returns
    -------
    MinimumTimeResult
    """
    if not isinstance(plan, Plan):
        raise ValueError(f"plan must be a Plan, got {type(plan).__name__}")
    L_motor, L = planned_limits(torque_limit, headroom)
    margin = positive("rho_margin", rho_margin, "m/s^2")
    homogeneous = plan.g0 == 0.0
    count = 0

    def feasible(T):
        nonlocal count
        count += 1
        try:
            p = rescale(plan, T, homogeneous)
            ok = verify(arm, p, L, margin, sin_q2_min=sin_q2_min, n_check=max(101, n_check // 8))[0]
        except (ValueError, np.linalg.LinAlgError):
            return False
        return ok

    if homogeneous:
        _, bound, _ = torque_bound(arm, plan, n_check)
        T = plan.T * math.sqrt(float(np.max(bound / L)))
        count = 1
        rho = plan.min_abs_rho()[0] * (plan.T / T) ** 2
        if rho < margin:
            raise ValueError(f"this shape cannot meet both limits: at T = {T:.4g} s, the shortest its torques allow, "
                             f"min |rho| = {rho:.4g} m/s^2 is below rho_margin = {margin:g}, and a longer T only "
                             "lowers it (rho ~ 1/T^2 in zero gravity)")
    else:
        Ts = plan.T * np.geomspace(*T_range, n_scan)
        ok = [feasible(T) for T in Ts]
        if not any(ok):
            raise ValueError(f"no duration in [{Ts[0]:.3g}, {Ts[-1]:.3g}] s meets the limits with this shape")
        j = ok.index(True)
        lo, hi = (Ts[j - 1] if j > 0 else Ts[0] * 0.5), Ts[j]
        for _ in range(30):
            mid = math.sqrt(lo * hi)
            lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
            if hi / lo < 1 + 1e-6:
                break
        T = hi
    p = rescale(plan, T, homogeneous)
    p, peak, bound, rho, smin = _stretch(arm, p, lambda T_: rescale(plan, T_, homogeneous), L, margin,
                                         sin_q2_min, n_check, homogeneous)
    p = plan_via(p.states, p.times, K=p.K, g0=p.g0, xi=p.xi, eta=p.eta, check=True)
    return MinimumTimeResult(p, p.T, "time-scaled", tuple(L_motor), margin, tuple(peak), tuple(bound), rho, smin, count,
                             0, n_check, _parameters(p), float(headroom))


def _parameters(plan):
    out = {"T": plan.T}
    for k in range(len(plan.states)):
        out[f"t[{k}]"] = plan.times[k]
        out[f"xi[{k}]"] = plan.xi[k]
        out[f"eta[{k}]"] = plan.eta[k]
    return out


def _refine(plan, knots):
    """The same motion with ``knots`` more knots inside each phase (states and ``xi``, ``eta`` sampled on it:
    the septic through sampled flat states is the original polynomial) and the indices of the new knots."""
    times = [plan.times[0]]
    for i in range(plan.n_phases):
        t0, t1 = plan.times[i], plan.times[i + 1]
        times += list(np.linspace(t0, t1, knots + 2)[1:])
    s = plan.sample(np.array(times))
    states = [LinkState(s.x[k], s.y[k], s.theta[k], s.dx[k], s.dy[k], s.dtheta[k]) for k in range(len(times))]
    old = {round(t / plan.T, 12) for t in plan.times}
    new = tuple(k for k, t in enumerate(times) if round(t / plan.T, 12) not in old)
    for k, st in enumerate(plan.states):          # keep the given knots exactly
        states[times.index(plan.times[k])] = st
    xi, eta = s.xi.copy(), s.eta.copy()
    for k, t in enumerate(plan.times):
        j = times.index(t)
        xi[j], eta[j] = plan.xi[k], plan.eta[k]
    return plan_via(states, times, K=plan.K, g0=plan.g0, xi=xi, eta=eta, check=False), new


# ----------------------------------------------------------------------------- the solver

def minimum_time_transfer(arm, start, goal, *, torque_limit, rho_margin, headroom=0.0, via=(), times=None, xi,
                          eta=None, knots=0, free_times=None, T0=None, sin_q2_min=0.1, n_grid=41, n_check=2001,
                          maxiter=100, starts=1):
    """The shortest transfer from ``start`` to ``goal`` with ``|tau_j| <= L_j`` and ``|rho| >= rho_margin`` throughout.

    Parameters
    ----------
    arm : Arm3R
    start, goal : LinkState
    torque_limit : float or pair of float
        ``L_1, L_2`` (N m) on the active joints.
    rho_margin : float > 0
        Required ``|rho|`` (m/s^2), checked exactly on every polynomial piece.
    headroom : float in [0, 1)
        Fraction of each limit kept for the tracking feedback: the plan is made against ``(1 - headroom) L``
        (:func:`planned_limits`), so that a controller on motors clamped at ``L`` has torque left to correct with.
    via : sequence of LinkState
        Intermediate states the motion must pass (kept fixed; their times are free).
    times : sequence of float, optional
        Knot times of the starting shape (``0, ..., T``; default evenly spaced over ``T0`` or 1 s).
    xi, eta : sequence of float
        Compensator values at the knots of the starting shape (``eta`` default 0); they are free.
    knots : int
        Free interior knots per phase of the richer output (the CP as a C^3 piecewise septic; 0: the septic).
    free_times : bool, optional
        Whether the phase fractions vary (default: when there is more than one phase).
    T0 : float, optional
        Duration of the starting shape (default: the last of ``times``, or 1 s).
    sin_q2_min : float in (0, 1)
        Required ``|sin q2|`` (distance from the elbow singularity), on the grids.
    n_grid, n_check : int
        Torque grid of the optimiser and of the verification, points per polynomial piece.
    maxiter : int
        SLSQP iterations.
    starts : int in [1, 1 + len(START_ETA)]
        Starting shapes of the septic (multi-start; the program is far from convex): the given one, then the
        given one with ``eta T^3`` moved by each of :data:`START_ETA` times ``max_k |xi_k T^2|``.  The shortest
        verified septic is kept; the richer output starts from the given shape's septic (from the shortest one,
        on the zero-gravity transfer, it stalls at 5.15 s against 2.28 s) and the shorter of the two is returned.

    Returns
    -------
    MinimumTimeResult
        The septic or spline minimum; it is never slower than the starting shape time-scaled
        (:func:`time_scaled_minimum`), which is also the start of the search.

    Raises
    ------
    ValueError
        A non-finite or non-positive limit or margin; a limit below the static torque that holds a rest
        equilibrium at the start or goal; a margin above :func:`rest_rho_bound` at the start or goal; no
        verified plan.
    """
    if not isinstance(arm, Arm3R):
        raise ValueError(f"arm must be an Arm3R, got {type(arm).__name__}")
    L_motor, L = planned_limits(torque_limit, headroom)
    margin = positive("rho_margin", rho_margin, "m/s^2")
    states = [start, *via, goal]
    for i, s in enumerate(states):
        if not isinstance(s, LinkState):
            raise ValueError(f"start, via and goal must be LinkStates, got {type(s).__name__} at knot {i}")
    if int(knots) != knots or knots < 0:
        raise ValueError(f"knots must be an integer >= 0, got {knots!r}")
    for name, v, lo in (("n_grid", n_grid, 5), ("n_check", n_check, 11), ("maxiter", maxiter, 1), ("starts", starts, 1)):
        if int(v) != v or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    if starts > 1 + len(START_ETA):
        raise ValueError(f"starts must be at most {1 + len(START_ETA)} (the given shape and START_ETA), got {starts!r}")
    if not 0 < float(sin_q2_min) < 1:
        raise ValueError(f"sin_q2_min must be in (0, 1), got {sin_q2_min!r}")
    _check_task(arm, states, L, margin, float(headroom))
    n = len(states)
    if times is None:
        T_start = 1.0 if T0 is None else positive("T0", T0, "s")
        times = np.linspace(0.0, T_start, n)
    eta = np.zeros(n) if eta is None else eta
    first = plan_via(states, times, K=arm.K, g0=arm.g0, xi=xi, eta=eta, check=False)
    homogeneous = arm.g0 == 0.0
    try:
        base = time_scaled_minimum(arm, first, L_motor, margin, headroom=headroom, sin_q2_min=sin_q2_min,
                                   n_check=n_check)
        start_plan, nfev0 = base.plan, base.nfev
    except ValueError:            # the given shape cannot meet the limits: start from it anyway, infeasible
        base = None
        start_plan, nfev0 = first, 0
        if homogeneous:
            _, bound, _ = torque_bound(arm, first, n_check)
            start_plan = rescale(first, first.T * math.sqrt(float(np.max(bound / L))))
    sign0 = math.copysign(1.0, start_plan.xi[0] + arm.g0 * math.sin(start.theta))
    free_times = (n > 2) if free_times is None else bool(free_times)

    solve = dict(L=L, margin=margin, sin_q2_min=sin_q2_min, n_grid=n_grid, n_check=n_check, maxiter=maxiter,
                 sign0=sign0, homogeneous=homogeneous)
    plan, nfev, nit = _solve(arm, start_plan, free_times, (), **solve)
    nfev += nfev0
    given = plan             # the richer output starts from the given shape's septic (from the others' it stalls)
    T_s = start_plan.T
    size = float(np.max(np.abs(np.asarray(start_plan.xi)))) * T_s**2
    for amplitude, pattern in START_ETA[:int(starts) - 1]:
        signs = np.resize(np.asarray(pattern, dtype=float), n)
        other = plan_via(start_plan.states, start_plan.times, K=arm.K, g0=arm.g0, xi=start_plan.xi,
                         eta=np.asarray(start_plan.eta) + amplitude * size * signs / T_s**3, check=False)
        p_k, nf_k, it_k = _solve(arm, other, free_times, (), **solve)
        nfev, nit = nfev + nf_k, nit + it_k
        if p_k is not None and (plan is None or p_k.T < plan.T):
            plan = p_k
    method = "septic"
    if knots:
        refined, new = _refine(given if given is not None else start_plan, int(knots))
        plan2, nf2, nit2 = _solve(arm, refined, True, new, **solve)
        nfev, nit, method = nfev + nf2, nit + nit2, "spline"
        if plan2 is not None and (plan is None or plan2.T < plan.T):
            plan = plan2
    if plan is None and base is None:
        raise ValueError("no plan found that meets torque_limit and rho_margin from this starting shape: give "
                         "other xi, eta or via states, or a smaller rho_margin")
    if plan is None or (base is not None and plan.T >= base.T):
        return replace(base, method=method, nfev=nfev, nit=nit)
    ok, peak, bound, rho, smin, why = verify(arm, plan, L, margin, sin_q2_min=sin_q2_min, n_check=n_check)
    plan = plan_via(plan.states, plan.times, K=plan.K, g0=plan.g0, xi=plan.xi, eta=plan.eta, check=True)
    return MinimumTimeResult(plan, plan.T, method, tuple(L_motor), margin, tuple(peak), tuple(bound), rho, smin, nfev,
                             nit, n_check, _parameters(plan), float(headroom))


#: The further starts of the septic (``starts``): ``eta_k T^3`` moved by ``amplitude * max |xi T^2|`` with the signs
#: of ``pattern`` along the knots (repeated).  The program has many local minima and SLSQP ends in the one near its
#: start: on the zero-gravity transfer under the paper plan's peaks, from the paper's ``eta = 0`` at 6.66 s, from
#: the nine starts at 4.94 s (main's optimiser of whole plans 5.30 s; a coarse-to-fine grid search over the four
#: shape numbers, 4.86 s: the multi-start is 1.8 % above it).
START_ETA = ((1.0, (1, 1)), (1.0, (-1, -1)), (1.0, (1, -1)), (1.0, (-1, 1)),
             (5.0, (1, 1)), (5.0, (-1, -1)), (5.0, (1, -1)), (5.0, (-1, 1)))
#: Rounds of the exchange method: the fine grid's peaks are added to the optimiser's grid.
ROUNDS = 4
#: Headroom on the rho margin in zero gravity, where fitting T to the limits exactly may stretch T (rho ~ 1/T^2).
STRETCH = 0.01


def _solve(arm, plan, free_times, free_states, *, L, margin, sin_q2_min, n_grid, n_check, maxiter, sign0,
           homogeneous):
    """Minimum ``T`` from ``plan`` (feasible or not) as a semi-infinite program solved by exchange: after each
    SLSQP run the verification's worst points join the grid and the limits it exceeds are tightened by the
    excess; in zero gravity a small excess is removed exactly by stretching ``T``.

    Returns ``(verified plan or None, nfev, nit)``.
    """
    extra, nfev, nit = None, 0, 0
    current, L_opt = plan, np.array(L, dtype=float)
    m_opt = margin * (1 + 2 * STRETCH) if homogeneous else margin
    fixed = [k for k in range(len(plan.states)) if k not in free_states]
    smin2 = (sin_q2_min * (1 + 2 * NEAR)) ** 2     # iterates up to NEAR outside still meet the true margins
    for _ in range(ROUNDS):
        prog = FlatProgram(arm, current, fixed, free_times, L, m_opt * (1 + 2 * NEAR), smin2, sign0, n_grid, extra)
        z, it = prog.solve(L_opt * (1 - SLACK), maxiter, NEAR)
        nfev, nit = nfev + prog.nfev, nit + it
        if z is None:
            break
        start_of_round = current
        try:
            current = prog.plan(z)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            break
        # rho between the grid points: where the exact min |rho| of a piece is below the margin, that time joins the
        # grid and the round is repeated from its start (the torques grow without bound as rho falls to 0)
        low = [(i, (when - current.times[i]) / (current.times[i + 1] - current.times[i]))
               for i, (value, when, _) in enumerate(current.rho_extrema()) if value < margin]
        if low:
            extra = extra or [np.array([])] * current.n_phases
            for i, lam in low:
                extra[i] = np.unique(np.concatenate([extra[i], np.clip(lam + np.array([-0.01, 0.0, 0.01]), 0, 1)]))
            current = start_of_round
            continue
        try:
            peak, bound, smin, where = torque_bound(arm, current, n_check, worst=L)
        except ValueError:
            break
        over = float(np.max(bound / L))
        if homogeneous:
            # exact: T -> T sqrt(over) scales the torques and their bound by 1 / over (shorter when over < 1)
            fitted = rescale(current, current.T * math.sqrt(over) * (1 + 1e-9), True)
            try:
                return _stretch(arm, fitted, lambda T: rescale(fitted, T, True), L, margin, sin_q2_min,
                                n_check, True)[0], nfev, nit
            except ValueError:          # the margin fails at the fitted T: next round from there, its peaks added
                current = fitted
        ok = verify(arm, current, L, margin, sin_q2_min=sin_q2_min, n_check=n_check)
        if ok[0]:
            return current, nfev, nit
        if "torque bound" in ok[5] and "rho" not in ok[5] and "sin" not in ok[5]:
            try:                   # under gravity: the same shape stretched a little, verified
                fixed_shape = current
                return _stretch(arm, fixed_shape, lambda T: rescale(fixed_shape, T, False), L, margin, sin_q2_min,
                                n_check, False)[0], nfev, nit
            except ValueError:
                pass
        extra = [np.unique(np.concatenate([extra[i] if extra else [], w])) for i, w in enumerate(where)]
        L_opt = L_opt * np.minimum(1.0, L / np.maximum(bound, 1e-300))
    return None, nfev, nit

