"""Open-loop replay of a plan's nominal torques on the full joint-space dynamics of an :class:`robots.Arm3R`."""

from __future__ import annotations

import numpy as np

from ..maps.generated import open_loop_functions
from ..util.checks import check_tolerances, count, positive
from . import defaults as D
from .checks import joint_vector, output_times
from .phases import integrate_phases, stop_events
from .reference import initial_state_on_plan, nominal_torque_function
from .result import SimulationResult
from .truth import outputs, planned_outputs

__all__ = ["simulate_open_loop", "open_loop_result"]


def simulate_open_loop(arm, plan, q0=None, dq0=None, *, t_eval=None, rtol=D.RTOL, atol=D.ATOL,
                       method=D.METHOD, blowup=D.BLOWUP, max_nfev=D.MAX_NFEV):
    """Replay the plan's nominal torques on the full joint-space dynamics.

    Parameters
    ----------
    arm : Arm3R
    plan : Plan
    q0, dq0 : array_like, shape (3,), optional
        Initial joint state; defaults to the plan's start (inverse kinematics).
    t_eval : array_like, optional
        Output times (default: 1001 points on [0, T]).
    rtol, atol : float
    method : str
        ``solve_ivp`` method.
    blowup : float
        Stop with status ``"diverged"`` when a joint angle or rate exceeds this.
    max_nfev : int
        Stop with status ``"stalled"`` after this many right-hand-side evaluations.

    Returns
    -------
    SimulationResult
        ``extra["goal_error"]``: final (x, y, theta, dx, dy, dtheta) minus the
        plan's, when the run completed.
    """
    check_tolerances(rtol, atol)
    blowup, max_nfev = positive("blowup", blowup), count("max_nfev", max_nfev)
    t_out = output_times(plan, t_eval, D.OUTPUT_POINTS)
    qs, dqs, _, _ = initial_state_on_plan(arm, plan)
    q0 = qs if q0 is None else joint_vector("q0", q0, 3)
    dq0 = dqs if dq0 is None else joint_vector("dq0", dq0, 3)

    torque = nominal_torque_function(arm, plan)
    _, _, forward = open_loop_functions()
    params = (*arm.lengths, *arm.masses, arm.g0)

    def rhs(t, z):
        return np.array([*z[3:].tolist(), *forward(*z.tolist(), *torque(t), *params)])

    # open loop: no controller to become singular, so only the elbow and blow-up events
    events = stop_events(None, 0.0, 1.0, blowup)[1:]
    t, z, status, message, t_stop, nfev = integrate_phases(
        rhs, np.concatenate([q0, dq0]), plan, t_out, events, rtol, atol, method, max_nfev)
    tau = arm.nominal_torques(plan, np.clip(t, 0, plan.T))
    return open_loop_result(arm, plan, t, z, tau, status, message, t_stop, nfev)


def open_loop_result(arm, plan, t, z, tau, status, message, stop_time, nfev, extra=None, goal=True):
    """The :class:`SimulationResult` of a replay (no linearizing controller), whichever engine integrated it.

    Parameters
    ----------
    arm : Arm3R
        The arm replayed (the plant).
    plan : Plan
    t : ndarray, shape (nt,)
    z : ndarray, shape (nt, 6)
        Joint states ``(q, dq)`` at ``t``.
    tau : ndarray, shape (nt, 2)
        The torques applied from ``t``.
    status, message : str
    stop_time : float
    nfev : int
    extra : dict, optional
    goal : bool
        Record ``extra["goal_error"]``.

    Returns
    -------
    SimulationResult
        ``xi``, ``eta`` the plan's, ``rho`` with the actual theta; ``extra["goal_error"]``: final
        ``(x, y, theta, dx, dy, dtheta)`` minus the plan's, when the run completed.
    """
    q, dq = z[:, :3], z[:, 3:]
    s = plan.sample(np.clip(t, 0, plan.T))
    x, y, th = arm.forward_kinematics(q)
    extra = {} if extra is None else dict(extra)
    if goal and status == "completed":
        dx, dy, dth = arm.task_velocity(q[-1], dq[-1])
        fin = s.x[-1], s.y[-1], s.theta[-1], s.dx[-1], s.dy[-1], s.dtheta[-1]
        extra["goal_error"] = np.array([x[-1], y[-1], th[-1], dx, dy, dth]) - np.array(fin)
    rho = s.xi + plan.g0 * np.sin(th)
    out = outputs(arm, arm, q, planned_outputs(plan, t))
    return SimulationResult(
        t=t, q=q, dq=dq, xi=s.xi, eta=s.eta, rho=rho, tau=tau, status=status, message=message,
        min_abs_rho=float(np.abs(rho).min()), stop_time=float(stop_time), nfev=int(nfev), extra=extra, **out)
