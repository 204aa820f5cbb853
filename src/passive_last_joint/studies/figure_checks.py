"""What the paper says about Figs. 3, 10 and 14 and the tracking start of section 5.1.1, measured.

- :func:`controller_loop`: the controller of Fig. 3 ((15), (17)-(18), (21)) closed around the
  model (12) and integrated numerically from two compensator initialisations: ``y^[4] = v``.
- :func:`inverse_dynamics_agreement`: Fig. 10's torques by inverse dynamics (6) and by (10)-(8).
- :func:`arm_motion`: Fig. 14, the 3R arm of the swing-up by kinematic inversion.
- :func:`tracking_start_error`: the initial CP error of the tracking test of section 5.1.1.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp

from .. import paper
from ..derivation import linearization as S
from ..maps import flat as F
from ..util.cache import lambdify
from . import gravity as gc
from . import zero_gravity as zg

__all__ = ["controller_loop", "printed_controller_loops", "inverse_dynamics_agreement", "arm_motion", "ARM_FIGURES",
           "arm_motions", "stick_balance", "stick_balances", "tracking_start_error"]


@lru_cache(maxsize=None)
def _model12():
    return lambdify((S.theta, S.ax, S.ay, S.g0, S.K), S.reduced_model()[2], "math")


@lru_cache(maxsize=None)
def _printed_controller():
    """The printed (21) and (15) lambdified: ``sigma(theta, dtheta, xi, eta, v1, v2, g0, K)`` and
    ``(a_x, a_y)(theta, dtheta, xi, sigma2, g0, K)``."""
    p = paper.printed()
    args = (S.theta, S.dtheta, S.xi, S.eta, S.v1, S.v2, S.g0, S.K)
    sigma = lambdify(args, list(p["21"]), "math")
    acc = lambdify((S.theta, S.dtheta, S.xi, S.sigma2, S.g0, S.K), list(p["15"]), "math")
    return sigma, acc


def controller_loop(v=(0.3, -0.2), T=1.0, inits=((2.0, 0.0), (-1.5, 0.4)), K=paper.K_PAPER, g0=0.0,
                    printed=False):
    """Close Fig. 3's controller around (12) with a constant ``v`` and compare ``y(T)`` with ``y^[4] = v``.

    State ``(x, y, theta, dx, dy, dtheta, xi, eta)`` from rest at ``(0.5, 1, 0)``; (21) gives
    ``sigma``, (17)-(18) integrate ``xi' = eta, eta' = sigma1``, (15) gives ``(a_x, a_y)`` and the
    model (12) (lambdified from :func:`derivation.linearization.reduced_model`) moves the link.
    The chain of integrators predicts ``y(T) = sum_k y^[k](0) T^k / k! + v T^4 / 24``.
    With ``printed=True`` the controller is the paper's printed (21) and (15) (:func:`paper.printed`),
    not the derived one: the printed controller against the derived plant.

    Returns
    -------
    tuple of float
        Per initialisation ``(xi0, eta0)``, the largest error of the flat coordinates 0..3 at T
        against the prediction (m, m/s, ...).
    """
    v = np.asarray(v, dtype=float)
    passive = _model12()
    sigma_p, acc_p = _printed_controller() if printed else (None, None)

    def rhs(_, z):
        x, y, th, dx, dy, dth, xi, eta = z
        if printed:
            sig = sigma_p(th, dth, xi, eta, v[0], v[1], g0, K)
            ax, ay = acc_p(th, dth, xi, sig[1], g0, K)
        else:
            sig = F.linearizing_control(th, dth, xi, eta, v, K=K, g0=g0)
            ax, ay, _ = F.base_accelerations(th, dth, xi, sig[1], K=K, g0=g0)
        return [dx, dy, dth, ax, ay, passive(th, ax, ay, g0, K), eta, sig[0]]

    errors = []
    for xi0, eta0 in inits:
        z0 = [0.5, 1.0, 0.0, 0.0, 0.0, 0.0, xi0, eta0]
        sol = solve_ivp(rhs, (0.0, T), z0, rtol=1e-11, atol=1e-12, method="DOP853")
        f0 = F.flat_from_state(*z0, K=K, g0=g0)
        fT = F.flat_from_state(*sol.y[:, -1], K=K, g0=g0)
        pred = np.array([sum(f0[k + j] * T**j / math.factorial(j) for j in range(4 - k))
                         + v * T**(4 - k) / math.factorial(4 - k) for k in range(4)])
        errors.append(float(np.abs(fT - pred).max()))
    return tuple(errors)


def printed_controller_loops():
    """:func:`controller_loop` with the printed controller, at ``g0 = 0`` and ``g0 = 9.81`` (Fig. 3 under gravity).

    Returns
    -------
    dict
        ``g0 -> tuple of float`` (the errors of :func:`controller_loop` per initialisation).
    """
    return {g0: controller_loop(g0=g0, printed=True) for g0 in (0.0, 9.81)}


def inverse_dynamics_agreement(name="fast", n=501):
    """Fig. 10 (or another case): nominal torques by (6) and by (10)-(8), and the passive torque.

    Returns
    -------
    (difference, peak, passive) : floats
        Largest ``|tau_(6) - tau_(10),(8)|``, largest ``|tau|`` (N m), largest ``|tau_3|`` of (6).
    """
    plan, arm = gc.case(name)
    t = np.linspace(0.0, plan.T, n)
    a = arm.nominal_torques(plan, t)
    b = arm.nominal_torques_joint_space(plan, t)
    return float(np.abs(a - b).max()), float(np.abs(a).max()), float(np.abs(arm.passive_torque(plan, t)).max())


def arm_motion(name="swing", n=1601):
    """Fig. 14 (or 5, 9, 11): the 3R arm along a case by kinematic inversion.

    ``name``: a case of :data:`studies.gravity.CASES` (``"swing"``: Fig. 14, ``"fast"``: Fig. 9, ``"slow"``:
    Fig. 11) or ``"zero-gravity"`` (Fig. 5, :func:`studies.zero_gravity.case`).

    Returns
    -------
    dict
        ``round_trip``: largest ``|fk(q(t)) - (x, y, theta)(t)|`` (theta modulo 2 pi);
        ``min_sin_q2``: the smallest ``|sin q2|`` (0 at the elbow singularity);
        ``reach``: the largest distance of the link's base from joint 1 over ``l1 + l2``;
        ``passive``: largest ``|tau_3|`` of (6) along the motion (N m).
    """
    plan, arm = zg.case() if name == "zero-gravity" else gc.case(name)
    t = np.linspace(0.0, plan.T, n)
    q, _, _ = arm.joint_trajectory(plan, t)
    s = plan.sample(t)
    x, y, th = arm.forward_kinematics(q)
    dth = np.angle(np.exp(1j * (th - s.theta)))
    rt = max(float(np.abs(x - s.x).max()), float(np.abs(y - s.y).max()), float(np.abs(dth).max()))
    return {"round_trip": rt, "min_sin_q2": float(np.abs(np.sin(q[:, 1])).min()),
            "reach": float(np.hypot(s.x, s.y).max() / (arm.lengths[0] + arm.lengths[1])),
            "passive": float(np.abs(arm.passive_torque(plan, t)).max()),
            "peak": float(np.abs(arm.nominal_torques(plan, t)).max())}


#: The cases of Figs. 5, 9 and 11 for :func:`arm_motion`.
ARM_FIGURES = {5: "zero-gravity", 9: "fast", 11: "slow"}


def arm_motions():
    """:func:`arm_motion` for the arm motions of Figs. 5, 9 and 11: figure number -> dict."""
    return {fig: arm_motion(name) for fig, name in ARM_FIGURES.items()}


def tracking_start_error():
    """The CP error state at t = 0 of the tracking test of section 5.1.1, simulated and predicted.

    Returns
    -------
    (simulated, e0) : ndarray (2,), ndarray (4, 2)
        ``simulated``: ``y_d(0) - y(0)`` of the closed-loop run; ``e0``: the initial error
        state ``(e, e', e'', e''')`` from the start state by (13)-(19).
    """
    tc = zg.paper_tracking()
    return np.asarray(tc.result.cp_error[0], dtype=float), np.asarray(tc.e0, dtype=float)


def stick_balance(name="slow", n=2001):
    """The inverted transfer against a stick balanced quasi-statically on the moving base (Figs. 9, 11).

    A stick on a base with acceleration ``(ddx, ddy)`` stays at rest relative to it when the passive
    equation (11) holds with ``ddtheta = 0``: ``tan(theta) = (ddy + g0) / ddx``, leaning towards the
    acceleration.  That angle, from the plan's base accelerations, against the plan's own ``theta``.

    Returns
    -------
    dict
        ``tilt``: max |theta - 90 deg| of the plan (deg); ``quasi_static_gap``: max |theta - theta_qs| (deg);
        ``lean_first``, ``lean_last``: mean of ``theta - 90 deg`` over the first and the last quarter of the
        motion (deg; the base moves towards +x, so a lean forward is negative); ``direction``: sign of
        ``x_g - x_s``.
    """
    plan, _ = gc.case(name)
    s = plan.sample(np.linspace(0.0, plan.T, n))
    qs = np.arctan2(s.ddy + plan.g0, s.ddx)
    dev = np.degrees(s.theta - np.pi / 2)
    q = n // 4
    return {"tilt": float(np.abs(dev).max()), "quasi_static_gap": float(np.degrees(np.abs(s.theta - qs)).max()),
            "lean_first": float(dev[:q].mean()), "lean_last": float(dev[-q:].mean()),
            "direction": float(np.sign(s.x[-1] - s.x[0]))}


def stick_balances():
    """:func:`stick_balance` of the slow (Fig. 11) and the fast (Fig. 9) inverted transfer."""
    return {name: stick_balance(name) for name in ("slow", "fast")}
