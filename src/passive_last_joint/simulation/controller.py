"""The linearizing controller (15)-(26) with its compensator, evaluated on a measured joint state.

For an :class:`robots.Arm3R` it is the one generated function
:func:`maps.generated.controller_function` (forward kinematics, (13)-(19), (26), (21), (15),
(10), (8) composed symbolically); the compiled kernel runs the numba copy of the same
expressions.  For any other :class:`robots.PassiveLastJointArm` the same chain runs modular: the
arm's kinematics, the generated flat maps (13)-(19), (21), (15) of :mod:`maps.flat`, and the
arm's own task-space model (7), PFL (10) and torque map (8): its ``task_space_terms``,
``pfl_forces`` and ``torques_from_forces`` (:class:`robots.PassiveLastJointArm`) on the state's
``dynamics_terms``, evaluated once per call.  The redundant joints of an arm with ``n > 3`` get
the computed-torque acceleration ``a_r = ddq_rd + k_d (dq_rd - dq_r) + k_p (q_rd - q_r)`` towards
their independent trajectory.
"""

from __future__ import annotations

import numpy as np

from ..maps import flat as F
from ..maps.generated import controller_function
from ..robots import Arm3R

__all__ = ["controller", "arm3r_parameters"]


def arm3r_parameters(arm):
    """``(l1, l2, l3, m1, m2, m3, g0)`` of an :class:`robots.Arm3R`, the generated functions' arm arguments."""
    return (*arm.lengths, *arm.masses, arm.g0)


def controller(arm, desired, gains, K, g0, joint_gains=(0.0, 0.0)):
    """The controller built on the model ``arm``: ``c(t, q, dq, xi, eta, terms=None) -> (tau, sigma1)``.

    ``terms``: the model's :meth:`~robots.PassiveLastJointArm.dynamics_terms` at ``(q, dq)`` when
    the loop has them already (the modular controller uses them; the generated one needs none).

    Parameters
    ----------
    arm : PassiveLastJointArm
        The controller's model.
    desired : callable
        ``desired(t) -> (10,)``: the plan's flat coordinates 0..4
        (:func:`simulation.reference.desired_flat_function`).
    gains : (4,)
        ``[f3, f2, f1, f0]`` of (26).
    K, g0 : float
        The plan's.
    joint_gains : (k_d, k_p)
        PD gains of the redundant joints (``n > 3`` only).

    Returns
    -------
    callable
        ``tau`` has ``n - 1`` entries; ``sigma1`` drives the compensator ``eta' = sigma1``.
    """
    if isinstance(arm, Arm3R):
        gen = controller_function()
        fixed = (*gains.tolist(), K, *arm3r_parameters(arm))

        def arm3r(t, q, dq, xi, eta, terms=None):          # the generated function evaluates the arm itself
            sigma1, tau1, tau2, _ = gen(*q, *dq, xi, eta, *desired(t).tolist(), *fixed)
            return np.array([tau1, tau2]), sigma1

        return arm3r
    return _modular(arm, desired, gains, K, g0, joint_gains)


def _modular(arm, desired, gains, K, g0, joint_gains):
    n, r = arm.n_joints, arm.n_joints - 3
    f3, f2, f1, f0 = (float(v) for v in gains)
    kd, kp = joint_gains
    comp = F.compiled_maps()
    control, feedback, flat_of = comp["control"], comp["feedback"], comp["flat_scalar"]
    reference = arm.redundant_reference if r else None

    def modular(t, q, dq, xi, eta, terms=None):
        terms = arm.dynamics_terms(q, dq) if terms is None else terms
        rates = terms[4] @ dq                                           # Jt dq: the task rates
        x, y, th = terms[3]
        dx, dy, dth = rates[-3:]
        y_act = flat_of(x, y, th, dx, dy, dth, xi, eta, K, g0)          # (13)-(19): (y1, y2, y1', y2', ...)
        yd = desired(t)
        v = [yd[8 + i] + f3 * (yd[6 + i] - y_act[6 + i]) + f2 * (yd[4 + i] - y_act[4 + i])
             + f1 * (yd[2 + i] - y_act[2 + i]) + f0 * (yd[i] - y_act[i]) for i in range(2)]     # (26)
        sigma = control(th, dth, xi, eta, v[0], v[1], K, g0)            # (21)
        ax, ay, _ = feedback(th, dth, xi, sigma[1], K, g0)              # (15)
        if r:
            qrd, dqrd, ddqrd = (a[0] for a in reference(t))
            ar = ddqrd + kd * (dqrd - dq[:r]) + kp * (qrd - q[:r])
            a = np.concatenate([ar, [ax, ay]])
        else:
            a = np.array([ax, ay])
        F = arm.pfl_forces(q, dq, a, terms=terms)                       # task-space model (7), PFL (10)
        return arm.torques_from_forces(q, F, terms=terms), float(sigma[0])                   # torque map (8)

    modular.n_joints = n
    return modular
