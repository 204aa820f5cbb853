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

__all__ = ["closed_loop_function", "desired_flat_function"]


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

    # Linear algebra on generic entry symbols (inverse, Schur complement, Cramer's
    # rule stay small), the entries substituted afterwards: no expression swell.
    def generic(name, rows, cols, symmetric=False):
        m = sp.zeros(rows, cols)
        for r in range(rows):
            for k in range(cols):
                m[r, k] = m[k, r] if symmetric and k < r else sp.Symbol(f"{name}_{r}{k}", real=True)
        return m

    Mg, cg, gg, hg = generic("M", 3, 3, True), generic("c", 3, 1), generic("g", 3, 1), generic("h", 3, 1)
    Jg = sp.Matrix([[sp.Symbol("J_00"), sp.Symbol("J_01"), 0], [sp.Symbol("J_10"), sp.Symbol("J_11"), 0],
                    [1, 1, 1]])

    def entries(generic_m, actual):
        return {generic_m[r, k]: actual[r, k] for r in range(generic_m.rows) for k in range(generic_m.cols)
                if isinstance(generic_m[r, k], sp.Symbol)}

    # PFL (10) in the paper's coordinates: task-space model of the controller's arm,
    # theta_dd eliminated from its last row (Schur complement), then tau = J^T F (8).
    Jinv = Jg.inv()
    B = Jinv.T * Mg * Jinv
    cq = Jinv.T * (cg - Mg * Jinv * hg)
    gq = Jinv.T * gg
    b33 = B[2, 2]
    F = []
    for r in range(2):
        Bhat = [B[r, 0] - B[r, 2] * B[2, 0] / b33, B[r, 1] - B[r, 2] * B[2, 1] / b33]
        F.append(Bhat[0] * a[0] + Bhat[1] * a[1] + cq[r] - B[r, 2] * cq[2] / b33 + gq[r] - B[r, 2] * gq[2] / b33)
    tau_generic = list(Jg[:2, :2].T * sp.Matrix(F))                      # (8)
    ctrl_entries = {**entries(Mg, model.M.subs(to_ctrl)), **entries(cg, model.c.subs(to_ctrl)),
                    **entries(gg, model.g.subs(to_ctrl)), **entries(hg, model.jdot_dq.subs(to_ctrl)),
                    **{Jg[r, k]: Jc[r, k] for r in range(2) for k in range(2)}}
    tau = [e.xreplace(ctrl_entries) for e in tau_generic]

    # plant: M_p ddq = (tau1, tau2, 0) - c_p - g_p, by Cramer's rule on generic entries
    rg = generic("r", 3, 1)
    det = Mg.det(method="berkowitz")
    ddq_generic = []
    for j in range(3):
        Mj = Mg.copy()
        Mj[:, j] = rg
        ddq_generic.append(Mj.det(method="berkowitz") / det)
    plant_rhs = sp.Matrix([tau[0], tau[1], 0]) - model.c.subs(to_plant) - model.g.subs(to_plant)
    plant_entries = {**entries(Mg, model.M.subs(to_plant)), **{rg[r, 0]: plant_rhs[r] for r in range(3)}}
    ddq = [e.xreplace(plant_entries) for e in ddq_generic]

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
    import sympy as sp

    args, outputs = _symbolic_closed_loop()
    return sp.lambdify(args, outputs, modules="math", cse=True)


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
