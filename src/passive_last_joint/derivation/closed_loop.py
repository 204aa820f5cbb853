"""Compositions of the derived equations, built symbolically for code generation (:mod:`maps.generated`).

Each ``*_expressions()`` returns ``(args, exprs)`` for :func:`util.lambdified`:

- the PFL (10) then the torque map (8) (:func:`pfl_expressions`), and the same torques from (7)
  with the full task motion (:func:`task_space_torque_expressions`, about 2/3 of the operations);
- the 3R arm's forward dynamics by Cramer's rule (:func:`forward_dynamics_expressions`);
- the flat coordinates to motion map (23), (21), (15) (:func:`flat_to_motion_expressions`,
  :func:`motion_expressions`);
- the whole closed loop of section 5 with a plant that may differ from the controller's model
  (:func:`closed_loop_expressions`): measured state -> (13)-(19) -> (26) -> (21) -> (15) -> (10)
  -> (8) -> plant forward dynamics.

Linear algebra runs on matrices of generic entry symbols, then the arm's entries are substituted:
no symbolic inverse of trigonometric matrices, no expression swell.
"""

from __future__ import annotations

from functools import lru_cache

from . import linearization as S

__all__ = ["generic_matrix", "generic_entries", "pfl_torques", "forward_dynamics", "pfl_expressions",
           "task_space_torque_expressions", "flat_to_motion_expressions", "forward_dynamics_expressions",
           "closed_loop_expressions", "controller_expressions",
           "motion_expressions"]


def generic_matrix(name, rows, cols, symmetric=False):
    """A matrix of plain symbols ``name_rk`` (linear algebra on it stays small)."""
    import sympy as sp

    m = sp.zeros(rows, cols)
    for r in range(rows):
        for k in range(cols):
            m[r, k] = m[k, r] if symmetric and k < r else sp.Symbol(f"{name}_{r}{k}", real=True)
    return m


def generic_entries(generic_m, actual):
    import sympy as sp

    return {generic_m[r, k]: actual[r, k] for r in range(generic_m.rows) for k in range(generic_m.cols)
            if isinstance(generic_m[r, k], sp.Symbol)}


def pfl_torques(model, params, J, a):
    """(10) then (8): torques of the active joints for base accelerations ``a = (ax, ay)``.

    The task-space model of (7) is ``J^-T M J^-1`` etc.; theta_dd is eliminated
    from its last row (Schur complement); ``tau = J2^T F_a``.  Built on generic
    entry symbols, then the arm's entries are substituted (``xreplace``): no
    symbolic inverse of trigonometric matrices, no expression swell.
    """
    import sympy as sp

    Mg, cg, gg, hg = generic_matrix("M", 3, 3, True), generic_matrix("c", 3, 1), generic_matrix("g", 3, 1), generic_matrix("h", 3, 1)
    Jg = sp.Matrix([[sp.Symbol("J_00"), sp.Symbol("J_01"), 0], [sp.Symbol("J_10"), sp.Symbol("J_11"), 0],
                    [1, 1, 1]])
    Jinv = Jg.inv()
    B = Jinv.T * Mg * Jinv
    cq = Jinv.T * (cg - Mg * Jinv * hg)
    gq = Jinv.T * gg
    b33 = B[2, 2]
    F = []
    for r in range(2):
        Bhat = [B[r, 0] - B[r, 2] * B[2, 0] / b33, B[r, 1] - B[r, 2] * B[2, 1] / b33]
        F.append(Bhat[0] * a[0] + Bhat[1] * a[1] + cq[r] - B[r, 2] * cq[2] / b33 + gq[r] - B[r, 2] * gq[2] / b33)
    tau = list(Jg[:2, :2].T * sp.Matrix(F))
    sub = {**generic_entries(Mg, model.M.subs(params)), **generic_entries(cg, model.c.subs(params)),
           **generic_entries(gg, model.g.subs(params)), **generic_entries(hg, model.jdot_dq.subs(params)),
           **{Jg[r, k]: J[r, k] for r in range(2) for k in range(2)}}
    return [e.xreplace(sub) for e in tau]


def forward_dynamics(model, params, tau):
    """``M ddq = (tau1, tau2, 0) - c - g`` solved by Cramer's rule on generic entries."""
    import sympy as sp

    Mg, rg = generic_matrix("M", 3, 3, True), generic_matrix("r", 3, 1)
    det = Mg.det(method="berkowitz")
    out = []
    for j in range(3):
        Mj = Mg.copy()
        Mj[:, j] = rg
        out.append(Mj.det(method="berkowitz") / det)
    rhs = sp.Matrix([tau[0], tau[1], 0]) - model.c.subs(params) - model.g.subs(params)
    sub = {**generic_entries(Mg, model.M.subs(params)), **{rg[r, 0]: rhs[r] for r in range(3)}}
    return [e.xreplace(sub) for e in out]


@lru_cache(maxsize=None)
def pfl_expressions():
    """``(args, [tau1, tau2])`` of (10) then (8) for the arm of :func:`derivation.arm3r.derive_arm_model`.

    ``args = (q1, q2, q3, dq1, dq2, dq3, ax, ay, l1, l2, l3, m1, m2, m3, g0)``.
    """
    import sympy as sp

    from .arm3r import derive_arm_model

    model = derive_arm_model()
    ax, ay = sp.symbols("a_x a_y", real=True)
    identity = dict(zip(model.params, model.params))
    tau = pfl_torques(model, identity, model.jacobian, (ax, ay))
    return (*model.q, *model.dq, ax, ay, *model.params), tau


def task_space_torque_expressions():
    """``(args, [tau1, tau2])`` of (7) with the full task motion, then (8).

    With ``qdd' = (ax, ay, thetadd)`` consistent with (11), the first two rows of (7) give
    ``F_a`` and the third vanishes; ``J^T F = M qdd + c + g`` with ``dq = J^-1 dq'`` and
    ``qdd = J^-1 (qdd' - Jdot dq)`` (``J2^-1`` in closed form, singular where sin q2 = 0).
    ``args = (q1, q2, q3, dx, dy, dtheta, ax, ay, thetadd, l1, ..., g0)``.
    """
    import sympy as sp

    from .arm3r import derive_arm_model

    m = derive_arm_model()
    dx, dy, dth, ax, ay, ddth = sp.symbols("dx dy dtheta a_x a_y thetadd", real=True)
    J2 = m.jacobian[:2, :2]
    inv2 = sp.Matrix([[J2[1, 1], -J2[0, 1]], [-J2[1, 0], J2[0, 0]]]) / J2.det()

    def from_task(v12, v3):           # J^-1 for J = [[J2, 0], [1, 1, 1]]: theta = q1 + q2 + q3
        a12 = inv2 * sp.Matrix(v12)
        return sp.Matrix([a12[0], a12[1], v3 - a12[0] - a12[1]])

    dq = from_task([dx, dy], dth)
    on = dict(zip(m.dq, dq))
    h = m.jdot_dq.xreplace(on)
    ddq = from_task([ax - h[0], ay - h[1]], ddth)
    tau = list((m.M * ddq + m.c.xreplace(on) + m.g)[:2])
    return (*m.q, dx, dy, dth, ax, ay, ddth, *m.params), tau


def flat_to_motion_expressions():
    import sympy as sp

    from . import linearization as S

    d = S.derivation()
    yd = [[sp.Symbol(f"yd_{k}{i}", real=True) for i in range(2)] for k in range(5)]
    flat_sub = {S.Y[k][i]: yd[k][i] for k in range(4) for i in range(2)}
    st = {S.theta: d.inverse[S.theta].xreplace(flat_sub)}
    for key in (S.xi, S.dtheta, S.eta, S.x, S.y, S.dx, S.dy):        # (23), in its order
        st[key] = d.inverse[key].xreplace(flat_sub).xreplace(st)
    on = {**st, S.v1: yd[4][0], S.v2: yd[4][1]}
    sigma = [e.xreplace(on) for e in d.control]                                     # (21)
    a = [e.xreplace(on).xreplace({S.sigma2: sigma[1]}) for e in d.feedback]         # (15)
    motion = [st[S.x], st[S.y], st[S.theta], st[S.dx], st[S.dy], st[S.dtheta], a[0], a[1]]
    return (*[s for row in yd for s in row], S.sgn, S.K, S.g0), motion


def forward_dynamics_expressions():
    import sympy as sp

    from .arm3r import derive_arm_model

    model = derive_arm_model()
    identity = dict(zip(model.params, model.params))
    tau_sym = sp.symbols("tau_1:3", real=True)
    ddq = forward_dynamics(model, identity, tau_sym)
    return (*model.q, *model.dq, *tau_sym, *model.params), ddq


@lru_cache(maxsize=None)
def _controller_part():
    """The controller of section 5 on the measured state: its arguments, ``(sigma1, tau1, tau2, rho)``, the model."""
    import sympy as sp

    from . import linearization as S
    from .arm3r import derive_arm_model

    model = derive_arm_model()
    dq = sp.Matrix(model.dq)
    xi = S.xi
    yd = [[sp.Symbol(f"yd_{k}{i}", real=True) for i in range(2)] for k in range(5)]
    gains = sp.symbols("f_3 f_2 f_1 f_0", real=True)
    K = S.K
    ctrl = sp.symbols("lc_1:4 mc_1:4 gc_0", real=True)
    to_ctrl = dict(zip(model.params, ctrl))

    # measured task state (controller's kinematic model)
    fk = model.fk.subs(to_ctrl)
    Jc = model.jacobian.subs(to_ctrl)
    rates = Jc * dq
    state = {S.x: fk[0], S.y: fk[1], S.theta: fk[2], S.dx: rates[0], S.dy: rates[1], S.dtheta: rates[2],
             S.g0: ctrl[6]}
    d = S.derivation()
    # (26): v = yd'''' + sum_k f_k (yd^(k) - y^(k)), f = [f3 f2 f1 f0] on derivatives 3..0
    v = []
    for i in range(2):
        vi = yd[4][i]
        for gk, k in zip(gains, (3, 2, 1, 0)):
            vi += gk * (yd[k][i] - d.flat[k][i].subs(state))
        v.append(vi)
    on_state = {**state, S.v1: v[0], S.v2: v[1]}
    sigma = [e.subs(on_state) for e in d.control]                      # (21)
    a = [e.subs(on_state).subs(S.sigma2, sigma[1]) for e in d.feedback]  # (15)

    tau = pfl_torques(model, to_ctrl, Jc, a)
    rho = xi + ctrl[6] * sp.sin(fk[2])
    args = (*model.q, *model.dq, xi, S.eta, *[s for row in yd for s in row], *gains, K, *ctrl)
    return args, (sigma[0], tau[0], tau[1], rho), model


@lru_cache(maxsize=None)
def closed_loop_expressions():
    import sympy as sp

    from . import linearization as S

    args, (sigma1, tau1, tau2, rho), model = _controller_part()
    plant = sp.symbols("lp_1:4 mp_1:4 gp_0", real=True)
    ddq = forward_dynamics(model, dict(zip(model.params, plant)), (tau1, tau2))
    outputs = [*model.dq, *ddq, S.eta, sigma1, tau1, tau2, rho]
    return (*args, *plant), outputs


@lru_cache(maxsize=None)
def controller_expressions():
    """``(args, [sigma1, tau1, tau2, rho])``: the closed loop without the plant, for a digital controller.

    ``args = (q1, q2, q3, dq1, dq2, dq3, xi, eta, yd_00, ..., yd_41, f3, f2, f1, f0, K, l1..l3, m1..m3, g0)``.
    """
    args, outputs, _ = _controller_part()
    return args, list(outputs)


def motion_expressions(d):
    """(23) given theta, then (21) with ``v`` and (15), composed into one list of expressions.

    Order: ``xi, dtheta, eta, x, y, dx, dy, sigma1, sigma2, ax, ay, ddtheta, rho``.  Composed
    symbolically so that one lambdified call with shared subexpressions does the work of
    :func:`state_from_flat`, :func:`linearizing_control` and :func:`base_accelerations`
    (about 6x faster on 10^5 points); only ``sin``/``cos`` of ``theta`` occur, so a
    wrapped ``theta`` gives the same values.
    """
    inv = d.inverse
    on = {S.xi: inv[S.xi], S.dtheta: inv[S.dtheta]}
    on[S.eta] = inv[S.eta].xreplace(on)
    state = [on[S.xi], on[S.dtheta], on[S.eta]] + [inv[k].xreplace(on) for k in (S.x, S.y, S.dx, S.dy)]
    sigma = [e.xreplace(on) for e in d.control]
    acc = [e.xreplace({S.sigma2: sigma[1]}).xreplace(on) for e in [*d.feedback, d.ddtheta]]
    return state + sigma + acc + [d.rho.xreplace(on)]
