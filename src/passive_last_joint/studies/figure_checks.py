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

__all__ = ["controller_loop", "inverse_dynamics_agreement", "arm_motion", "tracking_start_error"]


@lru_cache(maxsize=None)
def _model12():
    return lambdify((S.theta, S.ax, S.ay, S.g0, S.K), S.reduced_model()[2], "math")


def controller_loop(v=(0.3, -0.2), T=1.0, inits=((2.0, 0.0), (-1.5, 0.4)), K=paper.K_PAPER, g0=0.0):
    """Close Fig. 3's controller around (12) with a constant ``v`` and compare ``y(T)`` with ``y^[4] = v``.

    State ``(x, y, theta, dx, dy, dtheta, xi, eta)`` from rest at ``(0.5, 1, 0)``; (21) gives
    ``sigma``, (17)-(18) integrate ``xi' = eta, eta' = sigma1``, (15) gives ``(a_x, a_y)`` and the
    model (12) (lambdified from :func:`derivation.linearization.reduced_model`) moves the link.
    The chain of integrators predicts ``y(T) = sum_k y^[k](0) T^k / k! + v T^4 / 24``.

    Returns
    -------
    tuple of float
        Per initialisation ``(xi0, eta0)``, the largest error of the flat coordinates 0..3 at T
        against the prediction (m, m/s, ...).
    """
    v = np.asarray(v, dtype=float)
    passive = _model12()

    def rhs(_, z):
        x, y, th, dx, dy, dth, xi, eta = z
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
    """Fig. 14: the 3R arm along the swing-up by kinematic inversion.

    Returns
    -------
    dict
        ``round_trip``: largest ``|fk(q(t)) - (x, y, theta)(t)|`` (theta modulo 2 pi);
        ``min_sin_q2``: the smallest ``|sin q2|`` (0 at the elbow singularity);
        ``reach``: the largest distance of the link's base from joint 1 over ``l1 + l2``;
        ``passive``: largest ``|tau_3|`` of (6) along the motion (N m).
    """
    plan, arm = gc.case(name)
    t = np.linspace(0.0, plan.T, n)
    q, _, _ = arm.joint_trajectory(plan, t)
    s = plan.sample(t)
    x, y, th = arm.forward_kinematics(q)
    dth = np.angle(np.exp(1j * (th - s.theta)))
    rt = max(float(np.abs(x - s.x).max()), float(np.abs(y - s.y).max()), float(np.abs(dth).max()))
    return {"round_trip": rt, "min_sin_q2": float(np.abs(np.sin(q[:, 1])).min()),
            "reach": float(np.hypot(s.x, s.y).max() / (arm.lengths[0] + arm.lengths[1])),
            "passive": float(np.abs(arm.passive_torque(plan, t)).max())}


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
