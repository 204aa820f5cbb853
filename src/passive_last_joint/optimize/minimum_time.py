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
* **torque limit, on a grid with a gap bound:** ``tau`` is smooth on each piece; on an interval
  ``[t_k, t_k + h]`` between two grid points the linear interpolant of ``tau`` is off by at
  most ``h^2 / 8 max |tau''|``, so ``|tau(t)| <= max(|tau_k|, |tau_{k+1}|) + h^2 / 8 max |tau''|``.
  ``tau''`` is taken from the second divided differences of the fine verification grid
  (``n_check`` points per piece), the largest of the three around the interval, times
  :data:`GAP_SAFETY`.  The result's ``torque_bound`` is that bound; it is what must not exceed
  the limit.  (It estimates ``tau''`` from the grid rather than bounding it analytically: on
  the fine grid the second differences of these smooth torques change by a few per cent from
  one interval to the next, well inside the factor 2.)
* **feasibility, afterwards:** the returned plan is re-planned with the planner's own check,
  verified on the fine grid with the bound above and ``|sin q2| >= sin_q2_min``; if the bound
  exceeds a limit, ``T`` is stretched (exactly by ``sqrt(bound / L)`` in zero gravity, where
  time scaling ``T -> c T`` scales every torque by ``1 / c^2``; by small steps under gravity)
  until it holds, and a plan that still fails raises instead of being returned.

The optimiser is SLSQP on ``T`` (objective) and the shape parameters, with forward-difference
gradients; the start is the fixed shape time-scaled to its own minimum time
(:func:`time_scaled_minimum`: closed form in zero gravity, a scan and bisection over ``T`` under
gravity), so the result is never slower than that baseline.  Under zero gravity the shape is
parametrised by ``xi T^2``, ``eta T^3`` and ``T`` times the rates, which makes ``T`` and the
shape independent (the structure of time scaling).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import numpy as np
from scipy.optimize import minimize

from ..maps import flat as F
from ..planning import LinkState, Plan, plan_via
from ..robots import Arm3R
from ..util.checks import positive

__all__ = ["GAP_SAFETY", "MinimumTimeResult", "minimum_time_transfer", "rest_rho_bound", "static_torques",
           "time_scaled_minimum", "torque_bound", "verify"]

#: Factor on the estimated ``max |tau''|`` in the gap bound between grid points.
GAP_SAFETY = 2.0
#: The optimiser works against ``L (1 - SLACK)``: room for the gap bound of the verification.
SLACK = 2e-3
_FD = 1e-6
_FAIL = -1e3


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
    rho_margin : float
    peak : (float, float)
        ``max |tau_j|`` on the fine grid (N m).
    torque_bound : (float, float)
        ``max |tau_j|`` over the whole motion, bounded: fine grid plus the gap bound (<= the limit).
    min_abs_rho : (float, float)
        Exact ``min |rho|`` (m/s^2) and its time (>= the margin).
    min_sin_q2 : float
    nfev, nit : int
        Plans evaluated; SLSQP iterations (0 for ``"time-scaled"``).
    n_check : int
        Fine-grid points per polynomial piece.
    parameters : dict
        ``T``, knot times, ``xi``, ``eta`` of the result.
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


# ----------------------------------------------------------------------------- inputs

def _limits(torque_limit):
    try:
        vals = np.broadcast_to(np.asarray(torque_limit, dtype=float), (2,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"torque_limit must be a number or a pair of numbers (N m), got {torque_limit!r}") from None
    if not np.all(np.isfinite(vals)) or np.any(vals <= 0):
        raise ValueError(f"torque_limit must be finite and > 0 (N m), got {torque_limit!r}")
    return vals


def _rest(state):
    return state.dx == 0.0 and state.dy == 0.0 and state.dtheta == 0.0


def static_torques(arm, state):
    """Active torques that hold ``arm`` at rest in ``state`` (``g(q)`` of the active joints), shape (2,)."""
    q = arm.inverse_kinematics(state.x, state.y, state.theta)
    return arm.gravity(q)[:2]


def rest_rho_bound(arm, state, torque_limit):
    """The largest ``|rho|`` any motion can have in ``state`` with ``|tau_j| <= L_j``.

    In a state ``rho = cos(theta) a_x + sin(theta) (a_y + g0) - K dtheta^2`` (24), with ``(a_x, a_y)``
    the base acceleration, which is affine in the torques (``ddq = M^-1 (tau - c - g)``); ``|rho|``
    is convex in ``tau``, so its largest value over the box of limits is at one of its four vertices.
    """
    L = _limits(torque_limit)
    q, dq, _ = arm.joint_motion(state.x, state.y, state.theta, state.dx, state.dy, state.dtheta)
    th = state.theta
    best = 0.0
    for s1 in (-1.0, 1.0):
        for s2 in (-1.0, 1.0):
            ddq = arm.forward_dynamics(q, dq, np.array([s1 * L[0], s2 * L[1]]))
            acc = arm.jacobian(q) @ ddq + arm.jdot_dq(q, dq)
            r = math.cos(th) * acc[0] + math.sin(th) * (acc[1] + arm.g0) - arm.K * state.dtheta ** 2
            best = max(best, abs(float(r)))
    return best


def _check_task(arm, states, L, margin):
    for name, s in (("start", states[0]), ("goal", states[-1])):
        if _rest(s) and arm.g0 != 0.0 and abs(math.cos(s.theta)) < 1e-12:
            tau = static_torques(arm, s)
            j = int(np.argmax(np.abs(tau) / L))
            if abs(tau[j]) > L[j]:
                raise ValueError(
                    f"torque_limit {L[j]:g} N m on joint {j + 1} cannot hold the {name} state: at rest there gravity "
                    f"needs tau = ({tau[0]:.4g}, {tau[1]:.4g}) N m (static torque), so no duration meets the limits")
        bound = rest_rho_bound(arm, s, L)
        if margin > bound:
            raise ValueError(
                f"rho_margin = {margin:g} m/s^2 is above what any plan can have at the {name}: with |tau| <= "
                f"({L[0]:g}, {L[1]:g}) N m, |rho| there is at most {bound:.4g} m/s^2")


# ----------------------------------------------------------------------------- torques and their bound

def _grid_times(plan, n, extra=None):
    """Per piece ``n`` uniform times and the fractions ``extra[i]`` of piece ``i``; the last one just inside
    the piece (the left limit at a knot)."""
    out = []
    for i in range(plan.n_phases):
        t0, t1 = plan.times[i], plan.times[i + 1]
        lam = np.linspace(0.0, 1.0, n)
        if extra is not None and len(extra[i]):
            lam = np.sort(np.concatenate([lam, extra[i]]))
        if i < plan.n_phases - 1:
            lam[-1] = 1.0 - 1e-9
        out.append(t0 + lam * (t1 - t0))
    return np.concatenate(out)


def _torques(arm, plan, t):
    """Active torques and ``sin^2 q2`` at ``t`` from the flat output (wrapped theta: the torques depend on
    sin and cos of the angles only, so no unwrapping is needed)."""
    t = np.asarray(t, dtype=float)
    k = np.clip(np.searchsorted(np.asarray(plan.times[:-1]), t, side="right") - 1, 0, plan.n_phases - 1)
    flat = plan.flat(t, 4)
    sign = np.array(plan.rho_signs)[k]
    theta = F.theta_from_flat(flat, sign, plan.g0)
    _, dtheta, _, x, y, dx, dy, _, _, ax, ay, ddtheta, _ = F.motion_from_flat(theta, flat, plan.K, plan.g0)
    c2 = arm.cos_q2(x, y)
    sin2 = 1.0 - c2 * c2
    if not np.all(np.isfinite(sin2)) or sin2.min() <= 1e-12:
        return None, sin2
    s = SimpleNamespace(t=t, x=x, y=y, theta=theta, dx=dx, dy=dy, dtheta=dtheta, ddx=ax, ddy=ay, ddtheta=ddtheta)
    return arm.nominal_torques(plan, t, sample=s), sin2


def torque_bound(arm, plan, n_check=2001, *, worst=None):
    """``(peak, bound, min |sin q2|)``: ``max |tau_j|`` on ``n_check`` points per piece, and the bound over the whole
    motion with the gap term ``GAP_SAFETY h^2 / 8 max |tau''|`` of each interval (module docstring).

    ``worst``: limits ``L``; then also, per piece, the fractions of the piece where the bound of an interval
    exceeds ``0.98 L`` at a local maximum (the points a grid must add to see the peaks).
    """
    peak, bound, smin = np.zeros(2), np.zeros(2), 1.0
    where = []
    for i in range(plan.n_phases):
        t0, t1 = plan.times[i], plan.times[i + 1]
        h = (t1 - t0) / (n_check - 1)
        t = np.linspace(t0, t1, n_check)
        if i < plan.n_phases - 1:
            t[-1] = t1 - 1e-9 * (t1 - t0)
        tau, sin2 = _torques(arm, plan, t)
        if tau is None:
            raise ValueError(f"the plan reaches the elbow singularity or leaves the workspace on piece {i}")
        smin = min(smin, float(np.sqrt(max(sin2.min(), 0.0))))
        a = np.abs(tau)
        d2 = np.abs(np.diff(tau, 2, axis=0)) / h**2                    # (n - 2, 2), at interior points
        d2 = np.vstack([d2[:1], d2, d2[-1:]])                          # one per point
        curv = np.maximum(np.maximum(d2[:-1], d2[1:]), np.vstack([d2[2:], d2[-1:]]))    # around each interval
        gap = np.maximum(a[:-1], a[1:]) + GAP_SAFETY * h**2 / 8 * curv
        peak = np.maximum(peak, a.max(axis=0))
        bound = np.maximum(bound, gap.max(axis=0))
        if worst is not None:
            r = gap / np.asarray(worst)
            pad = np.pad(r, ((1, 1), (0, 0)), constant_values=-np.inf)
            local = (r >= pad[:-2]) & (r >= pad[2:]) & (r > 0.98)
            where.append(np.unique(np.flatnonzero(local.any(axis=1)) / (n_check - 1)))
    if worst is not None:
        return peak, bound, smin, where
    return peak, bound, smin


def verify(arm, plan, torque_limit, rho_margin, *, sin_q2_min=0.1, n_check=2001):
    """Check a plan against the limits: ``(ok, peak, bound, (min |rho|, t), min |sin q2|, why)``."""
    L = _limits(torque_limit)
    rho = plan.min_abs_rho()
    r = np.array([a + plan.g0 * math.sin(s.theta) for s, a in zip(plan.states, plan.xi)])
    try:
        peak, bound, smin = torque_bound(arm, plan, n_check)
    except ValueError as exc:
        return False, np.full(2, np.inf), np.full(2, np.inf), rho, 0.0, str(exc)
    why = []
    if np.any(bound > L):
        why.append(f"torque bound ({bound[0]:.6g}, {bound[1]:.6g}) above the limit")
    if rho[0] < rho_margin * (1 - 1e-9) or np.any(r * r[0] <= 0):
        why.append(f"min |rho| = {rho[0]:.4g} below the margin {rho_margin:g} or a change of sign")
    if smin < sin_q2_min:
        why.append(f"|sin q2| = {smin:.3g} below {sin_q2_min:g}")
    return not why, peak, bound, rho, smin, "; ".join(why)


# ----------------------------------------------------------------------------- shapes

class _Shape:
    """The plan as a function of ``(T, p)``: knot times, states, ``xi``, ``eta`` at each knot.

    ``p`` holds, in order: the phase fractions (``free_times``), then per knot ``xi``, ``eta`` and, for the
    knots in ``free_states``, ``(x, y, theta, dx, dy, dtheta)``.  Under zero gravity ``xi``, ``eta`` and the
    rates are stored as ``xi T^2``, ``eta T^3``, ``T rates``: the shape of the flat output then does not
    depend on ``T``.
    """

    def __init__(self, plan, homogeneous, free_times, free_states, free_xi=True, free_eta=True):
        self.K, self.g0 = plan.K, plan.g0
        self.n = len(plan.states)
        self.homog = homogeneous
        self.free_times, self.free_states = free_times, tuple(free_states)
        self.free_xi, self.free_eta = free_xi, free_eta
        self.base = plan
        T = plan.T
        self.fixed_frac = np.diff(plan.times) / T
        p = []
        if free_times:
            p += list(self.fixed_frac)
        for k, s in enumerate(plan.states):
            xi, eta = plan.xi[k], plan.eta[k]
            if homogeneous:
                xi, eta = xi * T**2, eta * T**3
            if free_xi:
                p.append(xi)
            if free_eta:
                p.append(eta)
            if k in self.free_states:
                c = T if homogeneous else 1.0
                p += [s.x, s.y, s.theta, s.dx * c, s.dy * c, s.dtheta * c]
        self.p0 = np.array(p, dtype=float)

    def build(self, T, p, check=False):
        i = 0
        if self.free_times:
            frac = np.asarray(p[: self.n - 1])
            i = self.n - 1
        else:
            frac = self.fixed_frac
        times = np.concatenate([[0.0], np.cumsum(frac) / np.sum(frac) * T])
        times[-1] = T
        states, xi, eta = [], [], []
        c = T if self.homog else 1.0
        for k, s in enumerate(self.base.states):
            a, b = self.base.xi[k], self.base.eta[k]
            if self.homog:
                a, b = a * self.base.T**2, b * self.base.T**3
            if self.free_xi:
                a = p[i]
                i += 1
            if self.free_eta:
                b = p[i]
                i += 1
            if k in self.free_states:
                x, y, th, dx, dy, dth = p[i: i + 6]
                i += 6
                s = LinkState(x, y, th, dx / c, dy / c, dth / c)
            elif self.homog and not _rest(s):
                f = self.base.T / T
                s = LinkState(s.x, s.y, s.theta, s.dx * f, s.dy * f, s.dtheta * f)
            if self.homog:
                a, b = a / T**2, b / T**3
            states.append(s)
            xi.append(a)
            eta.append(b)
        return plan_via(states, times, K=self.K, g0=self.g0, xi=xi, eta=eta, check=check)

    def scale(self):
        """Typical sizes of the parameters (for the optimiser's variables)."""
        out = []
        if self.free_times:
            out += [0.1] * (self.n - 1)
        xs = max(0.1, float(np.abs([v for v in self.p0]).max()) * 0.1) if self.p0.size else 1.0
        for k in range(self.n):
            if self.free_xi:
                out.append(xs)
            if self.free_eta:
                out.append(xs)
            if k in self.free_states:
                out += [0.05, 0.05, 0.1, 0.1, 0.1, 0.1]
        return np.array(out)


def _evaluate(arm, plan, L, margin, smin2, n_grid, sign0, extra):
    """Constraint vector (>= 0 when feasible) of a plan: torques on the grid, knots' rho, min |rho|, sin q2."""
    t = _grid_times(plan, n_grid, extra)
    tau, sin2 = _torques(arm, plan, t)
    r = np.array([a + plan.g0 * math.sin(s.theta) for s, a in zip(plan.states, plan.xi)])
    rho = min(e[0] for e in plan.rho_extrema())
    head = np.concatenate([(sign0 * r - margin) / margin, [(rho - margin) / margin]])
    sin = np.minimum((sin2 - smin2) / smin2, 1e3)
    if tau is None or not np.all(np.isfinite(tau)):
        return np.concatenate([head, sin, np.full(2 * t.size, _FAIL)])
    u = tau / (L * (1 - SLACK))
    return np.concatenate([head, sin, (1 - u * u).ravel()])


def _optimize(arm, shape, T0, L, margin, sin_q2_min, n_grid, maxiter, sign0, extra=None):
    """SLSQP on ``(T, p)``: minimise ``T`` under the constraints of :func:`_evaluate`; the best feasible point."""
    scale = np.concatenate([[0.1 * T0], shape.scale()])
    x0 = np.concatenate([[T0], shape.p0])
    cache, count, best = {}, [0], [None]
    smin2 = sin_q2_min**2
    m = [3 * _grid_times(shape.base, n_grid, extra).size + shape.n + 1]

    def cons(z):
        key = np.asarray(z).tobytes()
        if key not in cache:
            x = x0 + np.asarray(z) * scale
            count[0] += 1
            try:
                if x[0] <= 0:
                    raise ValueError("T <= 0")
                plan = shape.build(x[0], x[1:])
                g = _evaluate(arm, plan, L, margin, smin2, n_grid, sign0, extra)
            except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                g = np.full(m[0], _FAIL)
            if np.all(g >= -1e-9) and (best[0] is None or x[0] < best[0][0]):
                best[0] = (x[0], x.copy())
            cache[key] = g
        return cache[key]

    def jac(z):
        g0 = cons(z)
        cols = []
        for i in range(len(z)):
            dz = np.array(z, dtype=float)
            dz[i] += _FD
            cols.append((cons(dz) - g0) / _FD)
        return np.stack(cols, axis=1)

    bounds = [(-(1 - 1e-3) * T0 / scale[0], None)]
    if shape.free_times:
        bounds += [((0.05 - f) / 0.1, None) for f in shape.p0[: shape.n - 1]]
    bounds += [(None, None)] * (len(x0) - len(bounds))
    cons(np.zeros(len(x0)))
    res = minimize(lambda z: (x0[0] + z[0] * scale[0]) / T0, np.zeros(len(x0)),
                   jac=lambda z: np.eye(len(z))[0] * scale[0] / T0, method="SLSQP", bounds=bounds,
                   constraints=[{"type": "ineq", "fun": cons, "jac": jac}],
                   options={"maxiter": int(maxiter), "ftol": 1e-6})
    cons(res.x)
    return best[0], count[0], int(res.nit)


def _stretch(arm, plan, shape_build, L, margin, sin_q2_min, n_check, homogeneous):
    """Lengthen ``T`` until the verification passes (exact factor in zero gravity); the verified plan."""
    for _ in range(40):
        ok, peak, bound, rho, smin, why = verify(arm, plan, L, margin, sin_q2_min=sin_q2_min, n_check=n_check)
        if ok:
            return plan, peak, bound, rho, smin
        over = float(np.max(bound / L))
        if homogeneous and over > 1:
            factor = math.sqrt(over) * (1 + 1e-9)
        else:
            factor = 1.0 + min(max(2e-3, 0.5 * (over - 1)), 0.02)
        plan = shape_build(plan.T * factor)
    raise ValueError(f"no verified plan found: {why}")


# ----------------------------------------------------------------------------- the fixed shape: time scaling

def _scaled_plan(plan, T, homogeneous):
    """The plan's shape over duration ``T``: knot times scaled; in zero gravity ``xi``, ``eta``, rates scaled
    as ``1/c^2``, ``1/c^3``, ``1/c`` (an exact time scaling of the flat output)."""
    c = T / plan.T
    if homogeneous:
        states = [LinkState(s.x, s.y, s.theta, s.dx / c, s.dy / c, s.dtheta / c) for s in plan.states]
        xi, eta = [a / c**2 for a in plan.xi], [b / c**3 for b in plan.eta]
    else:
        states, xi, eta = plan.states, plan.xi, plan.eta
    return plan_via(states, [t * c for t in plan.times], K=plan.K, g0=plan.g0, xi=xi, eta=eta, check=False)


def time_scaled_minimum(arm, plan, torque_limit, rho_margin, *, sin_q2_min=0.1, n_check=2001, T_range=(0.05, 20.0),
                        n_scan=80):
    """The shortest duration of a plan's own shape within the limits: the time-scaling baseline.

    In zero gravity ``T -> c T`` (with ``xi / c^2``, ``eta / c^3``) scales every torque and ``rho`` by
    ``1 / c^2`` exactly: ``T* = T sqrt(max_j bound_j / L_j)`` in closed form, feasible when ``min |rho|`` at
    ``T*`` is above the margin (``rho`` falls as ``T`` grows, so no longer duration helps then).  Under
    gravity (states, ``xi``, ``eta`` kept) the torques are not homogeneous in ``T``: the shortest feasible
    ``T`` is found by a scan of ``n_scan`` durations ``T_range`` times the plan's (geometric) and bisection.

    Returns
    -------
    MinimumTimeResult
    """
    if not isinstance(plan, Plan):
        raise ValueError(f"plan must be a Plan, got {type(plan).__name__}")
    L = _limits(torque_limit)
    margin = positive("rho_margin", rho_margin, "m/s^2")
    homogeneous = plan.g0 == 0.0
    count = 0

    def feasible(T):
        nonlocal count
        count += 1
        try:
            p = _scaled_plan(plan, T, homogeneous)
            ok = verify(arm, p, L, margin, sin_q2_min=sin_q2_min, n_check=max(101, n_check // 8))[0]
        except (ValueError, np.linalg.LinAlgError):
            return False
        return ok

    if homogeneous:
        _, bound, _ = torque_bound(arm, plan, n_check)
        T = plan.T * math.sqrt(float(np.max(bound / L)))
        count = 1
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
    p = _scaled_plan(plan, T, homogeneous)
    p, peak, bound, rho, smin = _stretch(arm, p, lambda T_: _scaled_plan(plan, T_, homogeneous), L, margin,
                                         sin_q2_min, n_check, homogeneous)
    p = plan_via(p.states, p.times, K=p.K, g0=p.g0, xi=p.xi, eta=p.eta, check=True)
    return MinimumTimeResult(p, p.T, "time-scaled", tuple(L), margin, tuple(peak), tuple(bound), rho, smin, count, 0,
                             n_check, _parameters(p))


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

def minimum_time_transfer(arm, start, goal, *, torque_limit, rho_margin, via=(), times=None, xi, eta=None,
                          knots=0, free_times=None, T0=None, sin_q2_min=0.1, n_grid=41, n_check=2001, maxiter=60):
    """The shortest transfer from ``start`` to ``goal`` with ``|tau_j| <= L_j`` and ``|rho| >= rho_margin`` throughout.

    Parameters
    ----------
    arm : Arm3R
    start, goal : LinkState
    torque_limit : float or pair of float
        ``L_1, L_2`` (N m) on the active joints.
    rho_margin : float > 0
        Required ``|rho|`` (m/s^2), checked exactly on every polynomial piece.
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
    L = _limits(torque_limit)
    margin = positive("rho_margin", rho_margin, "m/s^2")
    states = [start, *via, goal]
    for i, s in enumerate(states):
        if not isinstance(s, LinkState):
            raise ValueError(f"start, via and goal must be LinkStates, got {type(s).__name__} at knot {i}")
    if int(knots) != knots or knots < 0:
        raise ValueError(f"knots must be an integer >= 0, got {knots!r}")
    for name, v, lo in (("n_grid", n_grid, 5), ("n_check", n_check, 11), ("maxiter", maxiter, 1)):
        if int(v) != v or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    if not 0 < float(sin_q2_min) < 1:
        raise ValueError(f"sin_q2_min must be in (0, 1), got {sin_q2_min!r}")
    _check_task(arm, states, L, margin)
    n = len(states)
    if times is None:
        T_start = 1.0 if T0 is None else positive("T0", T0, "s")
        times = np.linspace(0.0, T_start, n)
    eta = np.zeros(n) if eta is None else eta
    first = plan_via(states, times, K=arm.K, g0=arm.g0, xi=xi, eta=eta, check=False)
    base = time_scaled_minimum(arm, first, L, margin, sin_q2_min=sin_q2_min, n_check=n_check)
    homogeneous = arm.g0 == 0.0
    sign0 = math.copysign(1.0, base.plan.xi[0] + arm.g0 * math.sin(start.theta))
    free_times = (n > 2) if free_times is None else bool(free_times)

    solve = dict(L=L, margin=margin, sin_q2_min=sin_q2_min, n_grid=n_grid, n_check=n_check, maxiter=maxiter,
                 sign0=sign0, homogeneous=homogeneous)
    plan, nfev, nit = _solve(arm, base.plan, free_times, (), **solve)
    nfev += base.nfev
    method = "septic"
    if knots:
        refined, new = _refine(plan if plan is not None else base.plan, int(knots))
        plan2, nf2, nit2 = _solve(arm, refined, True, new, **solve)
        nfev, nit, method = nfev + nf2, nit + nit2, "spline"
        if plan2 is not None and (plan is None or plan2.T < plan.T):
            plan = plan2
    if plan is None or plan.T >= base.T:
        return replace(base, method=method, nfev=nfev, nit=nit)
    ok, peak, bound, rho, smin, why = verify(arm, plan, L, margin, sin_q2_min=sin_q2_min, n_check=n_check)
    plan = plan_via(plan.states, plan.times, K=plan.K, g0=plan.g0, xi=plan.xi, eta=plan.eta, check=True)
    return MinimumTimeResult(plan, plan.T, method, tuple(L), margin, tuple(peak), tuple(bound), rho, smin, nfev, nit,
                             n_check, _parameters(plan))


#: Rounds of the exchange method: the fine grid's peaks are added to the optimiser's grid.
ROUNDS = 4


def _solve(arm, plan, free_times, free_states, *, L, margin, sin_q2_min, n_grid, n_check, maxiter, sign0,
           homogeneous):
    """Minimum ``T`` from ``plan`` (feasible or not), its grid refined where the verification finds the bound
    above the limit (a semi-infinite program solved by exchange); then, if still needed, ``T`` stretched.

    Returns ``(verified plan or None, nfev, nit)``.
    """
    extra, nfev, nit = None, 0, 0
    current = plan
    for _ in range(ROUNDS):
        shape = _Shape(current, homogeneous, free_times, free_states)
        best, nf, it = _optimize(arm, shape, current.T, L, margin, sin_q2_min, n_grid, maxiter, sign0, extra)
        nfev, nit = nfev + nf, nit + it
        if best is None:
            break
        current = shape.build(best[0], best[1][1:])
        peak, bound, smin, where = torque_bound(arm, current, n_check, worst=L)
        if np.all(bound <= L):
            break
        extra = [np.unique(np.concatenate([extra[i] if extra else [], w])) for i, w in enumerate(where)]
    if homogeneous:
        def rebuild(T):
            return _scaled_plan(current, T, True)
    else:
        def rebuild(T):
            return plan_via(current.states, [t * T / current.T for t in current.times], K=current.K, g0=current.g0,
                            xi=current.xi, eta=current.eta, check=False)
    try:
        out = _stretch(arm, current, rebuild, L, margin, sin_q2_min, n_check, homogeneous)[0]
    except ValueError:
        return None, nfev, nit
    return out, nfev, nit
