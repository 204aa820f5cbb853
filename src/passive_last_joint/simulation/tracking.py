"""Closed-loop tracking of a plan (section 5): the one entry point, :func:`simulate_tracking`.

A loop is the controller (:mod:`.controller`: for an :class:`robots.Arm3R` the one generated
function), a plant and a clock:

- the plant, ``engine=``: ``"scipy"`` (``solve_ivp`` on any :class:`robots.PassiveLastJointArm`;
  for an ``Arm3R`` the generated closed loop is its fast path), ``"numba"`` (the compiled kernel of
  :mod:`.batch_kernel`, one run; ``Arm3R``), ``"mujoco"`` (MuJoCo, registered by
  :mod:`engines.digital`);
- the clock: continuous (``control_rate=None``, :mod:`.continuous`) or sample-and-hold at
  ``control_rate`` (:mod:`.sampled`; MuJoCo's only clock).

Every input is checked first, at once (:func:`checks.check_inputs`), before an engine is chosen,
so the same bad input gets the same one-line message on every engine; then one loop runs and
returns the plant's outputs (:mod:`.truth`).  ``arm`` and ``plan`` go only downwards from here.
"""

from __future__ import annotations

from . import defaults as D
from .batch import run_kernel
from .checks import ENGINES, check_inputs
from .continuous import run_continuous
from .sampled import REGISTERED, register_engine, run_sampled

__all__ = ["ENGINES", "register_engine", "simulate_tracking", "simulate_tracking_arm"]


def simulate_tracking(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=D.POLES, plant=None, engine="scipy",
                      control_rate=None, torque_limit=None, measurement_noise=None, t_eval=None, rtol=D.RTOL,
                      atol=D.ATOL, method=None, rho_min=D.RHO_MIN, blowup=D.BLOWUP, max_nfev=D.MAX_NFEV,
                      joint_poles=D.JOINT_POLES, timestep=None, delay=0.0, torque_response=1.0,
                      torque_disturbance=None):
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
    delay : float, optional
        The controller reads the state ``delay`` s late (a whole number of periods on the sampled loop).
    torque_response : float, optional
        The actuators apply ``torque_response`` times the (clipped) commanded torques.
    torque_disturbance : TorqueDisturbance, optional
        Added to the applied torques (bias, held noise, pulses; :mod:`simulation.effects`).
        The effects run on the sampled loop (scipy, MuJoCo) and on the numba kernel.

    Returns
    -------
    SimulationResult
        ``cp``, ``cp_error`` and ``pose_error`` of the plant, ``cp_model`` of the controller's model.
    """
    c = check_inputs(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, poles=poles, plant=plant, engine=engine,
                     control_rate=control_rate, torque_limit=torque_limit, measurement_noise=measurement_noise,
                     t_eval=t_eval, rtol=rtol, atol=atol, method=method, rho_min=rho_min, blowup=blowup,
                     max_nfev=max_nfev, joint_poles=joint_poles, timestep=timestep, registered=tuple(REGISTERED),
                     delay=delay, torque_response=torque_response, torque_disturbance=torque_disturbance)
    if engine == "numba":
        return run_kernel(arm, plan, c)
    if c.rate is not None:
        return run_sampled(arm, plan, c)
    return run_continuous(arm, plan, c)


def simulate_tracking_arm(arm, plan, q0, dq0=None, **options):
    """:func:`simulate_tracking` (kept for callers that named the generic loop; every arm runs there)."""
    return simulate_tracking(arm, plan, q0, dq0, **options)
