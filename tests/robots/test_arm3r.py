"""Tests of passive_last_joint.robots.Arm3R (robots/arm3r.py) and its model derivation/arm3r.py.

Expected values come from independent sources: a recursive Newton-Euler
written here in NumPy, a second SymPy derivation with Kane's method, kinematics,
Jacobians and energy written by hand, and a feasible motion built analytically
from a path of the centre of percussion.
"""

import math
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from passive_last_joint.robots import Arm3R

ARMS = [
    Arm3R(lengths=(1.5, 1.5, 1.0), masses=(10.0, 5.0, 1.0), g0=9.81),
    Arm3R(lengths=(1.2, 0.8, 0.6), masses=(2.0, 3.0, 0.7), g0=4.2, elbow="down"),
]
RNG = np.random.default_rng(20020501)


# ---------------------------------------------------------------------------
# Independent references
# ---------------------------------------------------------------------------

def newton_euler(arm, q, dq, ddq):
    """Recursive Newton-Euler for the planar chain of thin rods (one state)."""
    l, m = arm.lengths, arm.masses
    phi = np.cumsum(q)
    om = np.cumsum(dq)
    al = np.cumsum(ddq)
    e = [np.array([math.cos(p), math.sin(p)]) for p in phi]
    n = [np.array([-math.sin(p), math.cos(p)]) for p in phi]
    # Gravity as an upward acceleration of the base (d'Alembert).
    a_joint = np.array([0.0, arm.g0])
    a_com = []
    for i in range(3):
        a_com.append(a_joint + al[i] * l[i] / 2 * n[i] - om[i] ** 2 * l[i] / 2 * e[i])
        a_joint = a_joint + al[i] * l[i] * n[i] - om[i] ** 2 * l[i] * e[i]

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    f_next, tau_next = np.zeros(2), 0.0
    tau = np.zeros(3)
    for i in reversed(range(3)):
        inertia = m[i] * l[i] ** 2 / 12
        f = m[i] * a_com[i] + f_next
        tau[i] = (tau_next + cross(l[i] * e[i], f_next) + cross(l[i] / 2 * e[i], m[i] * a_com[i])
                  + inertia * al[i])
        f_next, tau_next = f, tau[i]
    return tau


def energy_by_hand(arm, q, dq):
    l, m = arm.lengths, arm.masses
    phi, om = np.cumsum(q), np.cumsum(dq)
    base, vbase, total = np.zeros(2), np.zeros(2), 0.0
    for i in range(3):
        e = np.array([math.cos(phi[i]), math.sin(phi[i])])
        nrm = np.array([-math.sin(phi[i]), math.cos(phi[i])])
        com, vcom = base + l[i] / 2 * e, vbase + om[i] * l[i] / 2 * nrm
        total += 0.5 * m[i] * vcom @ vcom + 0.5 * m[i] * l[i] ** 2 / 12 * om[i] ** 2
        total += m[i] * arm.g0 * com[1]
        base, vbase = base + l[i] * e, vbase + om[i] * l[i] * nrm
    return total


def jacobian_by_hand(arm, q):
    l1, l2, _ = arm.lengths
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12, 0.0],
                     [l1 * c1 + l2 * c12, l2 * c12, 0.0],
                     [1.0, 1.0, 1.0]])


def jdot_dq_by_hand(arm, q, dq):
    l1, l2, _ = arm.lengths
    w1, w12 = dq[0], dq[0] + dq[1]
    return np.array([-l1 * math.cos(q[0]) * w1 ** 2 - l2 * math.cos(q[0] + q[1]) * w12 ** 2,
                     -l1 * math.sin(q[0]) * w1 ** 2 - l2 * math.sin(q[0] + q[1]) * w12 ** 2,
                     0.0])


def branch_state(arm, rng):
    """Random joint state on the arm's elbow branch, away from singularities."""
    sign = -1.0 if arm.elbow == "up" else 1.0
    q = np.array([rng.uniform(-math.pi, math.pi), sign * rng.uniform(0.3, 2.8),
                  rng.uniform(-math.pi, math.pi)])
    return q, rng.normal(size=3), rng.normal(size=3)


@pytest.fixture(scope="module")
def kane():
    """M, c, g of the 3R arm from Kane's method, lambdified (second derivation)."""
    import sympy.physics.mechanics as me

    q = me.dynamicsymbols("k1:4")
    u = me.dynamicsymbols("u1:4")
    l = sp.symbols("L1:4")
    m = sp.symbols("M1:4")
    g0 = sp.Symbol("G0")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    bodies, loads = [], []
    parent, joint = N, O
    for i in range(3):
        A = N.orientnew(f"A{i}", "Axis", (sum(q[: i + 1]), N.z))   # absolute orientation
        A.set_ang_vel(N, sum(u[: i + 1]) * N.z)
        G = joint.locatenew(f"G{i}", l[i] / 2 * A.x)
        G.set_vel(N, joint.vel(N) + (l[i] / 2 * A.x).dt(N))
        nxt = joint.locatenew(f"P{i}", l[i] * A.x)
        nxt.set_vel(N, joint.vel(N) + (l[i] * A.x).dt(N))
        bodies.append(me.RigidBody(f"B{i}", G, A, m[i], (me.inertia(A, 0, 0, m[i] * l[i] ** 2 / 12), G)))
        loads.append((G, -m[i] * g0 * N.y))
        parent, joint = A, nxt
    kd = [qi.diff() - ui for qi, ui in zip(q, u)]
    km = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    km.kanes_equations(bodies, loads)
    Q, U = sp.symbols("Q1:4"), sp.symbols("U1:4")
    sub = dict(zip(q, Q)) | dict(zip(u, U))
    Mk = me.msubs(km.mass_matrix, sub)
    Fk = me.msubs(km.forcing, sub)
    args = (Q, U, l, m, g0)
    return sp.lambdify(args, Mk), sp.lambdify(args, Fk)


# ---------------------------------------------------------------------------
# Model
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("arm", ARMS)
def test_mass_matrix_symmetric_positive_definite(arm):
    q = RNG.uniform(-4, 4, size=(50, 3))
    M = arm.mass_matrix(q)
    assert M.shape == (50, 3, 3)
    assert np.abs(M - np.swapaxes(M, -1, -2)).max() < 1e-14
    assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("arm", ARMS)
def test_model_matches_newton_euler(arm):
    for _ in range(20):
        q, dq, ddq = RNG.uniform(-4, 4, 3), RNG.normal(size=3), RNG.normal(size=3)
        assert np.allclose(arm.inverse_dynamics(q, dq, ddq), newton_euler(arm, q, dq, ddq),
                           rtol=0, atol=1e-10)
        # Columns of M, gravity and velocity terms separately.
        zero = np.zeros(3)
        for j in range(3):
            col = newton_euler(arm, q, zero, np.eye(3)[j]) - newton_euler(arm, q, zero, zero)
            assert np.allclose(arm.mass_matrix(q)[:, j], col, rtol=0, atol=1e-10)
        assert np.allclose(arm.gravity(q), newton_euler(arm, q, zero, zero), atol=1e-10, rtol=0)
        assert np.allclose(arm.coriolis(q, dq),
                           newton_euler(arm, q, dq, zero) - newton_euler(arm, q, zero, zero),
                           atol=1e-10, rtol=0)


@pytest.mark.parametrize("arm", ARMS)
def test_model_matches_kanes_method(arm, kane):
    Mf, Ff = kane
    for _ in range(20):
        q, dq = RNG.uniform(-4, 4, 3), RNG.normal(size=3)
        Mk = np.array(Mf(q, dq, arm.lengths, arm.masses, arm.g0), dtype=float)
        Fk = np.array(Ff(q, dq, arm.lengths, arm.masses, arm.g0), dtype=float).ravel()
        gk = -np.array(Ff(q, np.zeros(3), arm.lengths, arm.masses, arm.g0), dtype=float).ravel()
        assert np.allclose(arm.mass_matrix(q), Mk, rtol=0, atol=1e-10)
        assert np.allclose(arm.gravity(q), gk, rtol=0, atol=1e-10)
        assert np.allclose(arm.coriolis(q, dq), -Fk - gk, rtol=0, atol=1e-10)


def test_energy_function_and_conservation():
    arm = Arm3R(g0=9.81)
    q0, dq0 = np.array([0.4, -1.1, 0.7]), np.array([1.5, -2.0, 3.0])
    assert abs(arm.energy(q0, dq0) - energy_by_hand(arm, q0, dq0)) < 1e-12

    def rhs(_, s):
        return np.concatenate([s[3:], arm.forward_dynamics(s[:3], s[3:], np.zeros(2))])

    sol = solve_ivp(rhs, (0, 3), np.concatenate([q0, dq0]), method="DOP853",
                    rtol=1e-10, atol=1e-12, dense_output=False, t_eval=np.linspace(0, 3, 61))
    assert sol.success
    E = np.array([energy_by_hand(arm, s[:3], s[3:]) for s in sol.y.T])
    assert abs(E[0]) > 10  # a relative drift is meaningful
    assert np.abs(E - E[0]).max() / abs(E[0]) < 1e-7
    assert np.ptp(sol.y[0]) > 0.5   # the arm did move


@pytest.mark.parametrize("arm", ARMS)
def test_inverse_of_forward_dynamics(arm):
    q, dq, tau = RNG.normal(size=(7, 3)), RNG.normal(size=(7, 3)), 10 * RNG.normal(size=(7, 3))
    ddq = arm.forward_dynamics(q, dq, tau)
    assert np.allclose(arm.inverse_dynamics(q, dq, ddq), tau, rtol=0, atol=1e-10)
    # Two active torques: the passive joint gets zero.
    ddq2 = arm.forward_dynamics(q, dq, tau[:, :2])
    assert np.allclose(arm.inverse_dynamics(q, dq, ddq2)[:, 2], 0, atol=1e-10)


def test_vectorised_shapes_and_broadcasting():
    arm = ARMS[0]
    q, dq, ddq = RNG.normal(size=(4, 5, 3)), RNG.normal(size=(4, 5, 3)), RNG.normal(size=(4, 5, 3))
    tau = arm.inverse_dynamics(q, dq, ddq)
    assert tau.shape == (4, 5, 3)
    assert np.allclose(tau[2, 3], arm.inverse_dynamics(q[2, 3], dq[2, 3], ddq[2, 3]))
    assert arm.forward_dynamics(q[0, 0], dq, tau[..., :2]).shape == (4, 5, 3)
    assert arm.mass_matrix(q).shape == (4, 5, 3, 3)
    assert arm.energy(q, dq).shape == (4, 5)
    x, y, th = arm.forward_kinematics(q)
    assert x.shape == (4, 5)
    assert arm.inverse_kinematics(x, y, th).shape == (4, 5, 3)


# ---------------------------------------------------------------------------
# Kinematics
# ---------------------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(r=st.floats(0.05, 0.999), phi=st.floats(-math.pi, math.pi), theta=st.floats(-20, 20),
       elbow=st.sampled_from(["up", "down"]))
def test_fk_of_ik(r, phi, theta, elbow):
    arm = Arm3R(lengths=(1.5, 1.2, 1.0), elbow=elbow)
    rmin, rmax = 0.3, 2.7
    rad = rmin + r * (rmax - rmin)
    x, y = rad * math.cos(phi), rad * math.sin(phi)
    q = arm.inverse_kinematics(x, y, theta)
    assert (q[1] < 0) if elbow == "up" else (q[1] > 0)
    assert -math.pi <= q[0] < math.pi
    xf, yf, thf = arm.forward_kinematics(q)
    assert abs(xf - x) < 1e-12 and abs(yf - y) < 1e-12 and abs(thf - theta) < 1e-12


def test_ik_branches_and_elbow_geometry():
    up, down = Arm3R(elbow="up"), Arm3R(elbow="down")
    qu, qd = up.inverse_kinematics(1.5, 1.5, 0.2), down.inverse_kinematics(1.5, 1.5, 0.2)
    assert -math.pi < qu[1] < 0 < qd[1] < math.pi
    assert np.isclose(qu[1], -qd[1])
    # "Up": the elbow lies to the left of the line from the base to (x, y).
    elbow_u = 1.5 * np.array([math.cos(qu[0]), math.sin(qu[0])])
    assert 1.5 * elbow_u[1] - 1.5 * elbow_u[0] > 0
    # IK of FK returns the same angles on the right branch.
    q = np.array([0.3, -1.0, 0.5])
    assert np.allclose(up.inverse_kinematics(*up.forward_kinematics(q)), q, atol=1e-12)


def test_ik_unreachable_raises():
    arm = Arm3R(lengths=(1.5, 1.0, 1.0))
    with pytest.raises(ValueError, match=r"\(x, y\).*reach.*0\.5.*2\.5"):
        arm.inverse_kinematics(3.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="reach"):
        arm.inverse_kinematics([1.0, 0.1], [1.0, 0.1], 0.0)   # inside the inner radius 0.5
    with pytest.raises(ValueError, match="theta"):
        arm.inverse_kinematics(1.0, 1.0, np.nan)
    # The boundary itself is reachable (stretched arm).
    q = arm.inverse_kinematics(2.5, 0.0, 0.0)
    assert np.allclose(q[:2], 0, atol=1e-6)


def test_jacobian_and_task_velocity():
    arm = ARMS[0]
    q, dq, _ = branch_state(arm, RNG)
    assert np.allclose(arm.jacobian(q), jacobian_by_hand(arm, q), atol=1e-13)
    assert np.allclose(arm.task_velocity(q, dq), jacobian_by_hand(arm, q) @ dq, atol=1e-13)


def test_joint_motion_inverts_task_motion():
    for arm in ARMS:
        q, dq, ddq = branch_state(arm, RNG)
        J = jacobian_by_hand(arm, q)
        p = arm.forward_kinematics(q)
        v = J @ dq
        acc = J @ ddq + jdot_dq_by_hand(arm, q, dq)
        q2, dq2, ddq2 = arm.joint_motion(*p, *v, *acc)
        assert np.allclose(q2[:2], q[:2], atol=1e-12)
        assert np.isclose(q2.sum(), q.sum(), atol=1e-12)
        assert np.allclose(dq2, dq, atol=1e-10) and np.allclose(ddq2, ddq, atol=1e-10)


# ---------------------------------------------------------------------------
# Input validation
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, word", [
    (dict(lengths=(1.0, -1.0, 1.0)), "lengths"),
    (dict(lengths=(1.0, 1.0)), "lengths"),
    (dict(lengths=(1.0, np.inf, 1.0)), "lengths"),
    (dict(lengths=None), "lengths"),
    (dict(masses=(1.0, 0.0, 1.0)), "masses"),
    (dict(masses=(1.0, np.nan, 1.0)), "masses"),
    (dict(g0=np.inf), "g0"),
    (dict(g0="x"), "g0"),
    (dict(elbow="left"), "elbow"),
])
def test_constructor_validation(kwargs, word):
    with pytest.raises(ValueError, match=word):
        Arm3R(**kwargs)


def test_shape_validation():
    arm = ARMS[0]
    with pytest.raises(ValueError, match="q must have shape"):
        arm.mass_matrix(np.zeros(4))
    with pytest.raises(ValueError, match="dq"):
        arm.inverse_dynamics(np.zeros(3), np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="tau"):
        arm.forward_dynamics(np.zeros(3), np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="F"):
        arm.joint_torques(np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="q must be finite"):
        arm.forward_kinematics([0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="q must be an array of numbers"):
        arm.forward_kinematics(["a", "b", "c"])
    with pytest.raises(ValueError, match="^y must be"):
        arm.inverse_kinematics(1.0, "up", 0.0)
    with pytest.raises(ValueError, match="broadcast"):
        arm.inverse_kinematics([1.0, 1.1], [1.0, 1.1, 1.2], 0.0)


# ---------------------------------------------------------------------------
# The model in (x, y, theta): structure of eq. (7)
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("arm", ARMS)
def test_task_space_structure_of_eq7(arm):
    m3, d3, I3 = arm.masses[2], arm.lengths[2] / 2, arm.masses[2] * arm.lengths[2] ** 2 / 12
    for _ in range(10):
        q, dq, _ = branch_state(arm, RNG)
        x, y, th = arm.forward_kinematics(q)
        dx, dy, dth = jacobian_by_hand(arm, q) @ dq
        B, c, g = arm.task_space_terms_at(x, y, th, dx, dy, dth)
        s, co = math.sin(th), math.cos(th)
        assert np.allclose(B, B.T, atol=1e-10)
        assert np.allclose(B[2], [-m3 * d3 * s, m3 * d3 * co, I3 + m3 * d3 ** 2], rtol=0, atol=1e-10)
        assert abs(c[2]) < 1e-10
        assert abs(g[2] - arm.g0 * m3 * d3 * co) < 1e-10
        # B_a and g_a depend on q_a = (x, y) only; c_a on theta only via -m3 d3 dtheta^2 (c, s).
        B2, c2, g2 = arm.task_space_terms_at(x, y, th + 1.234, dx, dy, 0.0)
        assert np.allclose(B2[:2, :2], B[:2, :2], atol=1e-10)
        assert np.allclose(g2[:2], g[:2], atol=1e-10)
        assert np.allclose(c[:2] - c2[:2], -m3 * d3 * dth ** 2 * np.array([co, s]), atol=1e-10)


@pytest.mark.parametrize("arm", ARMS)
def test_task_space_route_equals_joint_space(arm):
    for _ in range(10):
        q, dq, ddq = branch_state(arm, RNG)
        J = jacobian_by_hand(arm, q)
        p, v = arm.forward_kinematics(q), J @ dq
        acc = J @ ddq + jdot_dq_by_hand(arm, q, dq)
        B, c, g = arm.task_space_terms_at(*p, *v)
        F = B @ acc + c + g
        assert np.allclose(J.T @ F, newton_euler(arm, q, dq, ddq), rtol=0, atol=1e-9)


def test_kinematic_singularity_raises():
    arm = ARMS[0]
    with pytest.raises(ValueError, match="singularity"):
        arm.task_space_terms_at(3.0, 0.0, 0.0, 0.1, 0.0, 0.0)


# ---------------------------------------------------------------------------
# PFL (10) and the torque map (8) along a feasible motion
# ---------------------------------------------------------------------------

_MOTION_CACHE = {}


def feasible_motion(arm, y1, y2, ts):
    """Analytic feasible motion from a CP path: theta = atan2(ddy2 + g0, ddy1) (rho > 0).

    ``(x, y, theta)`` and their first two derivatives are differentiated
    symbolically; the joint state comes from IK and Jacobians written here
    (not the library's).  Returns a dict of arrays over ``ts``.
    """
    key = (arm, y1, y2)
    if key not in _MOTION_CACHE:
        t = sp.Symbol("t", real=True)
        K, g0 = sp.Rational(2, 3) * sp.nsimplify(arm.lengths[2]), sp.nsimplify(arm.g0)
        Y1, Y2 = y1(t), y2(t)
        th = sp.atan2(Y2.diff(t, 2) + g0, Y1.diff(t, 2))
        link = dict(x=Y1 - K * sp.cos(th), y=Y2 - K * sp.sin(th), theta=th)
        _MOTION_CACHE[key] = {pre + name: sp.lambdify(t, e.diff(t, k), "numpy")
                              for name, e in link.items() for k, pre in enumerate(("", "d", "dd"))}
    funcs = _MOTION_CACHE[key]
    out = {k: np.broadcast_to(np.asarray(f(ts), dtype=float), ts.shape).copy() for k, f in funcs.items()}
    l1, l2, _ = arm.lengths
    x, y = out["x"], out["y"]
    q2 = (-1 if arm.elbow == "up" else 1) * np.arccos((x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2))
    q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    q = np.stack([q1, q2, out["theta"] - q1 - q2], -1)
    v = np.stack([out["dx"], out["dy"], out["dtheta"]], -1)
    a = np.stack([out["ddx"], out["ddy"], out["ddtheta"]], -1)
    dq = np.array([np.linalg.solve(jacobian_by_hand(arm, qi), vi) for qi, vi in zip(q, v)])
    ddq = np.array([np.linalg.solve(jacobian_by_hand(arm, qi), ai - jdot_dq_by_hand(arm, qi, dqi))
                    for qi, dqi, ai in zip(q, dq, a)])
    for j in range(3):
        out[f"q{j + 1}"], out[f"dq{j + 1}"], out[f"ddq{j + 1}"] = q[:, j], dq[:, j], ddq[:, j]
    return out


MOTIONS = [
    # Under gravity: the link swings about the vertical.
    (Arm3R(g0=9.81), lambda t: sp.Rational(8, 5) + sp.Rational(2, 5) * sp.sin(2 * t),
     lambda t: sp.Rational(6, 5) + sp.Rational(1, 4) * sp.cos(sp.Rational(11, 10) * t)),
    # Zero gravity: keep the CP acceleration away from zero.
    (Arm3R(g0=0.0), lambda t: 1 + t ** 2 / 2 - sp.Rational(3, 10) * sp.sin(t),
     lambda t: 1 + t ** 2 / 5 + sp.cos(2 * t) / 10),
    (Arm3R(lengths=(1.2, 0.8, 0.6), masses=(2.0, 3.0, 0.7), g0=4.2, elbow="down"),
     lambda t: 1 + sp.sin(t) / 5, lambda t: sp.Rational(1, 2) + t / 10),
]


@pytest.mark.parametrize("arm, y1, y2", MOTIONS)
def test_pfl_and_torque_map_match_inverse_dynamics(arm, y1, y2):
    ts = np.linspace(0.0, 1.5, 31)
    mo = feasible_motion(arm, y1, y2, ts)
    K = 2 * arm.lengths[2] / 3
    # The motion obeys the passive constraint (12).
    s, c = np.sin(mo["theta"]), np.cos(mo["theta"])
    assert np.allclose(K * mo["ddtheta"], s * mo["ddx"] - c * (mo["ddy"] + arm.g0), atol=1e-10)
    q = np.stack([mo["q1"], mo["q2"], mo["q3"]], -1)
    dq = np.stack([mo["dq1"], mo["dq2"], mo["dq3"]], -1)
    ddq = np.stack([mo["ddq1"], mo["ddq2"], mo["ddq3"]], -1)
    tau_id = np.array([newton_euler(arm, *z) for z in zip(q, dq, ddq)])
    assert np.allclose(arm.inverse_dynamics(q, dq, ddq), tau_id, atol=1e-9, rtol=0)
    assert np.abs(tau_id[:, 2]).max() < 1e-9
    F = arm.pfl_forces_at(mo["x"], mo["y"], mo["theta"], mo["dx"], mo["dy"], mo["dtheta"],
                       mo["ddx"], mo["ddy"])
    tau = arm.joint_torques(q[:, :2], F)
    assert np.abs(tau - tau_id[:, :2]).max() < 1e-9
    assert np.abs(tau).max() > 1.0   # not a trivial comparison


@pytest.mark.parametrize("arm", ARMS)
def test_pfl_closed_loop_is_eq11(arm):
    """Apply (10) + (8) at random states and accelerations: the arm obeys (11)."""
    K = 2 * arm.lengths[2] / 3
    for _ in range(10):
        q, dq, _ = branch_state(arm, RNG)
        J = jacobian_by_hand(arm, q)
        x, y, th = arm.forward_kinematics(q)
        a = RNG.normal(size=2) * 3
        F = arm.pfl_forces_at(x, y, th, *(J @ dq), *a)
        tau = arm.joint_torques(q[:2], F)
        ddq = arm.forward_dynamics(q, dq, tau)
        acc = J @ ddq + jdot_dq_by_hand(arm, q, dq)
        assert np.allclose(acc[:2], a, atol=1e-9)
        assert np.isclose(acc[2], (math.sin(th) * a[0] - math.cos(th) * (a[1] + arm.g0)) / K, atol=1e-9)


def test_pfl_model_is_schur_complement():
    arm = ARMS[0]
    q, dq, _ = branch_state(arm, RNG)
    state = (*arm.forward_kinematics(q), *(jacobian_by_hand(arm, q) @ dq))
    B, c, g = arm.task_space_terms_at(*state)
    B_hat, c_a, g_hat = arm.pfl_terms_at(*state)
    b = B[:2, 2]
    assert np.allclose(B_hat, B[:2, :2] - np.outer(b, b) / B[2, 2], atol=1e-12)
    assert np.allclose(g_hat, g[:2] - b * g[2] / B[2, 2], atol=1e-12)
    assert np.allclose(c_a, c[:2])
    assert np.isclose(np.linalg.det(B), B[2, 2] * np.linalg.det(B_hat))
    assert np.linalg.eigvalsh(B_hat).min() > 0


# ---------------------------------------------------------------------------
# K, the centre of percussion
# ---------------------------------------------------------------------------

def test_K_for_thin_rod():
    m, l = sp.symbols("m l", positive=True)
    I, d = m * l ** 2 / 12, l / 2
    assert sp.simplify((I + m * d ** 2) / (m * d) - sp.Rational(2, 3) * l) == 0
    for arm in ARMS:
        m3, d3, I3 = arm.masses[2], arm.com_distances[2], arm.inertias[2]
        assert math.isclose(arm.K, (I3 + m3 * d3 ** 2) / (m3 * d3), rel_tol=1e-15)
        assert arm.K == 2 * arm.lengths[2] / 3


def test_K_is_centre_of_percussion():
    """At rest in zero gravity, a base acceleration a along the link normal gives
    ddtheta = -a / K, and the point at distance K does not accelerate."""
    arm = Arm3R(g0=0.0)
    q = np.array([0.6, -1.2, 0.9])
    x, y, th = arm.forward_kinematics(q)
    nrm = np.array([-math.sin(th), math.cos(th)])
    for a in (0.7, -2.5):
        F = arm.pfl_forces_at(x, y, th, 0.0, 0.0, 0.0, *(a * nrm))
        ddq = arm.forward_dynamics(q, np.zeros(3), arm.joint_torques(q[:2], F))
        base_acc = (jacobian_by_hand(arm, q) @ ddq)[:2]
        ddth = ddq.sum()
        assert np.allclose(base_acc, a * nrm, atol=1e-12)
        assert math.isclose(ddth, -a / arm.K, rel_tol=1e-12)
        assert np.allclose(base_acc + arm.K * ddth * nrm, 0, atol=1e-12)
        # Any other point of the link does accelerate.
        assert np.linalg.norm(base_acc + 0.5 * arm.K * ddth * nrm) > 0.1


# ---------------------------------------------------------------------------
# Nominal torques along a plan
# ---------------------------------------------------------------------------

class FakePlan:
    """A plan-like object from an analytic CP path (the planner's interface)."""

    def __init__(self, arm, y1, y2, K=None, g0=None):
        self.K = arm.K if K is None else K
        self.g0 = arm.g0 if g0 is None else g0
        self._arm, self._y1, self._y2 = arm, y1, y2

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        mo = feasible_motion(self._arm, self._y1, self._y2, t)
        keys = ("x", "y", "theta", "dx", "dy", "dtheta", "ddx", "ddy", "ddtheta")
        z = np.zeros_like(t)
        return SimpleNamespace(t=t, **{k: mo[k] for k in keys}, xi=z, eta=z, rho=z + 1,
                               flat=np.zeros(t.shape + (5, 2)), _motion=mo)


@pytest.mark.parametrize("arm, y1, y2", MOTIONS[:2])
def test_nominal_torques_on_fake_plan(arm, y1, y2):
    plan = FakePlan(arm, y1, y2)
    ts = np.linspace(0, 1.5, 16)
    tau = arm.nominal_torques(plan, ts)
    assert tau.shape == (16, 2)
    mo = plan.sample(ts)._motion
    ref = np.array([newton_euler(arm, (a, b, c), (d, e, f), (g, h, i)) for a, b, c, d, e, f, g, h, i in zip(
        mo["q1"], mo["q2"], mo["q3"], mo["dq1"], mo["dq2"], mo["dq3"], mo["ddq1"], mo["ddq2"], mo["ddq3"])])
    assert np.abs(tau - ref[:, :2]).max() < 1e-9
    # The joint trajectory reproduces the same torques through (6), and tau3 = 0.
    q, dq, ddq = arm.joint_trajectory(plan, ts)
    assert np.allclose(arm.inverse_dynamics(q, dq, ddq), ref, atol=1e-9)
    assert arm.nominal_torques(plan, 0.5).shape == (1, 2)


def test_nominal_torques_rejects_other_link():
    arm = Arm3R(g0=9.81)
    y1, y2 = MOTIONS[0][1:]
    with pytest.raises(ValueError, match="plan.K"):
        arm.nominal_torques(FakePlan(arm, y1, y2, K=0.5), [0.0, 1.0])
    with pytest.raises(ValueError, match="plan.g0"):
        arm.nominal_torques(FakePlan(arm, y1, y2, g0=0.0), [0.0, 1.0])
    # Round-off in K is accepted.
    arm.nominal_torques(FakePlan(arm, y1, y2, K=arm.K * (1 + 1e-14)), [0.0, 1.0])


def test_no_derivation_at_import():
    """Importing the package derives nothing: pins down the private lazy cache robots.arm3r._numeric."""
    code = ("import passive_last_joint.derivation.arm3r as d, passive_last_joint.robots.arm3r as a, "
            "passive_last_joint as p; "
            "print(d.derive_arm_model.cache_info().currsize, a._numeric.cache_info().currsize)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["0", "0"]
