"""Structural statements of sections 3, 4 and 6.1, decided symbolically.

- :func:`accessibility_determinant`: the second-order constraint of (12) is not integrable
  (completely nonholonomic, Oriolo and Nakamura 1991): the accessibility Lie algebra of (12)
  spans the whole state space at every state.
- :func:`pure_rotation_about_cp`: a rotation about a fixed CP is a motion of (12) when
  ``g0 = 0``, and on it ``rho = xi = 0`` (section 4); under gravity it is not a motion.
- :func:`frozen_distal_joint_residual`: a passive joint followed by an active joint held fixed
  has the passive equation of (7) for the composite body (section 6.1, intermediate joint).
- :func:`first_joint_passive`: with the first joint passive and ``g0 = 0`` its momentum is a
  first integral, not a holonomic one (section 6.1, "at least partially integrable").
- :func:`base_dof_after_one_joint`: with the second joint passive, its axis has one degree of
  freedom (section 6.1), so the two independent base forces of (7) do not exist.
- :func:`relative_degrees`: the relative degrees of the CP output of the extended system and the
  Jacobian of the linearizing coordinates (section 4, after (22): 4 + 4 = 6 + 2, no zero dynamics).
- :func:`uniform_link_K`: K = 2 l / 3 for a uniform last link, from its mass distribution (section 3.1).
- :func:`two_active_joints_rank`: two active joints move the passive joint's axis with a Jacobian of rank 2
  (section 3: n >= 3 for independent F_x, F_y).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from . import linearization as S

__all__ = ["reduced_vector_fields", "lie_bracket", "accessibility_fields", "accessibility_determinant",
           "minimum_over_states",
           "pure_rotation_about_cp", "frozen_distal_joint_residual", "first_joint_passive",
           "base_dof_after_one_joint", "relative_degrees", "uniform_link_K", "two_active_joints_rank"]

_STATE = (S.x, S.y, S.theta, S.dx, S.dy, S.dtheta)


def reduced_vector_fields():
    """Drift ``f`` and input fields ``g1, g2`` of (12) on the state ``(x, y, theta, dx, dy, dtheta)``.

    Taken from :func:`linearization.reduced_model`: ``dz/dt = f + g1 a_x + g2 a_y``.
    """
    acc = S.reduced_model()
    f = sp.Matrix([S.dx, S.dy, S.dtheta, *acc.subs({S.ax: 0, S.ay: 0})])
    g1 = sp.Matrix([0, 0, 0, *(sp.diff(acc, S.ax))])
    g2 = sp.Matrix([0, 0, 0, *(sp.diff(acc, S.ay))])
    return f, g1, g2


def lie_bracket(a, b, z=_STATE):
    """``[a, b] = (db/dz) a - (da/dz) b``."""
    za = sp.Matrix(z)
    return sp.expand(b.jacobian(za) * a - a.jacobian(za) * b)


@lru_cache(maxsize=None)
def accessibility_fields():
    """Eight fields of the accessibility algebra of (12), by name.

    ``g1, g2, [f,g1], [f,g2]`` and the two pairs ``[g1,[f,g1]], [f,[g1,[f,g1]]]`` and
    ``[g1,[f,g2]], [f,[g1,[f,g2]]]``.
    """
    f, g1, g2 = reduced_vector_fields()
    fg1, fg2 = lie_bracket(f, g1), lie_bracket(f, g2)
    out = {"g1": g1, "g2": g2, "[f,g1]": fg1, "[f,g2]": fg2}
    for name, h in (("[g1,[f,g1]]", lie_bracket(g1, fg1)), ("[g1,[f,g2]]", lie_bracket(g1, fg2))):
        out[name] = h
        out[f"[f,{name}]"] = lie_bracket(f, h)
    return out


@lru_cache(maxsize=None)
def accessibility_determinant():
    """Sum of the squares of two 6 x 6 minors of the fields of :func:`accessibility_fields`.

    The minors are ``det(g1, g2, [f,g1], [f,g2], h, [f,h])`` for ``h = [g1,[f,g1]]`` and
    ``h = [g1,[f,g2]]``; each vanishes on some lines ``theta = const``, their squares' sum
    ``(1 + cos(4 theta)^2) / (2 K^8)`` nowhere.  Positive at a state means the accessibility
    rank is 6 there: no function of the state is constant along all motions, so the passive
    joint's constraint integrates neither to a velocity constraint nor to a holonomic one.
    """
    F = accessibility_fields()
    base = [F[k] for k in ("g1", "g2", "[f,g1]", "[f,g2]")]
    minors = [sp.Matrix.hstack(*base, F[h], F[f"[f,{h}]"]).det() for h in ("[g1,[f,g1]]", "[g1,[f,g2]]")]
    return sp.simplify(sp.trigsimp(sp.expand(sum(m**2 for m in minors))))


@lru_cache(maxsize=None)
def minimum_over_states(expr):
    """Exact minimum over all states of ``K^8 expr``, ``expr`` a function of ``theta`` and ``K`` only.

    ``expr`` is written as a polynomial in ``c = cos(theta)`` (even powers of ``sin`` through
    ``sin^2 = 1 - c^2``) and minimised on ``[-1, 1]`` at the real roots of its derivative and
    the ends.  Raises ``ValueError`` if ``expr`` depends on another state variable or on an
    odd power of ``sin(theta)``.  Kept per expression for the process (the real roots of the
    certificate's derivative take seconds, and chapter 2 and its claim ask for them four times).
    """
    c, s2 = sp.symbols("c s2", real=True)
    e = sp.expand(expr * S.K**8)
    other = e.free_symbols - {S.theta}
    if other:
        raise ValueError(f"expr depends on {sorted(map(str, other))}, not on theta alone")
    e = sp.expand(sp.expand_trig(e)).subs(sp.cos(S.theta), c)
    e = sp.expand(e.subs(sp.sin(S.theta) ** 2, s2)).subs(s2, 1 - c**2)
    if e.has(S.theta):
        raise ValueError("expr is not a polynomial in cos(theta) and sin(theta)^2")
    poly = sp.Poly(sp.expand(e), c)
    candidates = [sp.Integer(-1), sp.Integer(1)] + [r for r in sp.real_roots(poly.diff(c)) if -1 <= r <= 1]
    return min(sp.nsimplify(poly.eval(r)) if r.is_rational else poly.eval(r) for r in candidates)


def pure_rotation_about_cp():
    """A rotation ``theta(t)`` about a CP fixed at ``(c1, c2)``, through (12) and (15) (derived once per process).

    The base moves on ``(x, y) = (c1, c2) - K (cos theta, sin theta)``; its accelerations are the
    inputs ``(a_x, a_y)``.

    Returns
    -------
    dict
        ``residual``: ``ddtheta`` minus the passive dynamics of (12) (0: the rotation is a motion
        of the robot); ``xi``: the compensator state that (15) needs for these inputs;
        ``rho``: ``xi + g0 sin theta``.  Functions of ``theta, dtheta, ddtheta`` and ``g0``.
    """
    return dict(_pure_rotation_about_cp())


@lru_cache(maxsize=None)
def _pure_rotation_about_cp():
    """The dict of :func:`pure_rotation_about_cp`, kept (the public function returns a copy)."""
    t = sp.Symbol("t", real=True)
    th = sp.Function("theta_t", real=True)(t)
    c1, c2 = sp.symbols("c_1 c_2", real=True)
    K = S.K
    base = sp.Matrix([c1 - K * sp.cos(th), c2 - K * sp.sin(th)])
    a = base.diff(t, 2)
    d = S.derivation()
    model = S.reduced_model().subs({S.ax: a[0], S.ay: a[1], S.theta: th})
    residual = th.diff(t, 2) - model[2]
    # (15): (a_x, a_y) = R(theta) (xi + K dtheta^2, sigma2); solve it for xi
    xi_needed = sp.solve(sp.Matrix(d.feedback).subs(S.theta, th) - a, [S.xi, S.sigma2], dict=True)[0][S.xi]
    names = {th.diff(t, 2): sp.Symbol("ddtheta"), th.diff(t): S.dtheta, th: S.theta}
    def clean(e):
        return sp.simplify(sp.expand(e.subs(names)))
    xi_c = clean(xi_needed.subs(S.dtheta, th.diff(t)))
    return {"residual": clean(residual), "xi": xi_c, "rho": clean(xi_c + S.g0 * sp.sin(S.theta))}


def frozen_distal_joint_residual():
    """Passive equation of link 3 with link 4 rigidly attached at ``phi`` (joint 4 active, held fixed).

    Lagrange's equation for ``theta`` of two thin rods (lengths ``l3, l4``, masses ``m3, m4``),
    base of rod 3 at ``(x(t), y(t))``, minus the passive equation of (7) written for the composite
    body: ``I_O ddtheta + M (c_x (ddy + g0) - c_y ddx)``, with ``(c_x, c_y)`` the composite
    centre of mass relative to the base, rotated by ``theta``, and ``I_O`` the inertia about the
    base.  Zero means the composite body is a "last link" of the paper with
    ``K = I_O / (M |c|)``, its axis through the base and the composite centre of mass.
    """
    t = sp.Symbol("t", real=True)
    l3, l4, m3, m4, phi, g0 = sp.symbols("l_3 l_4 m_3 m_4 phi g_0", positive=True)
    x, y, th = (sp.Function(n, real=True)(t) for n in ("x_t", "y_t", "theta_t"))
    e3 = sp.Matrix([sp.cos(th), sp.sin(th)])
    e4 = sp.Matrix([sp.cos(th + phi), sp.sin(th + phi)])
    base = sp.Matrix([x, y])
    coms = (base + l3 / 2 * e3, base + l3 * e3 + l4 / 2 * e4)
    masses, inertias = (m3, m4), (m3 * l3**2 / 12, m4 * l4**2 / 12)
    T = sum(m / 2 * c.diff(t).dot(c.diff(t)) + i / 2 * th.diff(t)**2 for m, c, i in zip(masses, coms, inertias))
    V = sum(m * g0 * c[1] for m, c in zip(masses, coms))
    L = T - V
    lagrange = L.diff(th.diff(t)).diff(t) - L.diff(th)
    M = m3 + m4
    c = (m3 * (coms[0] - base) + m4 * (coms[1] - base)) / M
    I_O = sum(i + m * (cm - base).dot(cm - base) for m, cm, i in zip(masses, coms, inertias))
    composite = I_O * th.diff(t, 2) + M * (c[0] * (y.diff(t, 2) + g0) - c[1] * x.diff(t, 2))
    return sp.simplify(sp.expand(sp.trigsimp(sp.expand(lagrange - composite))))


def _rod_chain_energies(n):
    """Kinetic and potential energy of ``n`` thin uniform revolute rods (relative angles)."""
    q = sp.symbols(f"q1:{n + 1}", real=True)
    dq = sp.symbols(f"dq1:{n + 1}", real=True)
    ls = sp.symbols(f"l1:{n + 1}", positive=True)
    ms = sp.symbols(f"m1:{n + 1}", positive=True)
    g0 = sp.Symbol("g_0", real=True)
    T = V = 0
    joint = sp.Matrix([0, 0])
    angle = dangle = 0
    vjoint = sp.Matrix([0, 0])
    for i in range(n):
        angle, dangle = angle + q[i], dangle + dq[i]
        e = sp.Matrix([sp.cos(angle), sp.sin(angle)])
        de = sp.Matrix([-sp.sin(angle), sp.cos(angle)]) * dangle
        com, vcom = joint + ls[i] / 2 * e, vjoint + ls[i] / 2 * de
        T += ms[i] / 2 * vcom.dot(vcom) + ms[i] * ls[i]**2 / 24 * dangle**2
        V += ms[i] * g0 * com[1]
        joint, vjoint = joint + ls[i] * e, vjoint + ls[i] * de
    return q, dq, sp.expand(T), sp.expand(V), g0


def first_joint_passive(n=3):
    """The first joint of an ``n``-rod revolute chain passive: what its equation integrates to.

    Returns
    -------
    dict
        ``dT_dq1``: ``dT/dq1`` (0: q1 is cyclic, so with ``g0 = 0`` the passive equation is
        ``d/dt p1 = 0``, ``p1 = dT/d(dq1)`` a first integral); ``dV_dq1``: ``dV/dq1``
        (nonzero: under gravity no such integral); ``curl``: ``d M_11/dq2 - d M_12/dq1`` of
        the 1-form ``omega = sum_j M_1j dq_j`` (nonzero: ``p1 = c != 0`` is not the derivative
        of a function of ``q``); ``frobenius``: ``omega . curl omega`` for ``n = 3`` (nonzero:
        even from rest, ``p1 = 0`` is not holonomic), 0 for ``n = 2`` (one form in two
        variables always integrates: from rest the 2R's constraint is holonomic).
    """
    q, dq, T, V, _ = _rod_chain_energies(n)
    p1 = sp.diff(T, dq[0])
    w = [sp.diff(p1, d) for d in dq]
    out = {"dT_dq1": sp.simplify(sp.diff(T, q[0])), "dV_dq1": sp.simplify(sp.diff(V, q[0])),
           "curl": sp.simplify(sp.diff(w[0], q[1]) - sp.diff(w[1], q[0])), "frobenius": sp.Integer(0)}
    if n >= 3:
        def d(i, j):
            return sp.diff(w[j], q[i])
        out["frobenius"] = sp.simplify(w[0] * (d(1, 2) - d(2, 1)) + w[1] * (d(2, 0) - d(0, 2))
                                       + w[2] * (d(0, 1) - d(1, 0)))
    return out


def base_dof_after_one_joint():
    """Rank of the Jacobian of the second joint's axis w.r.t. the first (active) joint, R and P.

    Returns
    -------
    dict
        ``{"R": rank, "P": rank}``, generic rank over the joint variable.
    """
    q1, l1, alpha = sp.symbols("q_1 l_1 alpha", real=True)
    axis = {"R": sp.Matrix([l1 * sp.cos(q1), l1 * sp.sin(q1)]),
            "P": sp.Matrix([q1 * sp.cos(alpha), q1 * sp.sin(alpha)])}
    return {k: int(v.jacobian([q1]).rank(simplify=True)) for k, v in axis.items()}


@lru_cache(maxsize=None)
def relative_degrees():
    """The relative degrees of the CP output (13) of (12) with the compensator (15), (17)-(18), and the
    Jacobian of the map from the state to the linearizing coordinates (section 4, after (22)).

    The extended state is ``(x, y, theta, dx, dy, dtheta, xi, eta)`` (6 of the link, 2 of the compensator),
    the inputs ``(sigma1, sigma2)``.  Output ``i`` has relative degree ``r_i``, the first derivative of
    ``y_i`` that depends on an input; the derivatives are those of :func:`linearization.derivation`.

    Returns
    -------
    dict
        ``degrees`` (r_1, r_2); ``state_dimension`` (6, 2); ``decoupling_det``: det of ``d y^[4] / d sigma``;
        ``jacobian_det``: det of the Jacobian of the derivatives 0..3 of y w.r.t. the state (8 x 8); both
        in canonical form.
    """
    d = S.derivation()
    state = [S.x, S.y, S.theta, S.dx, S.dy, S.dtheta, S.xi, S.eta]
    inputs = {S.sigma1, S.sigma2}
    ders = [*d.flat, d.d4]
    degrees = tuple(next((k for k, m in enumerate(ders) if sp.Matrix(m)[i].free_symbols & inputs), None)
                    for i in range(2))
    coords = sp.Matrix.vstack(*[sp.Matrix(m) for m in d.flat])
    return {"degrees": degrees, "state_dimension": (6, 2),
            "decoupling_det": S.trig_difference(sp.Matrix(d.d4).jacobian([S.sigma1, S.sigma2]).det(), 0),
            "jacobian_det": S.trig_difference(coords.jacobian(state).det(), 0)}


def uniform_link_K():
    """K of a uniform last link, from its mass distribution: ``(I_n + m d^2) / (m d)`` (section 3.1, after (11)).

    The rod of length ``l`` and mass ``m`` has density ``m / l``: its centre of mass ``d`` and its inertia
    about the centre ``I_n`` are integrals along it.

    Returns
    -------
    (K, l) : sympy expressions
        ``K`` in terms of ``l`` (``m`` cancels).
    """
    m, l, s = sp.symbols("m l s", positive=True)
    d = sp.integrate(s * m / l, (s, 0, l)) / m
    inertia = sp.integrate((s - d) ** 2 * m / l, (s, 0, l))
    return sp.simplify((inertia + m * d**2) / (m * d)), l


def two_active_joints_rank():
    """Generic rank of the Jacobian of the passive joint's axis w.r.t. two active joints (RR, RP, PR, PP).

    Section 3: "F_x and F_y ... can be independently assigned. To this end, the planar robot must have at
    least two active joints, i.e., n >= 3".  Each active joint is revolute (R, about the previous frame) or
    prismatic (P, sliding along a fixed direction of the previous frame).

    Returns
    -------
    dict
        chain -> ``(rank, det)``: the generic rank of the 2 x 2 Jacobian and its determinant.
    """
    q1, q2, l1, l2, a1, a2 = sp.symbols("q_1 q_2 l_1 l_2 alpha_1 alpha_2", real=True)

    def frame(kind, q, length, alpha, angle):
        if kind == "R":
            return angle + q, length * sp.Matrix([sp.cos(angle + q), sp.sin(angle + q)])
        return angle, q * sp.Matrix([sp.cos(angle + alpha), sp.sin(angle + alpha)])

    out = {}
    for chain in ("RR", "RP", "PR", "PP"):
        ang1, p1 = frame(chain[0], q1, l1, a1, 0)
        _, p2 = frame(chain[1], q2, l2, a2, ang1)
        J = (p1 + p2).jacobian([q1, q2])
        out[chain] = (int(J.rank(simplify=True)), sp.simplify(J.det()))
    return out
