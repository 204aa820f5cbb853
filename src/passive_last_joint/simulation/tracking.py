"""Closed-loop tracking of a plan (section 5): the one entry point, :func:`simulate_tracking`.

A loop is the controller (:mod:`.controller`: for an :class:`robots.Arm3R` the one generated
function), a plant and a clock:

- the plant, ``engine=``: ``"scipy"`` (``solve_ivp`` on any :class:`robots.PassiveLastJointArm`;
  for an ``Arm3R`` the generated closed loop is its fast path), ``"numba"`` (the compiled kernel of
  :mod:`.batch_kernel`, one run; ``Arm3R``), ``"mujoco"`` (MuJoCo, registered by
  :mod:`engines.digital`);
- the clock: continuous (``control_rate=None``, :mod:`.continuous`) or sample-and-hold at
  ``control_rate`` (:mod:`.sampled`; MuJoCo's only clock).

Every input is checked here, before an engine is chosen, so the same bad input gets the same
one-line message on every engine; the outputs (:mod:`.truth`) are the plant's.
"""

from __future__ import annotations

import math

import numpy as np

from ..robots import Arm3R, PassiveLastJointArm
from ..tracking.law import joint_gains as pd_gains
from ..tracking.law import tracking_gains
from ..util.checks import finite, number, one_of
from . import defaults as D
from .checks import (check_control_rate, check_elbow_start, check_plant, check_settings, check_start,
                     joint_vector, noise_max_step, output_times)
from .batch import simulate_tracking_batch
from .continuous import run_continuous
from .result import SimulationResult
from .sampled import HeldODEPlant, run_sampled
from .saturation import saturate, torque_limits
from .truth import outputs, planned_outputs

__all__ = ["ENGINES", "register_engine", "simulate_tracking", "simulate_tracking_arm", "tracking_result"]

#: The plants a loop can run on.
ENGINES = ("scipy", "numba", "mujoco")
#: Sampled plants provided by layers above this one (``"mujoco"``, by :mod:`engines.digital`).
_REGISTERED = {}


def register_engine(name, make_plant, default_step):
    """Register a sampled plant: ``make_plant(plant, period, timestep)`` -> an object of :mod:`.sampled`'s kind."""
    one_of("engine", name, ENGINES)
    _REGISTERED[name] = (make_plant, default_step)


def tracking_result(arm, plant, plan, t, z, tau, status, message, stop_time, nfev, extra, n):
    """A :class:`SimulationResult` from the joint and compensator rows ``z`` (N, 2 n + 2) of a closed loop."""
    q, dq, xi, eta = z[:, :n], z[:, n:2 * n], z[:, 2 * n], z[:, 2 * n + 1]
    theta = q.sum(axis=1) if isinstance(plant, Arm3R) else np.asarray(plant.forward_kinematics(q)[2])
    rho = xi + plan.g0 * np.sin(theta)
    out = outputs(arm, plant, q, planned_outputs(plan, t))
    return SimulationResult(t=t, status=status, q=q, dq=dq, xi=xi, eta=eta, rho=rho, tau=tau,
                            min_abs_rho=float(np.abs(rho).min()), stop_time=float(stop_time), message=message,
                            nfev=int(nfev), extra=extra, **out)


def simulate_tracking(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=D.POLES, plant=None, engine="scipy",
                      control_rate=None, torque_limit=None, measurement_noise=None, t_eval=None, rtol=D.RTOL,
                      atol=D.ATOL, method=None, rho_min=D.RHO_MIN, blowup=D.BLOWUP, max_nfev=D.MAX_NFEV,
                      joint_poles=D.JOINT_POLES, timestep=None):
    """Closed-loop tracking of a plan by the linearizing controller with the law (26).

    Parameters
    ----------
    arm : PassiveLastJointArm
        The controller's model (an :class:`robots.Arm3R`, a :class:`robots.PlanarChain`, ...); its
        ``K`` and ``g0`` must be the plan's.
    plan : Plan
    q0, dq0 : array_like, shape (n,)
        Initial (measured) joint state of the plant; ``dq0`` defaults to rest.
    xi0, eta0 : float
        Initial compensator state.
    poles : 4 numbers
        Eigenvalues of each CP error chain; gains by :func:`tracking.tracking_gains`.
    plant : PassiveLastJointArm, optional
        The arm actually driven, of the model's kind (model mismatch); defaults to ``arm``.
    engine : ``"scipy"``, ``"numba"`` or ``"mujoco"``
        The plant's integrator: ``solve_ivp`` (any arm), the compiled Dormand-Prince 5(4) kernel
        (an ``Arm3R``; the RK45 pair, step for step as ``solve_ivp(method="RK45")``), or MuJoCo
        (needs ``control_rate``; ``import passive_last_joint.engines`` registers it).
    control_rate : float, optional
        Sample the controller at this rate (Hz) and hold its torques (a digital controller);
        ``None``: the continuous loop.  Between :data:`defaults.MIN_CONTROL_PERIODS` and
        :data:`defaults.MAX_CONTROL_PERIODS` periods over the plan.
    torque_limit : float or n - 1 floats, optional
        Actuator limits: the commands are clipped; ``extra`` records ``tau_demanded``,
        ``saturated`` and ``saturated_times`` (scipy and MuJoCo).
    measurement_noise : callable, optional
        ``noise(t) -> (2 n,)`` added to the measured ``(q, dq)`` that the controller sees; the plant
        moves on its true state.  Deterministic in ``t`` (the solver evaluates it at trial times);
        an attribute ``period`` caps the continuous solver's step, an attribute ``T`` (its horizon)
        must cover the plan.  The numba engine takes a :class:`simulation.SensorNoise` with
        ``hold="spline"``.
    t_eval : array_like, optional
        Output times of the continuous clock (default :data:`defaults.OUTPUT_POINTS` on [0, T]);
        the sampled clock reports at its sampling instants.
    rtol, atol : float
        Integrator tolerances (scipy, numba; the sampled scipy plant per period).
    method : str, optional
        ``solve_ivp`` method (default :data:`defaults.METHOD`); the numba engine is ``"RK45"`` only.
    rho_min, blowup, max_nfev :
        Stop with ``"singular"`` when |rho| < ``rho_min``, ``"diverged"`` when a state component
        exceeds ``blowup`` (or is not finite), ``"stalled"`` after ``max_nfev`` evaluations.
    joint_poles : 2 numbers
        Eigenvalues of each redundant joint's error (arms with more than 3 joints).
    timestep : float, optional
        MuJoCo's largest engine step (default :data:`engines.TIMESTEP`); other engines refuse it.

    Returns
    -------
    SimulationResult
        ``cp``, ``cp_error`` and ``pose_error`` of the plant, ``cp_model`` of the controller's model.
    """
    one_of("engine", engine, ENGINES)
    plant = check_plant(arm, plant)
    rtol, atol, rho_min, blowup, max_nfev = check_settings(rtol, atol, rho_min, blowup, max_nfev)
    arm.check_plan(plan)
    n = arm.n_joints
    q0 = joint_vector("q0", q0, n)
    dq0 = np.zeros(n) if dq0 is None else joint_vector("dq0", dq0, n)
    xi0, eta0 = (float(finite(name, number(name, v))) for name, v in (("xi0", xi0), ("eta0", eta0)))
    gains = tracking_gains(poles)
    kd, kp = pd_gains(joint_poles) if n > 3 else (0.0, 0.0)
    limit = torque_limits(torque_limit, n - 1)
    max_step = noise_max_step(measurement_noise, 2 * n, plan.T)
    rate = None if control_rate is None else check_control_rate(control_rate, plan.T)
    if method is not None:
        one_of("method", method, ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"))
    theta0 = float(q0.sum()) if isinstance(arm, Arm3R) else float(arm.forward_kinematics(q0)[2])
    rho0 = xi0 + plan.g0 * math.sin(theta0)
    check_start(rho0, rho_min)
    check_elbow_start(math.sin(q0[1]) if isinstance(arm, Arm3R) else float(arm.singularity_measure(q0)),
                      "sin q2" if isinstance(arm, Arm3R) else "det Jt")
    if engine != "mujoco" and timestep is not None:
        raise ValueError(f"timestep is MuJoCo's engine step; engine={engine!r} does not take it")
    if engine == "numba":
        if not isinstance(arm, Arm3R):
            raise ValueError(f"engine='numba' runs the generated loop of an Arm3R, got {type(arm).__name__}: "
                             "use engine='scipy'")
        if method not in (None, D.KERNEL_METHOD):
            raise ValueError(f"method: engine='numba' integrates the RK45 pair only, got {method!r}")
        if rate is not None:
            raise ValueError("control_rate: the numba kernel runs the continuous loop only; use engine='scipy' "
                             "or 'mujoco' for a sampled controller")
        noise = None if measurement_noise is None else [measurement_noise]
        batch = simulate_tracking_batch(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, poles=poles, plants=[plant],
                                        t_eval=output_times(plan, t_eval, D.OUTPUT_POINTS), rtol=rtol, atol=atol,
                                        torque_limit=torque_limit, rho_min=rho_min, blowup=blowup,
                                        max_nfev=max_nfev, measurement_noise=noise, engine="numba")
        return batch.run(0)
    extra = {"gains": gains}
    if n > 3:
        extra["joint_gains"] = (kd, kp)
    sign0 = math.copysign(1.0, rho0)
    if engine == "mujoco" or rate is not None:
        if engine == "mujoco":
            if "mujoco" not in _REGISTERED:
                raise ValueError("engine='mujoco' is provided by passive_last_joint.engines: import it first")
            if rate is None:
                raise ValueError("control_rate: engine='mujoco' runs a sampled controller; give control_rate (Hz)")
            make, default_step = _REGISTERED["mujoco"]
            stepped = make(plant, 1.0 / rate, default_step if timestep is None else timestep)
        else:
            stepped = HeldODEPlant(plant, rtol, atol, method or D.METHOD, blowup, max_nfev)
        t, z, status, message, stop_time = run_sampled(
            arm, stepped, plan, q0, dq0, xi0, eta0, rate=rate, gains=gains, joint_gains=(kd, kp), limit=limit,
            noise=measurement_noise, rho_min=rho_min, blowup=blowup, sign0=sign0)
        extra.update(control_rate=rate, **getattr(stepped, "info", {}))
        tau = saturate(t, z[:, 2 * n + 2:], limit, extra)
        return tracking_result(arm, plant, plan, t, z, tau, status, message, stop_time, len(z), extra, n)
    t_out = output_times(plan, t_eval, D.OUTPUT_POINTS)
    z0 = np.concatenate([q0, dq0, [xi0, eta0]])
    t, z, tau, status, message, stop_time, nfev = run_continuous(
        arm, plant, plan, z0, t_out, gains=gains, joint_gains=(kd, kp), limit=limit, noise=measurement_noise,
        max_step=max_step, rtol=rtol, atol=atol, method=method or D.METHOD, rho_min=rho_min, blowup=blowup,
        max_nfev=max_nfev, sign0=sign0)
    tau = saturate(t, tau, limit, extra)
    if n > 3:
        extra["joint_error"] = arm.redundant_reference(t)[0] - z[:, :n - 3]
    return tracking_result(arm, plant, plan, t, z, tau, status, message, stop_time, nfev, extra, n)


def simulate_tracking_arm(arm, plan, q0, dq0=None, **options):
    """:func:`simulate_tracking` (kept for callers that named the generic loop; every arm runs there)."""
    return simulate_tracking(arm, plan, q0, dq0, **options)
