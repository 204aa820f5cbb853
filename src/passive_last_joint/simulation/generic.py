"""Closed-loop tracking (section 5, law (26)) for any :class:`robots.PassiveLastJointArm`, modular NumPy.

Same signature and result as :func:`closed_loop.simulate_tracking`, which it reproduces on the
3R arm to 1e-12 (the tests compare them).
"""

from __future__ import annotations

import numpy as np

from ..maps import flat as F
from ..robots import PassiveLastJointArm
from ..tracking.law import joint_gains, tracking_gains
from ..util.checks import check_tolerances
from .integrate import (centre_of_percussion, check_rho_min, check_start, integrate_phases, joint_vector,
                        noise_max_step, output_times, saturate, stop_events, torque_limits)
from .reference import desired_flat_function
from .result import SimulationResult

__all__ = ["simulate_tracking_arm"]


def simulate_tracking_arm(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=(-2, -2, -2, -2),
                          joint_poles=(-2.0, -2.0), t_eval=None, rtol=1e-9, atol=1e-9, method="DOP853",
                          rho_min=1e-6, blowup=1e6, max_nfev=50_000, plant=None, torque_limit=None,
                          measurement_noise=None):
    """Closed-loop tracking of a plan by any :class:`PassiveLastJointArm` (same result type as ``simulate_tracking``).

    The controller of section 5, modular: measured ``(q, dq)`` -> forward
    kinematics and ``dq' = Jt dq`` -> task state ``(x, y, theta, dx, dy,
    dtheta)`` -> flat coordinates (13)-(19) -> law (26) -> (21) -> (15) gives
    ``(a_x, a_y)``; the redundant joints get the computed-torque acceleration
    ``a_r = ddq_rd + k_d (dq_rd - dq_r) + k_p (q_rd - q_r)`` towards their
    independent trajectory (in the PFL coordinates ``ddq_r = a_r`` exactly, eq.
    (11), so their error obeys ``s^2 + k_d s + k_p``); the PFL (10) gives the
    forces ``F_a`` and (8) ``tau = Jt^T (F_a, 0)``.  The compensator (17)-(18)
    is integrated with the arm.

    Parameters
    ----------
    arm : PassiveLastJointArm
        The controller's model (an :class:`robots.Arm3R` works too); its ``K`` and
        ``g0`` must be the plan's.
    plan : Plan
    q0, dq0 : array_like, shape (n,)
        Initial (measured) joint state; ``dq0`` defaults to rest.
    xi0, eta0 : float
        Initial compensator state.
    poles : 4 numbers
        Eigenvalues of each CP error chain (:func:`tracking.tracking_gains`).
    joint_poles : 2 numbers
        Eigenvalues of each redundant joint's error (ignored for n = 3).
    t_eval, rtol, atol, method, rho_min, blowup, max_nfev
        As :func:`simulation.simulate_tracking`.
    plant : PassiveLastJointArm, optional
        The arm actually driven (same joint count), default ``arm``.
    torque_limit : float or n - 1 floats, optional
        Clip the commands to ``|tau_i| <= limit_i``; ``extra`` then records
        ``tau_demanded``, ``saturated`` and ``saturated_times``.
    measurement_noise : callable, optional
        ``noise(t) -> (2 n,)`` added to the measured ``(q, dq)`` that the
        controller sees (the plant moves on the true state), deterministic in
        ``t``; an attribute ``period`` caps the solver's step.  As in
        :func:`simulation.simulate_tracking`.

    Returns
    -------
    simulate.SimulationResult
        ``q, dq`` of shape ``(N, n)``, ``tau`` ``(N, n - 1)``; ``extra`` holds
        ``gains``, ``joint_gains`` and, for n > 3, ``joint_error`` ``(N, n - 3)``
        (desired minus actual redundant joints).
    """
    if not isinstance(arm, PassiveLastJointArm):
        raise ValueError(f"arm must be a PassiveLastJointArm (e.g. PlanarChain or Arm3R), got {type(arm).__name__}")
    plant = arm if plant is None else plant
    if not isinstance(plant, PassiveLastJointArm) or plant.n_joints != arm.n_joints:
        raise ValueError(f"plant must be a PassiveLastJointArm with {arm.n_joints} joints, got {plant!r}")
    check_tolerances(rtol, atol)
    arm.check_plan(plan)
    n, r = arm.n_joints, arm.n_joints - 3
    t_out = output_times(plan, t_eval)
    q0 = joint_vector("q0", q0, n)
    dq0 = np.zeros(n) if dq0 is None else joint_vector("dq0", dq0, n)
    xi0, eta0 = (float(joint_vector(nm, [v], 1)[0]) for nm, v in (("xi0", xi0), ("eta0", eta0)))
    check_rho_min(rho_min)
    gains = tracking_gains(poles)
    f3, f2, f1, f0 = (float(v) for v in gains)
    kd, kp = joint_gains(joint_poles) if r else (0.0, 0.0)
    K, g0 = plan.K, plan.g0
    limit = torque_limits(torque_limit, n - 1)
    noise = measurement_noise
    max_step = noise_max_step(noise, 2 * n)
    desired = desired_flat_function(plan)
    comp = F.compiled_maps()
    control, feedback, flat_of = comp["control"], comp["feedback"], comp["flat_scalar"]
    reference = arm.redundant_reference if r else None

    def controller(t, z):
        if noise is not None:
            z = np.array(z, dtype=float)
            z[:2 * n] += noise(t)
        q, dq, xi, eta = z[:n], z[n:2 * n], z[2 * n], z[2 * n + 1]
        M, c, g, fk, Jt, h = arm.dynamics_terms(q, dq)
        rates = Jt @ dq
        x, y, th = fk
        dx, dy, dth = rates[-3:]
        y_act = flat_of(x, y, th, dx, dy, dth, xi, eta, K, g0)          # (y1, y2, y1', y2', ...)
        yd = desired(t)
        v = [yd[8 + i] + f3 * (yd[6 + i] - y_act[6 + i]) + f2 * (yd[4 + i] - y_act[4 + i])
             + f1 * (yd[2 + i] - y_act[2 + i]) + f0 * (yd[i] - y_act[i]) for i in range(2)]
        sigma = control(th, dth, xi, eta, v[0], v[1], K, g0)            # (21)
        ax, ay, _ = feedback(th, dth, xi, sigma[1], K, g0)              # (15)
        if r:
            qrd, dqrd, ddqrd = (a[0] for a in reference(t))
            ar = ddqrd + kd * (dqrd - dq[:r]) + kp * (qrd - q[:r])
            a = np.concatenate([ar, [ax, ay]])
        else:
            a = np.array([ax, ay])
        # task-space model (7), PFL (10), torque map (8)
        JinvT = np.linalg.inv(Jt).T
        MJinv = M @ JinvT.T
        B = JinvT @ MJinv
        ct = JinvT @ (c - MJinv @ h)
        gt = JinvT @ g
        Bat, btt = B[:-1, -1], B[-1, -1]
        Fa = B[:-1, :-1] @ a - Bat * ((Bat @ a) / btt) + ct[:-1] - Bat * (ct[-1] / btt) + gt[:-1] - Bat * (gt[-1] / btt)
        tau = Jt[:-1, :-1].T @ Fa
        return tau, float(sigma[0]), (M, c, g)

    same = plant is arm and noise is None

    def rhs(t, z):
        tau, s1, terms = controller(t, z)
        if limit is not None:
            tau = np.clip(tau, -limit, limit)
        q, dq = z[:n], z[n:2 * n]
        M, c, g = terms if same else plant.dynamics_terms(q, dq)[:3]
        ddq = np.linalg.solve(M, np.concatenate([tau, [0.0]]) - c - g)
        return np.concatenate([dq, ddq, [z[2 * n + 1], s1]])

    def rho_of(t, z):
        q = z[:n] if np.ndim(z) == 1 else z[:n].T
        return z[2 * n] + g0 * np.sin(np.asarray(arm.forward_kinematics(q)[2]))

    z0 = np.concatenate([q0, dq0, [xi0, eta0]])
    rho0 = float(rho_of(0.0, z0))
    check_start(rho0, rho_min)
    singular, _, diverged = stop_events(rho_of, rho_min, np.sign(rho0), blowup)

    def kinematic(t, z):
        return abs(float(arm.singularity_measure(z[:n]))) - 1e-6
    kinematic.terminal, kinematic.direction = True, -1

    step = {"max_step": max_step}
    t, z, status, message, t_stop, nfev = integrate_phases(
        rhs, z0, plan, t_out, [singular, kinematic, diverged], rtol, atol, method, max_nfev, **step)
    if status == "singular":
        message += f" (|rho| = {abs(float(rho_of(t[-1], z[-1]))):.3g})"
    elif status == "elbow singular":
        status = "kinematic singular"
        message = f"the arm reached a kinematic singularity (singularity measure < 1e-6) at t = {t_stop:.6g} s"
    tau = np.array([controller(tk, zk)[0] for tk, zk in zip(t, z)]).reshape(-1, n - 1)
    extra = {"gains": gains, "joint_gains": (kd, kp)}
    tau = saturate(t, tau, limit, extra)
    q = z[:, :n]
    if r:
        extra["joint_error"] = arm.redundant_reference(t)[0] - q[:, :r]
    cp = centre_of_percussion(arm, q)
    yd = plan.flat(np.clip(t, 0, plan.T), 0)[:, 0]
    return SimulationResult(
        t=t, q=q, dq=z[:, n:2 * n], xi=z[:, 2 * n], eta=z[:, 2 * n + 1], rho=np.asarray(rho_of(t, z.T)),
        tau=tau, cp=cp, cp_error=yd - cp, status=status, message=message, t_stop=t_stop, nfev=nfev, extra=extra)
