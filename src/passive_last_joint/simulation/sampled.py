"""The sample-and-hold clock: the controller as a digital controller at ``control_rate``, on any plant.

At the instants ``t_k = k / control_rate`` the controller reads the plant's joint state (plus the
measurement noise), evaluates :mod:`.controller` (for an :class:`robots.Arm3R` the one generated
function) with its own compensator state ``(xi, eta)``, and holds the torques until the next
sample (zero-order hold) while the plant moves.  With the effects of :mod:`.effects` the
controller reads the measurement of ``delay * control_rate`` periods ago, and the plant gets
``k`` times the clipped torques plus the disturbance's mean over the period.  The compensator (17)-(18), ``xi' = eta``,
``eta' = sigma1``, is integrated exactly over the period with ``sigma1`` held as well:
``xi += h eta + h^2 sigma1 / 2``, ``eta += h sigma1``.

A plant is anything with ``reset(q0, dq0)``, ``state() -> (q..., dq...)`` (a list) and
``advance(tau, h) -> None`` (or a :class:`Status` with a message when the plant could not go on: a NaN,
Inf or huge state, a spent budget); ``HeldODEPlant`` is the scipy one (``solve_ivp`` over each
period with the torques held), and :mod:`engines.digital` gives MuJoCo's.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..maps.generated import open_loop_functions
from ..robots import Arm3R
from .controller import arm3r_parameters, controller
from ..util.checks import one_of
from .checks import ENGINES
from .defaults import ELBOW, KINEMATIC, METHOD
from .reference import desired_flat_function
from .result import Status
from .truth import run_result

__all__ = ["HeldODEPlant", "register_engine", "run_sampled", "sample_times"]

#: Sampled plants provided by layers above this one (``"mujoco"``, by :mod:`engines.digital`).
REGISTERED = {}


def register_engine(name, make_plant, default_step):
    """Register a sampled plant: ``make_plant(plant, period, timestep)`` -> an object of this module's kind."""
    one_of("engine", name, ENGINES)
    REGISTERED[name] = (make_plant, default_step)


def stepped_plant(c):
    """The sampled clock's plant of the checked inputs ``c``: a registered engine's (MuJoCo) or
    :class:`HeldODEPlant` (``solve_ivp`` over each period)."""
    if c.engine in REGISTERED:
        make, default_step = REGISTERED[c.engine]
        return make(c.plant, 1.0 / c.rate, default_step if c.timestep is None else c.timestep)
    return HeldODEPlant(c.plant, c.rtol, c.atol, c.method or METHOD, c.blowup, c.max_nfev)


class HeldODEPlant:
    """The plant's forward dynamics integrated by ``solve_ivp`` over each control period, the torques held."""

    def __init__(self, plant, rtol, atol, method, blowup, max_nfev):
        self.plant, self.rtol, self.atol, self.method = plant, rtol, atol, method
        self.blowup, self.max_nfev = blowup, max_nfev
        self.n = plant.n_joints
        if isinstance(plant, Arm3R):
            forward, params = open_loop_functions()[2], arm3r_parameters(plant)

            def accel(z, tau):
                return forward(*z.tolist(), *tau, *params)
        else:
            def accel(z, tau):
                return plant.forward_dynamics(z[:self.n], z[self.n:], tau)
        self._accel = accel
        self.nfev = 0

    def reset(self, q0, dq0):
        self.z = np.concatenate([q0, dq0]).astype(float)

    def state(self):
        return self.z.tolist()

    def advance(self, tau, h):
        tau = [float(v) for v in tau]
        n = self.n
        spent = [0]

        def rhs(t, z):
            self.nfev += 1
            spent[0] += 1
            if spent[0] > self.max_nfev:          # the budget of one control period
                raise _Spent
            return np.concatenate([z[n:], np.asarray(self._accel(z, tau), dtype=float)])

        def diverged(t, z):
            return self.blowup - np.abs(z).max()
        diverged.terminal, diverged.direction = True, -1

        try:
            with np.errstate(all="ignore"):
                sol = solve_ivp(rhs, (0.0, h), self.z, method=self.method, rtol=self.rtol, atol=self.atol,
                                events=diverged)
        except _Spent:
            return Status.STALLED, (f"the plant's integration spent the evaluation budget max_nfev = {self.max_nfev}"
                                    " within one control period; raise max_nfev to go on")
        except (ZeroDivisionError, OverflowError, ValueError, np.linalg.LinAlgError) as exc:
            return Status.DIVERGED, f"the plant's dynamics could not be evaluated ({type(exc).__name__})"
        if sol.status != 0 or not np.all(np.isfinite(sol.y[:, -1])):
            return Status.DIVERGED, f"the plant's state exceeded {self.blowup:.3g} or was not finite"
        self.z = sol.y[:, -1]
        return None


def sample_times(T, rate):
    """The sampling instants ``k / rate`` in ``[0, T)``, then ``T`` itself."""
    n = int(math.floor(T * rate * (1 + 1e-12)))
    t = np.arange(n + 1) / rate
    t = t[t < T * (1 - 1e-12)]
    return np.append(t, T)



class _Spent(Exception):
    """The plant's evaluation budget is spent."""


def run_sampled(arm, plan, c):
    """Run the sampled loop of the model ``arm`` on the stepped plant of ``c.plant`` from the checked inputs ``c``.

    The plant (``reset``, ``state``, ``advance``) is :func:`stepped_plant`'s: ``c.engine``'s when
    registered (MuJoCo), else :class:`HeldODEPlant`.

    Parameters
    ----------
    arm : PassiveLastJointArm
        The controller's model.
    plan : Plan
    c : checks.Checked

    Returns
    -------
    SimulationResult
        At the sampling instants: ``q, dq`` of the plant, the controller's ``xi, eta``, the
        commanded torques held from each instant.
    """
    rate, limit, noise, rho_min, blowup, sign0 = c.rate, c.limit, c.noise, c.rho_min, c.blowup, c.sign0
    xi, eta = c.xi0, c.eta0
    n, g0 = arm.n_joints, plan.g0
    limit_ = None if limit is None else [float(v) for v in limit]
    period = 1.0 / rate
    times = sample_times(plan.T, rate)
    steps = np.diff(times).tolist()
    n_full = sum(1 for h in steps if abs(h - period) <= 1e-9 * period)    # then at most one shorter period
    steps[:n_full] = [period] * n_full
    times = times.tolist()
    plant_kind = stepped_plant(c)
    ctrl = controller(arm, desired_flat_function(plan), c.gains, plan.K, g0, c.joint_gains)
    arm3r = isinstance(arm, Arm3R)
    plant_kind.reset(c.q0, c.dq0)
    rows = []
    status, message = Status.COMPLETED.value, "reached the final time"
    stop_time = float(plan.T)
    fx = c.effects
    lag = int(round(fx.delay * rate))           # the delay in whole periods (checks.check_effects)
    readings = []                               # the measurements, for a delayed controller
    for k, t in enumerate(times):
        state = plant_kind.state()
        measured = state if noise is None else (np.asarray(state) + noise(t)).tolist()
        if lag:                                 # the reading of lag periods ago (the start's before t = 0)
            readings.append(measured)
            measured = readings[max(0, k - lag)]
        terms = None
        try:
            if not arm3r:      # the model once per step, at the plant's state: the controller's terms without noise
                terms = arm.dynamics_terms(state[:n], state[n:])
            tau, sigma1 = ctrl(t, measured[:n], measured[n:], xi, eta, terms if noise is None and not lag else None)
            tau = [float(v) for v in tau]
        except (ZeroDivisionError, OverflowError, ValueError, np.linalg.LinAlgError):
            tau, sigma1 = [math.nan] * (n - 1), math.nan
        if arm3r:
            theta = state[0] + state[1] + state[2]
        else:
            theta = float(terms[3][2]) if terms is not None else math.nan     # no terms: tau is NaN, a stop below
        rho = xi + g0 * math.sin(theta) if math.isfinite(theta) else math.nan
        finite_now = all(map(math.isfinite, (*tau, sigma1)))
        if not finite_now or not max(map(abs, state)) <= blowup or not abs(xi) <= blowup or not abs(eta) <= blowup:
            status, stop_time = Status.DIVERGED.value, float(t)
            message = (f"the state or the controller's output exceeded {blowup:.3g} at t = {t:.6g} s: "
                       "the motion diverged")
            if not finite_now:
                message = f"the controller's output was not finite at t = {t:.6g} s: the motion diverged"
            if not rows:           # a run keeps its start: the state at t = 0, no torque applied
                rows.append((*state, xi, eta, *[0.0] * (n - 1)))
            break
        rows.append((*state, xi, eta, *tau))
        if not sign0 * rho >= rho_min:
            status, stop_time = Status.SINGULAR.value, float(t)
            message = (f"rho = {rho:.3g} at t = {t:.6g} s: |rho| fell below rho_min or rho changed sign since "
                       "the last sample; the linearizing controller is singular there")
            break
        m = math.sin(state[1]) if arm3r else terms[6]
        if abs(m) < (ELBOW if arm3r else KINEMATIC):
            status, stop_time = (Status.ELBOW_SINGULAR.value if arm3r
                                 else Status.KINEMATIC_SINGULAR.value), float(t)
            message = (f"the arm reached its elbow singularity (sin q2 = 0) at t = {t:.6g} s" if arm3r else
                       f"the arm reached a kinematic singularity (det Jt = {m:.3g}) at t = {t:.6g} s")
            break
        if k == len(times) - 1:
            break
        h = steps[k]
        if limit_ is not None:
            tau = [min(max(v, -lv), lv) for v, lv in zip(tau, limit_)]
        if fx.response != 1.0:
            tau = [fx.response * v for v in tau]
        if fx.disturbance is not None:          # the disturbance's mean over the period: its true impulse
            tau = [v + float(w) for v, w in zip(tau, fx.disturbance.mean(t, t + h))]
        failed = plant_kind.advance(tau, h)
        if failed is not None:
            status, stop_time = failed[0].value, float(times[k + 1])
            message = f"{failed[1]} before t = {stop_time:.6g} s" + (": the motion diverged" if
                                                                       failed[0] == Status.DIVERGED else "")
            break
        xi, eta = xi + h * eta + 0.5 * h * h * sigma1, eta + h * sigma1
    z = np.array(rows, dtype=float).reshape(-1, 3 * n + 1)
    t = np.array(times[: len(z)])
    extra = {"gains": c.gains}
    if n > 3:
        extra["joint_gains"] = c.joint_gains
    extra.update(control_rate=rate, **getattr(plant_kind, "info", {}))
    return run_result(arm, c.plant, plan, t, z, z[:, 2 * n + 2:], status, message, stop_time, len(z), extra, limit)

