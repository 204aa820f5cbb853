"""Choosing the free parameters of a plan (section 6.1): minimum peak torque or minimum squared torque.

The planner of section 5 leaves free the compensator values ``xi`` and ``eta``
at the start, the goal and every via point (and, for a multi-phase plan, the
knot times and the via states).  Section 6.1 of De Luca and Oriolo (2002)
notes that these free choices "leave room for many optimization issues, e.g.,
in terms of energy or torque minimization".  This module does that with
:func:`scipy.optimize.minimize` (SLSQP) for a given arm:

* objective ``"peak"``: the largest active torque ``max_t max_j |tau_j(t)|``;
  ``"squared"``: ``int_0^T (tau_1^2 + tau_2^2) dt`` (trapezoid rule);
* subject to ``min |rho| >= rho_margin`` over the whole plan (exact, from
  ``plan.min_abs_rho()``), the same sign of ``rho = xi + g0 sin(theta)`` at
  the two ends of every phase (otherwise the plan is singular,
  :class:`planning.SingularPlanError`), and ``|sin q2| >= sin_q2_min`` on the
  grid: away from the elbow singularity and from unreachable poses, where
  the joint speeds blow up or inverse kinematics fails.

The torques are evaluated on a fixed grid of ``n_grid`` times (plus the left
limits at interior knots, where the torques jump): the peak over the grid is
a *discretised* objective.  The peak is solved in epigraph form (minimise
``z`` subject to ``z >= +-tau_j(t_k)``), so that SLSQP sees smooth functions;
gradients are forward differences.  Every result is verified on a fine grid
(``n_check`` points, :func:`plan_metrics`).  Every evaluated point is
recorded, and the result is the best *feasible* one: never worse, on the
grid, than the starting point (when that is feasible).  Runs are
deterministic (fixed start, no random numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from ..planning import LinkState, Plan, plan_via
from ..planning.time_scaling import TimeScaledPlan, plan_time_scaled
from ..util.checks import one_of
from .metrics import PlanMetrics, _check_arm, _grid, _knot_rho, _sin2_q2, _torques, plan_metrics

__all__ = ["OBJECTIVES", "FREE_GROUPS", "OptimizationResult", "minimize_torques", "optimize_plan",
           "optimize_time_scaled"]


OBJECTIVES = ("peak", "squared")


#: Groups of free parameters of :func:`optimize_plan`.
FREE_GROUPS = ("xi", "eta", "times", "via")


#: Finite-difference step in the scaled variables.
_FD_STEP = 1e-6


#: Exponent of the smooth surrogate of the peak (first stage of the "peak" objective).
LP = 16


#: Constraint value reported at points where the torques cannot be computed.
_FAIL = -1e3


@dataclass(frozen=True)
class OptimizationResult:
    """The outcome of :func:`optimize_plan` (or :func:`minimize_torques`).

    Attributes
    ----------
    plan, start_plan : plan objects
        Optimal and starting plans (the optimal one re-planned with ``check=True``).
    objective : str
        ``"peak"`` or ``"squared"``.
    names : tuple of str
        Names of the free parameters, e.g. ``"xi[0]"``, ``"t[1]"``, ``"via[1].x"``.
    parameters, start_parameters : dict
        Name -> value at the optimum and at the start (SI units, radians).
    value, start_value : float
        Objective on the optimisation grid (N m for ``"peak"``, N^2 m^2 s for ``"squared"``).
    metrics, start_metrics : PlanMetrics
        Verification on the fine grid.
    nfev : int
        Plans built and evaluated (finite differences included).
    nit : int
        SLSQP iterations.
    success : bool
        SLSQP's own convergence flag (the result is feasible either way).
    message : str
    rho_margin, sin_q2_min : float
        The constraints used.
    margins : dict
        ``"rho"``: exact ``min |rho| - rho_margin``; ``"sin_q2"``: ``min |sin q2| - sin_q2_min`` on the
        fine grid; ``"rho_sign"``: smallest ``rho_k rho_{k+1}`` over the phases' ends (> 0).
    """

    plan: object
    start_plan: object
    objective: str
    names: tuple
    parameters: dict
    start_parameters: dict
    value: float
    start_value: float
    metrics: PlanMetrics
    start_metrics: PlanMetrics
    nfev: int
    nit: int
    success: bool
    message: str
    rho_margin: float
    sin_q2_min: float
    margins: dict = field(default_factory=dict)

    @property
    def improvement(self):
        """Relative reduction of the objective on the fine grid, ``1 - after / before``."""
        key = "peak" if self.objective == "peak" else "squared"
        return 1.0 - getattr(self.metrics, key) / getattr(self.start_metrics, key)


class _Problem:
    """Memoised evaluation of plans on the grid, with forward-difference Jacobians."""

    def __init__(self, build, x0, scale, arm, objective, rho_margin, sin_q2_min, n_grid):
        self.build, self.x0, self.scale, self.arm = build, x0, scale, arm
        self.objective, self.margin, self.smin2 = objective, rho_margin, sin_q2_min**2
        self.n_grid = n_grid
        self.cache = {}
        self.evaluations = 0
        self.best = None      # (value, params)
        self.J0 = 1.0

    def params(self, z):
        return self.x0 + np.asarray(z, dtype=float) * self.scale

    def record(self, z):
        z = np.asarray(z, dtype=float)
        key = z.tobytes()
        if key in self.cache:
            return self.cache[key]
        p = self.params(z)
        self.evaluations += 1
        rec = {"ok": False}
        try:
            plan = self.build(p)
            t = _grid(plan, self.n_grid)
            s = plan.sample(t)
            sin2 = _sin2_q2(self.arm, s.x, s.y)
            rho_min = plan.min_abs_rho()[0]
            r = _knot_rho(plan)
            prod = r[:-1] * r[1:]
            rec.update(t=t, sin2=sin2, rho=rho_min, prod=prod)
            if np.all(np.isfinite(s.theta)) and sin2.min() > 1e-12:
                tau = _torques(self.arm, s)
                if np.all(np.isfinite(tau)):
                    rec.update(ok=True, tau=tau)
        except ValueError:
            pass
        if rec["ok"]:
            tau = rec["tau"]
            rec["peak"] = float(np.abs(tau).max())
            rec["squared"] = float(np.trapezoid((tau**2).sum(axis=1), rec["t"]))
            feasible = (rec["rho"] >= self.margin * (1 - 1e-9) and np.all(rec["prod"] > 0)
                        and rec["sin2"].min() >= self.smin2 * (1 - 1e-9))
            if feasible:
                v = rec[self.objective]
                if self.best is None or v < self.best[0]:
                    self.best = (v, p.copy())
        self.cache[key] = rec
        return rec

    # vector of quantities the constraints and objective use; failures give _FAIL
    def _vector(self, rec):
        m = self.margin
        n_t = self.n_grid_points
        if "rho" in rec:
            head = [(rec["rho"] - m) / m, *(rec["prod"] / m**2 - 1.0)]
            sin = (rec["sin2"] - self.smin2) / self.smin2
        else:
            head = [_FAIL] * (1 + self.n_prod)
            sin = np.full(n_t, _FAIL)
        if rec["ok"]:
            tau = rec["tau"].ravel() / self.J0
            sq = rec["squared"] / self.J0
        else:
            tau = np.full(2 * n_t, 1e3)
            sq = 1e3
        return np.concatenate([head, np.minimum(sin, 1e3), tau, [sq]])

    def vector(self, z):
        return self._vector(self.record(z))

    def jacobian(self, z):
        z = np.asarray(z, dtype=float)
        key = ("jac", z.tobytes())
        if key in self.cache:
            return self.cache[key]
        f0 = self.vector(z)
        cols = []
        for i in range(z.size):
            dz = np.zeros_like(z)
            dz[i] = _FD_STEP
            cols.append((self.vector(z + dz) - f0) / _FD_STEP)
        jac = np.stack(cols, axis=1)
        self.cache[key] = jac
        return jac


def minimize_torques(build, x0, arm, *, names=None, scale=None, bounds=None, objective="peak",
                     rho_margin=None, sin_q2_min=0.1, n_grid=201, n_check=4001, maxiter=100, autoscale=True):
    """Minimise the peak (or squared) active torque over a parametrised family of plans.

    The engine behind :func:`optimize_plan` and :func:`optimize_time_scaled`;
    use it for any family ``build(params) -> plan``.

    Parameters
    ----------
    build : callable (ndarray) -> plan
        Builds a plan (``Plan`` or ``TimeScaledPlan``; with ``check=False``)
        from the parameter vector; may raise ValueError (counted as infeasible).
    x0 : array_like, shape (p,)
        Starting parameters; ``build(x0)`` must give a plan whose torques can be computed.
    arm : Arm3R
    names : sequence of str, optional
    scale : array_like, shape (p,), optional
        Typical size of each parameter (the optimiser works in ``(x - x0) / scale``); default 1.
    bounds : sequence of (lo, hi), optional
        Bounds in the parameters' own units (``None`` for no bound).
    objective : {"peak", "squared"}
    rho_margin : float > 0, optional
        Required ``min |rho|`` (m/s^2); default: that of the starting plan.
    sin_q2_min : float in (0, 1)
        Required ``|sin q2|`` on the grid.
    n_grid : int
        Grid of the objective (uniform, plus knot left limits).
    n_check : int
        Fine grid of the verification.
    maxiter : int
        SLSQP iterations.
    autoscale : bool
        Rescale the variables at the start so that a unit step of each changes the torques by about
        10 % of the objective (a diagonal preconditioner for SLSQP; deterministic).

    Returns
    -------
    OptimizationResult
    """
    one_of("objective", objective, OBJECTIVES)
    x0 = np.asarray(x0, dtype=float)
    if x0.ndim != 1 or x0.size == 0 or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be a non-empty finite 1-D array, got {x0!r}")
    p = x0.size
    names = tuple(names) if names is not None else tuple(f"p[{i}]" for i in range(p))
    if len(names) != p:
        raise ValueError(f"names must have {p} entries, got {len(names)}")
    scale = np.ones(p) if scale is None else np.array(scale, dtype=float)
    if scale.shape != (p,) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
        raise ValueError(f"scale must hold {p} finite positive values, got {scale!r}")
    for name, v, lo_ok in (("n_grid", n_grid, 11), ("n_check", n_check, 11), ("maxiter", maxiter, 1)):
        if not isinstance(v, (int, np.integer)) or v < lo_ok:
            raise ValueError(f"{name} must be an integer >= {lo_ok}, got {v!r}")
    try:
        sin_q2_min = float(sin_q2_min)
    except (TypeError, ValueError):
        raise ValueError(f"sin_q2_min must be a number in (0, 1), got {sin_q2_min!r}") from None
    if not 0.0 < sin_q2_min < 1.0:
        raise ValueError(f"sin_q2_min must be in (0, 1), got {sin_q2_min}")

    start_plan = build(x0)
    _check_arm(start_plan, arm)
    if rho_margin is None:
        rho_margin = start_plan.min_abs_rho()[0]
    try:
        rho_margin = float(rho_margin)
    except (TypeError, ValueError):
        raise ValueError(f"rho_margin must be a positive number, got {rho_margin!r}") from None
    if not math.isfinite(rho_margin) or rho_margin <= 0:
        raise ValueError(f"rho_margin must be finite and > 0 (m/s^2), got {rho_margin}: the starting plan is "
                         "singular, give an explicit margin")

    prob = _Problem(build, x0, scale, arm, objective, rho_margin, sin_q2_min, n_grid)
    rec0 = prob.record(np.zeros(p))
    if not rec0["ok"]:
        raise ValueError("the torques of the starting plan cannot be computed (unreachable pose or elbow "
                         "singularity on the grid): start from a feasible plan")
    prob.n_grid_points = rec0["t"].size
    prob.n_prod = rec0["prod"].size
    prob.J0 = rec0[objective]
    start_value = rec0[objective]
    if autoscale:
        # precondition: a unit step of each scaled variable changes the torques by ~10 % of the
        # objective (RMS over the grid), measured by a forward difference at the start
        tau0 = rec0["tau"]
        peak0 = float(np.abs(tau0).max())
        for i in range(p):
            dz = np.zeros(p)
            dz[i] = 1e-3
            rec = prob.record(dz)
            if rec["ok"]:
                sens = float(np.sqrt(np.mean((rec["tau"] - tau0) ** 2))) / (1e-3 * peak0)
                ratio = 0.1 / sens if sens > 0 else 1.0
                scale[i] *= min(max(ratio, 1e-3), 1e3)
        spent = prob.evaluations
        prob = _Problem(build, x0, scale, arm, objective, rho_margin, sin_q2_min, n_grid)
        prob.evaluations = spent
        prob.record(np.zeros(p))
        prob.n_grid_points, prob.n_prod, prob.J0 = rec0["t"].size, rec0["prod"].size, rec0[objective]

    n_head = 1 + prob.n_prod
    n_t = prob.n_grid_points
    sl_head, sl_sin = slice(0, n_head), slice(n_head, n_head + n_t)
    sl_tau, i_sq = slice(n_head + n_t, n_head + 3 * n_t), n_head + 3 * n_t

    zb = None
    if bounds is not None:
        if len(bounds) != p:
            raise ValueError(f"bounds must have {p} pairs, got {len(bounds)}")
        zb = [((lo - x0[i]) / scale[i] if lo is not None else None,
               (hi - x0[i]) / scale[i] if hi is not None else None) for i, (lo, hi) in enumerate(bounds)]

    def head_cons(z):
        f = prob.vector(z)
        return np.concatenate([f[sl_head], f[sl_sin]])

    def head_jac(z):
        J = prob.jacobian(z)
        return np.concatenate([J[sl_head], J[sl_sin]])

    def smooth(z0, kind, iters):
        """SLSQP on a smooth objective: the squared torque, or the L^p mean of |tau| (p = LP)."""
        def fun(z):
            f = prob.vector(z)
            if kind == "squared":
                return f[i_sq]
            return float(np.mean(np.abs(f[sl_tau]) ** LP) ** (1 / LP))

        def jac(z):
            f, J = prob.vector(z), prob.jacobian(z)
            if kind == "squared":
                return J[i_sq]
            u = f[sl_tau]
            m = np.mean(np.abs(u) ** LP)
            return m ** (1 / LP - 1) * np.mean((np.abs(u) ** (LP - 1) * np.sign(u))[:, None] * J[sl_tau], axis=0)

        return minimize(fun, z0, jac=jac, method="SLSQP", bounds=zb,
                        constraints=[{"type": "ineq", "fun": head_cons, "jac": head_jac}],
                        options={"maxiter": int(iters), "ftol": 1e-6})

    def epigraph(z0, iters):
        """SLSQP on (z, w): minimise w subject to w >= |tau| / J0 on the grid (the discretised peak)."""
        def cons(v):
            f = prob.vector(v[:-1])
            tau = f[sl_tau]
            return np.concatenate([f[sl_head], f[sl_sin], v[-1] - tau, v[-1] + tau])

        def cons_jac(v):
            J = prob.jacobian(v[:-1])
            Jt = J[sl_tau]
            one = np.ones((Jt.shape[0], 1))
            zero = np.zeros((n_head + n_t, 1))
            return np.block([[J[sl_head], zero[:n_head]], [J[sl_sin], zero[n_head:]], [-Jt, one], [Jt, one]])

        w0 = float(np.abs(prob.vector(z0)[sl_tau]).max())
        vb = None if zb is None else zb + [(None, None)]
        return minimize(lambda v: v[-1], np.append(z0, w0), jac=lambda v: np.eye(v.size)[-1], method="SLSQP",
                        bounds=vb, constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}],
                        options={"maxiter": int(iters), "ftol": 1e-6})

    z0 = np.zeros(p)
    if objective == "squared":
        res = smooth(z0, "squared", maxiter)
        nit = res.nit
    else:
        # stage 1: a smooth surrogate of the peak (L^p mean), stage 2: the epigraph form from the best point
        first = smooth(z0, "lp", maxiter)
        prob.record(first.x)
        z1 = (prob.best[1] - x0) / scale if prob.best is not None else z0
        res = epigraph(z1, maxiter)
        nit = first.nit + res.nit
    prob.record(res.x[:p])        # make sure the final point is recorded
    if prob.best is None:
        raise ValueError("no feasible plan found (the constraints cannot be met from this start): "
                         "lower rho_margin or sin_q2_min")
    value, x_best = prob.best
    plan = build(x_best)
    # re-plan with the planner's own check where the builder supports it
    plan = _rechecked(plan)
    metrics = plan_metrics(plan, arm, n_check)
    start_metrics = plan_metrics(start_plan, arm, n_check)
    r = _knot_rho(plan)
    margins = {"rho": metrics.min_abs_rho[0] - rho_margin, "sin_q2": metrics.min_sin_q2 - sin_q2_min,
               "rho_sign": float((r[:-1] * r[1:]).min())}
    return OptimizationResult(
        plan=plan, start_plan=start_plan, objective=objective, names=names,
        parameters=dict(zip(names, map(float, x_best))), start_parameters=dict(zip(names, map(float, x0))),
        value=float(value), start_value=float(start_value), metrics=metrics, start_metrics=start_metrics,
        nfev=prob.evaluations, nit=int(nit), success=bool(res.success),
        message=str(res.message), rho_margin=rho_margin, sin_q2_min=sin_q2_min, margins=margins)


def _rechecked(plan):
    if isinstance(plan, Plan):
        return plan_via(plan.states, plan.times, K=plan.K, g0=plan.g0, xi=plan.xi, eta=plan.eta, check=True)
    if isinstance(plan, TimeScaledPlan):
        return plan_time_scaled(*plan.states, plan.T, K=plan.K, g0=plan.g0, xi=plan.xi, eta=plan.eta,
                                tangents=plan.tangents, check=True)
    return plan


def _time_map(times, gap):
    """Interior knot times <-> u in [0, 1]^(n-2): ``t_k = t_{k-1} + gap + u_k (T - t_{k-1} - (n-k) gap)``."""
    T, n = times[-1], len(times)

    def to_times(u):
        t = [0.0]
        for k in range(1, n - 1):
            room = T - t[-1] - (n - k) * gap
            t.append(t[-1] + gap + u[k - 1] * room)
        return t + [T]

    u = []
    prev = 0.0
    for k in range(1, n - 1):
        room = T - prev - (n - k) * gap
        u.append((times[k] - prev - gap) / room if room > 0 else 0.0)
        prev = times[k]
    return np.array(u), to_times


def optimize_plan(plan, arm, *, objective="peak", free=("xi", "eta"), rho_margin=None, sin_q2_min=0.1,
                  n_grid=201, n_check=4001, min_phase=None, maxiter=100):
    """Choose the free parameters of a plan (:func:`plan_transfer` / :func:`plan_via`) for minimum torque.

    Parameters
    ----------
    plan : Plan
        The starting plan (e.g. ``paper.case_plan(paper.ZERO_GRAVITY)``); its states, times, ``xi``,
        ``eta``, ``K`` and ``g0`` define the task and the starting point.
    arm : Arm3R
        The arm whose active torques are minimised (``K`` and ``g0`` must match the plan's).
    objective : {"peak", "squared"}
        ``"peak"``: ``max_t max_j |tau_j|`` on the grid; ``"squared"``: ``int (tau_1^2 + tau_2^2) dt``.
    free : sequence of {"xi", "eta", "times", "via"}
        Which parameters vary: the compensator values ``xi``, ``eta`` at every knot; the interior knot
        times (kept at least ``min_phase`` apart); the interior states' ``(x, y, theta)`` (their rates
        stay as given).  Start, goal and the total time ``T`` are the task: they never vary.
    rho_margin : float > 0, optional
        Required exact ``min |rho|`` (m/s^2); default: the starting plan's (the optimum is no less regular).
    sin_q2_min : float in (0, 1)
        Required ``|sin q2|`` on the grid (distance from the elbow singularity / workspace boundary).
    n_grid, n_check : int
        Objective grid and verification grid (uniform on [0, T], plus knot left limits).
    min_phase : float, optional
        Shortest phase when ``"times"`` is free (s); default ``T / (10 n_phases)``.
    maxiter : int

    Returns
    -------
    OptimizationResult

    Raises
    ------
    ValueError
        Bad arguments; ``"times"`` or ``"via"`` on a single-phase plan; a starting plan whose torques
        cannot be computed.
    """
    if not isinstance(plan, Plan):
        raise ValueError(f"plan must be a Plan (from plan_transfer or plan_via), got {type(plan).__name__}")
    if isinstance(free, str):
        free = (free,)
    free = tuple(free)
    bad = [f for f in free if f not in FREE_GROUPS]
    if bad or not free:
        raise ValueError(f"free must be a non-empty subset of {FREE_GROUPS}, got {free!r}")
    n = len(plan.states)
    if n < 3 and ("times" in free or "via" in free):
        raise ValueError('"times" and "via" need a plan with an intermediate state (plan_via with >= 3 states)')
    _check_arm(plan, arm)
    T = plan.T
    gap = T / (10 * (n - 1)) if min_phase is None else float(min_phase)
    if not (math.isfinite(gap) and 0 < gap * (n - 1) < T):
        raise ValueError(f"min_phase must be > 0 and leave room for {n - 1} phases in T = {T:g} s, got {min_phase}")
    if "times" in free and min(np.diff(plan.times)) < gap * (1 - 1e-12):
        raise ValueError(f"the plan has a phase shorter than min_phase = {gap:g} s")

    xi0, eta0 = np.array(plan.xi), np.array(plan.eta)
    g0 = plan.g0
    xi_scale = max(0.1, 0.1 * abs(g0), float(np.abs(xi0).max()))
    shortest = float(min(np.diff(plan.times)))
    blocks, names, scale, bounds = [], [], [], []
    if "xi" in free:
        blocks.append(("xi", n))
        names += [f"xi[{k}]" for k in range(n)]
        scale += [xi_scale] * n
        bounds += [(None, None)] * n
    if "eta" in free:
        blocks.append(("eta", n))
        names += [f"eta[{k}]" for k in range(n)]
        scale += [xi_scale / shortest] * n
        bounds += [(None, None)] * n
    u0, to_times = _time_map(plan.times, gap)
    if "times" in free:
        blocks.append(("times", n - 2))
        names += [f"t[{k}]" for k in range(1, n - 1)]
        scale += [0.1] * (n - 2)
        bounds += [(0.0, 1.0)] * (n - 2)
    if "via" in free:
        blocks.append(("via", 3 * (n - 2)))
        for k in range(1, n - 1):
            names += [f"via[{k}].x", f"via[{k}].y", f"via[{k}].theta"]
            scale += [0.1, 0.1, 0.1]
            bounds += [(None, None)] * 3

    x0 = []
    for kind, _ in blocks:
        if kind == "xi":
            x0 += list(xi0)
        elif kind == "eta":
            x0 += list(eta0)
        elif kind == "times":
            x0 += list(u0)
        else:
            for s in plan.states[1:-1]:
                x0 += [s.x, s.y, s.theta]
    x0 = np.array(x0, dtype=float)
    states0, times0 = list(plan.states), list(plan.times)

    def build(p):
        xi, eta, times, states = xi0, eta0, times0, states0
        i = 0
        for kind, m in blocks:
            chunk = p[i:i + m]
            i += m
            if kind == "xi":
                xi = chunk
            elif kind == "eta":
                eta = chunk
            elif kind == "times":
                times = to_times(chunk)
            else:
                states = [states0[0]] + [
                    LinkState(chunk[3 * j], chunk[3 * j + 1], chunk[3 * j + 2], s.dx, s.dy, s.dtheta)
                    for j, s in enumerate(states0[1:-1])] + [states0[-1]]
        return plan_via(states, times, K=plan.K, g0=g0, xi=xi, eta=eta, check=False)

    res = minimize_torques(build, x0, arm, names=names, scale=scale, bounds=bounds, objective=objective,
                           rho_margin=rho_margin, sin_q2_min=sin_q2_min, n_grid=n_grid, n_check=n_check,
                           maxiter=maxiter)
    # report knot times, not the internal u
    if "times" in free:
        params = dict(res.parameters)
        t_opt = res.plan.times
        t_start = plan.times
        start = dict(res.start_parameters)
        for k in range(1, n - 1):
            params[f"t[{k}]"] = float(t_opt[k])
            start[f"t[{k}]"] = float(t_start[k])
        res = _replace(res, parameters=params, start_parameters=start)
    return res


def _replace(res, **changes):
    from dataclasses import replace
    return replace(res, **changes)


def optimize_time_scaled(start, goal, T, arm, *, xi, eta=(0.0, 0.0), tangents=None, objective="peak",
                         free=("tangents", "xi", "eta"), rho_margin=None, sin_q2_min=0.1, n_grid=201,
                         n_check=4001, maxiter=100):
    """Choose the tangent lengths and compensator values of a time-scaled plan for minimum torque.

    Parameters
    ----------
    start, goal : LinkState
        Rest states.
    T : float
    arm : Arm3R
        ``K`` and ``g0`` of the plan are the arm's.
    xi, eta, tangents :
        Starting values (see :func:`time_scaling.plan_time_scaled`).
    objective, rho_margin, sin_q2_min, n_grid, n_check, maxiter :
        As in :func:`optimize_plan`.
    free : sequence of {"tangents", "xi", "eta"}

    Returns
    -------
    OptimizationResult
    """

    if isinstance(free, str):
        free = (free,)
    free = tuple(free)
    allowed = ("tangents", "xi", "eta")
    if not free or any(f not in allowed for f in free):
        raise ValueError(f"free must be a non-empty subset of {allowed}, got {free!r}")
    first = plan_time_scaled(start, goal, T, K=arm.K, g0=arm.g0, xi=xi, eta=eta, tangents=tangents, check=False)
    vals = {"tangents": np.array(first.tangents), "xi": np.array(first.xi), "eta": np.array(first.eta)}
    xi_scale = max(0.1, 0.1 * abs(arm.g0), float(np.abs(vals["xi"]).max()))
    scales = {"tangents": float(np.mean(first.tangents)), "xi": xi_scale, "eta": xi_scale / first.T}
    names, x0, scale, bounds = [], [], [], []
    for kind in free:
        names += [f"{kind}[{k}]" for k in range(2)]
        x0 += list(vals[kind])
        scale += [scales[kind]] * 2
        bounds += [(1e-3 * scales[kind], None)] * 2 if kind == "tangents" else [(None, None)] * 2

    def build(p):
        v = dict(vals)
        for j, kind in enumerate(free):
            v[kind] = p[2 * j: 2 * j + 2]
        return plan_time_scaled(start, goal, T, K=arm.K, g0=arm.g0, xi=v["xi"], eta=v["eta"],
                                tangents=v["tangents"], check=False)

    return minimize_torques(build, np.array(x0), arm, names=names, scale=scale, bounds=bounds,
                            objective=objective, rho_margin=rho_margin, sin_q2_min=sin_q2_min, n_grid=n_grid,
                            n_check=n_check, maxiter=maxiter)
