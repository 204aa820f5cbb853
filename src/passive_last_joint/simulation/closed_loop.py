"""Closed-loop tracking of a plan by the linearizing controller with the law (26), section 5.

From the measured joint state, the forward kinematics and (13)-(19) give the actual flat
coordinates, the tracking law (26) gives ``v``, then (21), the feedback (15), the PFL (10)
and the torque map (8) give the torques, and the compensator (17)-(18) is integrated
alongside the arm.  For an :class:`robots.Arm3R` the whole loop is one function generated
from the SymPy expressions (:func:`maps.generated.closed_loop_function`); any other arm runs
the modular loop of :mod:`.generic`.
"""

from __future__ import annotations

import numpy as np

from ..maps.generated import closed_loop_function, open_loop_functions
from ..robots import Arm3R
from ..tracking.law import tracking_gains
from ..util.checks import check_tolerances
from .generic import simulate_tracking_arm
from .integrate import (centre_of_percussion, check_rho_min, check_start, integrate_phases, joint_vector,
                        noise_max_step, output_times, saturate, stop_events, torque_limits)
from .reference import desired_flat_function
from .result import SimulationResult

__all__ = ["simulate_tracking"]


def simulate_tracking(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=(-2, -2, -2, -2),
                      t_eval=None, rtol=1e-9, atol=1e-9, method="DOP853", rho_min=1e-6, blowup=1e6,
                      max_nfev=50_000, plant=None, torque_limit=None, measurement_noise=None):
    """Closed-loop tracking of a plan by the linearizing controller with the law (26).

    Parameters
    ----------
    arm : Arm3R or robots.PassiveLastJointArm
        Its ``K`` and ``g0`` must be the plan's.  An :class:`robots.Arm3R` runs the
        generated closed loop of :mod:`maps.generated`; any other arm (a PPR gantry, a 4R
        arm, ...) the generic loop :func:`simulation.simulate_tracking_arm`, with the
        same arguments and result (``q0``, ``dq0`` and the noise then have the
        arm's number of joints).
    plan : Plan
    q0, dq0 : array_like, shape (3,)
        Initial joint state of the arm (measured); ``dq0`` defaults to rest.
    xi0, eta0 : float
        Initial compensator state.
    poles : 4 numbers
        Eigenvalues of each CP error chain; gains by :func:`tracking.tracking_gains`.
    t_eval : array_like, optional
        Output times (default: 1001 points on [0, T]).
    rtol, atol : float
    method : str
    rho_min : float
        Stop with status ``"singular"`` when |rho| falls below this.
    blowup : float
        Stop with status ``"diverged"`` when a state component exceeds this.
    max_nfev : int
        Stop with status ``"stalled"`` after this many right-hand-side evaluations
        (near a singularity the steps shrink without end).
    plant : Arm3R, optional
        The arm that is actually driven, when it differs from the controller's
        model ``arm`` (model mismatch); defaults to ``arm``.
    torque_limit : float or pair of float, optional
        Actuator limits ``|tau_i| <= limit_i``: the commands are clipped, and
        ``extra`` records ``tau_demanded``, ``saturated`` (N, 2) and
        ``saturated_times`` (output times where a joint saturated).
    measurement_noise : callable, optional
        ``noise(t) -> (6,) array`` added to the measured joint state
        ``(q, dq)`` that the controller sees; the plant is integrated on the
        true state, driven by the torques computed from the noisy reading
        (forward dynamics of ``plant``), and the compensator ``(xi, eta)`` is
        the controller's own state (not measured, no noise).  ``noise`` must
        be a deterministic function of ``t`` (the solver evaluates it at
        trial times, rejects steps and repeats them); use a band-limited or
        piecewise-constant (zero-order-hold) signal such as
        :class:`simulation.SensorNoise`.  When the callable has an attribute
        ``period`` (its hold time), the solver's step is capped at it, so
        that no sample of the sequence is stepped over.  The outputs ``q``,
        ``dq``, ``cp``, ``cp_error`` and ``rho`` are of the true state (the
        singularity event too: rho of the true theta, in zero gravity the
        controller's own ``xi``); ``tau`` are the torques commanded from the
        noisy readings at the output times.  ``None`` (default) is the
        noise-free loop, bit for bit.

    Returns
    -------
    SimulationResult
    """
    if not isinstance(arm, Arm3R):
        return simulate_tracking_arm(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, poles=poles, t_eval=t_eval, rtol=rtol,
                                     atol=atol, method=method, rho_min=rho_min, blowup=blowup, max_nfev=max_nfev,
                                     plant=plant, torque_limit=torque_limit, measurement_noise=measurement_noise)
    check_tolerances(rtol, atol)
    arm.check_plan(plan)
    t_out = output_times(plan, t_eval)
    q0 = joint_vector("q0", q0, 3)
    dq0 = joint_vector("dq0", (0.0, 0.0, 0.0) if dq0 is None else dq0, 3)
    xi0, eta0 = (float(joint_vector(n, [v], 1)[0]) for n, v in (("xi0", xi0), ("eta0", eta0)))
    check_rho_min(rho_min)
    gains = tracking_gains(poles)
    K, g0 = plan.K, plan.g0
    plant = arm if plant is None else plant
    # The whole loop -- measured state -> (13)-(19) -> (26) -> (21) -> (15) -> (10) -> (8) ->
    # plant forward dynamics -- is one function generated from the SymPy expressions.
    loop = closed_loop_function()
    desired = desired_flat_function(plan)
    fixed = (*gains.tolist(), K, *arm.lengths, *arm.masses, arm.g0, *plant.lengths, *plant.masses, plant.g0)

    limit = torque_limits(torque_limit, 2)
    _, _, forward = open_loop_functions()
    plant_params = (*plant.lengths, *plant.masses, plant.g0)
    noise = measurement_noise
    max_step = noise_max_step(noise, 6)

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

    def rho_of(t, z):
        return z[6] + g0 * np.sin(z[0] + z[1] + z[2])

    z0 = np.concatenate([q0, dq0, [xi0, eta0]])
    rho0 = rho_of(0.0, z0)
    check_start(rho0, rho_min)
    events = stop_events(rho_of, rho_min, np.sign(rho0), blowup)
    t, z, status, message, t_stop, nfev = integrate_phases(
        rhs, z0, plan, t_out, events, rtol, atol, method, max_nfev, max_step)
    if status == "singular":
        message += f" (|rho| = {abs(rho_of(t[-1], z[-1])):.3g})"
    tau = np.array([torques(tk, zk) for tk, zk in zip(t, z)]).reshape(-1, 2)
    extra = {"gains": gains}
    tau = saturate(t, tau, limit, extra)
    q = z[:, :3]
    cp = centre_of_percussion(arm, q)
    desired = plan.flat(np.clip(t, 0, plan.T), 0)[:, 0]
    return SimulationResult(
        t=t, q=q, dq=z[:, 3:6], xi=z[:, 6], eta=z[:, 7], rho=rho_of(t, z.T), tau=tau, cp=cp,
        cp_error=desired - cp, status=status, message=message, t_stop=t_stop, nfev=nfev, extra=extra)
