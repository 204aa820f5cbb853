"""The planar 3R arm's equations of motion, derived with :mod:`sympy.physics.mechanics`.

Lagrange's method on three thin uniform rods with relative joint angles; gravity
``g0`` along ``-y``.  The link lengths, masses and ``g0`` stay symbols, so one
derivation serves every :class:`robots.Arm3R` (which lambdifies it).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

__all__ = ["ArmModel", "derive_arm_model"]


@dataclass(frozen=True)
class ArmModel:
    """The 3R arm derived with :mod:`sympy.physics.mechanics`.

    All expressions are in plain symbols (no functions of time):
    ``M(q) ddq + c(q, dq) + g(q) = tau``.

    Attributes
    ----------
    q, dq : tuple of Symbol
        Joint angles ``q_1..q_3`` and rates.
    lengths, masses : tuple of Symbol
        ``l_1..l_3`` and ``m_1..m_3`` (positive).
    g0 : Symbol
        ``g_0``, gravity along ``-y``.
    M : Matrix
        3x3 inertia matrix.
    c : Matrix
        Coriolis and centrifugal vector (zero at ``dq = 0``).
    g : Matrix
        Gravity vector (the gradient of ``potential``).
    kinetic, potential : Expr
        Kinetic and potential energy.
    fk : Matrix
        ``(x, y, theta)``: base of link 3 and its orientation.
    jacobian : Matrix
        ``d fk / dq`` (3x3); its top-left 2x2 block is the ``J`` of eq. (8).
    jdot_dq : Matrix
        ``d/dt(jacobian) dq``, the velocity-product part of the task acceleration.
    method : LagrangesMethod
        The mechanics object, in the dynamic symbols ``q_t``.
    q_t : tuple of Function
        Dynamic symbols used by ``method``.
    frames, mass_centres, joints, bodies, loads
        The mechanics objects the derivation is built from (``joints[i]`` is the
        axis of joint ``i + 1``; ``joints[3]`` is the tip).
    """

    q: tuple
    dq: tuple
    lengths: tuple
    masses: tuple
    g0: object
    M: object
    c: object
    g: object
    kinetic: object
    potential: object
    fk: object
    jacobian: object
    jdot_dq: object
    method: object
    q_t: tuple
    frames: tuple
    mass_centres: tuple
    joints: tuple
    bodies: tuple
    loads: tuple

    @property
    def params(self):
        """``(l_1, l_2, l_3, m_1, m_2, m_3, g_0)``, the order of the numeric arguments."""
        return (*self.lengths, *self.masses, self.g0)

    def to_plain(self, expr):
        """Replace the dynamic symbols of ``method`` by the plain ``q``, ``dq``."""
        import sympy.physics.mechanics as me

        t = me.dynamicsymbols._t
        sub = {qt.diff(t): d for qt, d in zip(self.q_t, self.dq)}
        sub.update(dict(zip(self.q_t, self.q)))
        return me.msubs(expr, sub)


@lru_cache(maxsize=None)
def derive_arm_model() -> ArmModel:
    """Derive the 3R arm's equations of motion with Lagrange's method, once per process.

    Three thin uniform rods in a chain of revolute joints with relative angles;
    gravity ``g_0`` along ``-y`` acts at each centre of mass.  ``c`` and ``g``
    are split from the forcing vector ``-(c + g)``: ``c`` is its part that is
    quadratic in the rates, ``g`` the part that is not.

    Returns
    -------
    ArmModel
    """
    import sympy as sp
    import sympy.physics.mechanics as me
    from sympy.simplify.fu import TR10i

    q_t = tuple(me.dynamicsymbols("q1:4"))
    lengths = sp.symbols("l_1:4", positive=True)
    masses = sp.symbols("m_1:4", positive=True)
    g0 = sp.Symbol("g_0", real=True)          # same symbol as derivation.linearization

    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    frames, centres, joints, bodies, loads = [], [], [O], [], []
    parent, joint = N, O
    for i in range(3):
        # Relative angle: link i+1 is rotated by q_{i+1} from the previous link.
        A = me.ReferenceFrame(f"L{i + 1}")
        A.orient_axis(parent, parent.z, q_t[i])
        G = joint.locatenew(f"G{i + 1}", lengths[i] / 2 * A.x)
        G.v2pt_theory(joint, N, A)
        inertia = me.inertia(A, 0, 0, masses[i] * lengths[i] ** 2 / 12)
        bodies.append(me.RigidBody(f"link{i + 1}", G, A, masses[i], (inertia, G)))
        loads.append((G, -masses[i] * g0 * N.y))
        nxt = joint.locatenew(f"P{i + 2}", lengths[i] * A.x)
        nxt.v2pt_theory(joint, N, A)
        frames.append(A)
        centres.append(G)
        joints.append(nxt)
        parent, joint = A, nxt

    lagrangian = me.Lagrangian(N, *bodies)
    method = me.LagrangesMethod(lagrangian, q_t, forcelist=loads, frame=N)
    method.form_lagranges_equations()

    q = sp.symbols("q_1:4", real=True)
    dq = sp.symbols(r"\dot{q}_1:4", real=True)
    t = me.dynamicsymbols._t
    plain = {qt.diff(t): d for qt, d in zip(q_t, dq)}
    plain.update(dict(zip(q_t, q)))

    # Chained rotations leave products such as sin(q1) cos(q2) + cos(q1) sin(q2);
    # TR10i folds them back into sin(q1 + q2) cheaply (trigsimp would take seconds).
    def tidy(e):
        return TR10i(sp.expand(e))

    M = me.msubs(method.mass_matrix, plain).applyfunc(tidy)
    forcing = me.msubs(method.forcing, plain)
    c = (-forcing.subs(g0, 0)).applyfunc(tidy)
    g = (-forcing.subs(dict.fromkeys(dq, 0))).applyfunc(tidy)
    kinetic = tidy(me.msubs(sum(b.kinetic_energy(N) for b in bodies), plain))
    potential = sum(m * g0 * G.pos_from(O).dot(N.y) for m, G in zip(masses, centres))
    potential = tidy(me.msubs(potential, plain))

    base3 = joints[2].pos_from(O)              # axis of the passive joint
    fk = sp.Matrix([tidy(me.msubs(base3.dot(N.x), plain)), tidy(me.msubs(base3.dot(N.y), plain)), sum(q)])
    jac = fk.jacobian(q)
    jdot_dq = ((jac * sp.Matrix(dq)).jacobian(q) * sp.Matrix(dq)).applyfunc(sp.factor_terms)

    return ArmModel(
        q=q, dq=dq, lengths=lengths, masses=masses, g0=g0, M=M, c=c, g=g,
        kinetic=kinetic, potential=potential, fk=fk, jacobian=jac, jdot_dq=jdot_dq,
        method=method, q_t=q_t, frames=tuple(frames), mass_centres=tuple(centres),
        joints=tuple(joints), bodies=tuple(bodies), loads=tuple(loads),
    )
