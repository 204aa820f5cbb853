"""Equations of motion of any planar chain of revolute (R) and prismatic (P) joints.

The kinematics as in :mod:`.arm3r` (reference frames, points and rigid bodies of
:mod:`sympy.physics.mechanics`) for any joint string ending with ``R``, then
Lagrange's equations in closed form.  :class:`robots.PlanarChain` lambdifies them.

Two models per joint string: the thin uniform rods of the conventions (``general=False``: centre of
mass at ``l_i / 2``, ``I_i = m_i l_i^2 / 12``), and general links (``general=True``): each link's
centre of mass at ``(a_i, b_i)`` in its own frame (along and across the link; for a prismatic
carriage from the slider's end, in the frame turned by ``alpha_i``) and its barycentral inertia
``I_i`` about z, as symbols.  The rods stay a model of their own, so that their generated code,
and every number computed from it, is what it was.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

__all__ = ["ChainModel", "check_joint_types", "derive_chain_model"]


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
    along, across, inertias : tuple of Symbol
        ``a_i``, ``b_i``, ``I_i`` of general links; empty for the rods.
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
    along: tuple = ()
    across: tuple = ()
    inertias: tuple = ()

    @property
    def params(self):
        """``(l, m, alpha, [a, b, I,] g_0)`` (each ``1..n``), the order of the numeric arguments."""
        return (*self.lengths, *self.masses, *self.alphas, *self.along, *self.across, *self.inertias, self.g0)


def check_joint_types(types):
    if not isinstance(types, str) or len(types) < 3 or set(types) - {"R", "P"}:
        raise ValueError(f"types must be a string of at least 3 joint types 'R' or 'P', got {types!r}")
    if types[-1] != "R":
        raise ValueError(f"the last (passive) joint must be revolute 'R', got types {types!r}")
    return types


@lru_cache(maxsize=None)
def derive_chain_model(types, general=False) -> ChainModel:
    """Derive a chain's equations of motion with Lagrange's method, once per joint string, model and process.

    The kinematics as in :func:`derivation.arm3r.derive_arm_model` (reference frames,
    points, rigid bodies of :mod:`sympy.physics.mechanics`), for any string of
    ``R`` and ``P`` joints ending with ``R``; point velocities are the time
    derivatives of their positions in the inertial frame.  Lagrange's
    equations are then formed in closed form, a second route next to
    ``LagrangesMethod`` of :func:`derivation.arm3r.derive_arm_model` (and about three times
    faster for four joints): ``M`` is the Hessian of the kinetic energy in the
    rates, ``c_i = sum_jk Gamma_ijk dq_j dq_k`` with the Christoffel symbols
    ``Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2``, and ``g`` the
    gradient of the potential energy of gravity ``g0`` along ``-y``.

    Parameters
    ----------
    types : str
    general : bool
        False: thin uniform rods; True: each link's centre of mass ``(a_i, b_i)`` and barycentral
        inertia ``I_i`` as symbols (see the module docstring).

    Returns
    -------
    ChainModel
    """
    import sympy as sp
    import sympy.physics.mechanics as me
    from sympy.simplify.fu import TR10i

    types = check_joint_types(types)
    n = len(types)
    q_t = tuple(me.dynamicsymbols(f"q1:{n + 1}"))
    t = me.dynamicsymbols._t
    lengths = sp.symbols(f"l_1:{n + 1}", nonnegative=True)
    masses = sp.symbols(f"m_1:{n + 1}", positive=True)
    alphas = sp.symbols(f"alpha_1:{n + 1}", real=True)
    g0 = sp.Symbol("g_0", real=True)
    if general:
        along = sp.symbols(f"a_1:{n + 1}", real=True)
        across = sp.symbols(f"b_1:{n + 1}", real=True)
        inertias = sp.symbols(f"I_1:{n + 1}", nonnegative=True)
    else:
        along = across = inertias = ()

    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    bodies, centres, joints = [], [], [O]
    parent, joint = N, O
    for i, kind in enumerate(types):
        A = me.ReferenceFrame(f"L{i + 1}")
        if kind == "R":
            A.orient_axis(parent, parent.z, q_t[i])
            G = joint.locatenew(f"G{i + 1}", (along[i] * A.x + across[i] * A.y) if general else lengths[i] / 2 * A.x)
            nxt = joint.locatenew(f"P{i + 2}", lengths[i] * A.x)
        else:
            # the carriage slides along its axis alpha_i in the parent frame, which it does not rotate
            A.orient_axis(parent, parent.z, alphas[i])
            nxt = joint.locatenew(f"P{i + 2}", q_t[i] * A.x)
            G = nxt.locatenew(f"G{i + 1}", along[i] * A.x + across[i] * A.y) if general else nxt
        for P in {G, nxt}:
            P.set_vel(N, P.pos_from(O).dt(N))
        inertia = me.inertia(A, 0, 0, inertias[i] if general else masses[i] * lengths[i] ** 2 / 12)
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
                      task_jacobian=tjac, task_jdot_dq=tjdot, points=pts, along=along, across=across,
                      inertias=inertias)
