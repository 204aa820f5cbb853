"""What a minimum-time plan must satisfy, and its check: torque limits with a gap bound, an exact rho margin.

Used by :mod:`.minimum_time`.  The torque limit is checked on a grid with a bound on the gaps: ``tau``
is smooth on each polynomial piece; on an interval ``[t_k, t_k + h]`` between two grid points the
linear interpolant of ``tau`` is off by at most ``h^2 / 8 max |tau''|``, so
``|tau(t)| <= max(|tau_k|, |tau_{k+1}|) + h^2 / 8 max |tau''|``.  ``tau''`` is taken from the second
divided differences of the grid (``n_check`` points per piece), the largest of the three around the
interval, times :data:`GAP_SAFETY` (:func:`torque_bound`).  It estimates ``tau''`` from the grid
rather than bounding it analytically: the bound needs a grid that resolves ``tau''``.  On the
paper's three plans it covers a 40001-point grid from 101 points per piece on, and fails at 41 on
the spinning zero-gravity plan (``tests/optimize/test_minimum_time.py``); the default is 2001.
The margin on ``rho`` is exact (:meth:`planning.Plan.rho_extrema`).  :func:`rest_rho_bound` and
:func:`static_torques` say what no duration can meet.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from ..maps import flat as F

__all__ = ["GAP_SAFETY", "check_limits", "rest_rho_bound", "static_torques", "torque_bound", "torques_from_flat", "verify"]

#: Factor on the estimated ``max |tau''|`` in the gap bound between grid points.
GAP_SAFETY = 2.0


def check_limits(torque_limit):
    """``torque_limit`` (a number or a pair, N m) as an array of two finite positive limits."""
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
    L = check_limits(torque_limit)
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


def _check_task(arm, states, L, margin, headroom=0.0):
    """Refuse what no duration can meet with the planned limits ``L`` (the motors' times ``1 - headroom``)."""
    kept = f" (the motors' limit less the headroom {headroom:g})" if headroom else ""
    for name, s in (("start", states[0]), ("goal", states[-1])):
        if _rest(s) and arm.g0 != 0.0 and abs(math.cos(s.theta)) < 1e-12:
            tau = static_torques(arm, s)
            j = int(np.argmax(np.abs(tau) / L))
            if abs(tau[j]) > L[j]:
                raise ValueError(
                    f"torque_limit {L[j]:g} N m{kept} on joint {j + 1} cannot hold the {name} state: at rest there gravity "
                    f"needs tau = ({tau[0]:.4g}, {tau[1]:.4g}) N m (static torque), so no duration meets the limits")
        bound = rest_rho_bound(arm, s, L)
        if margin > bound:
            raise ValueError(
                f"rho_margin = {margin:g} m/s^2 is above what any plan can have at the {name}: with |tau| <= "
                f"({L[0]:g}, {L[1]:g}) N m{kept}, |rho| there is at most {bound:.4g} m/s^2")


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


def torques_from_flat(arm, flat, sign):
    """Active torques (N, 2) and ``sin^2 q2`` (N,) at flat outputs ``flat`` (N, 5, 2) with rho of sign ``sign``:
    (23), (21), (15), then (7) and (8) by ``Arm3R.nominal_torques``; NaN torques where the arm reaches its elbow
    singularity or leaves the workspace, or a value is not finite (wrapped theta: the torques depend on sin and cos
    of the angles only)."""
    theta = F.theta_from_flat(flat, sign, arm.g0)
    _, dtheta, _, x, y, dx, dy, _, _, ax, ay, ddtheta, _ = F.motion_from_flat(theta, flat, arm.K, arm.g0)
    c2 = arm.cos_q2(x, y)
    sin2 = 1.0 - c2 * c2
    ok = np.isfinite(sin2) & (sin2 > 1e-12)
    for c in (dx, dy, dtheta, ax, ay, ddtheta):
        ok &= np.isfinite(c)
    tau = np.full((x.size, 2), np.nan)
    if ok.any():
        t = np.flatnonzero(ok).astype(float)
        s = SimpleNamespace(t=t, x=x[ok], y=y[ok], theta=theta[ok], dx=dx[ok], dy=dy[ok], dtheta=dtheta[ok],
                            ddx=ax[ok], ddy=ay[ok], ddtheta=ddtheta[ok])
        tau[ok] = arm.nominal_torques(SimpleNamespace(K=arm.K, g0=arm.g0), t, sample=s)
    return tau, sin2


def _torques_many(arm, plans, times):
    """Active torques and ``sin^2 q2`` of several plans (same ``K``, ``g0``) at their times, in one evaluation.

    Returns a list of ``(tau or None, sin2)``: ``None`` where the arm reaches its elbow singularity or leaves the
    workspace.
    """
    flats, signs = [], []
    for p, t in zip(plans, times):
        t = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(np.asarray(p.times[:-1]), t, side="right") - 1, 0, p.n_phases - 1)
        flats.append(p.flat(t, 4))
        signs.append(np.array(p.rho_signs)[k])
    tau, sin2 = torques_from_flat(arm, np.concatenate(flats), np.concatenate(signs))
    out, i = [], 0
    for t in times:
        n = len(t)
        tk = tau[i: i + n]
        out.append((tk if np.all(np.isfinite(tk)) else None, sin2[i: i + n]))
        i += n
    return out


def _torques(arm, plan, t):
    """Active torques and ``sin^2 q2`` of one plan at ``t`` (:func:`_torques_many`)."""
    return _torques_many(arm, [plan], [t])[0]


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
    L = check_limits(torque_limit)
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
