"""Sections 3, 4 and 6.1 decided symbolically: checked against numbers computed here by other routes."""

import math

import numpy as np
import pytest
import sympy as sp

from passive_last_joint.derivation import linearization as S
from passive_last_joint.derivation import structure as st


def _fields(z, K=0.7, g0=9.81):
    """(12) typed from the paper: drift and input fields at a state z = (x, y, th, dx, dy, dth)."""
    th, dx, dy, dth = z[2], z[3], z[4], z[5]
    f = np.array([dx, dy, dth, 0.0, 0.0, -g0 * math.cos(th) / K])
    g1 = np.array([0, 0, 0, 1.0, 0, math.sin(th) / K])
    g2 = np.array([0, 0, 0, 0, 1.0, -math.cos(th) / K])
    return f, g1, g2


def _numeric_bracket(a, b, z, h=1e-6):
    """[a, b](z) = Db a - Da b by central differences; a, b callables of z."""
    z = np.asarray(z, float)
    Da = np.column_stack([(a(z + h * e) - a(z - h * e)) / (2 * h) for e in np.eye(6)])
    Db = np.column_stack([(b(z + h * e) - b(z - h * e)) / (2 * h) for e in np.eye(6)])
    return Db @ a(z) - Da @ b(z)


@pytest.mark.parametrize("theta", [0.0, math.pi / 8, math.pi / 4, 1.3, -2.0])
def test_accessibility_rank_six_by_finite_differences(theta):
    f = lambda z: _fields(z)[0]
    g1 = lambda z: _fields(z)[1]
    g2 = lambda z: _fields(z)[2]
    fg1 = lambda z: _numeric_bracket(f, g1, z)
    fg2 = lambda z: _numeric_bracket(f, g2, z)
    g1fg1 = lambda z: _numeric_bracket(g1, fg1, z, 1e-4)
    g1fg2 = lambda z: _numeric_bracket(g1, fg2, z, 1e-4)
    z = np.array([0.3, -0.2, theta, 0.1, 0.4, -0.7])
    M = np.column_stack([g1(z), g2(z), fg1(z), fg2(z), g1fg1(z), g1fg2(z),
                         _numeric_bracket(f, g1fg1, z, 1e-3), _numeric_bracket(f, g1fg2, z, 1e-3)])
    s = np.linalg.svd(M, compute_uv=False)
    assert s[5] > 1e-3 * s[0]


def test_accessibility_certificate_value():
    cert = st.accessibility_determinant()
    # (1 + cos(4 theta)^2) / (2 K^8): 1 / (2 K^8) at theta = pi / 8, 1 / K^8 at theta = 0
    assert sp.simplify(cert.subs(S.theta, sp.pi / 8) * S.K**8) == sp.Rational(1, 2)
    assert sp.simplify(cert.subs(S.theta, 0) * S.K**8) == 1
    assert float(sp.N(st.minimum_over_states(cert))) == pytest.approx(0.5, abs=1e-12)


def test_minimum_over_states():
    assert st.minimum_over_states(sp.cos(S.theta) ** 2 / S.K**8) == 0
    assert st.minimum_over_states((2 + sp.sin(S.theta) ** 2) / S.K**8) == 2
    with pytest.raises(ValueError):
        st.minimum_over_states(S.dtheta / S.K**8)


def test_pure_rotation_numerically():
    """theta(t) = 0.8 sin(1.3 t) about the CP fixed at (1, 2), g0 = 0: (12) holds and xi = 0."""
    K, t, h = 2 / 3, np.linspace(0.2, 3.0, 15), 1e-4
    th = lambda t: 0.8 * np.sin(1.3 * t)
    base = lambda t: np.array([1 - K * np.cos(th(t)), 2 - K * np.sin(th(t))])
    acc = (base(t + h) - 2 * base(t) + base(t - h)) / h**2
    dth = (th(t + h) - th(t - h)) / (2 * h)
    ddth = (th(t + h) - 2 * th(t) + th(t - h)) / h**2
    passive = (np.sin(th(t)) * acc[0] - np.cos(th(t)) * acc[1]) / K
    xi = np.cos(th(t)) * acc[0] + np.sin(th(t)) * acc[1] - K * dth**2
    assert np.abs(ddth - passive).max() < 1e-5
    assert np.abs(xi).max() < 1e-5
    r = st.pure_rotation_about_cp()
    assert r["xi"] == 0 and sp.simplify(r["residual"] - S.g0 * sp.cos(S.theta) / S.K) == 0


def test_frozen_distal_joint_is_a_last_link():
    assert st.frozen_distal_joint_residual() == 0


def test_first_joint_passive_two_rods_by_hand():
    # 2R rods by hand: M11 = ... + m2 (l1^2 + l2^2 / 4 + l1 l2 cos q2), M12 = I2 + m2 (l2^2 / 4 + l1 l2 cos(q2) / 2):
    # dM11/dq2 - dM12/dq1 = -m2 l1 l2 sin q2
    v = st.first_joint_passive(2)
    q2, l1, l2, m2 = sp.symbols("q2 l1 l2 m2")
    assert v["dT_dq1"] == 0
    assert sp.simplify(v["curl"].subs({sp.Symbol("q2", real=True): q2, sp.Symbol("l1", positive=True): l1,
                                       sp.Symbol("l2", positive=True): l2, sp.Symbol("m2", positive=True): m2})
                       + m2 * l1 * l2 * sp.sin(q2)) == 0
    assert v["dV_dq1"] != 0


def test_second_joint_passive_rank():
    assert st.base_dof_after_one_joint() == {"R": 1, "P": 1}


def test_first_joint_passive_frobenius_numerically():
    """omega . curl(omega) of the 3R at one configuration, by finite differences of M_1j typed by hand."""
    l1, l2, l3, m1, m2, m3 = 1.5, 1.5, 1.0, 10.0, 5.0, 1.0

    def row(q):
        # first row of the 3R mass matrix of thin rods (relative angles), by hand
        _, q2, q3 = q
        c2, c3, c23 = math.cos(q2), math.cos(q3), math.cos(q2 + q3)
        I1, I2, I3 = m1 * l1**2 / 12, m2 * l2**2 / 12, m3 * l3**2 / 12
        M13 = I3 + m3 * (l3**2 / 4 + l1 * l3 / 2 * c23 + l2 * l3 / 2 * c3)
        M12 = I2 + I3 + m2 * (l2**2 / 4 + l1 * l2 / 2 * c2) + m3 * (l2**2 + l3**2 / 4 + l1 * l2 * c2
                                                                    + l1 * l3 / 2 * c23 + l2 * l3 * c3)
        M11 = I1 + I2 + I3 + m1 * l1**2 / 4 + m2 * (l1**2 + l2**2 / 4 + l1 * l2 * c2) \
            + m3 * (l1**2 + l2**2 + l3**2 / 4 + 2 * l1 * l2 * c2 + l1 * l3 * c23 + l2 * l3 * c3)
        return np.array([M11, M12, M13])

    q, h = np.array([0.2, 0.3, -0.4]), 1e-6
    J = np.column_stack([(row(q + h * e) - row(q - h * e)) / (2 * h) for e in np.eye(3)])   # J[j, i] = dw_j/dq_i
    curl = np.array([J[2, 1] - J[1, 2], J[0, 2] - J[2, 0], J[1, 0] - J[0, 1]])
    expected = float(row(q) @ curl)
    v = st.first_joint_passive(3)
    subs = {sp.Symbol(n, positive=True): val for n, val in
            (("l1", l1), ("l2", l2), ("l3", l3), ("m1", m1), ("m2", m2), ("m3", m3))}
    subs.update({sp.Symbol("q2", real=True): 0.3, sp.Symbol("q3", real=True): -0.4, sp.Symbol("q1", real=True): 0.2})
    assert float(v["frobenius"].subs(subs)) == pytest.approx(expected, rel=1e-6)
    assert expected != 0


def test_relative_degrees_of_the_extended_system():
    v = st.relative_degrees()
    assert v["degrees"] == (4, 4) and sum(v["degrees"]) == sum(v["state_dimension"]) == 8
    from passive_last_joint import paper

    rho = S.xi + S.g0 * sp.sin(S.theta)
    # d y^[4] / d sigma = R(theta) A with the printed A: det = det A
    assert sp.simplify(v["decoupling_det"] - paper.printed()["A"].det()) == 0
    # by hand: ordered (x, y | dx, dy | theta, xi | dtheta, eta) the Jacobian is block triangular with blocks
    # I, I, d(16)/d(theta, xi) (det -rho) and d(19)/d(dtheta, eta) (det -rho): det = +-rho^2
    assert sp.simplify(v["jacobian_det"] ** 2 - rho**4) == 0


def test_uniform_link_K_and_two_active_joints():
    K, l = st.uniform_link_K()
    assert sp.simplify(K - 2 * l / 3) == 0
    ranks = st.two_active_joints_rank()
    assert {k: r for k, (r, _) in ranks.items()} == {"RR": 2, "RP": 2, "PR": 2, "PP": 2}
    q2 = sp.Symbol("q_2", real=True)
    l1, l2 = sp.symbols("l_1 l_2", real=True)
    assert sp.simplify(ranks["RR"][1] - l1 * l2 * sp.sin(q2)) == 0   # the elbow: singular at q2 = 0, pi
