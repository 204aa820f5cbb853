"""What a run reports about the robot: the plant's centre of percussion and pose, against the plan.

Under model mismatch the controller's model and the plant differ.  The error a robot makes is
the plant's: its kinematics and its ``K`` on the simulated joint state (:func:`outputs`).  What
the controller believes (its model's kinematics and ``K``) is kept apart as ``cp_model``.  The
last link's pose error ``(x, y, theta)`` involves no ``K`` at all.  :func:`run_result` is where
every single run's loop reports.
"""

from __future__ import annotations

import numpy as np

from ..robots import Arm3R
from .result import SimulationResult
from .saturation import saturate

__all__ = ["centre_of_percussion", "wrap_angle", "planned_outputs", "outputs", "outputs_per_run", "run_result"]


def centre_of_percussion(arm, q):
    """The CP (13) of ``arm``'s last link at joint positions ``q`` (``arm``'s kinematics and ``arm.K``), ``(..., 2)``."""
    x, y, th = arm.forward_kinematics(q)
    return np.stack([x + arm.K * np.cos(th), y + arm.K * np.sin(th)], axis=-1)


def wrap_angle(a):
    """Angles wrapped to ``[-pi, pi)``."""
    return np.remainder(np.asarray(a, dtype=float) + np.pi, 2 * np.pi) - np.pi


def planned_outputs(plan, t):
    """The plan's CP ``(..., 2)`` and last-link pose ``(x, y, theta)`` ``(..., 3)`` at times ``t`` (clipped to [0, T])."""
    t = np.asarray(t, dtype=float)
    s = plan.sample(np.clip(t.ravel(), 0.0, plan.T))
    cp = s.flat[:, 0].reshape(t.shape + (2,))
    pose = np.stack([s.x, s.y, s.theta], axis=-1).reshape(t.shape + (3,))
    return cp, pose


def outputs(model, plant, q, planned):
    """``cp``, ``cp_error``, ``pose_error``, ``cp_model`` of joint positions ``q`` (..., n) of ``plant``.

    Parameters
    ----------
    model : PassiveLastJointArm
        The controller's model (its ``K`` is the plan's).
    plant : PassiveLastJointArm
        The arm actually driven (``model`` without mismatch).
    q : ndarray (..., n)
        The simulated joint positions.
    planned : (cp, pose)
        :func:`planned_outputs` at the times of ``q`` (broadcast against ``q``'s leading axes).

    Returns
    -------
    dict
        ``cp`` (the plant's CP), ``cp_error`` (planned CP minus it), ``pose_error`` (the plant's
        ``(x, y, theta)`` minus the plan's, theta wrapped), ``cp_model`` (the model's CP).
    """
    cp_plan, pose_plan = planned
    x, y, th = plant.forward_kinematics(q)
    cp = np.stack([x + plant.K * np.cos(th), y + plant.K * np.sin(th)], axis=-1)
    pose = np.stack([x - pose_plan[..., 0], y - pose_plan[..., 1], wrap_angle(th - pose_plan[..., 2])], axis=-1)
    cp_model = cp if plant is model else centre_of_percussion(model, q)
    return {"cp": cp, "cp_error": cp_plan - cp, "pose_error": pose, "cp_model": cp_model}


def outputs_per_run(model, plants, q, planned):
    """:func:`outputs` of a batch: run ``k`` on ``plants[k]`` (its own kinematics and K), stacked on the run axis."""
    rows = [outputs(model, p, q[k], (planned[0][k], planned[1][k])) for k, p in enumerate(plants)]
    return {key: np.stack([r[key] for r in rows]) for key in rows[0]}


def run_result(arm, plant, plan, t, z, tau, status, message, stop_time, nfev, extra, limit):
    """A run's :class:`SimulationResult` from its joint and compensator rows ``z`` (N, 2 n + 2), the plant's truth.

    ``tau`` the commanded torques, clipped to ``limit`` (:func:`saturation.saturate`, which records the
    saturation in ``extra``); ``rho`` of the plant's ``theta``; ``cp``, ``cp_error``, ``pose_error`` and
    ``cp_model`` by :func:`outputs`; for an arm with ``n > 3`` ``extra["joint_error"]``, the redundant
    joints' reference minus the plant's joints.
    """
    n = arm.n_joints
    q, dq, xi, eta = z[:, :n], z[:, n:2 * n], z[:, 2 * n], z[:, 2 * n + 1]
    out = outputs(arm, plant, q, planned_outputs(plan, t))
    theta = q.sum(axis=1) if isinstance(plant, Arm3R) else np.asarray(plant.forward_kinematics(q)[2])
    rho = xi + plan.g0 * np.sin(theta)
    tau = saturate(t, tau, limit, extra)
    if n > 3:
        extra["joint_error"] = arm.redundant_reference(t)[0] - q[:, :n - 3]
    return SimulationResult(t=t, status=status, q=q, dq=dq, xi=xi, eta=eta, rho=rho, tau=tau,
                            min_abs_rho=float(np.abs(rho).min()), stop_time=float(stop_time), message=message,
                            nfev=int(nfev), extra=extra, **out)
