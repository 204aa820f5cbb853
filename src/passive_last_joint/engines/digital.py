"""The linearizing controller (15)-(26) as a digital controller driving MuJoCo.

At the instants ``t_k = k / control_rate`` the controller reads the engine's joint state
(``qpos``, ``qvel``, plus the measurement noise), evaluates the generated closed-loop function
of :mod:`maps.generated` (forward kinematics, (13)-(19), (26), (21), (15), (10), (8)) with its
own compensator state ``(xi, eta)``, and holds the torques until the next sample (zero-order
hold) while MuJoCo steps the plant, ``mj_step(model, data, nstep)`` in one call per period.  The
compensator (17)-(18), ``xi' = eta``, ``eta' = sigma1``, is integrated exactly over the period
with ``sigma1`` held as well: ``xi += h eta + h^2 sigma1 / 2``, ``eta += h sigma1``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..maps.generated import controller_function
from ..simulation import SimulationResult
from ..simulation.integrate import (centre_of_percussion, check_rho_min, check_start, joint_vector, noise_max_step,
                                    saturate, torque_limits)
from ..simulation.reference import desired_flat_function
from ..tracking.law import tracking_gains
from ..util.checks import finite, positive
from .model import TIMESTEP, check_arm3r, engine_warnings, mujoco_model, substeps, unstable

__all__ = ["MIN_PERIODS", "check_control_rate", "simulate_tracking_mujoco"]

#: The fewest control periods a plan may last (a lower ``control_rate`` is refused).
MIN_PERIODS = 10


def check_control_rate(control_rate, T):
    """``control_rate`` (Hz) as a float: finite, > 0 and at least :data:`MIN_PERIODS` periods over ``T``."""
    rate = positive("control_rate", control_rate, "Hz")
    if rate * T < MIN_PERIODS:
        raise ValueError(f"control_rate = {rate:g} Hz gives {rate * T:.3g} control periods over the plan's "
                         f"T = {T:g} s; need at least {MIN_PERIODS} (control_rate >= {MIN_PERIODS / T:g} Hz)")
    return rate


def sample_times(T, rate):
    """The sampling instants ``k / rate`` in ``[0, T)``, then ``T`` itself."""
    n = int(math.floor(T * rate * (1 + 1e-12)))
    t = np.arange(n + 1) / rate
    t = t[t < T * (1 - 1e-12)]
    return np.append(t, T)


def simulate_tracking_mujoco(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=(-2, -2, -2, -2), control_rate,
                             plant=None, torque_limit=None, measurement_noise=None, timestep=TIMESTEP,
                             rho_min=1e-6, blowup=1e6):
    """Track ``plan`` on MuJoCo with the linearizing controller sampled at ``control_rate``.

    Parameters
    ----------
    arm : Arm3R
        The controller's model; its ``K`` and ``g0`` must be the plan's.
    plan : Plan
    q0, dq0 : array_like, shape (3,)
        Initial joint state of the plant; ``dq0`` defaults to rest.
    xi0, eta0 : float
        Initial compensator state.
    poles : 4 numbers
        Eigenvalues of each CP error chain (gains by :func:`tracking.tracking_gains`).
    control_rate : float
        Sample rate of the controller (Hz), at least :data:`MIN_PERIODS` periods over the plan.
    plant : Arm3R, optional
        The arm MuJoCo simulates (model mismatch); defaults to ``arm``.
    torque_limit : float or pair of float, optional
        The commands are clipped; ``extra`` records ``tau_demanded``, ``saturated`` and
        ``saturated_times`` as in :func:`simulation.simulate_tracking`.
    measurement_noise : callable, optional
        ``noise(t) -> (6,)`` added to the ``(q, dq)`` read at each sample.
    timestep : float
        Largest engine step (s); each control period is split into equal steps no longer than it.
    rho_min, blowup : float
        Stop with ``"singular"`` when ``|rho|`` at a sample falls below ``rho_min``, with
        ``"diverged"`` when a state component exceeds ``blowup`` or MuJoCo reports bad accelerations.

    Returns
    -------
    SimulationResult
        At the sampling instants and ``T``: ``q``, ``dq`` of the plant, the controller's ``xi``,
        ``eta``, ``rho = xi + g0 sin(theta)`` of the true ``theta``, the torques ``tau`` held from
        each instant, ``cp`` (the controller's kinematic model, as in ``simulate_tracking``),
        ``cp_error``; ``nfev`` counts the controller evaluations, ``extra`` holds ``gains``,
        ``control_rate``, ``engine_timestep`` and ``substeps``.
    """
    check_arm3r(arm)
    plant = arm if plant is None else check_arm3r(plant, "plant")
    arm.check_plan(plan)
    rate = check_control_rate(control_rate, plan.T)
    q0 = joint_vector("q0", q0, 3)
    dq0 = joint_vector("dq0", (0.0, 0.0, 0.0) if dq0 is None else dq0, 3)
    xi, eta = (float(finite(n, v)) for n, v in (("xi0", xi0), ("eta0", eta0)))
    check_rho_min(rho_min)
    limit = torque_limits(torque_limit, 2)
    noise = measurement_noise
    noise_max_step(noise, 6)
    gains = tracking_gains(poles)
    g0 = plan.g0
    check_start(xi + g0 * math.sin(q0.sum()), rho_min)
    sign0 = math.copysign(1.0, xi + g0 * math.sin(q0.sum()))

    period = 1.0 / rate
    nstep, dt = substeps(period, timestep)
    model = mujoco_model(plant, dt)
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    data.qvel[:] = dq0
    controller = controller_function()
    desired = desired_flat_function(plan)
    fixed = (*gains.tolist(), plan.K, *arm.lengths, *arm.masses, arm.g0)

    times = sample_times(plan.T, rate)
    steps = np.diff(times).tolist()
    n_full = sum(1 for h in steps if abs(h - period) <= 1e-9 * period)    # then at most one shorter period
    steps[:n_full] = [period] * n_full
    times = times.tolist()
    rows = []          # (q1..dq3, xi, eta, tau1, tau2) per sample
    status, message = "completed", "reached the final time"
    t_stop = float(plan.T)
    with engine_warnings():   # no MUJOCO_LOG.TXT in the working folder
        for k, t in enumerate(times):
            state = [*data.qpos.tolist(), *data.qvel.tolist()]
            measured = state if noise is None else (np.asarray(state) + noise(t)).tolist()
            sigma1, tau1, tau2, _ = controller(*measured, xi, eta, *desired(t).tolist(), *fixed)
            rho = xi + g0 * math.sin(state[0] + state[1] + state[2])
            finite_now = all(map(math.isfinite, (tau1, tau2, sigma1)))
            if not finite_now or max(map(abs, state)) > blowup or abs(xi) > blowup or abs(eta) > blowup:
                status, t_stop = "diverged", float(t)
                message = (f"the state or the controller's output exceeded {blowup:.3g} at t = {t:.6g} s: "
                           "the motion diverged")
                if not finite_now:
                    message = f"the controller's output was not finite at t = {t:.6g} s: the motion diverged"
                break
            rows.append((*state, xi, eta, tau1, tau2))
            if sign0 * rho < rho_min:
                status, t_stop = "singular", float(t)
                message = (f"rho = {rho:.3g} at t = {t:.6g} s: |rho| fell below rho_min or rho changed sign since "
                           "the last sample; the linearizing controller is singular there")
                break
            if abs(math.sin(state[1])) < 1e-6:
                status, t_stop = "elbow singular", float(t)
                message = f"the arm reached its elbow singularity (sin q2 = 0) at t = {t:.6g} s"
                break
            if k == len(times) - 1:
                break
            h = steps[k]
            if limit is not None:
                tau1, tau2 = min(max(tau1, -limit[0]), limit[0]), min(max(tau2, -limit[1]), limit[1])
            data.ctrl[0], data.ctrl[1] = tau1, tau2
            if k < n_full:
                mujoco.mj_step(model, data, nstep)
            else:                                  # the last, shorter period up to T
                n_last, model.opt.timestep = substeps(h, timestep)
                mujoco.mj_step(model, data, n_last)
                model.opt.timestep = dt
            if unstable(data):
                status, t_stop = "diverged", float(times[k + 1])
                message = f"MuJoCo found a NaN, Inf or huge state before t = {t_stop:.6g} s: the motion diverged"
                break
            xi, eta = xi + h * eta + 0.5 * h * h * sigma1, eta + h * sigma1

    z = np.array(rows, dtype=float).reshape(-1, 10)
    t = np.array(times[: len(z)])
    extra = {"gains": gains, "control_rate": rate, "engine_timestep": dt, "substeps": nstep}
    tau = saturate(t, z[:, 8:10], limit, extra)
    q = z[:, :3]
    cp = centre_of_percussion(arm, q)
    target = plan.flat(np.clip(t, 0, plan.T), 0)[:, 0]
    return SimulationResult(
        t=t, q=q, dq=z[:, 3:6], xi=z[:, 6], eta=z[:, 7], rho=z[:, 6] + g0 * np.sin(q.sum(axis=1)), tau=tau, cp=cp,
        cp_error=target - cp, status=status, message=message, t_stop=t_stop, nfev=len(z), extra=extra)
