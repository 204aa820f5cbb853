"""The closed loop of :func:`simulate.simulate_tracking` as one generated function.

The modular controller (forward kinematics -> (13)-(19) -> (26) -> (21) ->
(15) -> (10) -> (8)) and the plant's forward dynamics are composed
*symbolically* from the very expressions of :mod:`symbolic` and
:func:`arm.derive_arm_model`, then lambdified once into a scalar function with
common subexpressions eliminated.  One call replaces some forty small numpy
calls; the tests check it against the modular route.

The controller and the plant have separate parameter sets (lengths, masses,
g0): the same arm by default, a mismatched model when studying robustness.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ._cache import lambdified

__all__ = ["closed_loop_function", "open_loop_functions", "nominal_torque_function", "desired_flat_function",
           "task_space_torque_arrays", "planned_joint_motion_function"]


def _generic(name, rows, cols, symmetric=False):
    """A matrix of plain symbols ``name_rk`` (linear algebra on it stays small)."""
    import sympy as sp

    m = sp.zeros(rows, cols)
    for r in range(rows):
        for k in range(cols):
            m[r, k] = m[k, r] if symmetric and k < r else sp.Symbol(f"{name}_{r}{k}", real=True)
    return m


def _entries(generic_m, actual):
    import sympy as sp

    return {generic_m[r, k]: actual[r, k] for r in range(generic_m.rows) for k in range(generic_m.cols)
            if isinstance(generic_m[r, k], sp.Symbol)}


def _pfl_torques(model, params, J, a):
    """(10) then (8): torques of the active joints for base accelerations ``a = (ax, ay)``.

    The task-space model of (7) is ``J^-T M J^-1`` etc.; theta_dd is eliminated
    from its last row (Schur complement); ``tau = J2^T F_a``.  Built on generic
    entry symbols, then the arm's entries are substituted (``xreplace``): no
    symbolic inverse of trigonometric matrices, no expression swell.
    """
    import sympy as sp

    Mg, cg, gg, hg = _generic("M", 3, 3, True), _generic("c", 3, 1), _generic("g", 3, 1), _generic("h", 3, 1)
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
    sub = {**_entries(Mg, model.M.subs(params)), **_entries(cg, model.c.subs(params)),
           **_entries(gg, model.g.subs(params)), **_entries(hg, model.jdot_dq.subs(params)),
           **{Jg[r, k]: J[r, k] for r in range(2) for k in range(2)}}
    return [e.xreplace(sub) for e in tau]


def _forward_dynamics(model, params, tau):
    """``M ddq = (tau1, tau2, 0) - c - g`` solved by Cramer's rule on generic entries."""
    import sympy as sp

    Mg, rg = _generic("M", 3, 3, True), _generic("r", 3, 1)
    det = Mg.det(method="berkowitz")
    out = []
    for j in range(3):
        Mj = Mg.copy()
        Mj[:, j] = rg
        out.append(Mj.det(method="berkowitz") / det)
    rhs = sp.Matrix([tau[0], tau[1], 0]) - model.c.subs(params) - model.g.subs(params)
    sub = {**_entries(Mg, model.M.subs(params)), **{rg[r, 0]: rhs[r] for r in range(3)}}
    return [e.xreplace(sub) for e in out]


@lru_cache(maxsize=None)
def _pfl_symbolic():
    """``(args, [tau1, tau2])`` of (10) then (8) for the arm of :func:`arm.derive_arm_model`.

    ``args = (q1, q2, q3, dq1, dq2, dq3, ax, ay, l1, l2, l3, m1, m2, m3, g0)``.
    """
    import sympy as sp

    from .arm import derive_arm_model

    model = derive_arm_model()
    ax, ay = sp.symbols("a_x a_y", real=True)
    identity = dict(zip(model.params, model.params))
    tau = _pfl_torques(model, identity, model.jacobian, (ax, ay))
    return (*model.q, *model.dq, ax, ay, *model.params), tau


def _task_space_torques_symbolic():
    """``(args, [tau1, tau2])`` of (7) with the full task motion, then (8).

    With ``qdd' = (ax, ay, thetadd)`` consistent with (11), the first two rows of (7) give
    ``F_a`` and the third vanishes; ``J^T F = M qdd + c + g`` with ``dq = J^-1 dq'`` and
    ``qdd = J^-1 (qdd' - Jdot dq)`` (``J2^-1`` in closed form, singular where sin q2 = 0).
    ``args = (q1, q2, q3, dx, dy, dtheta, ax, ay, thetadd, l1, ..., g0)``.
    """
    import sympy as sp

    from .arm import derive_arm_model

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


@lru_cache(maxsize=None)
def task_space_torque_arrays():
    """(7) then (8) lambdified for arrays: ``f(q1, q2, q3, dx, dy, dtheta, ax, ay, thetadd, l1, ..., g0)
    -> [tau1, tau2]``.

    :meth:`arm.Arm3R.nominal_torques` uses it: the joint rates come out inside, and it has
    about two thirds of the operations of the same torques through the PFL (10) (the
    expressions of :func:`_pfl_symbolic`), which the tests compare it with.
    """
    return lambdified("fused.task_space_torques", _task_space_torques_symbolic, modules="numpy")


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
    flat_to_motion = lambdified("fused.flat_to_motion", _flat_to_motion_symbolic, modules="math")
    pfl = lambdified("fused.pfl", _pfl_symbolic, modules="math")
    fd = lambdified("fused.forward_dynamics", _forward_dynamics_symbolic, modules="math")
    return flat_to_motion, pfl, fd


def _flat_to_motion_symbolic():
    import sympy as sp

    from . import symbolic as S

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


def _forward_dynamics_symbolic():
    import sympy as sp

    from .arm import derive_arm_model

    model = derive_arm_model()
    identity = dict(zip(model.params, model.params))
    tau_sym = sp.symbols("tau_1:3", real=True)
    ddq = _forward_dynamics(model, identity, tau_sym)
    return (*model.q, *model.dq, *tau_sym, *model.params), ddq


def planned_joint_motion_function(arm, plan):
    """Fast scalar joint motion of ``plan`` for ``arm`` at one time.

    (23), (21) and (15) from the plan's flat coordinates, then the arm's inverse
    kinematics (its elbow branch; ``q1`` wrapped by ``atan2``) and the joint rates from
    ``(dx, dy) = J2 (dq1, dq2)``, ``dtheta = dq1 + dq2 + dq3`` -- the route of
    :meth:`arm.Arm3R.joint_trajectory` without per-call array overhead.

    Returns
    -------
    callable ``f(t) -> (q1, q2, q3, dq1, dq2, dq3, ax, ay)``
        with ``(ax, ay)`` the planned base accelerations (15).
    """
    flat_to_motion, _, _ = open_loop_functions()
    desired = desired_flat_function(plan)
    signs = plan.rho_signs
    starts = plan.times[:-1]
    l1, l2, _ = arm.lengths
    branch = -1.0 if arm.elbow == "up" else 1.0

    def f(t):
        k = len(starts) - 1
        while k > 0 and t < starts[k]:
            k -= 1
        x, y, th, dx, dy, dth, ax, ay = flat_to_motion(*desired(t).tolist(), signs[k], plan.K, plan.g0)
        c2 = min(1.0, max(-1.0, (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)))
        q2 = branch * math.acos(c2)
        q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
        j00, j01, j10, j11 = -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12
        det = j00 * j11 - j01 * j10
        dq1 = (j11 * dx - j01 * dy) / det
        dq2 = (-j10 * dx + j00 * dy) / det
        return q1, q2, th - q1 - q2, dq1, dq2, dth - dq1 - dq2, ax, ay

    return f


def nominal_torque_function(arm, plan):
    """Fast scalar nominal torques of ``plan`` for ``arm`` at one time (open-loop replay).

    :func:`planned_joint_motion_function`, then the PFL (10) and the map (8), without
    per-call array overhead (:meth:`arm.Arm3R.nominal_torques` gives the same torques).

    Returns
    -------
    callable ``f(t) -> (tau1, tau2)``
    """
    _, pfl, _ = open_loop_functions()
    motion = planned_joint_motion_function(arm, plan)
    params = (*arm.lengths, *arm.masses, arm.g0)

    def f(t):
        return pfl(*motion(t), *params)

    return f


@lru_cache(maxsize=None)
def _symbolic_closed_loop():
    import sympy as sp

    from . import symbolic as S
    from .arm import derive_arm_model

    model = derive_arm_model()
    q, dq = sp.Matrix(model.q), sp.Matrix(model.dq)
    xi, eta = S.xi, S.eta
    yd = [[sp.Symbol(f"yd_{k}{i}", real=True) for i in range(2)] for k in range(5)]
    gains = sp.symbols("f_3 f_2 f_1 f_0", real=True)
    K = S.K
    ctrl = sp.symbols("lc_1:4 mc_1:4 gc_0", real=True)
    plant = sp.symbols("lp_1:4 mp_1:4 gp_0", real=True)
    to_ctrl = dict(zip(model.params, ctrl))
    to_plant = dict(zip(model.params, plant))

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

    tau = _pfl_torques(model, to_ctrl, Jc, a)

    ddq = _forward_dynamics(model, to_plant, tau)

    rho = xi + ctrl[6] * sp.sin(fk[2])
    args = (*model.q, *model.dq, xi, eta, *[s for row in yd for s in row], *gains, K, *ctrl, *plant)
    outputs = [*model.dq, *ddq, eta, sigma[0], tau[0], tau[1], rho]
    return args, outputs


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
    return lambdified("fused.closed_loop", _symbolic_closed_loop, modules="math")


def desired_flat_function(plan):
    """Fast scalar evaluation of a plan's flat coordinates 0..4 at one time.

    Returns
    -------
    callable ``f(t) -> ndarray (10,)`` ordered ``(y_01, y_02, y'_1, y'_2, ..., y''''_2)``;
    an interior knot belongs to the later phase, as in :meth:`planning.Plan.flat`.
    """
    from .septic import _FALLING

    mats, starts, durations = [], [], []
    for k in range(plan.n_phases):
        a = plan.coefficients[k]                     # (8, 2) in lambda
        T = plan.times[k + 1] - plan.times[k]
        D = np.zeros((10, 8))
        for order in range(5):
            for i in range(2):
                D[2 * order + i, : 8 - order] = a[order:, i] * _FALLING[order, order:] / T**order
        mats.append(D)
        starts.append(plan.times[k])
        durations.append(T)
    powers = np.arange(8)
    last = plan.n_phases - 1

    def f(t):
        k = last
        while k > 0 and t < starts[k]:
            k -= 1
        lam = (min(max(t, 0.0), plan.T) - starts[k]) / durations[k]
        return mats[k] @ (lam ** powers)

    return f
