"""The scipy integration of a run: terminal events and ``solve_ivp`` phase by phase.

Multi-phase plans are integrated phase by phase (the nominal input jumps at the knots).
Terminal events stop a run with a status and a message, never with NaN: |rho| below
``rho_min`` (the linearizing controller is singular there), the elbow singularity, a
blow-up, or a spent evaluation budget ("stalled").  A right-hand side that is not finite,
or that overflows or divides by zero (the generated functions run on Python floats), ends the
run with ``"diverged"``; the budget is also enforced on every evaluation, rejected steps
included, so that no input makes a run spin.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .defaults import ELBOW
from .result import Status

__all__ = ["stop_events", "integrate_phases"]


def stop_events(rho_of, rho_min, sign0, blowup):
    """Terminal events: |rho| < rho_min (closed loop only), sin q2 = 0, blow-up."""
    def singular(t, z):
        return sign0 * rho_of(t, z) - rho_min
    singular.terminal, singular.direction = True, -1

    def elbow(t, z):
        return abs(np.sin(z[1])) - ELBOW
    elbow.terminal, elbow.direction = True, -1

    def diverged(t, z):
        return blowup - np.abs(z).max()
    diverged.terminal, diverged.direction = True, -1
    return [singular, elbow, diverged]


class _Stop(Exception):
    """Raised inside the right-hand side: the run ends (``status``, ``message``) at ``t``."""

    def __init__(self, status, t, message):
        super().__init__(message)
        self.status, self.t, self.message = status, t, message


#: A run is cut hard after this many times its budget (the budget event normally stops it first).
_HARD_BUDGET = 2


def integrate_phases(rhs_raw, z0, plan, t_out, events, rtol, atol, method, max_nfev, max_step=np.inf):
    """Integrate phase by phase; returns ``(t, z, status, message, stop_time, nfev)``."""
    knots = np.asarray(plan.times)
    ts, zs = [], []
    z = np.asarray(z0, dtype=float)
    count = [0]
    hard = _HARD_BUDGET * max_nfev + 100

    def rhs(t, y):
        count[0] += 1
        if count[0] > hard:
            raise _Stop(Status.STALLED, t, f"stopped after {count[0]} right-hand-side evaluations at t = {t:.6g} s "
                                           "(steps shrink near a singularity); raise max_nfev to go on")
        try:
            f = np.asarray(rhs_raw(t, y), dtype=float)
        except (ZeroDivisionError, OverflowError, ValueError) as exc:      # math on Python floats
            raise _Stop(Status.DIVERGED, t, f"the closed loop could not be evaluated at t = {t:.6g} s "
                                            f"({type(exc).__name__}: {exc}): the motion diverged") from None
        if not np.all(np.isfinite(f)):
            raise _Stop(Status.DIVERGED, t, f"the state's rate of change was not finite at t = {t:.6g} s: "
                                            "the motion diverged")
        return f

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

    names = (Status.SINGULAR, Status.ELBOW_SINGULAR, Status.DIVERGED, Status.STALLED)
    for i in range(len(knots) - 1):
        a, b = knots[i], knots[i + 1]
        last = i == len(knots) - 2
        inside = t_out[(t_out >= a) & ((t_out <= b) if last else (t_out < b))]
        try:
            # b is always evaluated (the next phase starts from it) but kept only when asked for
            sol = solve_ivp(rhs, (a, b), z, method=method, t_eval=np.union1d(inside, [b]), events=events,
                            rtol=rtol, atol=atol, max_step=max_step)
        except _Stop as stop:
            # the outputs of this phase are lost with the solver; the run ends at the phase's start state
            ts.append(np.array([a]))
            zs.append(z[None, :])
            return (np.concatenate(ts), np.concatenate(zs), stop.status.value, stop.message, float(stop.t),
                    count[0])
        sol_t = np.asarray(sol.t, dtype=float).ravel()              # a failed first step leaves no output
        sol_y = np.asarray(sol.y, dtype=float).reshape(z.size, sol_t.size)
        keep = np.isin(sol_t, inside)
        ts.append(sol_t[keep])
        zs.append(sol_y.T[keep])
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
            return np.concatenate(ts), np.concatenate(zs), names[k].value, msgs[k], float(te), count[0]
        if sol.status < 0:
            te = float(sol_t[-1]) if sol_t.size else float(a)
            if not sum(x.size for x in ts):        # nothing kept: the start state, so that a row remains
                ts.append(np.array([a]))
                zs.append(z[None, :])
            return (np.concatenate(ts), np.concatenate(zs).reshape(-1, z.size), Status.DIVERGED.value,
                    f"the integrator failed at t = {te:.6g} s: {sol.message}", te, count[0])
        z = sol_y[:, -1]   # the state is continuous across the knot
    return (np.concatenate(ts), np.concatenate(zs), Status.COMPLETED.value, "reached the final time", float(plan.T),
            count[0])
