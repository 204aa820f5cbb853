"""Open-loop replay of a plan's nominal torques on MuJoCo.

Each phase of the plan is cut into equal engine steps no longer than ``timestep``; over a step
MuJoCo holds ``ctrl`` constant, and the replay sets it to the nominal torque at the step's
midpoint (:func:`simulation.reference.nominal_torque_function`).  The midpoint hold makes the
replay second order in the step: it differs from the continuous replay
:func:`simulation.simulate_open_loop` by ``O(dt^2)`` (``tests/engines`` fits the order), and RK4
adds ``O(dt^4)``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..simulation.checks import joint_vector
from ..simulation.open_loop import open_loop_result
from ..simulation.reference import initial_state_on_plan, nominal_torque_function
from .model import TIMESTEP, check_arm3r, engine_warnings, mujoco_model, substeps, unstable

__all__ = ["simulate_open_loop_mujoco"]


def simulate_open_loop_mujoco(arm, plan, q0=None, dq0=None, *, timestep=TIMESTEP, blowup=1e6):
    """Replay the plan's nominal torques of ``arm`` on its MuJoCo model.

    Parameters
    ----------
    arm : Arm3R
    plan : Plan
    q0, dq0 : array_like, shape (3,), optional
        Initial joint state; defaults to the plan's start (inverse kinematics).
    timestep : float
        Largest engine step (s).
    blowup : float
        Stop with ``"diverged"`` when a joint angle or rate exceeds this.

    Returns
    -------
    SimulationResult
        At every engine step; ``tau`` the torque held over the step that starts there (at ``T``
        the nominal torque at ``T``), ``xi``, ``eta`` the plan's, ``rho`` with the actual
        theta; ``nfev`` the number of engine steps; ``extra["goal_error"]``: final
        ``(x, y, theta, dx, dy, dtheta)`` minus the plan's, when the run completed.
    """
    check_arm3r(arm)
    arm.check_plan(plan)
    qs, dqs, _, _ = initial_state_on_plan(arm, plan)
    q0 = qs if q0 is None else joint_vector("q0", q0, 3)
    dq0 = dqs if dq0 is None else joint_vector("dq0", dq0, 3)
    torque = nominal_torque_function(arm, plan)
    model = mujoco_model(arm, timestep)
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    data.qvel[:] = dq0

    ts, rows, taus = [0.0], [[*q0, *dq0]], []
    status, message, t_stop = "completed", "reached the final time", float(plan.T)
    knots = np.asarray(plan.times, dtype=float)
    with engine_warnings():   # no MUJOCO_LOG.TXT in the working folder
        for a, b in zip(knots[:-1], knots[1:]):
            n, dt = substeps(b - a, timestep)
            model.opt.timestep = dt
            for i in range(n):
                t = a + i * dt
                tau = torque(t + 0.5 * dt)
                data.ctrl[0], data.ctrl[1] = tau
                mujoco.mj_step(model, data)
                state = [*data.qpos.tolist(), *data.qvel.tolist()]
                if unstable(data) or not all(map(math.isfinite, state)) or \
                        max(map(abs, state)) > blowup:
                    status, t_stop = "diverged", float(a + (i + 1) * dt)
                    message = f"the state exceeded {blowup:.3g} at t = {t_stop:.6g} s: the motion diverged"
                    break
                taus.append(tau)
                ts.append(b if i == n - 1 else a + (i + 1) * dt)
                rows.append(state)
                if abs(math.sin(state[1])) < 1e-6:
                    status, t_stop = "elbow singular", ts[-1]
                    message = f"the arm reached its elbow singularity (sin q2 = 0) at t = {t_stop:.6g} s"
                    break
            if status != "completed":
                break
    t, z = np.array(ts), np.array(rows)
    taus.append(torque(min(t[-1], plan.T)))
    return open_loop_result(arm, plan, t, z, np.array(taus, dtype=float), status, message, t_stop, len(t) - 1)
