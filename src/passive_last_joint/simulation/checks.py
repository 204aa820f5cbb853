"""The input checks of every simulation: each raises a one-line ``ValueError`` naming the argument.

:func:`check_inputs` checks every input of :func:`simulation.simulate_tracking` at once, before
any engine runs, and returns them as :class:`Checked`, which the loops read: the same bad input
gets the same message on every engine.  In its order: the values (the plant's kind, the run
settings: tolerances, ``rho_min``, ``blowup``, ``max_nfev``; the compensator's start, the gains,
actuator limits, the measurement noise, the control rate of a sampled controller, the output
times, the effects of :mod:`.effects`), then what the chosen engine cannot run, and last what evaluates the arm: the plan's ``K``
and ``g0`` and the start (:func:`check_start_state`: the joint vectors, |rho(0)| and the arm's
singularity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..robots import Arm3R, PassiveLastJointArm
from ..tracking.law import joint_gains as pd_gains
from ..tracking.law import tracking_gains
from ..util.checks import check_tolerances, count, finite, number, one_of, positive, vector
from .defaults import ELBOW, KERNEL_METHOD, MAX_CONTROL_PERIODS, MIN_CONTROL_PERIODS, OUTPUT_POINTS
from .effects import NO_EFFECTS, Effects, check_effects
from .noise import SensorNoise

__all__ = ["Checked", "check_inputs", "check_start_state", "joint_vector", "joint_vectors", "output_times",
           "check_rho_min", "check_settings", "torque_limits", "noise_max_step", "check_control_rate", "check_plant",
           "ENGINES", "METHODS", "SPLINE_NOISE_ONLY"]

#: The plants a loop can run on.
ENGINES = ("scipy", "numba", "mujoco")
#: The compiled kernel's measurement noise: what else it refuses.
SPLINE_NOISE_ONLY = ("measurement_noise must hold SensorNoise(..., hold='spline') only (a zero-order hold needs a "
                     "capped step: use simulate_tracking)")
#: The ``solve_ivp`` methods a scipy run takes.
METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class Checked:
    """The inputs of one closed loop, checked by :func:`check_inputs`: what every loop reads."""

    engine: str
    plant: PassiveLastJointArm      # the arm driven (the model without mismatch)
    q0: np.ndarray
    dq0: np.ndarray
    xi0: float
    eta0: float
    gains: np.ndarray               # [f3, f2, f1, f0] of (26)
    joint_gains: tuple              # (k_d, k_p) of the redundant joints, (0, 0) for n = 3
    limit: np.ndarray | None        # actuator limits (n - 1,)
    noise: object                   # measurement_noise
    max_step: float                 # the noise's hold period, else inf
    rate: float | None              # control_rate (Hz) of a sampled controller
    t_out: np.ndarray               # output times of the continuous clock
    sign0: float                    # the sign of rho(0)
    method: str | None
    rtol: float
    atol: float
    rho_min: float
    blowup: float
    max_nfev: int
    timestep: float | None          # MuJoCo's engine step
    effects: Effects = NO_EFFECTS   # delay, torque response, torque disturbance (:mod:`.effects`)


def joint_vector(name, value, n):
    """A finite float array of shape (n,) (a joint state), or a one-line ValueError naming it."""
    return joint_vectors(n, (name, value))[0]


def joint_vectors(n, *named):
    """:func:`joint_vector` of each ``(name, value)`` pair, in one call."""
    return [vector(name, value, n, f"values (shape ({n},))") for name, value in named]


def output_times(plan, t_eval, n_default):
    """Checked output times in [0, T] (default ``n_default`` uniform ones)."""
    if t_eval is None:
        return np.linspace(0.0, plan.T, n_default)
    try:
        t = np.asarray(t_eval, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("t_eval must be a non-empty 1-D array of finite times") from None
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("t_eval must be a non-empty 1-D array of finite times")
    if np.any(np.diff(t) <= 0) or t[0] < 0 or t[-1] > plan.T * (1 + 1e-12):
        raise ValueError(f"t_eval must be increasing and lie in [0, T] = [0, {plan.T:g}] s")
    return t


def check_rho_min(rho_min):
    """``rho_min`` finite and > 0, or a one-line ValueError."""
    return positive("rho_min", rho_min, "m/s^2")


def check_settings(rtol, atol, rho_min, blowup, max_nfev):
    """The run settings as ``(rtol, atol, rho_min, blowup, max_nfev)``: positive finite numbers, a whole budget.

    ``blowup`` 0, negative or NaN would switch divergence detection off; ``max_nfev`` must be a
    whole number (``inf`` would never stop a run).
    """
    check_tolerances(rtol, atol)
    return (float(rtol), float(atol), check_rho_min(rho_min), positive("blowup", blowup),
            count("max_nfev", max_nfev))


def check_start_state(arm, plan, q0, dq0, xi0, rho_min, run=None):
    """The start ``(q0, dq0)`` as joint vectors (``dq0`` None: rest) and the sign of rho(0), or one line.

    Refuses a start where the controller is singular: ``|rho(0)| < rho_min`` (rho = xi0 + g0
    sin(theta0)), or the arm's singularity (sin q2 for the 3R arm, the arm's
    :meth:`~robots.PassiveLastJointArm.singularity_measure` for any other, from its one
    :meth:`~robots.PassiveLastJointArm.dynamics_terms` at the start); ``run``: the start's index in a batch.
    """
    n = arm.n_joints
    q0, dq0 = joint_vectors(n, ("q0", q0), ("dq0", np.zeros(n) if dq0 is None else dq0))
    where = "" if run is None else f"run {run}: "
    arm3r = isinstance(arm, Arm3R)
    terms = None if arm3r else arm.dynamics_terms(q0, dq0)     # the arm evaluated once, at the checked start
    theta0 = float(q0.sum()) if arm3r else float(terms[3][2])
    rho0 = xi0 + plan.g0 * math.sin(theta0)
    if not abs(rho0) >= rho_min:
        raise ValueError(f"{where}xi0 gives rho = xi0 + g0 sin(theta0) = {rho0:.3g} at t = 0: the controller is "
                         "singular there; choose xi0 with |rho| > rho_min")
    measure, what = (math.sin(q0[1]), "sin q2") if arm3r else (terms[6], "det Jt")
    if not abs(measure) >= ELBOW:
        raise ValueError(f"{where}q0 starts at the arm's singularity ({what} = {measure:.3g}): the controller "
                         "divides by it there; start away from it")
    return q0, dq0, math.copysign(1.0, rho0)


def torque_limits(torque_limit, n_active):
    """``None``, or the per-joint actuator limits as an array of shape ``(n_active,)``, positive and finite."""
    if torque_limit is None:
        return None
    try:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n_active,)).copy()
    except (TypeError, ValueError):
        limit = np.full(n_active, np.nan)
    if not np.all(np.isfinite(limit) & (limit > 0)):
        raise ValueError(f"torque_limit must be positive and finite (one value or one per active joint), "
                         f"got {torque_limit!r}")
    return limit


def noise_max_step(noise, size, T=None):
    """Check a ``measurement_noise`` callable (``noise(t) -> (size,)``); the solver's step cap.

    A noise with a horizon ``noise.T`` shorter than the plan's ``T`` is refused.  Returns its
    ``period`` (a zero-order-hold time) when it has one, else ``inf``.
    """
    if noise is None:
        return np.inf
    if not callable(noise):
        raise ValueError(f"measurement_noise must be a callable noise(t) -> ({size},) array, got {type(noise).__name__}")
    shape = np.asarray(noise(0.0), dtype=float).shape
    if shape != (size,):
        raise ValueError(f"measurement_noise(t) must return shape ({size},) (noise on q and dq), got {shape}")
    horizon = getattr(noise, "T", None)
    if T is not None and horizon is not None and not horizon >= T * (1 - 1e-12):
        raise ValueError(f"measurement_noise covers [0, {horizon:g}] s only, shorter than the plan's T = {T:g} s")
    period = getattr(noise, "period", None)
    if period is None:
        return np.inf
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"measurement_noise.period must be finite and > 0, got {period!r}")
    return float(period)


def check_control_rate(control_rate, T):
    """``control_rate`` (Hz) as a float: a finite number > 0 giving between :data:`defaults.MIN_CONTROL_PERIODS`
    and :data:`defaults.MAX_CONTROL_PERIODS` periods over ``T`` (checked before anything is allocated)."""
    rate = positive("control_rate", control_rate, "Hz")
    periods = rate * T
    if periods < MIN_CONTROL_PERIODS:
        raise ValueError(f"control_rate = {rate:g} Hz gives {periods:.3g} control periods over the plan's "
                         f"T = {T:g} s; need at least {MIN_CONTROL_PERIODS} (control_rate >= {MIN_CONTROL_PERIODS / T:g} Hz)")
    if periods > MAX_CONTROL_PERIODS:
        raise ValueError(f"control_rate = {rate:g} Hz gives {periods:.3g} control periods over the plan's T = {T:g} s;"
                         f" at most {MAX_CONTROL_PERIODS:g} (control_rate <= {MAX_CONTROL_PERIODS / T:g} Hz)")
    return rate


def check_plant(arm, plant, name="plant"):
    """``plant`` (default ``arm``): a :class:`robots.PassiveLastJointArm` of the model's kind, or one line."""
    if not isinstance(arm, PassiveLastJointArm):
        raise ValueError(f"arm must be a PassiveLastJointArm (e.g. Arm3R or PlanarChain), got {type(arm).__name__}")
    if plant is None:
        return arm
    if not isinstance(plant, PassiveLastJointArm) or plant.n_joints != arm.n_joints:
        raise ValueError(f"{name} must be a PassiveLastJointArm with the model's {arm.n_joints} joints, "
                         f"got {type(plant).__name__}")
    if isinstance(arm, Arm3R) != isinstance(plant, Arm3R) or type(plant).__name__ != type(arm).__name__:
        raise ValueError(f"{name} must be of the model's kind ({type(arm).__name__}), got {type(plant).__name__}")
    if not isinstance(arm, Arm3R) and getattr(plant, "joints", None) != getattr(arm, "joints", None):
        raise ValueError(f"{name} must have the model's joints {arm.joints!r}, got {plant.joints!r}")
    return plant


def _check_engine(arm, engine, method, control_rate, timestep, noise, registered, effects=NO_EFFECTS):
    """The refusals of one engine: what it cannot run, once every value is checked."""
    if engine == "scipy" and control_rate is None and not effects.none:
        which = ("delay" if effects.delay else "torque_response" if effects.response != 1.0 else "torque_disturbance")
        raise ValueError(f"{which}: the continuous scipy loop runs without effects; give control_rate (the sampled "
                         "loop) or use engine='numba'")
    if method is not None:
        one_of("method", method, METHODS)
    if engine != "mujoco" and timestep is not None:
        raise ValueError(f"timestep is MuJoCo's engine step; engine={engine!r} does not take it")
    if engine == "numba":
        if not isinstance(arm, Arm3R):
            raise ValueError(f"engine='numba' runs the generated loop of an Arm3R, got {type(arm).__name__}: "
                             "use engine='scipy'")
        if method not in (None, KERNEL_METHOD):
            raise ValueError(f"method: engine='numba' integrates the RK45 pair only, got {method!r}")
        if control_rate is not None:
            raise ValueError("control_rate: the numba kernel runs the continuous loop only; use engine='scipy' "
                             "or 'mujoco' for a sampled controller")
        if noise is not None and not (isinstance(noise, SensorNoise) and noise.hold == "spline"):
            raise ValueError(SPLINE_NOISE_ONLY)
    if engine == "mujoco":
        if "mujoco" not in registered:
            raise ValueError("engine='mujoco' is provided by passive_last_joint.engines: import it first")
        if control_rate is None:
            raise ValueError("control_rate: engine='mujoco' runs a sampled controller; give control_rate (Hz)")


def check_inputs(arm, plan, q0, dq0, *, xi0, eta0, poles, plant, engine, control_rate, torque_limit,
                 measurement_noise, t_eval, rtol, atol, method, rho_min, blowup, max_nfev, joint_poles, timestep,
                 registered=(), delay=0.0, torque_response=1.0, torque_disturbance=None):
    """Every input of :func:`simulation.simulate_tracking` (its parameters), checked before any engine runs.

    ``registered``: the engines provided from above (``"mujoco"``).  The values come first (the
    same line on every engine), then what the chosen engine cannot run, and last what evaluates the
    arm: the plan's ``K`` and ``g0``, the start (:func:`check_start_state`).

    Returns
    -------
    Checked
    """
    one_of("engine", engine, ENGINES)
    plant = check_plant(arm, plant)
    rtol, atol, rho_min, blowup, max_nfev = check_settings(rtol, atol, rho_min, blowup, max_nfev)
    n = arm.n_joints
    xi0, eta0 = (float(finite(name, number(name, v))) for name, v in (("xi0", xi0), ("eta0", eta0)))
    gains = tracking_gains(poles)
    kd, kp = pd_gains(joint_poles) if n > 3 else (0.0, 0.0)
    limit = torque_limits(torque_limit, n - 1)
    max_step = noise_max_step(measurement_noise, 2 * n, plan.T)
    rate = None if control_rate is None else check_control_rate(control_rate, plan.T)
    t_out = output_times(plan, t_eval, OUTPUT_POINTS)
    effects = check_effects(delay, torque_response, torque_disturbance, plan.T, n - 1, rate)
    _check_engine(arm, engine, method, control_rate, timestep, measurement_noise, registered, effects)
    arm.check_plan(plan)
    q0, dq0, sign0 = check_start_state(arm, plan, q0, dq0, xi0, rho_min)
    return Checked(engine=engine, plant=plant, q0=q0, dq0=dq0, xi0=xi0, eta0=eta0, gains=gains, joint_gains=(kd, kp),
                   limit=limit, noise=measurement_noise, max_step=max_step, rate=rate, t_out=t_out, sign0=sign0,
                   method=method, rtol=rtol, atol=atol, rho_min=rho_min, blowup=blowup, max_nfev=max_nfev,
                   timestep=timestep, effects=effects)
