"""The continuous-time closed loop on the scipy plant: controller, plant and compensator as one ODE.

From the measured joint state the controller (:mod:`.controller`) gives the torques and
``sigma1``; the plant's forward dynamics and the compensator (17)-(18) ``xi' = eta``,
``eta' = sigma1`` are integrated together by ``solve_ivp`` (:func:`phases.integrate_phases`).
For an :class:`robots.Arm3R` the whole loop is one generated function
(:func:`maps.generated.closed_loop_function`: the controller's expressions and the plant's
forward dynamics composed symbolically), the fast path of the same plant; any other arm runs
the modular controller and its own forward dynamics.
"""

from __future__ import annotations

import numpy as np

from ..maps.generated import closed_loop_function, open_loop_functions
from ..robots import Arm3R
from .controller import arm3r_parameters, controller
from .defaults import KINEMATIC, METHOD
from .phases import integrate_phases, stop_events
from .reference import desired_flat_function
from .result import Status
from .truth import run_result

__all__ = ["run_continuous"]


def _arm3r_rhs(arm, plant, desired, gains, K, limit, noise):
    """Right-hand side and torques of the generated loop (the fused controller + plant function)."""
    loop = closed_loop_function()
    _, _, forward = open_loop_functions()
    fixed = (*gains.tolist(), K, *arm3r_parameters(arm), *arm3r_parameters(plant))
    plant_params = arm3r_parameters(plant)

    def measured(t, z):
        if noise is None:
            return z
        m = np.array(z, dtype=float)
        m[:6] += noise(t)
        return m

    def rhs(t, z):
        if noise is not None:
            # the controller sees the noisy reading; the plant moves on its true state
            out = loop(*measured(t, z).tolist(), *desired(t).tolist(), *fixed)
            tau = out[8:10] if limit is None else np.clip(out[8:10], -limit, limit)
            return np.array([*z[3:6], *forward(*z[:6].tolist(), *np.asarray(tau).tolist(), *plant_params),
                             *out[6:8]])
        out = loop(*z.tolist(), *desired(t).tolist(), *fixed)
        if limit is not None:
            tau = np.clip(out[8:10], -limit, limit)
            if tau[0] != out[8] or tau[1] != out[9]:   # saturated: the plant gets the clipped torques
                return np.array([*out[:3], *forward(*z[:6].tolist(), *tau.tolist(), *plant_params), *out[6:8]])
        return np.array(out[:8])

    def torques(t, z):
        return loop(*measured(t, z).tolist(), *desired(t).tolist(), *fixed)[8:10]

    return rhs, torques


def _generic_rhs(arm, plant, desired, gains, K, g0, joint_gains, limit, noise):
    """Right-hand side and torques of the modular loop on any arm."""
    n = arm.n_joints
    ctrl = controller(arm, desired, gains, K, g0, joint_gains)
    same = plant is arm and noise is None

    def control(t, z):
        m = z
        if noise is not None:
            m = np.array(z, dtype=float)
            m[:2 * n] += noise(t)
        q, dq = m[:n], m[n:2 * n]
        terms = arm.dynamics_terms(q, dq)
        tau, s1 = ctrl(t, q, dq, m[2 * n], m[2 * n + 1], terms)
        return tau, s1, terms[:3]

    def rhs(t, z):
        tau, s1, terms = control(t, z)
        if limit is not None:
            tau = np.clip(tau, -limit, limit)
        q, dq = z[:n], z[n:2 * n]
        M, c, g = terms if same else plant.dynamics_terms(q, dq)[:3]
        ddq = np.linalg.solve(M, np.concatenate([tau, [0.0]]) - c - g)
        return np.concatenate([dq, ddq, [z[2 * n + 1], s1]])

    def torques(t, z):
        return control(t, z)[0]

    return rhs, torques


def run_continuous(arm, plan, c):
    """Integrate the continuous loop of the model ``arm`` on ``c.plant`` from the checked inputs ``c``.

    Parameters
    ----------
    arm : PassiveLastJointArm
    plan : Plan
    c : checks.Checked

    Returns
    -------
    SimulationResult
    """
    plant, n, g0, K = c.plant, arm.n_joints, plan.g0, plan.K
    desired = desired_flat_function(plan)
    if isinstance(arm, Arm3R) and isinstance(plant, Arm3R):
        rhs, torques = _arm3r_rhs(arm, plant, desired, c.gains, K, c.limit, c.noise)

        def rho_of(t, z):
            return z[6] + g0 * np.sin(z[0] + z[1] + z[2])

        events = stop_events(rho_of, c.rho_min, c.sign0, c.blowup)
    else:
        rhs, torques = _generic_rhs(arm, plant, desired, c.gains, K, g0, c.joint_gains, c.limit, c.noise)

        def rho_of(t, z):
            return z[2 * n] + g0 * np.sin(float(plant.forward_kinematics(z[:n])[2]))

        singular, _, diverged = stop_events(rho_of, c.rho_min, c.sign0, c.blowup)

        def kinematic(t, z):
            return abs(float(arm.singularity_measure(z[:n]))) - KINEMATIC     # where the controller divides
        kinematic.terminal, kinematic.direction = True, -1
        events = [singular, kinematic, diverged]
    z0 = np.concatenate([c.q0, c.dq0, [c.xi0, c.eta0]])
    t, z, status, message, stop_time, nfev = integrate_phases(
        rhs, z0, plan, c.t_out, events, c.rtol, c.atol, c.method or METHOD, c.max_nfev, c.max_step)
    if status == Status.SINGULAR:
        message += f" (|rho| = {abs(float(rho_of(t[-1], z[-1]))):.3g})"
    elif status == Status.ELBOW_SINGULAR and not isinstance(arm, Arm3R):
        status = Status.KINEMATIC_SINGULAR.value
        message = (f"the arm reached a kinematic singularity (singularity measure < {KINEMATIC:g}) at "
                   f"t = {stop_time:.6g} s")
    tau = np.array([_commanded(torques, tk, zk, n - 1) for tk, zk in zip(t, z)], dtype=float).reshape(-1, n - 1)
    extra = {"gains": c.gains}
    if n > 3:
        extra["joint_gains"] = c.joint_gains
    return run_result(arm, plant, plan, t, z, tau, status, message, stop_time, nfev, extra, c.limit)


def _commanded(torques, t, z, size):
    """The commanded torques at an output row; zeros where the controller has no finite value (the stop of a
    diverged run), so that no NaN reaches the result."""
    try:
        tau = np.asarray(torques(t, z), dtype=float)
    except (ZeroDivisionError, OverflowError, ValueError, np.linalg.LinAlgError):
        return np.zeros(size)
    return tau if np.all(np.isfinite(tau)) else np.zeros(size)
