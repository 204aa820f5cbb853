"""Other robots with a passive last joint: an arm abstraction and a generic planar chain.

Section 3 of De Luca and Oriolo (2002) holds for any ``(n-1) X_a - R_u`` planar
robot: ``n - 1`` active joints of any type (``X = R`` or ``P``) followed by a
passive revolute joint.  Planning happens for the last link alone, in
``(x, y, theta)``, and needs only ``K`` and ``g0``; an arm enters through its
kinematics (to turn the link's motion into joint motion) and its dynamics (to
turn the base accelerations into torques: the PFL (10) and the map (8), or
equivalently joint-space inverse dynamics).

This module provides

- :class:`PassiveLastJointArm`, the interface that planning and simulation need
  from an arm, with generic implementations (inverse and forward dynamics, the
  task-space model of (7), the PFL (10), torques by (8), nominal torques by two
  routes, the passive torque along a plan);  :class:`arm.Arm3R` is one;
- :class:`PlanarChain`, a chain of ``R`` / ``P`` joints of thin uniform rods
  whose equations are derived with :mod:`sympy.physics.mechanics`
  (:func:`derive_chain_model`: the kinematics of :func:`arm.derive_arm_model` generalised to any
  joint string, then Lagrange's equations in closed form);
- :class:`RestToRest`, an independent trajectory for the redundant joints
  ``q_1..q_{n-3}`` of an arm with ``n > 3`` (section 3.1 and footnote 2);
- :func:`simulate_tracking_arm`, the closed loop of section 5 for any such arm
  (modular NumPy, same signature and result as :func:`simulate.simulate_tracking`);
- :func:`g0_tilted`, gravity ``9.81 cos(psi)`` of a tilted plane;
- the cases of the chapter "Other robots" (:func:`case`, :func:`nominal`,
  :func:`tracking`), cached per process.

Conventions (``DESIGN.md``): joint 1 at the origin; a revolute joint ``R``
rotates its link by ``q_i`` relative to the previous revolute link (relative
angles); a prismatic joint ``P`` slides by ``q_i`` along a fixed direction
``alpha_i`` of the previous frame and does not rotate it (so ``theta`` is the
sum of the revolute angles); ``(x, y)`` is the axis of the passive joint; the
task coordinates of (7) are ``q' = (q_1, ..., q_{n-3}, x, y, theta)``.
Revolute links are thin uniform rods (centre of mass at ``l/2``, inertia
``m l^2 / 12``); a prismatic carriage is a rod of length ``l_i`` along its
axis, centred on the slider's end (its length only matters when a revolute
joint before it rotates it).  Gravity ``g0`` acts along ``-y``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

__all__ = [
    "PassiveLastJointArm", "PlanarChain", "ChainModel", "derive_chain_model", "RestToRest", "g0_tilted",
    "gantry", "arm_4r", "simulate_tracking_arm", "predicted_cp_error", "joint_gains",
    "CASES", "case", "nominal", "tracking", "NominalRun", "TrackingRun", "G",
]

#: Standard gravity used for the tilted plane, m/s^2 (as the paper: 9.81).
G = 9.81
# Relative tolerance for matching a plan's K and g0 to the arm's; |cos q2| may exceed 1 by rounding
# on the workspace boundary (both shared with arm.Arm3R).
_PARAM_RTOL = 1e-12
_REACH_TOL = 1e-12
_ELBOWS = ("up", "down")


def g0_tilted(psi, *, degrees=False):
    """Gravity along ``-y`` in a plane tilted by ``psi`` from the vertical: ``9.81 cos(psi)``.

    ``psi = 0`` is the vertical plane, ``psi = 90 deg`` the horizontal one.  Values of
    ``cos(psi)`` within 4e-16 of 0, +-1/2 or +-1 are snapped to them, so that
    ``psi = 90 deg`` gives exactly 0 (not 6e-16) and ``psi = 60 deg`` exactly 4.905.

    Parameters
    ----------
    psi : float
        Tilt angle, radians (degrees with ``degrees=True``), in [0, pi/2].
    degrees : bool

    Returns
    -------
    float

    Examples
    --------
    >>> g0_tilted(90, degrees=True), g0_tilted(60, degrees=True), g0_tilted(0.0)
    (0.0, 4.905, 9.81)
    """
    try:
        psi = float(psi)
    except (TypeError, ValueError):
        raise ValueError(f"psi must be a number, got {psi!r}") from None
    rad = math.radians(psi) if degrees else psi
    if not math.isfinite(rad) or not (-1e-15 <= rad <= math.pi / 2 + 1e-15):
        unit = "deg" if degrees else "rad"
        raise ValueError(f"psi must lie in [0, 90 deg] (the paper's psi in [0, 90 deg]), got {psi!r} {unit}")
    c = math.cos(rad)
    for exact in (0.0, 0.5, 1.0):
        if abs(c - exact) < 4e-16:
            c = exact
    return G * c


# ---------------------------------------------------------------------------
# Small input helpers (the messages name the argument)
# ---------------------------------------------------------------------------

def _vector(value, name, n=3, allowed=None):
    """A finite float array with trailing axis of length ``n`` (or one of ``allowed``)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {value!r}") from None
    ok = allowed if allowed is not None else (n,)
    if arr.ndim == 0 or arr.shape[-1] not in ok:
        want = " or ".join(f"(..., {k})" for k in ok)
        raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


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


def _scalars(names, values):
    """Broadcast finite float arrays; the error names the offending argument."""
    arrs = []
    for name, v in zip(names, values):
        try:
            a = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number or an array of numbers, got {v!r}") from None
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite")
        arrs.append(a)
    try:
        return np.broadcast_arrays(*arrs)
    except ValueError:
        shapes = ", ".join(f"{n}: {a.shape}" for n, a in zip(names, arrs))
        raise ValueError(f"arguments do not broadcast together ({shapes})") from None


def _close(a, b):
    return abs(a - b) <= _PARAM_RTOL * max(abs(a), abs(b))


def _matvec(A, x):
    return np.einsum("...ij,...j->...i", A, x)


# ---------------------------------------------------------------------------
# The interface
# ---------------------------------------------------------------------------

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
        v = _matvec(self.jacobian(q), _vector(dq, "dq", self.n_joints))
        return v[..., 0], v[..., 1], v[..., 2]

    def singularity_measure(self, q):
        """A number that vanishes where the task Jacobian is singular (here its determinant)."""
        return np.linalg.det(self.task_jacobian(q))

    def inverse_dynamics(self, q, dq, ddq):
        """Joint torques ``tau = M ddq + c + g``, shape ``(..., n)``; ``tau[..., -1]`` ~0 on feasible motions."""
        n = self.n_joints
        q, dq, ddq = _vector(q, "q", n), _vector(dq, "dq", n), _vector(ddq, "ddq", n)
        return _matvec(self.mass_matrix(q), ddq) + self.coriolis(q, dq) + self.gravity(q)

    def forward_dynamics(self, q, dq, tau):
        """Joint accelerations ``M^-1 (tau - c - g)``, shape ``(..., n)``.

        ``tau`` has the ``n - 1`` active torques (the passive one is padded with
        0) or all ``n`` (a nonzero last entry acts on the passive joint).
        """
        n = self.n_joints
        q, dq = _vector(q, "q", n), _vector(dq, "dq", n)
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

    def task_space_terms(self, q, dq):
        """The dynamics in the task coordinates of (7): ``B ddq' + c' + g' = (F_a, 0)``.

        ``B = Jt^-T M Jt^-1``, ``c' = Jt^-T (c - M Jt^-1 Jtdot dq)``,
        ``g' = Jt^-T g`` with ``Jt`` the :meth:`task_jacobian`.

        Returns
        -------
        B : ndarray, shape (..., n, n)
        c, g : ndarray, shape (..., n)
        """
        n = self.n_joints
        q, dq = _vector(q, "q", n), _vector(dq, "dq", n)
        Jt = self.task_jacobian(q)
        M = self.mass_matrix(q)
        JinvT = np.swapaxes(np.linalg.inv(Jt), -1, -2)
        MJinv = M @ np.swapaxes(JinvT, -1, -2)
        B = JinvT @ MJinv
        c = _matvec(JinvT, self.coriolis(q, dq) - _matvec(MJinv, self.jdot_dq(q, dq)))
        g = _matvec(JinvT, self.gravity(q))
        return B, c, g

    def pfl_forces(self, q, dq, a):
        """Generalized forces ``F_a`` on ``(q_1..q_{n-3}, x, y)`` of the PFL (10).

        ``F_a = B_hat a + c_hat + g_hat`` with ``B_hat`` the Schur complement of
        ``b_nn`` (``theta_dd`` eliminated from the passive row of (7)); under
        them ``ddq_a = a`` and ``ddtheta = (s a_x - c (a_y + g0)) / K``, eq. (11).

        Parameters
        ----------
        q, dq : array_like, shape (..., n)
        a : array_like, shape (..., n - 1)
            ``(a_1, ..., a_{n-3}, a_x, a_y)``.

        Returns
        -------
        ndarray, shape (..., n - 1)
        """
        a = _vector(a, "a", self.n_joints - 1)
        B, c, g = self.task_space_terms(q, dq)
        Baa, Bat, btt = B[..., :-1, :-1], B[..., :-1, -1], B[..., -1, -1]
        Bhat = Baa - Bat[..., :, None] * Bat[..., None, :] / btt[..., None, None]
        chat = c[..., :-1] - Bat * (c[..., -1] / btt)[..., None]
        ghat = g[..., :-1] - Bat * (g[..., -1] / btt)[..., None]
        return _matvec(Bhat, a) + chat + ghat

    def torques_from_forces(self, q, F):
        """Active torques from the task-space forces, eq. (8): ``tau = Jt^T (F_a, 0)``, shape ``(..., n - 1)``."""
        n = self.n_joints
        F = _vector(F, "F", n - 1)
        Jt = self.task_jacobian(_vector(q, "q", n))
        Fa = np.concatenate([F, np.zeros(F.shape[:-1] + (1,))], axis=-1)
        return np.einsum("...ji,...j->...i", Jt, Fa)[..., :-1]

    def _check_plan(self, plan):
        for name in ("K", "g0"):
            mine, theirs = float(getattr(self, name)), float(getattr(plan, name))
            if not _close(mine, theirs):
                raise ValueError(
                    f"plan.{name} = {theirs!r} but this arm has {name} = {mine!r}: "
                    "the plan was made for another last link or another plane")

    def check_plan(self, plan):
        """Raise ``ValueError`` unless the plan's ``K`` and ``g0`` are this arm's (relative 1e-12)."""
        self._check_plan(plan)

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
        self._check_plan(plan)
        t = np.atleast_1d(np.asarray(t, dtype=float))
        q, dq, ddq = self.joint_trajectory(plan, t)
        s = self._sample_at(plan, t, sample)
        a = np.concatenate([ddq[:, : self.n_joints - 3], np.stack([s.ddx, s.ddy], axis=-1)], axis=-1)
        return self.torques_from_forces(q, self.pfl_forces(q, dq, a))

    def nominal_torques_joint_space(self, plan, t):
        """Active torques along a plan by joint-space inverse dynamics on :meth:`joint_trajectory`, ``(N, n - 1)``."""
        self._check_plan(plan)
        q, dq, ddq = self.joint_trajectory(plan, t)
        return self.inverse_dynamics(q, dq, ddq)[:, :-1]

    def passive_torque(self, plan, t):
        """Torque the passive joint would need along a plan, shape ``(N,)``: ~0 when the plan is feasible."""
        self._check_plan(plan)
        q, dq, ddq = self.joint_trajectory(plan, t)
        return self.inverse_dynamics(q, dq, ddq)[:, -1]

    def redundant_reference(self, t):
        """Independent trajectory ``(q_r, dq_r, ddq_r)`` of the first ``n - 3`` joints, each ``(N, n - 3)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        z = np.zeros((t.size, self.n_joints - 3))
        return z, z, z

    def dynamics_terms(self, q, dq):
        """All the closed loop needs at one state: ``(M, c, g, (x, y, theta), Jt, Jtdot dq)`` (NumPy arrays)."""
        M = self.mass_matrix(q)
        c = self.coriolis(q, dq)
        g = self.gravity(q)
        x, y, th = self.forward_kinematics(q)
        return M, c, g, np.array([float(x), float(y), float(th)]), self.task_jacobian(q), self.jdot_dq(q, dq)


# ---------------------------------------------------------------------------
# Independent trajectories of the redundant joints (section 3.1, footnote 2)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class RestToRest:
    """Rest-to-rest motion of the redundant joints: ``q(t) = q_s + (q_g - q_s) s(t / T)``.

    ``s(lambda) = 35 lambda^4 - 84 lambda^5 + 70 lambda^6 - 20 lambda^7``, the
    7th-degree polynomial (25) with zero rate, acceleration and jerk at both
    ends; held at ``q_g`` after ``T`` (and at ``q_s`` before 0).

    Parameters
    ----------
    start, goal : sequence of float
        Joint values at ``t = 0`` and ``t = T`` (one per redundant joint).
    T : float > 0
    """

    start: tuple
    goal: tuple
    T: float

    def __post_init__(self):
        for name in ("start", "goal"):
            v = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if v.ndim != 1 or not np.all(np.isfinite(v)):
                raise ValueError(f"RestToRest.{name} must be a finite number or 1-D sequence, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(x) for x in v))
        if len(self.start) != len(self.goal):
            raise ValueError(f"RestToRest.start and goal must have the same length, got {len(self.start)} "
                             f"and {len(self.goal)}")
        T = float(self.T)
        if not (math.isfinite(T) and T > 0):
            raise ValueError(f"RestToRest.T must be finite and > 0, got {self.T!r}")
        object.__setattr__(self, "T", T)

    def __call__(self, t):
        """``(q, dq, ddq)`` at times ``t``, each of shape ``(N, len(start))``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        lam = np.clip(t / self.T, 0.0, 1.0)[:, None]
        inside = ((t >= 0) & (t <= self.T))[:, None]
        s = lam**4 * (35 - 84 * lam + 70 * lam**2 - 20 * lam**3)
        ds = 140 * lam**3 * (1 - lam) ** 3 / self.T
        dds = 420 * lam**2 * (1 - lam) ** 2 * (1 - 2 * lam) / self.T**2
        qs, dqg = np.array(self.start), np.array(self.goal) - np.array(self.start)
        return qs + dqg * s, dqg * ds * inside, dqg * dds * inside


@dataclass(frozen=True)
class _Frozen:
    values: tuple

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        q = np.broadcast_to(np.array(self.values, dtype=float), (t.size, len(self.values))).copy()
        return q, np.zeros_like(q), np.zeros_like(q)


# ---------------------------------------------------------------------------
# Symbolic derivation of a chain (lazy, cached per joint string)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ChainModel:
    """A planar chain derived with :mod:`sympy.physics.mechanics` (plain symbols, no functions of time).

    ``M(q) ddq + c(q, dq) + g(q) = tau``.

    Attributes
    ----------
    types : str
        Joint types, e.g. ``"PPR"``.
    q, dq : tuple of Symbol
    lengths, masses, alphas : tuple of Symbol
        ``l_i``, ``m_i`` and the prismatic directions ``alpha_i`` (unused for ``R``).
    g0 : Symbol
    M, c, g : Matrix
    kinetic, potential : Expr
    fk : Matrix
        ``(x, y, theta)`` of the last link.
    task, task_jacobian, task_jdot_dq : Matrix
        ``q' = (q_1..q_{n-3}, x, y, theta)``, ``d q'/dq`` and ``d/dt(d q'/dq) dq``.
    jacobian : Matrix
        ``d fk / dq`` (3 x n).
    points : Matrix
        ``(n + 1) x 2``: the joint axes from joint 1 (the origin) to the tip.
    """

    types: str
    q: tuple
    dq: tuple
    lengths: tuple
    masses: tuple
    alphas: tuple
    g0: object
    M: object
    c: object
    g: object
    kinetic: object
    potential: object
    fk: object
    jacobian: object
    task: object
    task_jacobian: object
    task_jdot_dq: object
    points: object

    @property
    def params(self):
        """``(l_1..l_n, m_1..m_n, alpha_1..alpha_n, g_0)``, the order of the numeric arguments."""
        return (*self.lengths, *self.masses, *self.alphas, self.g0)


def _check_types(types):
    if not isinstance(types, str) or len(types) < 3 or set(types) - {"R", "P"}:
        raise ValueError(f"types must be a string of at least 3 joint types 'R' or 'P', got {types!r}")
    if types[-1] != "R":
        raise ValueError(f"the last (passive) joint must be revolute 'R', got types {types!r}")
    return types


@lru_cache(maxsize=None)
def derive_chain_model(types) -> ChainModel:
    """Derive a chain's equations of motion with Lagrange's method, once per joint string and process.

    The kinematics as in :func:`arm.derive_arm_model` (reference frames,
    points, rigid bodies of :mod:`sympy.physics.mechanics`), for any string of
    ``R`` and ``P`` joints ending with ``R``; point velocities are the time
    derivatives of their positions in the inertial frame.  Lagrange's
    equations are then formed in closed form, a second route next to
    ``LagrangesMethod`` of :func:`arm.derive_arm_model` (and about three times
    faster for four joints): ``M`` is the Hessian of the kinetic energy in the
    rates, ``c_i = sum_jk Gamma_ijk dq_j dq_k`` with the Christoffel symbols
    ``Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2``, and ``g`` the
    gradient of the potential energy of gravity ``g0`` along ``-y``.

    Parameters
    ----------
    types : str

    Returns
    -------
    ChainModel
    """
    import sympy as sp
    import sympy.physics.mechanics as me
    from sympy.simplify.fu import TR10i

    types = _check_types(types)
    n = len(types)
    q_t = tuple(me.dynamicsymbols(f"q1:{n + 1}"))
    t = me.dynamicsymbols._t
    lengths = sp.symbols(f"l_1:{n + 1}", nonnegative=True)
    masses = sp.symbols(f"m_1:{n + 1}", positive=True)
    alphas = sp.symbols(f"alpha_1:{n + 1}", real=True)
    g0 = sp.Symbol("g_0", real=True)

    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    bodies, centres, joints = [], [], [O]
    parent, joint = N, O
    for i, kind in enumerate(types):
        A = me.ReferenceFrame(f"L{i + 1}")
        if kind == "R":
            A.orient_axis(parent, parent.z, q_t[i])
            G = joint.locatenew(f"G{i + 1}", lengths[i] / 2 * A.x)
            nxt = joint.locatenew(f"P{i + 2}", lengths[i] * A.x)
        else:
            # the carriage slides along its axis alpha_i in the parent frame, which it does not rotate
            A.orient_axis(parent, parent.z, alphas[i])
            nxt = joint.locatenew(f"P{i + 2}", q_t[i] * A.x)
            G = nxt
        for P in {G, nxt}:
            P.set_vel(N, P.pos_from(O).dt(N))
        inertia = me.inertia(A, 0, 0, masses[i] * lengths[i] ** 2 / 12)
        bodies.append(me.RigidBody(f"link{i + 1}", G, A, masses[i], (inertia, G)))
        centres.append(G)
        joints.append(nxt)
        if kind == "R":
            parent = A
        joint = nxt

    q = sp.symbols(f"q_1:{n + 1}", real=True)
    dq = sp.symbols(rf"\dot{{q}}_1:{n + 1}", real=True)
    plain = {qt.diff(t): d for qt, d in zip(q_t, dq)}
    plain.update(dict(zip(q_t, q)))

    def tidy(e):
        return TR10i(sp.expand(e))

    # Lagrange's equations in closed form: T = dq^T M dq / 2, so M is the Hessian of T in the rates;
    # c_i = sum_jk Gamma_ijk dq_j dq_k with the Christoffel symbols of M; g = grad V.  M and V are
    # folded (TR10i) once; c and g, their derivatives, then hold no trigonometric products to fold.
    kinetic = sp.expand(me.msubs(sum(b.kinetic_energy(N) for b in bodies), plain))
    M = sp.hessian(kinetic, dq).applyfunc(tidy)
    rates = sp.Matrix(dq)
    kinetic = sp.expand((rates.T * M * rates)[0, 0] / 2)
    potential = tidy(me.msubs(sum(m * g0 * G.pos_from(O).dot(N.y) for m, G in zip(masses, centres)), plain))
    g = sp.Matrix([sp.diff(potential, qi) for qi in q])
    half = sp.Rational(1, 2)
    dM = [M.diff(qk) for qk in q]
    c = sp.Matrix([sum(half * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * dq[j] * dq[k]
                       for j in range(n) for k in range(n)) for i in range(n)]).applyfunc(sp.expand)

    pts = sp.Matrix([[tidy(me.msubs(P.pos_from(O).dot(ax), plain)) for ax in (N.x, N.y)] for P in joints])
    theta = sum((q[i] for i, k in enumerate(types) if k == "R"), sp.Integer(0))
    fk = sp.Matrix([pts[n - 1, 0], pts[n - 1, 1], theta])
    jac = fk.jacobian(q)
    task = sp.Matrix([*q[: n - 3], *fk])
    tjac = task.jacobian(q)
    tjdot = ((tjac * sp.Matrix(dq)).jacobian(q) * sp.Matrix(dq)).applyfunc(sp.factor_terms)
    return ChainModel(types=types, q=q, dq=dq, lengths=lengths, masses=masses, alphas=alphas, g0=g0, M=M, c=c,
                      g=g, kinetic=kinetic, potential=potential, fk=fk, jacobian=jac, task=task,
                      task_jacobian=tjac, task_jdot_dq=tjdot, points=pts)


@lru_cache(maxsize=None)
def _chain_numeric(types):
    """Lambdified functions of a chain: vectorised (numpy) ones and one scalar function for the closed loop."""
    import sympy as sp

    m = derive_chain_model(types)
    args = (*m.q, *m.dq, *m.params)

    def make(matrix):
        return sp.lambdify(args, list(matrix), modules="numpy", cse=True), matrix.shape

    fns = {name: make(getattr(m, attr)) for name, attr in
           (("M", "M"), ("c", "c"), ("g", "g"), ("J", "jacobian"), ("Jt", "task_jacobian"),
            ("h", "task_jdot_dq"), ("pts", "points"), ("fk", "fk"))}
    fns["E"] = make(sp.Matrix([m.kinetic + m.potential]))
    scalar = [*m.M, *m.c, *m.g, *m.fk, *m.task_jacobian, *m.task_jdot_dq]
    fns["all"] = sp.lambdify(args, scalar, modules="math", cse=True)
    return fns


def _chain_eval(types, name, q, dq, params):
    func, shape = _chain_numeric(types)[name]
    lead = np.broadcast_shapes(q.shape[:-1], dq.shape[:-1])
    entries = func(*np.moveaxis(q, -1, 0), *np.moveaxis(dq, -1, 0), *params)
    out = np.stack([np.broadcast_to(np.asarray(e, dtype=float), lead) for e in entries], axis=-1)
    return out.reshape(lead + ((shape[0],) if shape[1] == 1 else shape))


# ---------------------------------------------------------------------------
# The generic planar chain
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PlanarChain(PassiveLastJointArm):
    """A planar chain of revolute / prismatic joints whose last (revolute) joint is passive.

    Parameters
    ----------
    types : str
        Joint types from the base, ``"R"`` or ``"P"``, ending with ``"R"``; at
        least 3 joints.  Inverse kinematics needs the last two active joints to
        be ``"RR"`` or ``"PP"``.
    lengths : n floats
        Rod lengths, m: > 0 for revolute links, >= 0 for prismatic carriages.
    masses : n floats > 0
        kg.
    g0 : float
        Gravity along ``-y`` (``g0_tilted(psi)``); exactly 0.0 for the horizontal plane.
    elbow : {"up", "down"}
        Branch of the last two active joints when they are ``"RR"``: "up" puts
        the relative angle ``q_{n-1}`` in ``(-pi, 0)``, as :class:`arm.Arm3R`.
    directions : n floats, optional
        Axis angle ``alpha_i`` of each prismatic joint in the previous frame
        (ignored for revolute joints).  Default: the prismatic joints alternate
        ``0, pi/2, 0, ...`` (x then y for a gantry).
    independent : optional
        Trajectory of the first ``n - 3`` joints (section 3.1): a callable
        ``t -> (q, dq, ddq)`` of arrays ``(N, n - 3)`` such as
        :class:`RestToRest`, or ``n - 3`` constants (frozen joints).  Default:
        frozen at 0.

    Examples
    --------
    >>> gantry_arm = PlanarChain("PPR", lengths=(0.0, 0.0, 1.0), masses=(10.0, 5.0, 1.0))
    >>> [round(float(v), 12) for v in gantry_arm.forward_kinematics([0.5, 1.0, 0.3])]
    [0.5, 1.0, 0.3]
    """

    types: str = "RRR"
    lengths: tuple = (1.5, 1.5, 1.0)
    masses: tuple = (10.0, 5.0, 1.0)
    g0: float = 0.0
    elbow: str = "up"
    directions: tuple = None
    independent: object = field(default=None, compare=False)

    def __post_init__(self):
        types = _check_types(self.types)
        n = len(types)
        for name in ("lengths", "masses"):
            raw = getattr(self, name)
            try:
                vals = tuple(float(v) for v in raw)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be {n} numbers (one per joint of {types!r}), got {raw!r}") from None
            if len(vals) != n or not all(math.isfinite(v) for v in vals):
                raise ValueError(f"{name} must be {n} finite numbers (one per joint of {types!r}), got {raw!r}")
            object.__setattr__(self, name, vals)
        bad = [i + 1 for i, (k, l) in enumerate(zip(types, self.lengths)) if (l <= 0 if k == "R" else l < 0)]
        if bad:
            raise ValueError(f"lengths must be > 0 for revolute links and >= 0 for prismatic carriages; "
                             f"joint(s) {bad} of {types!r} violate it: {self.lengths}")
        if not all(m > 0 for m in self.masses):
            raise ValueError(f"masses must be > 0, got {self.masses}")
        _check_g0_and_elbow(self)
        if self.directions is None:
            k = 0
            dirs = []
            for kind in types:
                dirs.append((k % 2) * math.pi / 2 if kind == "P" else 0.0)
                k += kind == "P"
        else:
            try:
                dirs = [float(v) for v in self.directions]
            except (TypeError, ValueError):
                raise ValueError(f"directions must be {n} angles in rad, got {self.directions!r}") from None
            if len(dirs) != n or not all(math.isfinite(v) for v in dirs):
                raise ValueError(f"directions must be {n} finite angles in rad, got {self.directions!r}")
            dirs = [d if kind == "P" else 0.0 for d, kind in zip(dirs, types)]
        object.__setattr__(self, "directions", tuple(dirs))
        if types[-3:-1] == "PP" and abs(math.sin(dirs[-2] - dirs[-3])) < 1e-9:
            raise ValueError(f"the prismatic joints {n - 2} and {n - 1} have parallel axes "
                             f"(directions {dirs[-3]:g}, {dirs[-2]:g} rad): they cannot place the last link")
        ind = self.independent
        if n == 3:
            if ind is not None:
                raise ValueError("a 3-joint chain has no redundant joint: independent must be None")
        elif ind is None:
            object.__setattr__(self, "independent", _Frozen((0.0,) * (n - 3)))
        elif not callable(ind):
            try:
                vals = tuple(float(v) for v in np.atleast_1d(ind))
            except (TypeError, ValueError):
                raise ValueError(f"independent must be a callable t -> (q, dq, ddq) or {n - 3} numbers, "
                                 f"got {ind!r}") from None
            if len(vals) != n - 3 or not all(math.isfinite(v) for v in vals):
                raise ValueError(f"independent must hold {n - 3} finite joint value(s), got {ind!r}")
            object.__setattr__(self, "independent", _Frozen(vals))
        elif isinstance(ind, RestToRest) and len(ind.start) != n - 3:
            raise ValueError(f"independent has {len(ind.start)} joint(s) but {types!r} has {n - 3} redundant "
                             "joint(s)")

    # -- basic data -----------------------------------------------------------

    @classmethod
    def from_arm3r(cls, arm):
        """The ``"RRR"`` chain with the lengths, masses, g0 and elbow branch of an :class:`arm.Arm3R`."""
        return cls("RRR", lengths=arm.lengths, masses=arm.masses, g0=arm.g0, elbow=arm.elbow)

    @property
    def n_joints(self):
        return len(self.types)

    @property
    def K(self):
        """``(I_n + m_n d_n^2) / (m_n d_n)``, exactly ``2 l_n / 3`` for the rod (returned in that closed form)."""
        return 2.0 * self.lengths[-1] / 3.0

    @property
    def _params(self):
        return (*self.lengths, *self.masses, *self.directions, self.g0)

    def _q(self, q):
        return _vector(q, "q", self.n_joints)

    def _eval(self, name, q, dq=None):
        dq = np.zeros(self.n_joints) if dq is None else dq
        return _chain_eval(self.types, name, q, dq, self._params)

    # -- joint-space model ----------------------------------------------------

    def mass_matrix(self, q):
        """Inertia matrix ``M(q)``, shape ``(..., n, n)``."""
        return self._eval("M", self._q(q))

    def coriolis(self, q, dq):
        """Coriolis and centrifugal vector, shape ``(..., n)``."""
        return self._eval("c", self._q(q), _vector(dq, "dq", self.n_joints))

    def gravity(self, q):
        """Gravity vector, shape ``(..., n)``."""
        return self._eval("g", self._q(q))

    def energy(self, q, dq):
        """Kinetic + potential energy (zero potential at y = 0), shape ``(...)``."""
        return self._eval("E", self._q(q), _vector(dq, "dq", self.n_joints))[..., 0]

    # -- kinematics -----------------------------------------------------------

    def forward_kinematics(self, q):
        """``(x, y, theta)``: the passive joint's axis and the last link's orientation, each ``(...)``."""
        out = self._eval("fk", self._q(q))
        return out[..., 0], out[..., 1], out[..., 2]

    def jacobian(self, q):
        """``d(x, y, theta)/dq``, shape ``(..., 3, n)``; its ``(x, y)`` rows are the ``J`` of eq. (8)."""
        return self._eval("J", self._q(q))

    def task_jacobian(self, q):
        """``d q'/dq`` with ``q' = (q_1..q_{n-3}, x, y, theta)``, shape ``(..., n, n)``."""
        return self._eval("Jt", self._q(q))

    def jdot_dq(self, q, dq):
        """``d/dt(task_jacobian) dq``, shape ``(..., n)``."""
        return self._eval("h", self._q(q), _vector(dq, "dq", self.n_joints))

    def joint_points(self, q):
        """Joint axes from the base to the tip, shape ``(..., n + 1, 2)`` (for drawing)."""
        return self._eval("pts", self._q(q))

    def singularity_measure(self, q):
        """``sin q_{n-1}`` when the last two active joints are ``RR`` (0: stretched or folded), else ``det Jt``."""
        q = self._q(q)
        if self.types[-3:-1] == "RR":
            return np.sin(q[..., -2])
        return np.linalg.det(self.task_jacobian(q))

    def _sub_base(self, qr):
        """Position of joint ``n - 2`` and the orientation of its frame for redundant joints ``qr``."""
        n, r = self.n_joints, self.n_joints - 3
        lead = qr.shape[:-1]
        q = np.concatenate([qr, np.zeros(lead + (3,))], axis=-1)
        base = self.joint_points(q)[..., r, :]
        phi = np.zeros(lead)
        for i in range(r):
            if self.types[i] == "R":
                phi = phi + qr[..., i]
        return base, phi

    def inverse_kinematics(self, x, y, theta, redundant=None):
        """Joint positions placing the last link at ``(x, y, theta)``.

        Parameters
        ----------
        x, y, theta : array_like, broadcastable
        redundant : array_like, shape (..., n - 3), optional
            Values of the first ``n - 3`` joints; default: the independent
            trajectory at ``t = 0``.

        Returns
        -------
        ndarray, shape (..., n)
            For ``RR``: the first of the two in ``[-pi, pi)``, the second on the
            elbow branch; the passive angle closes ``theta`` exactly.

        Raises
        ------
        ValueError
            Out of reach of the last two active joints, or when they are neither ``RR`` nor ``PP``.
        """
        n, r = self.n_joints, self.n_joints - 3
        pair = self.types[-3:-1]
        if pair not in ("RR", "PP"):
            raise ValueError(f"inverse kinematics is implemented when the last two active joints are 'RR' or "
                             f"'PP'; {self.types!r} has {pair!r}")
        x, y, theta = _scalars(("x", "y", "theta"), (x, y, theta))
        if r:
            qr = self.independent(0.0)[0][0] if redundant is None else _vector(redundant, "redundant", r)
            qr = np.broadcast_to(qr, x.shape + (r,))
        else:
            qr = np.zeros(x.shape + (0,))
        base, phi = self._sub_base(qr)
        dx, dy = x - base[..., 0], y - base[..., 1]
        cph, sph = np.cos(phi), np.sin(phi)
        lx, ly = cph * dx + sph * dy, -sph * dx + cph * dy          # target in the sub-chain's frame
        if pair == "RR":
            la, lb = self.lengths[n - 3], self.lengths[n - 2]
            c2 = (lx * lx + ly * ly - la * la - lb * lb) / (2 * la * lb)
            bad = np.abs(c2) > 1 + _REACH_TOL
            if np.any(bad):
                i = np.flatnonzero(bad.ravel())[0]
                d = math.hypot(lx.ravel()[i], ly.ravel()[i])
                raise ValueError(
                    f"(x, y) out of reach at {int(bad.sum())} of {bad.size} point(s), first (x, y) = "
                    f"({x.ravel()[i]:.6g}, {y.ravel()[i]:.6g}) at distance {d:.6g} from joint {n - 2}; "
                    f"reachable distances are {abs(la - lb):.6g} to {la + lb:.6g}")
            qb = np.arccos(np.clip(c2, -1.0, 1.0)) * (-1.0 if self.elbow == "up" else 1.0)
            qa = np.arctan2(ly, lx) - np.arctan2(lb * np.sin(qb), la + lb * np.cos(qb))
            qa = (qa + np.pi) % (2 * np.pi) - np.pi
            qn = theta - phi - qa - qb
        else:
            a1, a2 = self.directions[n - 3], self.directions[n - 2]
            det = math.sin(a2 - a1)
            qa = (lx * math.sin(a2) - ly * math.cos(a2)) / det
            qb = (-lx * math.sin(a1) + ly * math.cos(a1)) / det
            qn = theta - phi
        return np.concatenate([qr, np.stack([qa, qb, qn], axis=-1)], axis=-1)

    def joint_motion(self, x, y, theta, dx=0.0, dy=0.0, dtheta=0.0, ddx=0.0, ddy=0.0, ddtheta=0.0,
                     redundant=None):
        """Joint positions, rates and accelerations of a motion of the last link.

        ``dq = Jt^-1 dq'``, ``ddq = Jt^-1 (ddq' - Jtdot dq)``.

        Parameters
        ----------
        redundant : (q_r, dq_r, ddq_r), optional
            Arrays ``(..., n - 3)`` of the redundant joints (default: frozen at the
            independent trajectory's start).

        Raises
        ------
        ValueError
            Out of reach, or at a kinematic singularity.
        """
        names = ("x", "y", "theta", "dx", "dy", "dtheta", "ddx", "ddy", "ddtheta")
        vals = _scalars(names, (x, y, theta, dx, dy, dtheta, ddx, ddy, ddtheta))
        r = self.n_redundant
        lead = vals[0].shape
        if redundant is None:
            q0 = self.independent(0.0)[0][0] if r else np.zeros(0)
            redundant = (q0, np.zeros(r), np.zeros(r))
        qr, dqr, ddqr = (np.broadcast_to(_vector(v, name, r) if r else np.zeros(lead + (0,)), lead + (r,))
                         for v, name in zip(redundant, ("q_r", "dq_r", "ddq_r")))
        q = self.inverse_kinematics(vals[0], vals[1], vals[2], redundant=qr if r else None)
        Jt = self._regular_task_jacobian(q)
        rates = np.concatenate([dqr, np.stack(vals[3:6], axis=-1)], axis=-1)
        dq = np.linalg.solve(Jt, rates[..., None])[..., 0]
        acc = np.concatenate([ddqr, np.stack(vals[6:9], axis=-1)], axis=-1)
        ddq = np.linalg.solve(Jt, (acc - self.jdot_dq(q, dq))[..., None])[..., 0]
        return q, dq, ddq

    def _regular_task_jacobian(self, q):
        m = self.singularity_measure(q)
        if np.any(np.abs(m) < 1e-12):
            raise ValueError(f"kinematic singularity of the {self.types} chain (the last two active joints "
                             "stretched, folded or aligned): the base velocity of the last link does not "
                             "determine the joint rates")
        return self.task_jacobian(q)

    def redundant_reference(self, t):
        """The independent trajectory ``(q_r, dq_r, ddq_r)`` at ``t``, each ``(N, n - 3)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.n_redundant == 0:
            z = np.zeros((t.size, 0))
            return z, z, z
        return tuple(np.asarray(v, dtype=float).reshape(t.size, self.n_redundant) for v in self.independent(t))

    def joint_trajectory(self, plan, t):
        """Joint motion along a plan, ``(q, dq, ddq)`` each ``(N, n)``; the redundant joints follow ``independent``.

        The first active angle of an ``RR`` pair is unwrapped along ``t``, so all
        angles are continuous.
        """
        self._check_plan(plan)
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = plan.sample(t)
        red = self.redundant_reference(t)
        q, dq, ddq = self.joint_motion(s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.ddx, s.ddy, s.ddtheta,
                                       redundant=red)
        if self.types[-3:-1] == "RR":
            n = self.n_joints
            qa = np.unwrap(q[:, n - 3])
            q[:, n - 1] += q[:, n - 3] - qa
            q[:, n - 3] = qa
        return q, dq, ddq

    def dynamics_terms(self, q, dq):
        """``(M, c, g, (x, y, theta), Jt, Jtdot dq)`` at one state, from one generated scalar function."""
        n = self.n_joints
        out = _chain_numeric(self.types)["all"](*q, *dq, *self._params)
        k = 0
        M = np.array(out[k:k + n * n]).reshape(n, n); k += n * n
        c = np.array(out[k:k + n]); k += n
        g = np.array(out[k:k + n]); k += n
        fk = np.array(out[k:k + 3]); k += 3
        Jt = np.array(out[k:k + n * n], dtype=float).reshape(n, n); k += n * n
        h = np.array(out[k:k + n], dtype=float)
        return M, c, g, fk, Jt, h


def gantry(masses=(10.0, 5.0, 1.0), l3=1.0, g0=0.0):
    """The PPR gantry: carriages along x and y carrying the passive link.

    Joint 1 is the bridge (``q_1 = x``, moving everything), joint 2 the carriage
    on it (``q_2 = y``), joint 3 the passive revolute joint (``q_3 = theta``).
    The default masses are those of the paper's 3R arm (10, 5, 1 kg): the bridge
    moves 16 kg, the carriage 6 kg.
    """
    return PlanarChain("PPR", lengths=(0.0, 0.0, l3), masses=masses, g0=g0, directions=(0.0, math.pi / 2, 0.0))


def arm_4r(independent=None, lengths=(0.5, 1.5, 1.5, 1.0), masses=(10.0, 10.0, 5.0, 1.0), g0=0.0, elbow="up"):
    """A 4R arm: the paper's 3R arm (1.5, 1.5, 1.0 m; 10, 5, 1 kg) on a rotating 0.5 m, 10 kg first link."""
    return PlanarChain("RRRR", lengths=lengths, masses=masses, g0=g0, elbow=elbow, independent=independent)


# ---------------------------------------------------------------------------
# Closed-loop tracking for any arm (section 5, law (26))
# ---------------------------------------------------------------------------

def joint_gains(poles=(-2.0, -2.0)):
    """PD gains ``(k_d, k_p)`` placing the redundant joints' error poles: ``s^2 + k_d s + k_p``."""
    p = np.asarray(poles, dtype=complex)
    if p.shape != (2,) or not np.all(np.isfinite(p)) or np.any(p.real >= 0):
        raise ValueError(f"joint_poles must be 2 finite values with negative real parts, got {poles!r}")
    c = np.poly(p)
    if np.abs(c.imag).max() > 1e-9 * np.abs(c).max():
        raise ValueError(f"complex joint_poles must be a conjugate pair, got {poles!r}")
    return float(c[1].real), float(c[2].real)


def simulate_tracking_arm(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=(-2, -2, -2, -2),
                          joint_poles=(-2.0, -2.0), t_eval=None, rtol=1e-9, atol=1e-9, method="DOP853",
                          rho_min=1e-6, blowup=1e6, max_nfev=50_000, plant=None, torque_limit=None,
                          measurement_noise=None):
    """Closed-loop tracking of a plan by any :class:`PassiveLastJointArm` (same result type as ``simulate_tracking``).

    The controller of section 5, modular: measured ``(q, dq)`` -> forward
    kinematics and ``dq' = Jt dq`` -> task state ``(x, y, theta, dx, dy,
    dtheta)`` -> flat coordinates (13)-(19) -> law (26) -> (21) -> (15) gives
    ``(a_x, a_y)``; the redundant joints get the computed-torque acceleration
    ``a_r = ddq_rd + k_d (dq_rd - dq_r) + k_p (q_rd - q_r)`` towards their
    independent trajectory (in the PFL coordinates ``ddq_r = a_r`` exactly, eq.
    (11), so their error obeys ``s^2 + k_d s + k_p``); the PFL (10) gives the
    forces ``F_a`` and (8) ``tau = Jt^T (F_a, 0)``.  The compensator (17)-(18)
    is integrated with the arm.

    Parameters
    ----------
    arm : PassiveLastJointArm
        The controller's model (an :class:`arm.Arm3R` works too); its ``K`` and
        ``g0`` must be the plan's.
    plan : Plan
    q0, dq0 : array_like, shape (n,)
        Initial (measured) joint state; ``dq0`` defaults to rest.
    xi0, eta0 : float
        Initial compensator state.
    poles : 4 numbers
        Eigenvalues of each CP error chain (:func:`tracking.tracking_gains`).
    joint_poles : 2 numbers
        Eigenvalues of each redundant joint's error (ignored for n = 3).
    t_eval, rtol, atol, method, rho_min, blowup, max_nfev
        As :func:`simulate.simulate_tracking`.
    plant : PassiveLastJointArm, optional
        The arm actually driven (same joint count), default ``arm``.
    torque_limit : float or n - 1 floats, optional
        Clip the commands to ``|tau_i| <= limit_i``; ``extra`` then records
        ``tau_demanded``, ``saturated`` and ``saturated_times``.
    measurement_noise : callable, optional
        ``noise(t) -> (2 n,)`` added to the measured ``(q, dq)`` that the
        controller sees (the plant moves on the true state), deterministic in
        ``t``; an attribute ``period`` caps the solver's step.  As in
        :func:`simulate.simulate_tracking`.

    Returns
    -------
    simulate.SimulationResult
        ``q, dq`` of shape ``(N, n)``, ``tau`` ``(N, n - 1)``; ``extra`` holds
        ``gains``, ``joint_gains`` and, for n > 3, ``joint_error`` ``(N, n - 3)``
        (desired minus actual redundant joints).
    """
    from . import flat as F
    from .fused import desired_flat_function
    from . import simulate as S
    from .simulate import SimulationResult, _check_tolerances, _cp, _events, _integrate, _output_times
    from .tracking import tracking_gains

    if not isinstance(arm, PassiveLastJointArm):
        raise ValueError(f"arm must be a PassiveLastJointArm (e.g. PlanarChain or Arm3R), got {type(arm).__name__}")
    plant = arm if plant is None else plant
    if not isinstance(plant, PassiveLastJointArm) or plant.n_joints != arm.n_joints:
        raise ValueError(f"plant must be a PassiveLastJointArm with {arm.n_joints} joints, got {plant!r}")
    _check_tolerances(rtol, atol)
    arm._check_plan(plan)
    n, r = arm.n_joints, arm.n_joints - 3
    t_out = _output_times(plan, t_eval)
    q0 = F._vector("q0", q0, n, f"values (shape ({n},))")
    dq0 = np.zeros(n) if dq0 is None else F._vector("dq0", dq0, n, f"values (shape ({n},))")
    xi0, eta0 = (float(F._vector(nm, [v], 1)[0]) for nm, v in (("xi0", xi0), ("eta0", eta0)))
    if not (np.isfinite(rho_min) and rho_min > 0):
        raise ValueError(f"rho_min must be finite and > 0, got {rho_min!r}")
    gains = tracking_gains(poles)
    f3, f2, f1, f0 = (float(v) for v in gains)
    kd, kp = joint_gains(joint_poles) if r else (0.0, 0.0)
    K, g0 = plan.K, plan.g0
    limit = None
    if torque_limit is not None:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n - 1,)).copy()
        if not np.all(np.isfinite(limit) & (limit > 0)):
            raise ValueError(f"torque_limit must be positive and finite (one value or one per active joint), "
                             f"got {torque_limit!r}")
    noise = measurement_noise
    max_step = S._noise_max_step(noise, 2 * n)
    desired = desired_flat_function(plan)
    comp = F._compiled()
    control, feedback, flat_of = comp["control"], comp["feedback"], comp["flat_scalar"]
    reference = arm.redundant_reference if r else None

    def controller(t, z):
        if noise is not None:
            z = np.array(z, dtype=float)
            z[:2 * n] += noise(t)
        q, dq, xi, eta = z[:n], z[n:2 * n], z[2 * n], z[2 * n + 1]
        M, c, g, fk, Jt, h = arm.dynamics_terms(q, dq)
        rates = Jt @ dq
        x, y, th = fk
        dx, dy, dth = rates[-3:]
        y_act = flat_of(x, y, th, dx, dy, dth, xi, eta, K, g0)          # (y1, y2, y1', y2', ...)
        yd = desired(t)
        v = [yd[8 + i] + f3 * (yd[6 + i] - y_act[6 + i]) + f2 * (yd[4 + i] - y_act[4 + i])
             + f1 * (yd[2 + i] - y_act[2 + i]) + f0 * (yd[i] - y_act[i]) for i in range(2)]
        sigma = control(th, dth, xi, eta, v[0], v[1], K, g0)            # (21)
        ax, ay, _ = feedback(th, dth, xi, sigma[1], K, g0)              # (15)
        if r:
            qrd, dqrd, ddqrd = (a[0] for a in reference(t))
            ar = ddqrd + kd * (dqrd - dq[:r]) + kp * (qrd - q[:r])
            a = np.concatenate([ar, [ax, ay]])
        else:
            a = np.array([ax, ay])
        # task-space model (7), PFL (10), torque map (8)
        JinvT = np.linalg.inv(Jt).T
        MJinv = M @ JinvT.T
        B = JinvT @ MJinv
        ct = JinvT @ (c - MJinv @ h)
        gt = JinvT @ g
        Bat, btt = B[:-1, -1], B[-1, -1]
        Fa = B[:-1, :-1] @ a - Bat * ((Bat @ a) / btt) + ct[:-1] - Bat * (ct[-1] / btt) + gt[:-1] - Bat * (gt[-1] / btt)
        tau = Jt[:-1, :-1].T @ Fa
        return tau, float(sigma[0]), (M, c, g)

    same = plant is arm and noise is None

    def rhs(t, z):
        tau, s1, terms = controller(t, z)
        if limit is not None:
            tau = np.clip(tau, -limit, limit)
        q, dq = z[:n], z[n:2 * n]
        M, c, g = terms if same else plant.dynamics_terms(q, dq)[:3]
        ddq = np.linalg.solve(M, np.concatenate([tau, [0.0]]) - c - g)
        return np.concatenate([dq, ddq, [z[2 * n + 1], s1]])

    def rho_of(t, z):
        q = z[:n] if np.ndim(z) == 1 else z[:n].T
        return z[2 * n] + g0 * np.sin(np.asarray(arm.forward_kinematics(q)[2]))

    z0 = np.concatenate([q0, dq0, [xi0, eta0]])
    rho0 = float(rho_of(0.0, z0))
    if abs(rho0) < rho_min:
        raise ValueError(f"xi0 gives rho = xi0 + g0 sin(theta0) = {rho0:.3g} at t = 0: the controller is "
                         "singular there; choose xi0 with |rho| > rho_min")
    singular, _, diverged = _events(rho_of, rho_min, np.sign(rho0), blowup)

    def kinematic(t, z):
        return abs(float(arm.singularity_measure(z[:n]))) - 1e-6
    kinematic.terminal, kinematic.direction = True, -1

    step = {"max_step": max_step}
    t, z, status, message, t_stop, nfev = _integrate(rhs, z0, plan, t_out, [singular, kinematic, diverged],
                                                     rtol, atol, method, max_nfev, **step)
    if status == "singular":
        message += f" (|rho| = {abs(float(rho_of(t[-1], z[-1]))):.3g})"
    elif status == "elbow singular":
        status = "kinematic singular"
        message = f"the arm reached a kinematic singularity (singularity measure < 1e-6) at t = {t_stop:.6g} s"
    tau = np.array([controller(tk, zk)[0] for tk, zk in zip(t, z)]).reshape(-1, n - 1)
    extra = {"gains": gains, "joint_gains": (kd, kp)}
    if limit is not None:
        saturated = np.abs(tau) > limit
        extra.update(tau_demanded=tau, saturated=saturated, saturated_times=t[saturated.any(axis=1)])
        tau = np.clip(tau, -limit, limit)
    q = z[:, :n]
    if r:
        extra["joint_error"] = arm.redundant_reference(t)[0] - q[:, :r]
    cp = _cp(arm, q)
    yd = plan.flat(np.clip(t, 0, plan.T), 0)[:, 0]
    return SimulationResult(
        t=t, q=q, dq=z[:, n:2 * n], xi=z[:, 2 * n], eta=z[:, 2 * n + 1], rho=np.asarray(rho_of(t, z.T)),
        tau=tau, cp=cp, cp_error=yd - cp, status=status, message=message, t_stop=t_stop, nfev=nfev, extra=extra)


def predicted_cp_error(arm, plan, q0, dq0, xi0, eta0, t, poles=(-2, -2, -2, -2)):
    """CP error ``y_d - y`` that the linear error dynamics of (26) predict from the initial state.

    Each component obeys ``e'''' + f3 e''' + f2 e'' + f1 e' + f0 e = 0``; its
    initial value and derivatives 1-3 are the desired flat coordinates at
    ``t = 0`` minus those of the arm's initial state (13)-(19).  Independent of
    the simulation: ``e(t) = C expm(A t) e(0)``.

    Returns
    -------
    ndarray, shape (N, 2)
    """
    from . import flat as F
    from .tracking import chain_of_integrators, tracking_gains

    q0 = np.asarray(q0, dtype=float)
    x, y, th = (float(v) for v in arm.forward_kinematics(q0))
    dx, dy, dth = (float(v) for v in arm.task_velocity(q0, np.asarray(dq0, dtype=float)))
    actual = F.flat_from_state(x, y, th, dx, dy, dth, xi0, eta0, K=plan.K, g0=plan.g0)
    e0 = plan.flat([0.0], 3)[0] - actual                        # (4, 2)
    A, B = chain_of_integrators()
    f = tracking_gains(poles)                                   # [f3 f2 f1 f0]
    Acl = A - B @ f[::-1][None, :]
    return _free_response(Acl, e0, t)[:, 0]


def _free_response(A, e0, t):
    """``expm(A t_k) e0`` for increasing ``t``, shape ``(N,) + e0.shape``.

    Marches ``e(t_k) = expm(A (t_k - t_{k-1})) e(t_{k-1})``: one ``expm`` per distinct step
    (one on a uniform grid).
    """
    from scipy.linalg import expm

    t = np.atleast_1d(np.asarray(t, dtype=float))
    if t.ndim != 1 or np.any(np.diff(t) < 0):
        raise ValueError("t must be a 1-D array of increasing times")
    steps = {}
    e = expm(A * t[0]) @ e0
    out = [e]
    for dt in np.diff(t):
        key = round(float(dt), 12)
        if key not in steps:
            steps[key] = expm(A * dt)
        e = steps[key] @ e
        out.append(e)
    return np.array(out)


# ---------------------------------------------------------------------------
# The chapter's cases (cached)
# ---------------------------------------------------------------------------

#: Tilt of the plane for the tilted 3R case, degrees.
TILT_DEG = 60.0

CASES = {
    # name: (description, start (x, y, theta_deg), goal, T, xi, g0, off-path start (x, y, theta_deg), q_r error)
    "gantry": ("PPR gantry, horizontal plane: the transfer of section 5.1.1",
               (0.5, 1.0, 0.0), (1.5, 2.0, 45.0), 10.0, (-0.1, -0.1), 0.0, (0.5, 0.9, 15.0)),
    "4r": ("4R arm, vertical plane: the slow inverted transfer of section 5.2.1 while joint 1 turns by 30 deg",
           (0.75, 1.0, 90.0), (1.75, 1.0, 90.0), 5.0, (0.0, 0.0), G, (0.75, 0.95, 95.0)),
    "tilted": ("3R arm on a plane tilted by psi = 60 deg (g0 = 4.905): an inverted transfer in T = 4 s",
               (0.75, 1.0, 90.0), (1.75, 1.0, 90.0), 4.0, (0.0, 0.0), None, (0.75, 0.95, 95.0)),
}
#: Redundant joint of the 4R case: rest-to-rest from 0 to 30 deg over the plan; its start error in tracking.
Q1_GOAL_DEG = 30.0
Q1_START_ERROR_DEG = 5.0
_POINTS = {"gantry": 1001, "4r": 501, "tilted": 401}


def _case_name(name):
    if name not in CASES:
        raise ValueError(f"case must be one of {sorted(CASES)}, got {name!r}")
    return name


@lru_cache(maxsize=None)
def case(name):
    """``(plan, arm)`` of a chapter case: ``"gantry"``, ``"4r"`` or ``"tilted"`` (arms are :class:`PlanarChain`)."""
    from .arm import Arm3R
    from .planning import LinkState, plan_transfer

    _, start, goal, T, xi, g0, _ = CASES[_case_name(name)]
    g0 = g0_tilted(TILT_DEG, degrees=True) if g0 is None else g0
    if name == "gantry":
        arm = gantry(g0=g0)
    elif name == "4r":
        arm = arm_4r(RestToRest((0.0,), (math.radians(Q1_GOAL_DEG),), T), g0=g0)
    else:
        # the paper's 3R arm, as its "RRR" chain (equal to Arm3R to round-off, see the tests): no
        # second derivation in the process
        arm = PlanarChain.from_arm3r(Arm3R(lengths=(1.5, 1.5, 1.0), masses=(10.0, 5.0, 1.0), g0=g0))
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in (start, goal))
    return plan_transfer(s, g, T, K=arm.K, g0=g0, xi=xi), arm


@dataclass(frozen=True)
class NominalRun:
    """A case's plan along ``t``: joint motion, torques by two routes, passive torque."""

    t: np.ndarray
    sample: object
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray            # PFL (10) + (8)
    tau_joint_space: np.ndarray
    passive: np.ndarray        # tau_n by inverse dynamics

    @property
    def route_difference(self):
        """max |tau_PFL - tau_joint_space| over the run, N m (or N)."""
        return float(np.abs(self.tau - self.tau_joint_space).max())

    @property
    def max_passive(self):
        return float(np.abs(self.passive).max())


@lru_cache(maxsize=None)
def nominal(name):
    """The nominal motion of a case (cached): joint motion, torques by (10) + (8) and by inverse dynamics."""
    plan, arm = case(name)
    t = np.linspace(0.0, plan.T, _POINTS[_case_name(name)])
    q, dq, ddq = arm.joint_trajectory(plan, t)
    tau = arm.nominal_torques(plan, t)
    tau_js = arm.inverse_dynamics(q, dq, ddq)
    return NominalRun(t, plan.sample(t), q, dq, ddq, tau, tau_js[:, :-1], tau_js[:, -1])


@dataclass(frozen=True)
class TrackingRun:
    """A closed-loop run from an off-path start, with the error that (s+2)^4 predicts."""

    result: object
    q0: np.ndarray
    predicted: np.ndarray       # (N, 2)
    initial_error: float        # |CP error| at t = 0, m

    @property
    def prediction_gap(self):
        """max |simulated - predicted CP error| over the run, m."""
        return float(np.abs(self.result.cp_error - self.predicted).max())

    @property
    def final_error(self):
        return float(np.abs(self.result.cp_error[-1]).max())

    @property
    def joint_prediction_gap(self):
        """For n > 3: max |simulated - predicted redundant-joint error| (rad), else None.

        The prediction is ``expm([[0, 1], [-k_p, -k_d]] t)`` applied to the initial error
        (the arm starts at rest on a trajectory at rest, so the rate error starts at 0).
        """
        r = self.result
        if "joint_error" not in r.extra:
            return None
        kd, kp = r.extra["joint_gains"]
        e0 = r.extra["joint_error"][0]
        A = np.array([[0.0, 1.0], [-kp, -kd]])
        pred = _free_response(A, np.stack([e0, np.zeros_like(e0)]), r.t)[:, 0, :]
        return float(np.abs(r.extra["joint_error"] - pred).max())


@lru_cache(maxsize=None)
def tracking(name):
    """Closed loop of a case (poles -2) from the off-path start of :data:`CASES` (cached).

    The start is the off-path pose of the last link at rest, with the 4R's first
    joint 5 deg off its trajectory; the compensator starts at the plan's
    ``(xi_s, 0)``.
    """
    plan, arm = case(name)
    _, _, _, _, xi, _, off = CASES[_case_name(name)]
    x0, y0, th0 = off
    r = arm.n_joints - 3
    redundant = np.full(r, math.radians(Q1_START_ERROR_DEG)) if r else None
    if r:
        q0 = arm.inverse_kinematics(x0, y0, math.radians(th0), redundant=redundant)
    else:
        q0 = arm.inverse_kinematics(x0, y0, math.radians(th0))
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.zeros(arm.n_joints)
    t = np.linspace(0.0, plan.T, _POINTS[name])
    res = simulate_tracking_arm(arm, plan, q0, dq0, xi0=xi[0], eta0=0.0, t_eval=t)
    pred = predicted_cp_error(arm, plan, q0, dq0, xi[0], 0.0, res.t)
    return TrackingRun(res, q0, pred, float(np.hypot(*res.cp_error[0])))
