"""What the simulations share: checks of their inputs, terminal events, phase-by-phase integration.

Multi-phase plans are integrated phase by phase (the nominal input jumps at the knots).
Terminal events stop a run with a status and a message, never with NaN: |rho| below
``rho_min`` (the linearizing controller is singular there), the elbow singularity, a
blow-up, or a spent evaluation budget ("stalled").
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..util.checks import positive, vector

__all__ = ["check_rho_min", "check_start", "joint_vector", "output_times", "centre_of_percussion",
           "initial_state_on_plan", "noise_max_step", "stop_events", "integrate_phases", "torque_limits", "saturate"]


def joint_vector(name, value, n):
    """A finite float array of shape (n,) (a joint state), or a one-line ValueError naming it."""
    return vector(name, value, n, f"values (shape ({n},))")


def output_times(plan, t_eval, n_default=1001):
    """Checked output times in [0, T] (default ``n_default`` uniform ones)."""
    if t_eval is None:
        return np.linspace(0.0, plan.T, n_default)
    t = np.asarray(t_eval, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("t_eval must be a non-empty 1-D array of finite times")
    if np.any(np.diff(t) <= 0) or t[0] < 0 or t[-1] > plan.T * (1 + 1e-12):
        raise ValueError(f"t_eval must be increasing and lie in [0, T] = [0, {plan.T:g}] s")
    return t


def centre_of_percussion(arm, q):
    """The CP (13) of the last link at joint positions ``q``, shape ``(..., 2)``."""
    x, y, th = arm.forward_kinematics(q)
    return np.stack([x + arm.K * np.cos(th), y + arm.K * np.sin(th)], axis=-1)


def initial_state_on_plan(arm, plan):
    """Joint state ``(q0, dq0)`` and compensator ``(xi0, eta0)`` of the plan at t = 0."""
    q, dq, _ = arm.joint_trajectory(plan, [0.0])
    return q[0], dq[0], plan.xi[0], plan.eta[0]


def noise_max_step(noise, size):
    """Check a ``measurement_noise`` callable (``noise(t) -> (size,)``); the solver's step cap.

    Returns its ``period`` (a zero-order-hold time) when it has one, else ``inf``.
    """
    if noise is None:
        return np.inf
    if not callable(noise):
        raise ValueError(f"measurement_noise must be a callable noise(t) -> ({size},) array, got {noise!r}")
    shape = np.asarray(noise(0.0), dtype=float).shape
    if shape != (size,):
        raise ValueError(f"measurement_noise(t) must return shape ({size},) (noise on q and dq), got {shape}")
    period = getattr(noise, "period", None)
    if period is None:
        return np.inf
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"measurement_noise.period must be finite and > 0, got {period!r}")
    return float(period)


def stop_events(rho_of, rho_min, sign0, blowup):
    """Terminal events: |rho| < rho_min (closed loop only), sin q2 = 0, blow-up."""
    def singular(t, z):
        return sign0 * rho_of(t, z) - rho_min
    singular.terminal, singular.direction = True, -1

    def elbow(t, z):
        return abs(np.sin(z[1])) - 1e-6
    elbow.terminal, elbow.direction = True, -1

    def diverged(t, z):
        return blowup - np.abs(z).max()
    diverged.terminal, diverged.direction = True, -1
    return [singular, elbow, diverged]


def integrate_phases(rhs_raw, z0, plan, t_out, events, rtol, atol, method, max_nfev, max_step=np.inf):
    """Integrate phase by phase; returns (t, z, status, message, t_stop, nfev)."""
    knots = np.asarray(plan.times)
    ts, zs = [], []
    z = np.asarray(z0, dtype=float)
    count = [0]

    def rhs(t, y):
        count[0] += 1
        return rhs_raw(t, y)

    exceeded_at = []

    def budget(t, y):
        """Terminal event once the evaluation budget is spent: +1 before; after, a function of t
        that crosses zero at the step end where it was first seen (root finding needs a sign
        change in t). The run keeps every output up to there."""
        if count[0] <= max_nfev:
            return 1.0
        if not exceeded_at:
            exceeded_at.append(t)
        return exceeded_at[0] - t - 1e-12 * (1.0 + abs(t))
    budget.terminal, budget.direction = True, -1
    events = list(events) + [budget]

    names = ("singular", "elbow singular", "diverged", "stalled")
    for i in range(len(knots) - 1):
        a, b = knots[i], knots[i + 1]
        last = i == len(knots) - 2
        inside = t_out[(t_out >= a) & ((t_out <= b) if last else (t_out < b))]
        # b is always evaluated (the next phase starts from it) but kept only when asked for
        sol = solve_ivp(rhs, (a, b), z, method=method, t_eval=np.union1d(inside, [b]), events=events,
                        rtol=rtol, atol=atol, max_step=max_step)
        keep = np.isin(sol.t, inside)
        ts.append(sol.t[keep])
        zs.append(sol.y.T[keep])
        if sol.status == 1:
            k = next(j for j, e in enumerate(sol.t_events) if len(e))
            te, ze = sol.t_events[k][0], sol.y_events[k][0]
            ts.append(np.array([te]))
            zs.append(ze[None, :])
            msgs = (f"|rho| fell below rho_min at t = {te:.6g} s: the linearizing controller is singular there",
                    f"the arm reached its elbow singularity (sin q2 = 0) at t = {te:.6g} s",
                    f"the state exceeded {np.abs(ze).max():.3g} at t = {te:.6g} s: the motion diverged",
                    f"stopped after {count[0]} right-hand-side evaluations at t = {te:.6g} s (steps shrink "
                    f"near a singularity); raise max_nfev to go on")
            return np.concatenate(ts), np.concatenate(zs), names[k], msgs[k], float(te), count[0]
        if sol.status < 0:
            te = float(sol.t[-1]) if sol.t.size else float(a)
            return (np.concatenate(ts), np.concatenate(zs).reshape(-1, z.size), "diverged",
                    f"the integrator failed at t = {te:.6g} s: {sol.message}", te, count[0])
        z = sol.y[:, -1]   # the state is continuous across the knot
    return np.concatenate(ts), np.concatenate(zs), "completed", "reached the final time", float(plan.T), count[0]



def check_rho_min(rho_min):
    """``rho_min`` finite and > 0, or a one-line ValueError."""
    positive("rho_min", rho_min, "m/s^2")


def check_start(rho0, rho_min):
    """Refuse a start where the controller is singular: ``|rho(0)| < rho_min``."""
    if abs(rho0) < rho_min:
        raise ValueError(f"xi0 gives rho = xi0 + g0 sin(theta0) = {rho0:.3g} at t = 0: the controller is "
                         "singular there; choose xi0 with |rho| > rho_min")


def torque_limits(torque_limit, n_active):
    """``None``, or the per-joint actuator limits as an array of shape ``(n_active,)``, positive and finite."""
    if torque_limit is None:
        return None
    limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n_active,)).copy()
    if not np.all(np.isfinite(limit) & (limit > 0)):
        raise ValueError(f"torque_limit must be positive and finite (one value or one per active joint), "
                         f"got {torque_limit!r}")
    return limit


def saturate(t, tau, limit, extra):
    """The commanded torques at the output times, clipped to ``limit``; records the saturation in ``extra``.

    ``extra`` gets ``tau_demanded`` (the unclipped commands), ``saturated`` (N, n_active) and
    ``saturated_times`` (output times where a joint saturated).  Without a limit, ``tau`` unchanged.
    """
    if limit is None:
        return tau
    saturated = np.abs(tau) > limit
    extra.update(tau_demanded=tau, saturated=saturated, saturated_times=t[saturated.any(axis=1)])
    return np.clip(tau, -limit, limit)
