"""Open-loop replay of a plan's nominal torques on MuJoCo, for an :class:`robots.Arm3R` or a 3-joint
:class:`robots.PlanarChain`.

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

from ..robots import Arm3R
from ..simulation.checks import joint_vector
from ..simulation.open_loop import open_loop_result
from ..simulation.reference import initial_state_on_plan, nominal_torque_function
from ..util.checks import steps_for
from .model import TIMESTEP, check_mujoco_arm, engine_warnings, mujoco_model, substeps, unstable

__all__ = ["simulate_open_loop_mujoco"]


def _torque_source(arm, plan):
    """``f(times) -> [tau, ...]``: the nominal torques at the given times (one list entry per time).

    For an :class:`robots.Arm3R` the generated scalar function of :mod:`simulation.reference`, one call per time
    (as before chains were supported, so its numbers do not move); for a chain one vectorised call of
    :meth:`robots.PassiveLastJointArm.nominal_torques` (the PFL (10) and the map (8)).
    """
    if isinstance(arm, Arm3R):
        torque = nominal_torque_function(arm, plan)
        return lambda times: [torque(t) for t in times]
    return lambda times: arm.nominal_torques(plan, np.asarray(times, dtype=float)).tolist()


def simulate_open_loop_mujoco(arm, plan, q0=None, dq0=None, *, timestep=TIMESTEP, blowup=1e6):
    """Replay the plan's nominal torques of ``arm`` on its MuJoCo model.

    Parameters
    ----------
    arm : Arm3R or PlanarChain
        Of 3 joints (:func:`simulation.open_loop.open_loop_result` holds ``(q, dq)`` of 3 joints); a chain of
        more is refused in one line.
    plan : Plan
    q0, dq0 : array_like, shape (n,), optional
        Initial joint state; defaults to the plan's start (inverse kinematics).
    timestep : float
        Largest engine step (s): a number > 0 with at most :data:`util.checks.MAX_STEPS` steps over the plan's
        ``T`` (checked before anything is built).
    blowup : float
        Stop with ``"diverged"`` when a joint angle or rate exceeds this.

    Returns
    -------
    SimulationResult
        At every engine step; ``tau`` the torque held over the step that starts there (at ``T``
        the nominal torque at ``T``), ``xi``, ``eta`` the plan's, ``rho`` with the actual
        theta; ``nfev`` the number of engine steps; ``extra["goal_error"]``: final
        ``(x, y, theta, dx, dy, dtheta)`` minus the plan's, when the run completed.  The run stops with
        ``"elbow singular"`` where the arm's singularity measure falls below 1e-6 (``sin q2`` of the 3R arm,
        :meth:`robots.PlanarChain.singularity_measure` of a chain).

    Raises
    ------
    ValueError
        One line: an arm MuJoCo cannot build (:func:`engines.mujoco_model`), a chain of more than 3 joints, a bad
        ``timestep`` or one needing more than :data:`util.checks.MAX_STEPS` steps, or nominal torques above
        MuJoCo's ``mjMAXVAL`` (1e10), which the engine would zero; all before the model is built.
    """
    check_mujoco_arm(arm)
    n = arm.n_joints
    if n != 3:
        raise ValueError(f"arm: the MuJoCo open loop replays arms of 3 joints; this {arm.types} chain has {n} "
                         "(its result type holds 3)")
    arm.check_plan(plan)
    timestep, _ = steps_for("timestep", timestep, plan.T)
    qs, dqs, _, _ = initial_state_on_plan(arm, plan)
    q0 = qs if q0 is None else joint_vector("q0", q0, n)
    dq0 = dqs if dq0 is None else joint_vector("dq0", dq0, n)
    torques = _torque_source(arm, plan)
    if isinstance(arm, Arm3R):
        measure, what = (lambda q: np.sin(q[:, 1])), "its elbow singularity (sin q2 = 0)"
    else:
        measure, what = arm.singularity_measure, "a kinematic singularity (|singularity measure| < 1e-6)"
    knots = np.asarray(plan.times, dtype=float)
    phases = []                                    # (start, end, steps, step, torques held from each midpoint)
    for a, b in zip(knots[:-1], knots[1:]):
        n_steps, dt = substeps(b - a, timestep)
        phases.append((a, b, n_steps, dt, torques([(a + i * dt) + 0.5 * dt for i in range(n_steps)])))
    peak = max(float(np.abs(np.asarray(p[4], dtype=float)).max()) for p in phases)
    if not peak <= mujoco.mjMAXVAL:
        raise ValueError(f"arm: the plan's nominal torques reach {peak:.3g}, above MuJoCo's mjMAXVAL = "
                         f"{mujoco.mjMAXVAL:g} (the engine zeroes a larger control)")
    model = mujoco_model(arm, timestep)
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    data.qvel[:] = dq0

    ts, rows, taus = [0.0], [[*q0, *dq0]], []      # taus[k]: the torque held from ts[k] to ts[k + 1]
    status, message, t_stop = "completed", "reached the final time", float(plan.T)
    with engine_warnings():   # no MUJOCO_LOG.TXT in the working folder
        for a, b, n_steps, dt, phase in phases:
            model.opt.timestep = dt
            first = len(rows)
            for i in range(n_steps):
                tau = phase[i]
                data.ctrl[:] = tau
                mujoco.mj_step(model, data)
                state = [*data.qpos.tolist(), *data.qvel.tolist()]
                if unstable(data) or not all(map(math.isfinite, state)) or \
                        max(map(abs, state)) > blowup:
                    status, t_stop = "diverged", float(a + (i + 1) * dt)
                    message = f"the state exceeded {blowup:.3g} at t = {t_stop:.6g} s: the motion diverged"
                    break
                taus.append(tau)
                ts.append(b if i == n_steps - 1 else a + (i + 1) * dt)
                rows.append(state)
            # the singularity, checked on the phase's states at once: the run ends at the first singular step
            hits = np.flatnonzero(np.abs(measure(np.array(rows[first:]).reshape(-1, 2 * n)[:, :n])) < 1e-6)
            if hits.size:
                k = first + int(hits[0])
                del ts[k + 1:], rows[k + 1:], taus[k:]
                status, t_stop = "elbow singular", ts[-1]
                message = f"the arm reached {what} at t = {t_stop:.6g} s"
            if status != "completed":
                break
    t, z = np.array(ts), np.array(rows)
    taus.extend(torques([min(t[-1], plan.T)]))
    return open_loop_result(arm, plan, t, z, np.array(taus, dtype=float), status, message, t_stop, len(t) - 1)
