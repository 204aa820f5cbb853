"""The minimum-time transfer as a general optimal control problem: CasADi and IPOPT on the full 3R dynamics.

This is the independent anchor of :func:`optimize.minimum_time_transfer` (issue 22), not the method.

* **Dynamics, an independent transcription:** the three thin uniform rods of the conventions
  (centre of mass at ``l/2``, ``I = m l^2 / 12``) are written in CasADi symbols; the Lagrangian
  ``T - V`` is differentiated by CasADi's automatic differentiation (``M = d^2 T / d dq^2``,
  ``c = d(M dq)/dq dq - dT/dq``, ``g = dV/dq``).  Nothing comes from the SymPy derivation or the
  lambdified arm; only the arm's lengths, masses and ``g0`` are shared.
* **Transcription:** multiple shooting, ``N`` intervals of length ``T / N``, one explicit RK4
  step per interval, piecewise-constant torques ``(tau1, tau2)``; ``tau3 = 0`` (passive).
* **Problem:** minimise ``T`` subject to the dynamics, ``|tau_j| <= L_j``, the joint states of
  the start and the goal (inverse kinematics of the same ``LinkState``s, with the goal's ``q3``
  on the winding the caller gives) and ``T`` in ``[T_min, T_max]``.  It knows nothing of
  ``rho``: :func:`ocp_rho` measures it on the solution (the CP acceleration plus gravity,
  projected on the link: (24)).
* **Start:** a joint trajectory given by the caller (e.g. a time-scaled plan's), its torques and
  duration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["OcpResult", "arm_dynamics", "crosses_zero", "minimum_time_ocp", "ocp_rho"]


def _casadi():
    import casadi
    return casadi


def arm_dynamics(arm):
    """CasADi ``Function`` ``f(x, u) -> dx/dt`` of the 3R arm, ``x = (q, dq)``, ``u = (tau1, tau2)``, ``tau3 = 0``.

    Also returns the CP function ``cp(q) -> (2,)`` and the joint acceleration ``ddq(x, u)``.
    """
    ca = _casadi()
    q = ca.SX.sym("q", 3)
    dq = ca.SX.sym("dq", 3)
    u = ca.SX.sym("u", 2)
    l1, l2, l3 = arm.lengths
    m = arm.masses
    g0 = arm.g0
    a1, a2, a3 = q[0], q[0] + q[1], q[0] + q[1] + q[2]
    e = lambda a: ca.vertcat(ca.cos(a), ca.sin(a))  # noqa: E731
    j2 = l1 * e(a1)
    j3 = j2 + l2 * e(a2)
    coms = [0.5 * l1 * e(a1), j2 + 0.5 * l2 * e(a2), j3 + 0.5 * l3 * e(a3)]
    omegas = [dq[0], dq[0] + dq[1], dq[0] + dq[1] + dq[2]]
    kinetic, potential = 0, 0
    for mi, li, p, w in zip(m, (l1, l2, l3), coms, omegas):
        v = ca.jtimes(p, q, dq)
        kinetic += 0.5 * mi * ca.dot(v, v) + 0.5 * (mi * li * li / 12) * w * w
        potential += mi * g0 * p[1]
    M = ca.hessian(kinetic, dq)[0]
    c = ca.jtimes(ca.mtimes(M, dq), q, dq) - ca.gradient(kinetic, q)
    g = ca.gradient(potential, q)
    tau = ca.vertcat(u, 0)
    ddq = ca.solve(M, tau - c - g)
    f = ca.Function("f", [ca.vertcat(q, dq), u], [ca.vertcat(dq, ddq)])
    K = 2.0 * l3 / 3.0
    cp = ca.Function("cp", [q], [j3 + K * e(a3)])
    acc = ca.Function("ddq", [ca.vertcat(q, dq), u], [ddq])
    return f, cp, acc


@dataclass(frozen=True)
class OcpResult:
    """The OCP's solution: ``T``, nodes ``t`` (N + 1), states ``x`` (N + 1, 6), torques ``u`` (N, 2), IPOPT's
    ``status``, ``success``, ``iterations``; ``max_defect``: largest shooting gap; ``max_torque`` (2,)."""

    T: float
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    success: bool
    status: str
    iterations: int
    max_defect: float
    max_torque: tuple
    N: int


def minimum_time_ocp(arm, x_start, x_goal, torque_limit, *, guess_t, guess_x, guess_u, N=60, T_bounds=(1e-2, 1e3),
                     rho_margin=None, rho_sign=1.0, max_iter=500, tol=1e-8):
    """Solve the minimum-time OCP (module docstring) with IPOPT.

    Parameters
    ----------
    arm : Arm3R
    x_start, x_goal : array_like, shape (6,)
        Joint states ``(q, dq)`` at the start and the goal.
    torque_limit : pair of float
    guess_t : array_like, shape (n,)
        Times of the initial guess (its duration is the first guess of ``T``).
    guess_x, guess_u : array_like, shapes (n, 6), (n, 2)
        Joint states and torques of the guess, interpolated onto the nodes.
    N : int
        Shooting intervals.
    rho_margin : float, optional
        When given, also ``rho_sign * rho >= rho_margin`` at every node (with the torque of the interval that
        starts there; the goal with the last one): the OCP told about the singularity, at its nodes only.

    Returns
    -------
    OcpResult
    """
    ca = _casadi()
    f, _, _ = arm_dynamics(arm)
    L = np.broadcast_to(np.asarray(torque_limit, dtype=float), (2,))
    opti = ca.Opti()
    X = opti.variable(6, N + 1)
    U = opti.variable(2, N)
    T = opti.variable()
    step = _rk4_step(f)
    # one SX function of a step, mapped over the intervals: CasADi differentiates it once (the Hessian of the whole
    # inlined and expanded graph cost about 5 times the CPU time for the same iterates)
    opti.subject_to(X[:, 1:] == step.map(N)(X[:, :-1], U, ca.repmat(T / N, 1, N)))
    opti.subject_to(X[:, 0] == np.asarray(x_start, dtype=float))
    opti.subject_to(X[:, N] == np.asarray(x_goal, dtype=float))
    opti.subject_to(opti.bounded(-L[0], U[0, :], L[0]))
    opti.subject_to(opti.bounded(-L[1], U[1, :], L[1]))
    opti.subject_to(opti.bounded(T_bounds[0], T, T_bounds[1]))
    if rho_margin is not None:
        rho = _rho_function(arm)
        opti.subject_to(rho_sign * rho.map(N + 1)(X, ca.horzcat(U, U[:, N - 1])) >= float(rho_margin))
    opti.minimize(T)
    gt = np.asarray(guess_t, dtype=float)
    T0 = float(gt[-1])
    nodes = np.linspace(0.0, T0, N + 1)
    gx = np.stack([np.interp(nodes, gt, np.asarray(guess_x)[:, i]) for i in range(6)])
    mid = 0.5 * (nodes[:-1] + nodes[1:])
    gu = np.stack([np.clip(np.interp(mid, gt, np.asarray(guess_u)[:, i]), -L[i], L[i]) for i in range(2)])
    opti.set_initial(X, gx)
    opti.set_initial(U, gu)
    opti.set_initial(T, T0)
    opti.solver("ipopt", {"expand": False, "print_time": False},
                {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": tol})
    try:
        sol = opti.solve()
        stats = sol.stats()
        get = sol.value
        success = True
    except RuntimeError:
        stats = opti.stats()
        get = opti.debug.value
        success = False
    Tv = float(get(T))
    xv = np.asarray(get(X)).T
    uv = np.asarray(get(U)).T.reshape(N, 2)
    # shooting gaps of the returned solution, recomputed outside IPOPT
    hv = Tv / N
    gaps = []
    for k in range(N):
        xk, uk = xv[k], uv[k]
        k1 = np.asarray(f(xk, uk)).ravel()
        k2 = np.asarray(f(xk + hv / 2 * k1, uk)).ravel()
        k3 = np.asarray(f(xk + hv / 2 * k2, uk)).ravel()
        k4 = np.asarray(f(xk + hv * k3, uk)).ravel()
        gaps.append(np.abs(xv[k + 1] - (xk + hv / 6 * (k1 + 2 * k2 + 2 * k3 + k4))).max())
    return OcpResult(T=Tv, t=np.linspace(0.0, Tv, N + 1), x=xv, u=uv, success=success and stats["success"],
                     status=str(stats.get("return_status", "")), iterations=int(stats.get("iter_count", 0)),
                     max_defect=float(max(gaps)), max_torque=tuple(float(v) for v in np.abs(uv).max(axis=0)), N=N)


def _rk4_step(f):
    """CasADi ``step(x, u, h)``: one explicit RK4 step of ``f`` with the torque held, as one SX function."""
    ca = _casadi()
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", 2)
    h = ca.SX.sym("h")
    k1 = f(x, u)
    k2 = f(x + h / 2 * k1, u)
    k3 = f(x + h / 2 * k2, u)
    k4 = f(x + h * k3, u)
    return ca.Function("rk4", [x, u, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])


def _rho_function(arm):
    """CasADi ``rho(x, u)``: ``e(theta) . (CP acceleration + g0 e_y)`` (24), the CP differentiated by CasADi."""
    ca = _casadi()
    _, cp, acc = arm_dynamics(arm)
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("u", 2)
    q, dq = x[:3], x[3:]
    ddq = acc(x, u)
    vel = ca.jtimes(cp(q), q, dq)
    a_cp = ca.jtimes(vel, q, dq) + ca.jtimes(cp(q), q, ddq)
    th = q[0] + q[1] + q[2]
    return ca.Function("rho", [x, u], [ca.cos(th) * a_cp[0] + ca.sin(th) * (a_cp[1] + arm.g0)])


def ocp_rho(arm, result):
    """Signed ``rho`` along the OCP's solution at its nodes (torque of the following interval; the last node
    with the last interval's), by :func:`_rho_function`."""
    rho = _rho_function(arm)
    return np.array([float(rho(result.x[k], result.u[min(k, result.u.shape[0] - 1)]))
                     for k in range(result.x.shape[0])])


def crosses_zero(values):
    """Whether a sequence of ``rho`` values changes sign (or touches 0)."""
    v = np.asarray(values, dtype=float)
    return bool(np.any(v == 0) or (v.min() < 0 < v.max()))

