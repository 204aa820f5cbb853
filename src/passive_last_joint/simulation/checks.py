"""The input checks of every simulation: each raises a one-line ``ValueError`` naming the argument.

Joint vectors, output times, the run settings (tolerances, ``rho_min``, ``blowup``, ``max_nfev``),
the start (|rho(0)| and the elbow), the measurement noise and the control rate of a sampled
controller.  The engines of :func:`simulation.simulate_tracking` all call these, so the same
bad input gets the same message on every engine.
"""

from __future__ import annotations

import math

import numpy as np

from ..robots import Arm3R, PassiveLastJointArm
from ..util.checks import check_tolerances, count, positive, vector
from .defaults import ELBOW, MAX_CONTROL_PERIODS, MIN_CONTROL_PERIODS

__all__ = ["joint_vector", "output_times", "check_rho_min", "check_settings", "check_start", "check_elbow_start",
           "noise_max_step", "check_control_rate", "sample_times", "check_plant"]


def joint_vector(name, value, n):
    """A finite float array of shape (n,) (a joint state), or a one-line ValueError naming it."""
    return vector(name, value, n, f"values (shape ({n},))")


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


def check_start(rho0, rho_min, run=None):
    """Refuse a start where the controller is singular: ``|rho(0)| < rho_min`` (``run``: its index in a batch)."""
    if not abs(rho0) >= rho_min:
        where = "" if run is None else f"run {run}: "
        raise ValueError(f"{where}xi0 gives rho = xi0 + g0 sin(theta0) = {rho0:.3g} at t = 0: the controller is "
                         "singular there; choose xi0 with |rho| > rho_min")


def check_elbow_start(measure, what="sin q2", run=None):
    """Refuse a start on the arm's singularity (``measure`` = sin q2 for the 3R arm, det Jt for any arm)."""
    if not abs(measure) >= ELBOW:
        where = "" if run is None else f"run {run}: "
        raise ValueError(f"{where}q0 starts at the arm's singularity ({what} = {measure:.3g}): the controller "
                         "divides by it there; start away from it")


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


def sample_times(T, rate):
    """The sampling instants ``k / rate`` in ``[0, T)``, then ``T`` itself."""
    n = int(math.floor(T * rate * (1 + 1e-12)))
    t = np.arange(n + 1) / rate
    t = t[t < T * (1 - 1e-12)]
    return np.append(t, T)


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
