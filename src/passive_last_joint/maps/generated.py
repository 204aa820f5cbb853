"""The 3R arm's composed functions, generated from :mod:`derivation.closed_loop`.

One generated call replaces some forty small numpy calls of the modular route; the
tests compare the two.  Each is derived and lambdified once per process, or loaded from
the disk cache (:func:`util.lambdified`) as the very source ``lambdify`` generated.
"""

from __future__ import annotations

from functools import lru_cache

from ..derivation.closed_loop import (closed_loop_expressions, controller_expressions, flat_to_motion_expressions,
                                      forward_dynamics_expressions, pfl_expressions, task_space_torque_expressions)
from ..util.cache import lambdified

__all__ = ["task_space_torque_arrays", "open_loop_functions", "closed_loop_function", "controller_function",
           "closed_loop_arrays", "forward_dynamics_arrays"]


@lru_cache(maxsize=None)
def task_space_torque_arrays():
    """(7) then (8) lambdified for arrays: ``f(q1, q2, q3, dx, dy, dtheta, ax, ay, thetadd, l1, ..., g0)
    -> [tau1, tau2]``.

    :meth:`robots.Arm3R.nominal_torques` uses it: the joint rates come out inside, and it has
    about two thirds of the operations of the same torques through the PFL (10) (the
    expressions of :func:`pfl_expressions`), which the tests compare it with.
    """
    return lambdified("fused.task_space_torques", task_space_torque_expressions, modules="numpy")


@lru_cache(maxsize=None)
def open_loop_functions():
    """Generated scalar functions for replaying a plan's nominal torques.

    Returns
    -------
    (flat_to_motion, pfl_torques, forward_dynamics) : callables
        ``flat_to_motion(yd_00, ..., yd_41, sign_rho, K, g0) -> [x, y, theta, dx, dy, dtheta, ax, ay]``:
        (23), then (21) with ``v`` the planned fourth derivative, then (15);
        ``pfl_torques(q1, q2, q3, dq1, dq2, dq3, ax, ay, l1, l2, l3, m1, m2, m3, g0) -> [tau1, tau2]``:
        (10) then (8);
        ``forward_dynamics(q1, q2, q3, dq1, dq2, dq3, tau1, tau2, l1, ..., g0) -> [ddq1, ddq2, ddq3]``.
    """
    flat_to_motion = lambdified("fused.flat_to_motion", flat_to_motion_expressions, modules="math")
    pfl = lambdified("fused.pfl", pfl_expressions, modules="math")
    fd = lambdified("fused.forward_dynamics", forward_dynamics_expressions, modules="math")
    return flat_to_motion, pfl, fd


@lru_cache(maxsize=None)
def closed_loop_function():
    """The generated closed-loop function (derived and lambdified once per process).

    Returns
    -------
    callable
        ``f(q1, q2, q3, dq1, dq2, dq3, xi, eta, yd_00, yd_01, ..., yd_41, f3, f2, f1, f0, K,
        l1c, l2c, l3c, m1c, m2c, m3c, g0c, l1p, l2p, l3p, m1p, m2p, m3p, g0p)``
        returning ``[dq1, dq2, dq3, ddq1, ddq2, ddq3, eta, sigma1, tau1, tau2, rho]``
        (scalars), where ``yd_ki`` is the k-th derivative of the desired output i.
    """
    return lambdified("fused.closed_loop", closed_loop_expressions, modules="math")


@lru_cache(maxsize=None)
def controller_function():
    """The generated controller alone: :func:`closed_loop_function` without the plant's dynamics.

    Returns
    -------
    callable
        ``f(q1, q2, q3, dq1, dq2, dq3, xi, eta, yd_00, ..., yd_41, f3, f2, f1, f0, K, l1, l2, l3, m1, m2, m3, g0)``
        returning ``[sigma1, tau1, tau2, rho]`` (scalars) for a sampled (digital) controller.
    """
    return lambdified("fused.controller", controller_expressions, modules="math")


@lru_cache(maxsize=None)
def closed_loop_arrays():
    """:func:`closed_loop_function` lambdified for numpy arrays (the same expressions; one call for many runs)."""
    return lambdified("fused.closed_loop", closed_loop_expressions, modules="numpy")


@lru_cache(maxsize=None)
def forward_dynamics_arrays():
    """The forward dynamics of :func:`open_loop_functions` lambdified for numpy arrays."""
    return lambdified("fused.forward_dynamics", forward_dynamics_expressions, modules="numpy")
