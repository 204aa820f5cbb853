"""The planar 3R arm with a passive third joint: kinematics, dynamics, PFL, torques.

The equations of motion come from :func:`derivation.arm3r.derive_arm_model`
(:mod:`sympy.physics.mechanics`) and are lambdified into vectorised NumPy functions;
nothing is typed by hand and nothing symbolic happens at import time.  One
derivation serves every :class:`Arm3R`.

Conventions (ARCHITECTURE.md): joint 1 at the origin; relative joint angles, ``q1``
from the x axis, ``q2`` from link 1, ``q3`` (passive) from link 2; links are thin
uniform rods (centre of mass at ``l/2``, inertia ``m l^2 / 12``); gravity ``g0``
acts along ``-y``.  ``(x, y)`` is the base of link 3 (the passive joint axis)
and ``theta = q1 + q2 + q3`` its orientation, the coordinates ``q'`` of eq. (7).
The methods of :class:`base.PassiveLastJointArm` take joint states; the printed
forms of (7) and (10) take the last link's state and end in ``_at``.

Every numeric method broadcasts over leading axes: a state array of shape
``(..., 3)`` gives results of shape ``(...)``, ``(..., 3)`` or ``(..., 3, 3)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..derivation.arm3r import derive_arm_model
from ..maps.generated import task_space_torque_arrays
from ..util.arrays import evaluate_blocked
from ..util.cache import lambdified
from ..util.checks import broadcast_scalars, trailing_vector
from .base import _REACH_TOL, PassiveLastJointArm, _check_g0_and_elbow, _evaluate_matrix

__all__ = ["ARM_RANGE", "Arm3R"]


@lru_cache(maxsize=None)
def _numeric():
    """Lambdify the model once: every function takes ``(q1, q2, q3, dq1, dq2, dq3, l1..l3, m1..m3, g0)``."""

    def make(name, shape):
        # the derivation runs on first need only (the generated code may be on disk)
        def build():
            model = derive_arm_model()
            matrix = getattr(model, name) if name != "E" else [model.kinetic + model.potential]
            return (*model.q, *model.dq, *model.params), list(matrix)

        return lambdified(f"arm3r.{name}", build, modules="numpy"), shape

    return {
        "M": make("M", (3, 3)),
        "c": make("c", (3, 1)),
        "g": make("g", (3, 1)),
        "J": make("jacobian", (3, 3)),
        "h": make("jdot_dq", (3, 1)),
        "E": make("E", (1, 1)),
    }


def _evaluate(name, q, dq, params):
    """Evaluate the lambdified matrix ``name`` of the 3R arm, entries on trailing axes."""
    return _evaluate_matrix(*_numeric()[name], q, dq, params)


#: Lengths (m) and masses (kg) of an :class:`Arm3R` lie in this range: ``l1 l2``, ``m l^2`` and
#: the torques stay far from overflow and underflow.
ARM_RANGE = (1e-50, 1e50)


def _positive_triple(value, name):
    try:
        vals = tuple(float(v) for v in value)
    except TypeError:
        raise ValueError(f"{name} must be three positive numbers, got {value!r}") from None
    if len(vals) != 3 or not all(math.isfinite(v) and v > 0 for v in vals):
        raise ValueError(f"{name} must be three finite numbers > 0, got {value!r}")
    if not all(ARM_RANGE[0] <= v <= ARM_RANGE[1] for v in vals):
        raise ValueError(f"{name} {value!r} are outside [{ARM_RANGE[0]:g}, {ARM_RANGE[1]:g}] (SI): the kinematics "
                         f"and dynamics multiply up to four of them, beyond what double precision holds")
    return vals


@dataclass(frozen=True)
class Arm3R(PassiveLastJointArm):
    """Planar 3R arm whose third (last) joint is passive.

    Parameters
    ----------
    lengths : three floats > 0
        Link lengths ``(l1, l2, l3)`` in m.
    masses : three floats > 0
        Link masses ``(m1, m2, m3)`` in kg; links are thin uniform rods.
    g0 : float
        Gravity along ``-y`` in m/s^2, ``9.81 cos(psi)``; use exactly ``0.0``
        for the horizontal plane.
    elbow : {"up", "down"}
        Inverse-kinematics branch: "up" means ``q2`` in ``(-pi, 0)``, "down"
        means ``q2`` in ``(0, pi)``.

    Examples
    --------
    >>> arm = Arm3R()
    >>> round(arm.K, 12)
    0.666666666667
    >>> q = arm.inverse_kinematics(0.5, 1.0, 0.0)
    >>> [round(float(v), 12) for v in arm.forward_kinematics(q)]
    [0.5, 1.0, 0.0]
    """

    lengths: tuple = (1.5, 1.5, 1.0)
    masses: tuple = (10.0, 5.0, 1.0)
    g0: float = 0.0
    elbow: str = "up"

    def __post_init__(self):
        object.__setattr__(self, "lengths", _positive_triple(self.lengths, "lengths"))
        object.__setattr__(self, "masses", _positive_triple(self.masses, "masses"))
        _check_g0_and_elbow(self)

    # -- link data ----------------------------------------------------------

    @property
    def com_distances(self):
        """Distances ``d_i`` of the centres of mass from the joint axes: ``l_i / 2``."""
        return tuple(l / 2 for l in self.lengths)

    @property
    def inertias(self):
        """Barycentric inertias ``I_i = m_i l_i^2 / 12`` of the rods."""
        return tuple(m * l * l / 12 for m, l in zip(self.masses, self.lengths))

    @property
    def K(self):
        """Distance of the last link's centre of percussion from its base.

        ``K = (I3 + m3 d3^2) / (m3 d3)``, which for the thin uniform rod is
        exactly ``2 l3 / 3``; that closed form is returned so that it matches a
        plan made with ``K = 2 l3 / 3`` bit for bit.
        """
        return 2.0 * self.lengths[2] / 3.0

    @property
    def _params(self):
        return (*self.lengths, *self.masses, self.g0)

    @property
    def n_joints(self):
        """Number of joints, 3 (:class:`robots.PassiveLastJointArm`)."""
        return 3

    def jdot_dq(self, q, dq):
        """``d/dt(jacobian) dq``, shape ``(..., 3)`` (:class:`robots.PassiveLastJointArm`)."""
        q, dq = trailing_vector(q, "q"), trailing_vector(dq, "dq")
        return _evaluate("h", q, dq, self._params)

    # -- joint-space model --------------------------------------------------

    def mass_matrix(self, q):
        """Inertia matrix ``M(q)``, shape ``(..., 3, 3)``, symmetric positive definite."""
        q = trailing_vector(q, "q")
        return _evaluate("M", q, np.zeros(3), self._params)

    def coriolis(self, q, dq):
        """Coriolis and centrifugal vector ``c(q, dq)``, shape ``(..., 3)``."""
        q, dq = trailing_vector(q, "q"), trailing_vector(dq, "dq")
        return _evaluate("c", q, dq, self._params)

    def gravity(self, q):
        """Gravity vector ``g(q)``, shape ``(..., 3)`` (zero when ``g0 == 0``)."""
        q = trailing_vector(q, "q")
        return _evaluate("g", q, np.zeros(3), self._params)

    def energy(self, q, dq):
        """Total energy (kinetic + potential, zero potential at ``y = 0``), shape ``(...)``."""
        q, dq = trailing_vector(q, "q"), trailing_vector(dq, "dq")
        return _evaluate("E", q, dq, self._params)[..., 0]

    def inverse_dynamics(self, q, dq, ddq):
        """Joint torques ``tau = M ddq + c + g``, shape ``(..., 3)``.

        On a motion that respects the passive joint, ``tau[..., 2]`` is ~0.
        """
        q, dq, ddq = trailing_vector(q, "q"), trailing_vector(dq, "dq"), trailing_vector(ddq, "ddq")
        p = self._params
        M = _evaluate("M", q, dq, p)
        return np.einsum("...ij,...j->...i", M, ddq) + _evaluate("c", q, dq, p) + _evaluate("g", q, dq, p)

    def forward_dynamics(self, q, dq, tau):
        """Joint accelerations ``ddq = M^-1 (tau - c - g)``, shape ``(..., 3)``.

        Parameters
        ----------
        q, dq : array_like, shape (..., 3)
        tau : array_like, shape (..., 2) or (..., 3)
            Active torques ``(tau1, tau2)``; a third component (0 for the
            passive joint) is padded when omitted, and any nonzero value is
            applied as an external torque on joint 3 (e.g. friction).
        """
        q, dq = trailing_vector(q, "q"), trailing_vector(dq, "dq")
        tau = trailing_vector(tau, "tau", allowed=(2, 3))
        if tau.shape[-1] == 2:
            tau = np.concatenate([tau, np.zeros(tau.shape[:-1] + (1,))], axis=-1)
        p = self._params
        M = _evaluate("M", q, dq, p)
        rhs = tau - _evaluate("c", q, dq, p) - _evaluate("g", q, dq, p)
        lead = np.broadcast_shapes(M.shape[:-2], rhs.shape[:-1])
        M, rhs = np.broadcast_to(M, lead + (3, 3)), np.broadcast_to(rhs, lead + (3,))
        return np.linalg.solve(M, rhs[..., None])[..., 0]

    # -- kinematics ---------------------------------------------------------

    def forward_kinematics(self, q):
        """Base of link 3 and its orientation.

        Parameters
        ----------
        q : array_like, shape (..., 3)
            Relative joint angles.

        Returns
        -------
        x, y, theta : ndarray, shape (...)
            ``theta = q1 + q2 + q3``, not wrapped.
        """
        q = trailing_vector(q, "q")
        l1, l2, _ = self.lengths
        a1, a12 = q[..., 0], q[..., 0] + q[..., 1]
        return (l1 * np.cos(a1) + l2 * np.cos(a12), l1 * np.sin(a1) + l2 * np.sin(a12),
                q[..., 0] + q[..., 1] + q[..., 2])

    def jacobian(self, q):
        """Jacobian ``d(x, y, theta)/dq``, shape ``(..., 3, 3)``.

        Its top-left 2x2 block is the ``J(q1, q2)`` of eq. (8); the last row is ``(1, 1, 1)``.
        """
        q = trailing_vector(q, "q")
        return _evaluate("J", q, np.zeros(3), self._params)

    def task_velocity(self, q, dq):
        """Rates ``(dx, dy, dtheta) = J(q) dq``, each of shape ``(...)``."""
        q, dq = trailing_vector(q, "q"), trailing_vector(dq, "dq")
        v = np.einsum("...ij,...j->...i", _evaluate("J", q, dq, self._params), dq)
        return v[..., 0], v[..., 1], v[..., 2]

    def cos_q2(self, x, y):
        """``cos q2`` that places the base of link 3 at ``(x, y)``: ``(x^2 + y^2 - l1^2 - l2^2) / (2 l1 l2)``.

        Floats or arrays; beyond +-1 the point is out of reach.  Every inverse kinematics of
        the 3R arm starts here (:meth:`inverse_kinematics`, :meth:`joint_state_scalar`).
        """
        l1, l2, _ = self.lengths
        return (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)

    def joint_state_scalar(self, x, y, theta, dx, dy, dtheta):
        """:meth:`inverse_kinematics` and the joint rates for one state of Python floats, unchecked.

        ``q1`` wrapped by ``atan2``, ``q2`` on the elbow branch, ``dq`` from
        ``(dx, dy) = J2 (dq1, dq2)`` and ``dtheta = dq1 + dq2 + dq3``: the fast path of the
        simulations' scalar right-hand sides, without per-call array overhead.

        Returns
        -------
        (q1, q2, q3, dq1, dq2, dq3) : tuple of float
        """
        l1, l2, _ = self.lengths
        branch = -1.0 if self.elbow == "up" else 1.0
        c2 = min(1.0, max(-1.0, self.cos_q2(x, y)))
        q2 = branch * math.acos(c2)
        q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
        j00, j01, j10, j11 = -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12
        det = j00 * j11 - j01 * j10
        dq1 = (j11 * dx - j01 * dy) / det
        dq2 = (-j10 * dx + j00 * dy) / det
        return q1, q2, theta - q1 - q2, dq1, dq2, dtheta - dq1 - dq2

    def joint_points(self, q):
        """Joint axes from the base to the tip, shape ``(..., 4, 2)``: base, elbow, passive joint, tip (for drawing)."""
        q = np.asarray(q, dtype=float)
        l1, l2, l3 = self.lengths
        a1, a2, a3 = q[..., 0], q[..., 0] + q[..., 1], q[..., 0] + q[..., 1] + q[..., 2]
        p0 = np.zeros(q.shape[:-1] + (2,))
        p1 = p0 + l1 * np.stack([np.cos(a1), np.sin(a1)], -1)
        p2 = p1 + l2 * np.stack([np.cos(a2), np.sin(a2)], -1)
        p3 = p2 + l3 * np.stack([np.cos(a3), np.sin(a3)], -1)
        return np.stack([p0, p1, p2, p3], axis=-2)

    def inverse_kinematics(self, x, y, theta):
        """Joint angles placing the base of link 3 at ``(x, y)`` with orientation ``theta``.

        Parameters
        ----------
        x, y, theta : array_like, broadcastable
            Base of link 3 (m) and its orientation (rad).

        Returns
        -------
        q : ndarray, shape (..., 3)
            ``q1`` in ``[-pi, pi)``, ``q2`` on the arm's elbow branch
            (``-acos`` for "up", ``+acos`` for "down"), and
            ``q3 = theta - q1 - q2`` so that ``q1 + q2 + q3 == theta`` exactly.

        Raises
        ------
        ValueError
            When ``(x, y)`` lies outside the annulus
            ``|l1 - l2| <= sqrt(x^2 + y^2) <= l1 + l2``.
        """
        x, y, theta = broadcast_scalars(("x", "y", "theta"), (x, y, theta))
        l1, l2, _ = self.lengths
        c2 = self.cos_q2(x, y)
        bad = np.abs(c2) > 1 + _REACH_TOL
        if np.any(bad):
            i = np.flatnonzero(bad.ravel())[0]
            xi, yi = x.ravel()[i], y.ravel()[i]
            raise ValueError(
                f"(x, y) out of reach at {int(bad.sum())} of {bad.size} point(s), first "
                f"(x, y) = ({xi:.6g}, {yi:.6g}) at distance {math.hypot(xi, yi):.6g} from "
                f"joint 1; reachable distances are {abs(l1 - l2):.6g} <= sqrt(x^2 + y^2) "
                f"<= {l1 + l2:.6g} (= |l1 - l2| and l1 + l2)")
        c2 = np.clip(c2, -1.0, 1.0)
        q2 = np.arccos(c2) * (-1.0 if self.elbow == "up" else 1.0)
        q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
        q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
        return np.stack([q1, q2, theta - q1 - q2], axis=-1)

    def joint_motion(self, x, y, theta, dx=0.0, dy=0.0, dtheta=0.0, ddx=0.0, ddy=0.0, ddtheta=0.0):
        """Joint positions, rates and accelerations of a motion of ``(x, y, theta)``.

        ``q`` from :meth:`inverse_kinematics`, ``dq = J^-1 (dx, dy, dtheta)``,
        ``ddq = J^-1 ((ddx, ddy, ddtheta) - Jdot dq)``.

        Returns
        -------
        q, dq, ddq : ndarray, shape (..., 3)

        Raises
        ------
        ValueError
            Out of reach, or at a kinematic singularity (``sin q2 = 0``) where
            the rates do not determine ``dq``.
        """
        names = ("x", "y", "theta", "dx", "dy", "dtheta", "ddx", "ddy", "ddtheta")
        x, y, theta, dx, dy, dtheta, ddx, ddy, ddtheta = broadcast_scalars(
            names, (x, y, theta, dx, dy, dtheta, ddx, ddy, ddtheta))
        q = self.inverse_kinematics(x, y, theta)
        J = self._regular_jacobian(q)
        dq = np.linalg.solve(J, np.stack([dx, dy, dtheta], axis=-1)[..., None])[..., 0]
        h = _evaluate("h", q, dq, self._params)
        ddq = np.linalg.solve(J, (np.stack([ddx, ddy, ddtheta], axis=-1) - h)[..., None])[..., 0]
        return q, dq, ddq

    def _regular_jacobian(self, q):
        s2 = np.sin(q[..., 1])
        if np.any(np.abs(s2) < 1e-12):
            raise ValueError("kinematic singularity: sin(q2) = 0 (arm stretched or folded), "
                             "the base velocity of link 3 does not determine the joint rates")
        return _evaluate("J", q, np.zeros(3), self._params)

    # -- the model in the paper's coordinates q' = (x, y, theta) ---------------

    def task_space_terms_at(self, x, y, theta, dx, dy, dtheta):
        """The dynamics in the coordinates ``(x, y, theta)`` of eq. (7).

        From ``M ddq + c + g = tau`` with ``q' = fk(q)``, ``dq' = J dq``,
        ``ddq' = J ddq + Jdot dq`` and ``tau = J^T F``:
        ``B = J^-T M J^-1``, ``c' = J^-T (c - M J^-1 Jdot dq)``, ``g' = J^-T g``,
        so that ``B ddq' + c' + g' = (F_x, F_y, F_theta)`` with
        ``F_theta = tau_3 = 0`` for the passive joint.

        Parameters
        ----------
        x, y, theta, dx, dy, dtheta : array_like, broadcastable
            State of the last link; the joint state comes from the arm's elbow branch.

        Returns
        -------
        B : ndarray, shape (..., 3, 3)
            Last row and column ``(-m3 d3 s, m3 d3 c, I3 + m3 d3^2)``.
        c : ndarray, shape (..., 3)
            Last entry 0.
        g : ndarray, shape (..., 3)
            Last entry ``g0 m3 d3 cos(theta)``.
        """
        q, dq, _ = self.joint_motion(x, y, theta, dx, dy, dtheta)
        p = self._params
        J = _evaluate("J", q, dq, p)
        M = _evaluate("M", q, dq, p)
        JT = np.swapaxes(J, -1, -2)
        Jinv = np.linalg.inv(J)
        B = np.linalg.solve(JT, M @ Jinv)
        h = _evaluate("h", q, dq, p)
        rhs = _evaluate("c", q, dq, p) - np.einsum("...ij,...j->...i", M @ Jinv, h)
        c = np.linalg.solve(JT, rhs[..., None])[..., 0]
        g = np.linalg.solve(JT, _evaluate("g", q, dq, p)[..., None])[..., 0]
        return B, c, g

    def pfl_terms_at(self, x, y, theta, dx, dy, dtheta):
        """Terms of the partially linearizing feedback (10), as printed in the paper.

        ``B_hat = B_a - m3^2 d3^2 / (I3 + m3 d3^2) [[s^2, -s c], [-s c, c^2]]`` and
        ``g_hat = g_a - g0 m3 d3 c / (I3 + m3 d3^2) (-m3 d3 s, m3 d3 c)``, with
        ``B_a, c_a, g_a`` the ``(x, y)`` blocks of :meth:`task_space_terms_at`.

        Returns
        -------
        B_hat : ndarray, shape (..., 2, 2)
        c_a, g_hat : ndarray, shape (..., 2)
        """
        B, c, g = self.task_space_terms_at(x, y, theta, dx, dy, dtheta)
        th = np.broadcast_to(np.asarray(theta, dtype=float), c.shape[:-1])
        s, co = np.sin(th), np.cos(th)
        m, d, inertia = self.masses[2], self.com_distances[2], self.inertias[2]
        b33 = inertia + m * d * d
        outer = np.stack([np.stack([s * s, -s * co], -1), np.stack([-s * co, co * co], -1)], -2)
        B_hat = B[..., :2, :2] - (m * m * d * d / b33) * outer
        g_hat = g[..., :2] - (self.g0 * m * d * co / b33)[..., None] * np.stack([-m * d * s, m * d * co], -1)
        return B_hat, c[..., :2], g_hat

    def pfl_forces_at(self, x, y, theta, dx, dy, dtheta, ax, ay):
        """Cartesian forces at the base of link 3 from the PFL (10): ``F_a = B_hat a + c_a + g_hat``.

        Under these forces the base accelerates with ``(ax, ay)`` and the passive
        link follows ``ddtheta = (s ax - c (ay + g0)) / K``, eq. (11).

        Returns
        -------
        F : ndarray, shape (..., 2)
            ``(F_x, F_y)``.
        """
        ax, ay = broadcast_scalars(("ax", "ay"), (ax, ay))
        B_hat, c_a, g_hat = self.pfl_terms_at(x, y, theta, dx, dy, dtheta)
        a = np.stack([ax, ay], axis=-1)
        return np.einsum("...ij,...j->...i", B_hat, a) + c_a + g_hat

    def joint_torques(self, q12, F):
        """Active joint torques from the Cartesian forces at the base of link 3, eq. (8).

        Parameters
        ----------
        q12 : array_like, shape (..., 2) or (..., 3)
            ``(q1, q2)`` (a third component is ignored).
        F : array_like, shape (..., 2)
            ``(F_x, F_y)``.

        Returns
        -------
        tau : ndarray, shape (..., 2)
            ``J(q1, q2)^T F``.
        """
        q12 = trailing_vector(q12, "q12", allowed=(2, 3))
        F = trailing_vector(F, "F", n=2)
        q = np.concatenate([q12[..., :2], np.zeros(q12.shape[:-1] + (1,))], axis=-1)
        J = _evaluate("J", q, np.zeros(3), self._params)[..., :2, :2]
        return np.einsum("...ji,...j->...i", J, F)

    # -- along a plan ---------------------------------------------------------

    def joint_trajectory(self, plan, t):
        """Joint motion along a plan: ``(q, dq, ddq)``, each of shape ``(N, 3)``.

        ``q1`` is unwrapped along ``t`` (so ``q3 = theta - q1 - q2`` is continuous
        too); the accelerations use the plan's ``ddx, ddy, ddtheta``.
        """
        self.check_plan(plan)
        s = plan.sample(np.atleast_1d(np.asarray(t, dtype=float)))
        q, dq, ddq = self.joint_motion(s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.ddx, s.ddy, s.ddtheta)
        q1 = np.unwrap(q[:, 0])
        q = np.stack([q1, q[:, 1], np.asarray(s.theta, dtype=float) - q1 - q[:, 1]], axis=-1)
        return q, dq, ddq

    def nominal_torques(self, plan, t, *, sample=None):
        """Active torques along a plan: (7) with the plan's accelerations, then (8).

        The plan is sampled at ``t``; the arm's inverse kinematics gives
        ``q``; ``F_a`` is the first two rows of (7) with ``qdd' = (ddx, ddy,
        ddtheta)``, the base accelerations of (15) and the link's of (11) that
        the plan carries (the third row then vanishes: the joint is passive);
        ``tau = J^T F_a``, i.e. ``M qdd + c + g`` with ``qdd = J^-1 (qdd' - Jdot
        dq)``.  The PFL route of the paper, (10) with ``a = (ddx, ddy)`` then
        (8), gives the same torques (:meth:`pfl_forces_at`, :meth:`joint_torques`;
        the tests compare the two).

        Parameters
        ----------
        plan : object
            Has ``K``, ``g0`` and ``sample(t)`` returning arrays ``x, y, theta,
            dx, dy, dtheta, ddx, ddy, ddtheta`` of shape ``(N,)``.
        t : array_like, shape (N,)
        sample : PlanSample, optional
            ``plan.sample(t)`` when the caller has it already (it is not recomputed).

        Returns
        -------
        tau : ndarray, shape (N, 2)

        Raises
        ------
        ValueError
            When ``plan.K`` or ``plan.g0`` differ from the arm's (relative 1e-12), or
            ``sample`` is not at the times ``t``.
        """
        self.check_plan(plan)
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = self._sample_at(plan, t, sample)
        q = self.inverse_kinematics(s.x, s.y, s.theta)
        q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
        if np.any(np.abs(np.sin(q2)) < 1e-12):
            self._regular_jacobian(q)           # raises, with the explanation
        # (7) with the plan's (ddx, ddy, ddtheta), then (8): one generated call, joint rates
        # included (maps.generated.task_space_torque_arrays); the PFL (10) gives the same torques
        # (pfl_forces_at, joint_torques)
        tau = evaluate_blocked(task_space_torque_arrays(),
                               (q1, q2, q3, s.dx, s.dy, s.dtheta, s.ddx, s.ddy, s.ddtheta), self._params)
        return np.ascontiguousarray(tau.T)
