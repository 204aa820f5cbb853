"""Any planar chain of revolute / prismatic joints whose last (revolute) joint is passive.

:class:`PlanarChain` lambdifies :func:`derivation.chain.derive_chain_model`;
:func:`gantry` (PPR) and :func:`arm_4r` are the chapter's examples;
:class:`RestToRest` plans the redundant joints ``q_1..q_{n-3}`` of an arm with
``n > 3`` independently (section 3.1 and footnote 2).

Conventions (ARCHITECTURE.md): joint 1 at the origin; a revolute joint ``R``
rotates its link by ``q_i`` relative to the previous revolute link (relative
angles); a prismatic joint ``P`` slides by ``q_i`` along a fixed direction
``alpha_i`` of the previous frame and does not rotate it (so ``theta`` is the
sum of the revolute angles); ``(x, y)`` is the axis of the passive joint; the
task coordinates of (7) are ``q' = (q_1, ..., q_{n-3}, x, y, theta)``.
Revolute links are thin uniform rods (centre of mass at ``l/2``, inertia
``m l^2 / 12``); a prismatic carriage is a rod of length ``l_i`` along its
axis, centred on the slider's end (its length only matters when a revolute
joint before it rotates it).  Gravity ``g0`` acts along ``-y``.

General links (issue 26): ``centres`` (per link its centre of mass ``(along, across)`` in its own
frame) and ``inertias`` (its barycentral inertia about z) replace the rods; either one given makes
the chain general, the other then keeps the rod's values.  The rods keep their own generated model
(:func:`derivation.chain.derive_chain_model`), so today's arms compute what they did.  K follows from
the last link, ``K = (I_n + m_n d_n^2) / (m_n d_n)`` with ``d_n = |(a_n, b_n)|``.  A last link whose
centre of mass lies off its axis (``b_n != 0``) keeps the paper's model with ``theta`` measured along the
line from the passive joint to its centre of mass: ``theta = (sum of the revolute angles) + beta``,
``beta = atan2(b_n, a_n)`` (:attr:`PlanarChain.theta_offset`), a constant offset that
:meth:`PlanarChain.forward_kinematics` adds and :meth:`PlanarChain.inverse_kinematics` takes away.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..derivation.chain import check_joint_types, derive_chain_model
from ..util.cache import lambdify
from ..util.checks import broadcast_scalars, trailing_vector
from .base import _REACH_TOL, PassiveLastJointArm, _check_g0_and_elbow, _evaluate_matrix

__all__ = ["PlanarChain", "RestToRest", "arm_4r", "gantry"]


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


@lru_cache(maxsize=None)
def _chain_numeric(types, general=False):
    """Lambdified functions of a chain: vectorised (numpy) ones and one scalar function for the closed loop."""
    import sympy as sp

    m = derive_chain_model(types, general)
    args = (*m.q, *m.dq, *m.params)

    def make(matrix):
        return lambdify(args, list(matrix), modules="numpy", cse=True), matrix.shape

    fns = {name: make(getattr(m, attr)) for name, attr in
           (("M", "M"), ("c", "c"), ("g", "g"), ("J", "jacobian"), ("Jt", "task_jacobian"),
            ("h", "task_jdot_dq"), ("pts", "points"), ("fk", "fk"))}
    fns["E"] = make(sp.Matrix([m.kinetic + m.potential]))
    scalar = [*m.M, *m.c, *m.g, *m.fk, *m.task_jacobian, *m.task_jdot_dq]
    fns["all"] = lambdify(args, scalar, modules="math", cse=True)
    return fns


def _chain_eval(types, general, name, q, dq, params):
    """Evaluate the lambdified matrix ``name`` of the chain ``types``, entries on trailing axes."""
    return _evaluate_matrix(*_chain_numeric(types, general)[name], q, dq, params)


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
        the relative angle ``q_{n-1}`` in ``(-pi, 0)``, as :class:`robots.Arm3R`.
    directions : n floats, optional
        Axis angle ``alpha_i`` of each prismatic joint in the previous frame
        (ignored for revolute joints).  Default: the prismatic joints alternate
        ``0, pi/2, 0, ...`` (x then y for a gantry).
    independent : optional
        Trajectory of the first ``n - 3`` joints (section 3.1): a callable
        ``t -> (q, dq, ddq)`` of arrays ``(N, n - 3)`` such as
        :class:`RestToRest`, or ``n - 3`` constants (frozen joints).  Default:
        frozen at 0.
    centres : n pairs of floats, optional
        Each link's centre of mass ``(along, across)`` in its own frame, m: from the joint axis
        along the link and across it for a revolute link; from the slider's end, in the frame
        turned by ``alpha_i``, for a prismatic carriage.  Default: the rods' ``(l_i / 2, 0)``
        (``(0, 0)`` for a carriage).
    inertias : n floats >= 0, optional
        Each link's barycentral inertia about z, kg m^2.  Default: the rods' ``m_i l_i^2 / 12``.
    source : robots.files.ModelFile, optional
        The MJCF / URDF file the chain was read from (:func:`robots.from_mjcf`): the MuJoCo plant of the
        closed loop then runs the file's own model.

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
    centres: tuple = None
    inertias: tuple = None
    source: object = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        types = check_joint_types(self.types)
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
        if self.general:
            self._check_links()

    def _check_links(self):
        """Fill and check ``centres`` and ``inertias`` of a general chain (the rods' values where not given)."""
        types, n = self.types, self.n_joints
        if self.centres is None:
            cs = tuple((l / 2 if k == "R" else 0.0, 0.0) for k, l in zip(types, self.lengths))
        else:
            try:
                cs = tuple((float(a), float(b)) for a, b in self.centres)
            except (TypeError, ValueError):
                raise ValueError(f"centres must be {n} pairs (along, across) in m, got {self.centres!r}") from None
            if len(cs) != n or not all(math.isfinite(v) for c in cs for v in c):
                raise ValueError(f"centres must be {n} pairs of finite numbers (along, across) in m, "
                                 f"got {self.centres!r}")
        if self.inertias is None:
            inert = tuple(m * l * l / 12 for m, l in zip(self.masses, self.lengths))
        else:
            try:
                inert = tuple(float(v) for v in self.inertias)
            except (TypeError, ValueError):
                raise ValueError(f"inertias must be {n} numbers in kg m^2, got {self.inertias!r}") from None
            if len(inert) != n or not all(math.isfinite(v) and v >= 0 for v in inert):
                raise ValueError(f"inertias must be {n} finite numbers >= 0 in kg m^2 (barycentral, about z), "
                                 f"got {self.inertias!r}")
        object.__setattr__(self, "centres", cs)
        object.__setattr__(self, "inertias", inert)
        if math.hypot(*cs[-1]) == 0.0:
            raise ValueError(f"centres: the last link's centre of mass {cs[-1]} lies on the passive joint's axis "
                             "(d_n = 0): it has no centre of percussion, K = (I_n + m_n d_n^2) / (m_n d_n) is infinite")
        if not (math.isfinite(self.K) and self.K > 0):
            raise ValueError(f"centres, inertias: the last link's K = (I_n + m_n d_n^2) / (m_n d_n) = {self.K!r} "
                             "is not a finite number > 0")

    # -- basic data -----------------------------------------------------------

    @classmethod
    def from_arm3r(cls, arm):
        """The ``"RRR"`` chain with the lengths, masses, g0 and elbow branch of an :class:`robots.Arm3R`."""
        return cls("RRR", lengths=arm.lengths, masses=arm.masses, g0=arm.g0, elbow=arm.elbow)

    @property
    def n_joints(self):
        return len(self.types)

    @property
    def general(self):
        """True when the links are not the default thin rods (``centres`` or ``inertias`` given)."""
        return self.centres is not None or self.inertias is not None

    @property
    def K(self):
        """``(I_n + m_n d_n^2) / (m_n d_n)``, exactly ``2 l_n / 3`` for the rod (returned in that closed form)."""
        if not self.general:
            return 2.0 * self.lengths[-1] / 3.0
        d, m = math.hypot(*self.centres[-1]), self.masses[-1]
        return (self.inertias[-1] + m * d * d) / (m * d)

    @property
    def theta_offset(self):
        """``beta = atan2(b_n, a_n)``: ``theta`` (the line to the last link's centre of mass) minus its frame's angle."""
        return math.atan2(self.centres[-1][1], self.centres[-1][0]) if self.general else 0.0

    @property
    def _params(self):
        if self.general:
            return (*self.lengths, *self.masses, *self.directions, *(c[0] for c in self.centres),
                    *(c[1] for c in self.centres), *self.inertias, self.g0)
        return (*self.lengths, *self.masses, *self.directions, self.g0)

    def _q(self, q):
        return trailing_vector(q, "q", self.n_joints)

    def _eval(self, name, q, dq=None):
        dq = np.zeros(self.n_joints) if dq is None else dq
        return _chain_eval(self.types, self.general, name, q, dq, self._params)

    # -- joint-space model ----------------------------------------------------

    def mass_matrix(self, q):
        """Inertia matrix ``M(q)``, shape ``(..., n, n)``."""
        return self._eval("M", self._q(q))

    def coriolis(self, q, dq):
        """Coriolis and centrifugal vector, shape ``(..., n)``."""
        return self._eval("c", self._q(q), trailing_vector(dq, "dq", self.n_joints))

    def gravity(self, q):
        """Gravity vector, shape ``(..., n)``."""
        return self._eval("g", self._q(q))

    def energy(self, q, dq):
        """Kinetic + potential energy (zero potential at y = 0), shape ``(...)``."""
        return self._eval("E", self._q(q), trailing_vector(dq, "dq", self.n_joints))[..., 0]

    # -- kinematics -----------------------------------------------------------

    def forward_kinematics(self, q):
        """``(x, y, theta)``: the passive joint's axis and the last link's orientation, each ``(...)``."""
        out = self._eval("fk", self._q(q))
        return out[..., 0], out[..., 1], out[..., 2] + self.theta_offset

    def jacobian(self, q):
        """``d(x, y, theta)/dq``, shape ``(..., 3, n)``; its ``(x, y)`` rows are the ``J`` of eq. (8)."""
        return self._eval("J", self._q(q))

    def task_jacobian(self, q):
        """``d q'/dq`` with ``q' = (q_1..q_{n-3}, x, y, theta)``, shape ``(..., n, n)``."""
        return self._eval("Jt", self._q(q))

    def jdot_dq(self, q, dq):
        """``d/dt(task_jacobian) dq``, shape ``(..., n)``."""
        return self._eval("h", self._q(q), trailing_vector(dq, "dq", self.n_joints))

    def joint_points(self, q):
        """Joint axes from the base to the tip, shape ``(..., n + 1, 2)`` (for drawing)."""
        return self._eval("pts", self._q(q))

    def singularity_measure(self, q):
        """``sin q_{n-1}`` when the last two active joints are ``RR`` (0: stretched or folded), else ``det Jt``."""
        q = self._q(q)
        if self.types[-3:-1] == "RR":
            return np.sin(q[..., -2])
        return np.linalg.det(self._eval("Jt", q))           # task_jacobian of the q checked just above

    def _sub_base(self, qr):
        """Position of joint ``n - 2`` and the orientation of its frame for redundant joints ``qr``."""
        r = self.n_joints - 3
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
        x, y, theta = broadcast_scalars(("x", "y", "theta"), (x, y, theta))
        if r:
            qr = self.independent(0.0)[0][0] if redundant is None else trailing_vector(redundant, "redundant", r)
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
            qn = theta - self.theta_offset - phi - qa - qb
        else:
            a1, a2 = self.directions[n - 3], self.directions[n - 2]
            det = math.sin(a2 - a1)
            qa = (lx * math.sin(a2) - ly * math.cos(a2)) / det
            qb = (-lx * math.sin(a1) + ly * math.cos(a1)) / det
            qn = theta - self.theta_offset - phi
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
        vals = broadcast_scalars(names, (x, y, theta, dx, dy, dtheta, ddx, ddy, ddtheta))
        r = self.n_redundant
        lead = vals[0].shape
        if redundant is None:
            q0 = self.independent(0.0)[0][0] if r else np.zeros(0)
            redundant = (q0, np.zeros(r), np.zeros(r))
        qr, dqr, ddqr = (np.broadcast_to(trailing_vector(v, name, r) if r else np.zeros(lead + (0,)), lead + (r,))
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
        self.check_plan(plan)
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
        """``(M, c, g, (x, y, theta), Jt, Jtdot dq, measure)`` at one state, from one generated scalar function.

        ``measure`` is :meth:`singularity_measure` at ``q`` (its ``det Jt`` of this ``Jt``), a float.
        """
        n = self.n_joints
        out = _chain_numeric(self.types, self.general)["all"](*q, *dq, *self._params)
        k = 0
        M = np.array(out[k:k + n * n]).reshape(n, n); k += n * n
        c = np.array(out[k:k + n]); k += n
        g = np.array(out[k:k + n]); k += n
        fk = np.array(out[k:k + 3]); k += 3
        fk[2] += self.theta_offset
        Jt = np.array(out[k:k + n * n], dtype=float).reshape(n, n); k += n * n
        h = np.array(out[k:k + n], dtype=float)
        measure = np.sin(float(q[-2])) if self.types[-3:-1] == "RR" else np.linalg.det(Jt)
        return M, c, g, fk, Jt, h, float(measure)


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
