"""Simulation of the full 3R arm (joint-space dynamics of :class:`arm.Arm3R`).

Two drives:

- :func:`simulate_open_loop` replays the nominal torques of a plan;
- :func:`simulate_tracking` closes the loop of section 5: from the measured
  joint state, the forward kinematics and (13)-(19) give the actual flat
  coordinates, the tracking law (26) gives ``v``, then (21), the feedback
  (15), the PFL (10) and the torque map (8) give the torques, and the
  compensator (17)-(18) is integrated alongside the arm.

The closed loop runs as one function generated from the SymPy expressions
(:mod:`fused`); the tests check it against the modular composition of
:mod:`flat` and :mod:`arm`.  Multi-phase plans are integrated phase by phase (the nominal input jumps at
the knots).  A simulation stops with a status, never with NaN, when |rho|
falls below ``rho_min`` (the linearizing controller is singular there), when
the arm reaches its elbow singularity, or when the state blows up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from . import flat as F
from .fused import closed_loop_function, desired_flat_function, nominal_torque_function, open_loop_functions
from .tracking import tracking_gains

__all__ = ["SimulationResult", "simulate_open_loop", "simulate_tracking", "initial_state_on_plan"]


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of a simulation: arrays over the output times ``t`` (shape (N,)).

    Attributes
    ----------
    t, q (N, 3), dq (N, 3), tau (N, 2)
    xi, eta, rho : (N,)
        Compensator state and regularity index (open loop: the plan's ``xi``,
        ``eta`` at ``t``, and rho of the actual theta with them).
    cp : (N, 2)
        Actual centre of percussion.
    cp_error : (N, 2)
        Desired CP minus actual CP.
    status : str
        ``"completed"``, ``"singular"`` (|rho| < rho_min), ``"elbow singular"``,
        ``"diverged"`` or ``"stalled"`` (evaluation budget spent).
    message : str
        What happened, with the time and the value when the run stopped early.
    t_stop : float
        Time when the run ended.
    nfev : int
        Right-hand-side evaluations.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    rho: np.ndarray
    tau: np.ndarray
    cp: np.ndarray
    cp_error: np.ndarray
    status: str
    message: str
    t_stop: float
    nfev: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def ok(self):
        return self.status == "completed"


def _as_vec(name, value, n):
    return F._vector(name, value, n, f"values (shape ({n},))")


def _check_tolerances(rtol, atol):
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v!r}")


def _output_times(plan, t_eval, n_default=1001):
    if t_eval is None:
        return np.linspace(0.0, plan.T, n_default)
    t = np.asarray(t_eval, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise ValueError("t_eval must be a non-empty 1-D array of finite times")
    if np.any(np.diff(t) <= 0) or t[0] < 0 or t[-1] > plan.T * (1 + 1e-12):
        raise ValueError(f"t_eval must be increasing and lie in [0, T] = [0, {plan.T:g}] s")
    return t


def _cp(arm, q):
    x, y, th = arm.forward_kinematics(q)
    return np.stack([x + arm.K * np.cos(th), y + arm.K * np.sin(th)], axis=-1)


def initial_state_on_plan(arm, plan):
    """Joint state ``(q0, dq0)`` and compensator ``(xi0, eta0)`` of the plan at t = 0."""
    q, dq, _ = arm.joint_trajectory(plan, [0.0])
    return q[0], dq[0], plan.xi[0], plan.eta[0]


def _noise_max_step(noise, size):
    """Check a ``measurement_noise`` callable (``noise(t) -> (size,)``); the solver's step cap.

    Returns its ``period`` (a zero-order-hold time) when it has one, else ``inf``.
    """
    if noise is None:
        return np.inf
    if not callable(noise):
        raise ValueError(f"measurement_noise must be a callable noise(t) -> ({size},) array, got {noise!r}")
    shape = np.asarray(noise(0.0), dtype=float).shape
    if shape != (size,):
        raise ValueError(f"measurement_noise(t) must return shape ({size},) (noise on q and dq), got {shape}")
    period = getattr(noise, "period", None)
    if period is None:
        return np.inf
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"measurement_noise.period must be finite and > 0, got {period!r}")
    return float(period)


def _events(rho_of, rho_min, sign0, blowup):
    """Terminal events: |rho| < rho_min (closed loop only), sin q2 = 0, blow-up."""
    def singular(t, z):
        return sign0 * rho_of(t, z) - rho_min
    singular.terminal, singular.direction = True, -1

    def elbow(t, z):
        return abs(np.sin(z[1])) - 1e-6
    elbow.terminal, elbow.direction = True, -1

    def diverged(t, z):
        return blowup - np.abs(z).max()
    diverged.terminal, diverged.direction = True, -1
    return [singular, elbow, diverged]


def _integrate(rhs_raw, z0, plan, t_out, events, rtol, atol, method, max_nfev, max_step=np.inf):
    """Integrate phase by phase; returns (t, z, status, message, t_stop, nfev)."""
    knots = np.asarray(plan.times)
    ts, zs = [], []
    z = np.asarray(z0, dtype=float)
    count = [0]

    def rhs(t, y):
        count[0] += 1
        return rhs_raw(t, y)

    exceeded_at = []

    def budget(t, y):
        """Terminal event once the evaluation budget is spent: +1 before; after, a function of t
        that crosses zero at the step end where it was first seen (root finding needs a sign
        change in t). The run keeps every output up to there."""
        if count[0] <= max_nfev:
            return 1.0
        if not exceeded_at:
            exceeded_at.append(t)
        return exceeded_at[0] - t - 1e-12 * (1.0 + abs(t))
    budget.terminal, budget.direction = True, -1
    events = list(events) + [budget]

    names = ("singular", "elbow singular", "diverged", "stalled")
    for i in range(len(knots) - 1):
        a, b = knots[i], knots[i + 1]
        last = i == len(knots) - 2
        inside = t_out[(t_out >= a) & ((t_out <= b) if last else (t_out < b))]
        # b is always evaluated (the next phase starts from it) but kept only when asked for
        sol = solve_ivp(rhs, (a, b), z, method=method, t_eval=np.union1d(inside, [b]), events=events,
                        rtol=rtol, atol=atol, max_step=max_step)
        keep = np.isin(sol.t, inside)
        ts.append(sol.t[keep])
        zs.append(sol.y.T[keep])
        if sol.status == 1:
            k = next(j for j, e in enumerate(sol.t_events) if len(e))
            te, ze = sol.t_events[k][0], sol.y_events[k][0]
            ts.append(np.array([te]))
            zs.append(ze[None, :])
            msgs = (f"|rho| fell below rho_min at t = {te:.6g} s: the linearizing controller is singular there",
                    f"the arm reached its elbow singularity (sin q2 = 0) at t = {te:.6g} s",
                    f"the state exceeded {np.abs(ze).max():.3g} at t = {te:.6g} s: the motion diverged",
                    f"stopped after {count[0]} right-hand-side evaluations at t = {te:.6g} s (steps shrink "
                    f"near a singularity); raise max_nfev to go on")
            return np.concatenate(ts), np.concatenate(zs), names[k], msgs[k], float(te), count[0]
        if sol.status < 0:
            te = float(sol.t[-1]) if sol.t.size else float(a)
            return (np.concatenate(ts), np.concatenate(zs).reshape(-1, z.size), "diverged",
                    f"the integrator failed at t = {te:.6g} s: {sol.message}", te, count[0])
        z = sol.y[:, -1]   # the state is continuous across the knot
    return np.concatenate(ts), np.concatenate(zs), "completed", "reached the final time", float(plan.T), count[0]


def simulate_open_loop(arm, plan, q0=None, dq0=None, *, t_eval=None, rtol=1e-9, atol=1e-9,
                       method="DOP853", blowup=1e6, max_nfev=50_000):
    """Replay the plan's nominal torques on the full joint-space dynamics.

    Parameters
    ----------
    arm : Arm3R
    plan : Plan
    q0, dq0 : array_like, shape (3,), optional
        Initial joint state; defaults to the plan's start (inverse kinematics).
    t_eval : array_like, optional
        Output times (default: 1001 points on [0, T]).
    rtol, atol : float
    method : str
        ``solve_ivp`` method.
    blowup : float
        Stop with status ``"diverged"`` when a joint angle or rate exceeds this.
    max_nfev : int
        Stop with status ``"stalled"`` after this many right-hand-side evaluations.

    Returns
    -------
    SimulationResult
        ``extra["goal_error"]``: final (x, y, theta, dx, dy, dtheta) minus the
        plan's, when the run completed.
    """
    _check_tolerances(rtol, atol)
    t_out = _output_times(plan, t_eval)
    qs, dqs, _, _ = initial_state_on_plan(arm, plan)
    q0 = qs if q0 is None else _as_vec("q0", q0, 3)
    dq0 = dqs if dq0 is None else _as_vec("dq0", dq0, 3)

    torque = nominal_torque_function(arm, plan)
    _, _, forward = open_loop_functions()
    params = (*arm.lengths, *arm.masses, arm.g0)

    def rhs(t, z):
        return np.array([*z[3:].tolist(), *forward(*z.tolist(), *torque(t), *params)])

    # open loop: no controller to become singular, so only the elbow and blow-up events
    events = _events(None, 0.0, 1.0, blowup)[1:]
    t, z, status, message, t_stop, nfev = _integrate(rhs, np.concatenate([q0, dq0]), plan, t_out, events,
                                                     rtol, atol, method, max_nfev)
    q, dq = z[:, :3], z[:, 3:]
    s = plan.sample(np.clip(t, 0, plan.T))
    cp = _cp(arm, q)
    tau = arm.nominal_torques(plan, np.clip(t, 0, plan.T))
    x, y, th = arm.forward_kinematics(q)
    extra = {}
    if status == "completed":
        dx, dy, dth = arm.task_velocity(q[-1], dq[-1])
        fin = s.x[-1], s.y[-1], s.theta[-1], s.dx[-1], s.dy[-1], s.dtheta[-1]
        extra["goal_error"] = np.array([x[-1], y[-1], th[-1], dx, dy, dth]) - np.array(fin)
    return SimulationResult(
        t=t, q=q, dq=dq, xi=s.xi, eta=s.eta, rho=s.xi + plan.g0 * np.sin(th), tau=tau, cp=cp,
        cp_error=s.flat[:, 0] - cp, status=status, message=message, t_stop=t_stop, nfev=nfev, extra=extra)


def simulate_tracking(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=(-2, -2, -2, -2),
                      t_eval=None, rtol=1e-9, atol=1e-9, method="DOP853", rho_min=1e-6, blowup=1e6,
                      max_nfev=50_000, plant=None, torque_limit=None, measurement_noise=None):
    """Closed-loop tracking of a plan by the linearizing controller with the law (26).

    Parameters
    ----------
    arm : Arm3R or robots.PassiveLastJointArm
        Its ``K`` and ``g0`` must be the plan's.  An :class:`arm.Arm3R` runs the
        generated closed loop of :mod:`fused`; any other arm (a PPR gantry, a 4R
        arm, ...) the generic loop :func:`robots.simulate_tracking_arm`, with the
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
        :class:`robustness.SensorNoise`.  When the callable has an attribute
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
    from .arm import Arm3R

    if not isinstance(arm, Arm3R):
        from .robots import simulate_tracking_arm

        return simulate_tracking_arm(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, poles=poles, t_eval=t_eval, rtol=rtol,
                                     atol=atol, method=method, rho_min=rho_min, blowup=blowup, max_nfev=max_nfev,
                                     plant=plant, torque_limit=torque_limit, measurement_noise=measurement_noise)
    _check_tolerances(rtol, atol)
    arm._check_plan(plan)
    t_out = _output_times(plan, t_eval)
    q0 = _as_vec("q0", q0, 3)
    dq0 = _as_vec("dq0", (0.0, 0.0, 0.0) if dq0 is None else dq0, 3)
    xi0, eta0 = (float(_as_vec(n, [v], 1)[0]) for n, v in (("xi0", xi0), ("eta0", eta0)))
    if not (np.isfinite(rho_min) and rho_min > 0):
        raise ValueError(f"rho_min must be finite and > 0, got {rho_min!r}")
    gains = tracking_gains(poles)
    K, g0 = plan.K, plan.g0
    plant = arm if plant is None else plant
    # The whole loop -- measured state -> (13)-(19) -> (26) -> (21) -> (15) -> (10) -> (8) ->
    # plant forward dynamics -- is one function generated from the SymPy expressions.
    loop = closed_loop_function()
    desired = desired_flat_function(plan)
    fixed = (*gains.tolist(), K, *arm.lengths, *arm.masses, arm.g0, *plant.lengths, *plant.masses, plant.g0)

    limit = None
    if torque_limit is not None:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (2,)).copy()
        if not np.all(np.isfinite(limit) & (limit > 0)):
            raise ValueError(f"torque_limit must be positive and finite (one value or one per joint), "
                             f"got {torque_limit!r}")
    _, _, forward = open_loop_functions()
    plant_params = (*plant.lengths, *plant.masses, plant.g0)
    noise = measurement_noise
    max_step = _noise_max_step(noise, 6)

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
    if abs(rho0) < rho_min:
        raise ValueError(f"xi0 gives rho = xi0 + g0 sin(theta0) = {rho0:.3g} at t = 0: the controller is "
                         "singular there; choose xi0 with |rho| > rho_min")
    events = _events(rho_of, rho_min, np.sign(rho0), blowup)
    t, z, status, message, t_stop, nfev = _integrate(rhs, z0, plan, t_out, events, rtol, atol, method, max_nfev,
                                                     max_step)
    if status == "singular":
        message += f" (|rho| = {abs(rho_of(t[-1], z[-1])):.3g})"
    tau = np.array([torques(tk, zk) for tk, zk in zip(t, z)]).reshape(-1, 2)
    extra = {"gains": gains}
    if limit is not None:
        saturated = np.abs(tau) > limit
        extra.update(tau_demanded=tau, saturated=saturated,
                     saturated_times=t[saturated.any(axis=1)])
        tau = np.clip(tau, -limit, limit)
    q = z[:, :3]
    cp = _cp(arm, q)
    desired = plan.flat(np.clip(t, 0, plan.T), 0)[:, 0]
    return SimulationResult(
        t=t, q=q, dq=z[:, 3:6], xi=z[:, 6], eta=z[:, 7], rho=rho_of(t, z.T), tau=tau, cp=cp,
        cp_error=desired - cp, status=status, message=message, t_stop=t_stop, nfev=nfev, extra=extra)
