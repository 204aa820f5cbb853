"""The interface every arm with a passive last joint provides, with generic dynamics.

Section 3 of De Luca and Oriolo (2002) holds for any ``(n-1) X_a - R_u`` planar
robot: ``n - 1`` active joints of any type (``X = R`` or ``P``) followed by a
passive revolute joint.  Planning happens for the last link alone, in
``(x, y, theta)``, and needs only ``K`` and ``g0``; an arm enters through its
kinematics (to turn the link's motion into joint motion) and its dynamics (to
turn the base accelerations into torques: the PFL (10) and the map (8), or
equivalently joint-space inverse dynamics).  Conventions: ARCHITECTURE.md.
"""

from __future__ import annotations

import math

import numpy as np

from ..util.checks import close, trailing_vector

__all__ = ["PassiveLastJointArm"]

#: |cos q2| may exceed 1 by rounding on the workspace boundary.
_REACH_TOL = 1e-12
_ELBOWS = ("up", "down")


def _check_g0_and_elbow(arm):
    """Validate a frozen arm dataclass's ``g0`` (stored as a float) and ``elbow``, in place."""
    try:
        g0 = float(arm.g0)
    except (TypeError, ValueError):
        raise ValueError(f"g0 must be a finite number, got {arm.g0!r}") from None
    if not math.isfinite(g0):
        raise ValueError(f"g0 must be a finite number, got {arm.g0!r}")
    object.__setattr__(arm, "g0", g0)
    if arm.elbow not in _ELBOWS:
        raise ValueError(f'elbow must be "up" or "down", got {arm.elbow!r}')


def _matvec(A, x):
    return np.einsum("...ij,...j->...i", A, x)



def _evaluate_matrix(func, shape, q, dq, params):
    """A lambdified matrix ``func(q..., dq..., params...)`` of ``shape``, its entries stacked on trailing axes.

    ``q`` and ``dq`` have shape ``(..., n)``; the result ``(...) + shape`` (a column vector comes
    back as ``(..., rows)``).  Constant entries come back from lambdify as Python scalars: they
    are broadcast.
    """
    lead = np.broadcast_shapes(q.shape[:-1], dq.shape[:-1])
    entries = func(*np.moveaxis(q, -1, 0), *np.moveaxis(dq, -1, 0), *params)
    out = np.stack([np.broadcast_to(np.asarray(e, dtype=float), lead) for e in entries], axis=-1)
    return out.reshape(lead + ((shape[0],) if shape[1] == 1 else shape))

class PassiveLastJointArm:
    """What planning and simulation need from a planar arm with a passive last revolute joint.

    A subclass provides the attributes ``K`` (distance of the last link's
    centre of percussion from its base), ``g0`` (gravity along ``-y``) and
    ``n_joints``, and the methods marked *required* below; everything else has
    a generic implementation here in terms of them.  Joint vectors have the
    trailing length ``n_joints``; the passive joint is the last one.  The task
    coordinates are ``q' = (q_1, ..., q_{n-3}, x, y, theta)`` (eq. (7)).

    Required: :meth:`forward_kinematics`, :meth:`inverse_kinematics`,
    :meth:`jacobian`, :meth:`mass_matrix`, :meth:`coriolis`, :meth:`gravity`,
    :meth:`jdot_dq`, :meth:`joint_trajectory`, and for ``n_joints > 3``
    :meth:`task_jacobian`.
    """

    # -- required -------------------------------------------------------------

    def forward_kinematics(self, q):
        """``(x, y, theta)`` of the last link, each of shape ``(...)``. *Required.*"""
        raise NotImplementedError

    def inverse_kinematics(self, x, y, theta):
        """Joint positions of a pose of the last link, shape ``(..., n)``. *Required.*"""
        raise NotImplementedError

    def jacobian(self, q):
        """``d(x, y, theta)/dq``, shape ``(..., 3, n)``. *Required.*"""
        raise NotImplementedError

    def mass_matrix(self, q):
        """Inertia matrix ``M(q)``, shape ``(..., n, n)``. *Required.*"""
        raise NotImplementedError

    def coriolis(self, q, dq):
        """Coriolis and centrifugal vector, shape ``(..., n)``. *Required.*"""
        raise NotImplementedError

    def gravity(self, q):
        """Gravity vector, shape ``(..., n)``. *Required.*"""
        raise NotImplementedError

    def jdot_dq(self, q, dq):
        """``d/dt(task_jacobian) dq``, shape ``(..., n)``. *Required.*"""
        raise NotImplementedError

    def joint_trajectory(self, plan, t):
        """``(q, dq, ddq)`` along a plan, each of shape ``(N, n)``. *Required.*"""
        raise NotImplementedError

    # -- generic --------------------------------------------------------------

    @property
    def n_active(self):
        """Number of active joints, ``n_joints - 1``."""
        return self.n_joints - 1

    @property
    def n_redundant(self):
        """Number of joints planned independently of the last link, ``n_joints - 3`` (section 3.1)."""
        return self.n_joints - 3

    def task_jacobian(self, q):
        """``d q' / dq`` for ``q' = (q_1..q_{n-3}, x, y, theta)``, shape ``(..., n, n)``.

        For ``n = 3`` it is :meth:`jacobian`.
        """
        if self.n_joints != 3:
            raise NotImplementedError("task_jacobian must be provided when n_joints > 3")
        return self.jacobian(q)

    def task_velocity(self, q, dq):
        """Rates ``(dx, dy, dtheta)`` of the last link, each of shape ``(...)``."""
        v = _matvec(self.jacobian(q), trailing_vector(dq, "dq", self.n_joints))
        return v[..., 0], v[..., 1], v[..., 2]

    def singularity_measure(self, q):
        """A number that vanishes where the task Jacobian is singular (here its determinant)."""
        return np.linalg.det(self.task_jacobian(q))

    def inverse_dynamics(self, q, dq, ddq):
        """Joint torques ``tau = M ddq + c + g``, shape ``(..., n)``; ``tau[..., -1]`` ~0 on feasible motions."""
        n = self.n_joints
        q, dq, ddq = trailing_vector(q, "q", n), trailing_vector(dq, "dq", n), trailing_vector(ddq, "ddq", n)
        return _matvec(self.mass_matrix(q), ddq) + self.coriolis(q, dq) + self.gravity(q)

    def forward_dynamics(self, q, dq, tau):
        """Joint accelerations ``M^-1 (tau - c - g)``, shape ``(..., n)``.

        ``tau`` has the ``n - 1`` active torques (the passive one is padded with
        0) or all ``n`` (a nonzero last entry acts on the passive joint).
        """
        n = self.n_joints
        q, dq = trailing_vector(q, "q", n), trailing_vector(dq, "dq", n)
        tau = np.asarray(tau, dtype=float)
        if tau.ndim == 0 or tau.shape[-1] not in (n - 1, n):
            raise ValueError(f"tau must have shape (..., {n - 1}) or (..., {n}), got shape {tau.shape}")
        if not np.all(np.isfinite(tau)):
            raise ValueError("tau must be finite")
        if tau.shape[-1] == n - 1:
            tau = np.concatenate([tau, np.zeros(tau.shape[:-1] + (1,))], axis=-1)
        M = self.mass_matrix(q)
        rhs = tau - self.coriolis(q, dq) - self.gravity(q)
        lead = np.broadcast_shapes(M.shape[:-2], rhs.shape[:-1])
        M, rhs = np.broadcast_to(M, lead + (n, n)), np.broadcast_to(rhs, lead + (n,))
        return np.linalg.solve(M, rhs[..., None])[..., 0]

    def task_space_terms(self, q, dq, *, terms=None):
        """The dynamics in the task coordinates of (7): ``B ddq' + c' + g' = (F_a, 0)``.

        ``B = Jt^-T M Jt^-1``, ``c' = Jt^-T (c - M Jt^-1 Jtdot dq)``,
        ``g' = Jt^-T g`` with ``Jt`` the :meth:`task_jacobian`.

        Parameters
        ----------
        q, dq : array_like, shape (..., n)
        terms : tuple, optional
            :meth:`dynamics_terms` at this one state, when the caller has it already (a closed
            loop's right-hand side): its ``M, c, g, Jt, Jtdot dq`` are used instead of evaluating them.

        Returns
        -------
        B : ndarray, shape (..., n, n)
        c, g : ndarray, shape (..., n)
        """
        if terms is None:
            n = self.n_joints
            q, dq = trailing_vector(q, "q", n), trailing_vector(dq, "dq", n)
            Jt, M, c, g, h = (self.task_jacobian(q), self.mass_matrix(q), self.coriolis(q, dq), self.gravity(q),
                              self.jdot_dq(q, dq))
        else:
            M, c, g, _, Jt, h = terms[:6]
        JinvT = np.swapaxes(np.linalg.inv(Jt), -1, -2)
        MJinv = M @ np.swapaxes(JinvT, -1, -2)
        B = JinvT @ MJinv
        c = _matvec(JinvT, c - _matvec(MJinv, h))
        g = _matvec(JinvT, g)
        return B, c, g

    def pfl_forces(self, q, dq, a, *, terms=None):
        """Generalized forces ``F_a`` on ``(q_1..q_{n-3}, x, y)`` of the PFL (10).

        ``F_a = B_hat a + c_hat + g_hat`` with ``B_hat`` the Schur complement of
        ``b_nn`` (``theta_dd`` eliminated from the passive row of (7)); under
        them ``ddq_a = a`` and ``ddtheta = (s a_x - c (a_y + g0)) / K``, eq. (11).

        Parameters
        ----------
        q, dq : array_like, shape (..., n)
        a : array_like, shape (..., n - 1)
            ``(a_1, ..., a_{n-3}, a_x, a_y)``.
        terms : tuple, optional
            :meth:`dynamics_terms` at this one state (see :meth:`task_space_terms`).

        Returns
        -------
        ndarray, shape (..., n - 1)
        """
        a = trailing_vector(a, "a", self.n_joints - 1)
        B, c, g = self.task_space_terms(q, dq, terms=terms)
        Baa, Bat, btt = B[..., :-1, :-1], B[..., :-1, -1], B[..., -1, -1]
        Bhat = Baa - Bat[..., :, None] * Bat[..., None, :] / btt[..., None, None]
        chat = c[..., :-1] - Bat * (c[..., -1] / btt)[..., None]
        ghat = g[..., :-1] - Bat * (g[..., -1] / btt)[..., None]
        return _matvec(Bhat, a) + chat + ghat

    def torques_from_forces(self, q, F, *, terms=None):
        """Active torques from the task-space forces, eq. (8): ``tau = Jt^T (F_a, 0)``, shape ``(..., n - 1)``.

        ``terms``: :meth:`dynamics_terms` at this one state, whose ``Jt`` is used (see :meth:`task_space_terms`).
        """
        n = self.n_joints
        F = trailing_vector(F, "F", n - 1)
        Jt = self.task_jacobian(trailing_vector(q, "q", n)) if terms is None else terms[4]
        Fa = np.concatenate([F, np.zeros(F.shape[:-1] + (1,))], axis=-1)
        return np.einsum("...ji,...j->...i", Jt, Fa)[..., :-1]

    def check_plan(self, plan):
        """Raise ``ValueError`` unless the plan's ``K`` and ``g0`` are this arm's (relative 1e-12)."""
        for name in ("K", "g0"):
            mine, theirs = float(getattr(self, name)), float(getattr(plan, name))
            if not close(mine, theirs):
                raise ValueError(
                    f"plan.{name} = {theirs!r} but this arm has {name} = {mine!r}: "
                    "the plan was made for another last link or another plane")

    @staticmethod
    def _sample_at(plan, t, sample):
        """``plan.sample(t)``, or ``sample`` when the caller has it at the same times already."""
        if sample is None:
            return plan.sample(t)
        if np.shape(sample.t) == t.shape and np.array_equal(sample.t, t):
            return sample
        raise ValueError("sample must be plan.sample(t) at the same times t")

    def nominal_torques(self, plan, t, *, sample=None):
        """Active torques along a plan by the paper's route: PFL (10) with the plan's accelerations, then (8).

        ``a = (ddq_1..ddq_{n-3}, ddx, ddy)``: the redundant joints' planned
        accelerations (footnote 2) and the base accelerations (15) of the plan.
        ``sample``: ``plan.sample(t)`` when the caller has it already.

        Returns
        -------
        ndarray, shape (N, n - 1)
        """
        self.check_plan(plan)
        t = np.atleast_1d(np.asarray(t, dtype=float))
        q, dq, ddq = self.joint_trajectory(plan, t)
        s = self._sample_at(plan, t, sample)
        a = np.concatenate([ddq[:, : self.n_joints - 3], np.stack([s.ddx, s.ddy], axis=-1)], axis=-1)
        return self.torques_from_forces(q, self.pfl_forces(q, dq, a))

    def nominal_torques_joint_space(self, plan, t):
        """Active torques along a plan by joint-space inverse dynamics on :meth:`joint_trajectory`, ``(N, n - 1)``."""
        self.check_plan(plan)
        q, dq, ddq = self.joint_trajectory(plan, t)
        return self.inverse_dynamics(q, dq, ddq)[:, :-1]

    def passive_torque(self, plan, t):
        """Torque the passive joint would need along a plan, shape ``(N,)``: ~0 when the plan is feasible."""
        self.check_plan(plan)
        q, dq, ddq = self.joint_trajectory(plan, t)
        return self.inverse_dynamics(q, dq, ddq)[:, -1]

    def redundant_reference(self, t):
        """Independent trajectory ``(q_r, dq_r, ddq_r)`` of the first ``n - 3`` joints, each ``(N, n - 3)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        z = np.zeros((t.size, self.n_joints - 3))
        return z, z, z

    def dynamics_terms(self, q, dq):
        """All the closed loop needs at one state: ``(M, c, g, (x, y, theta), Jt, Jtdot dq, measure)``.

        NumPy arrays and, last, the :meth:`singularity_measure` (a float): where the controller divides.
        """
        M = self.mass_matrix(q)
        c = self.coriolis(q, dq)
        g = self.gravity(q)
        x, y, th = self.forward_kinematics(q)
        return (M, c, g, np.array([float(x), float(y), float(th)]), self.task_jacobian(q), self.jdot_dq(q, dq),
                float(self.singularity_measure(q)))
