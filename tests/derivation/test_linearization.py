"""The derived expressions of section 4 against the paper's printed forms, and
against an independent numerical differentiation of the closed-loop model (12)."""

import numpy as np
import pytest
import sympy as sp
from math import factorial

from scipy.integrate import solve_ivp

from passive_last_joint import paper
from passive_last_joint.derivation import linearization as S


@pytest.fixture(scope="module")
def d():
    return S.derivation()


@pytest.fixture(scope="module")
def printed():
    return paper.printed()


@pytest.mark.parametrize("name, key", [
    ("d1", "14"), ("d2_in_a", "d2_in_a"), ("feedback", "15"), ("ddtheta", "ddtheta"),
    ("d2", "16"), ("d3", "19"), ("A", "A"), ("b", "b"), ("rho", "20"),
])
def test_derived_equals_printed(d, printed, name, key):
    assert S.trig_equal(getattr(d, name), printed[key])


def test_trig_equal_detects_a_difference(d, printed):
    # The comparison must be able to fail: a sign flip in b is caught.
    wrong = printed["b"].copy()
    wrong[0] = -wrong[0]
    assert not S.trig_equal(d.b, wrong)


def test_second_derivative_input_matrix_is_singular(d):
    assert sp.simplify(d.d2_input_matrix.det()) == 0
    assert d.d2_input_matrix.rank(simplify=True) == 1


def test_rho_is_minus_K_det_A(d):
    assert sp.simplify(d.rho - (S.xi + S.g0 * sp.sin(S.theta))) == 0
    assert sp.simplify(S.K * d.A.det() + d.rho) == 0


def test_identity_24(d, printed):
    assert sp.expand(d.rho_squared_flat - printed["24"]) == 0
    # and along the forward map: ydd1^2 + (ydd2 + g0)^2 = rho^2
    sub = {S.Y[2][0]: d.d2[0], S.Y[2][1]: d.d2[1]}
    assert S.trig_equal(d.rho_squared_flat.subs(sub), d.rho**2)


def test_inverse_map_equals_printed_23(d, printed):
    inv, p23 = d.inverse, printed["23"]
    assert inv[S.theta] == p23[S.theta]
    # Printed (23) writes rho = xi + g0 sin(theta) with xi from its second row.
    rho_of_flat = p23[S.xi] + S.g0 * sp.sin(S.theta)
    for key in (S.xi, S.eta, S.x, S.y, S.dx, S.dy):
        assert sp.simplify(inv[key] - p23[key]) == 0, key
    assert sp.simplify(inv[S.dtheta] - p23[S.dtheta].subs(S.xi, p23[S.xi])) == 0
    assert sp.simplify(rho_of_flat - (S.Y[2][0] * sp.cos(S.theta)
                                      + (S.Y[2][1] + S.g0) * sp.sin(S.theta))) == 0


def test_inverse_map_round_trip_symbolic(d):
    """Substituting the forward map (13)-(19) into (23) returns the state (theta given)."""
    fwd = {S.Y[k][i]: d.flat[k][i] for k in range(4) for i in range(2)}
    for key in (S.xi, S.dtheta, S.x, S.y):
        assert S.trig_equal(d.inverse[key].subs(fwd), key), key
    eta_back = d.inverse[S.eta].subs(fwd)
    assert S.trig_equal(eta_back, S.eta)
    for key in (S.dx, S.dy):
        assert S.trig_equal(d.inverse[key].subs(fwd), key), key


def test_control_21_gives_decoupled_chains(d):
    """With sigma from (21), the fourth derivative equals v exactly (22)."""
    sub = {S.sigma1: d.control[0], S.sigma2: d.control[1]}
    d4 = d.d4.subs(sub)
    assert S.trig_equal(d4, sp.Matrix([S.v1, S.v2]))


def _closed_loop_rhs(K, g0, sigma):
    """(12) under (15), (17), (18) with constant sigma; written from the paper's model directly."""
    def rhs(t, z):
        x, y, th, dx, dy, dth, xi, eta = z
        c, s = np.cos(th), np.sin(th)
        ax = c * (xi + K * dth**2) - s * sigma[1]
        ay = s * (xi + K * dth**2) + c * sigma[1]
        ddth = (s * ax - c * (ay + g0)) / K
        return [dx, dy, dth, ax, ay, ddth, eta, sigma[0]]
    return rhs


def test_output_derivatives_against_numerical_differentiation(d):
    """Derivatives 1..4 of the CP along a simulated trajectory match (14), (16), (19), A sigma + b."""
    rng = np.random.default_rng(3)
    K, g0 = 0.7, 9.81
    z0 = np.array([0.3, -0.2, 0.9, 0.4, -0.3, 0.8, 1.5, -0.7])
    sigma = rng.normal(size=2)
    h = 0.02
    ts = h * np.arange(-4, 5)
    sol_f = solve_ivp(_closed_loop_rhs(K, g0, sigma), (0, ts[-1]), z0, t_eval=ts[4:], rtol=1e-13, atol=1e-13)
    sol_b = solve_ivp(_closed_loop_rhs(K, g0, sigma), (0, ts[0]), z0, t_eval=ts[4::-1], rtol=1e-13, atol=1e-13)
    z = np.concatenate([sol_b.y[:, ::-1][:, :-1], sol_f.y], axis=1)
    out = np.stack([z[0] + K * np.cos(z[2]), z[1] + K * np.sin(z[2])])
    # Fit a degree-8 polynomial through the 9 samples: derivatives at 0 to O(h^(9-k)).
    coef = np.polynomial.polynomial.polyfit(ts, out.T, 8)
    numeric = [coef[k] * factorial(k) for k in range(5)]
    sub = dict(zip((S.x, S.y, S.theta, S.dx, S.dy, S.dtheta, S.xi, S.eta), z0))
    sub.update({S.K: K, S.g0: g0, S.sigma1: sigma[0], S.sigma2: sigma[1]})
    for k, expr in enumerate((d.output, d.d1, d.d2, d.d3, d.d4)):
        exact = np.array(expr.subs(sub).evalf(), dtype=float).ravel()
        np.testing.assert_allclose(numeric[k], exact, rtol=1e-5, atol=1e-5 * (1 + abs(exact).max()))


def test_passive_link_acceleration_from_the_lagrangian_is_the_third_row_of_12():
    assert S.trig_equal(S.passive_link_acceleration(), S.reduced_model()[2])
    assert not S.trig_equal(S.passive_link_acceleration(), -S.reduced_model()[2])


def test_trig_difference_is_exactly_zero_only_for_equal_expressions():
    c, s = sp.cos(S.theta), sp.sin(S.theta)
    assert S.trig_difference(c**2 + s**2, 1) == 0
    assert S.trig_difference(c, s) != 0
    assert S.trig_difference(sp.Matrix([c**2, 1]), sp.Matrix([1 - s**2, 1])) == sp.zeros(2, 1)


def test_on_state_substitutes_the_derived_flat_coordinates(d):
    assert d.on_state(S.Y[0][0]) == d.output[0]
    assert S.trig_equal(d.on_state(S.Y[2][1]), d.d2[1])


def test_round_trip_of_23_holds_for_the_printed_map_and_fails_for_wrong_ones(printed):
    def zero(residuals):
        return all(e == 0 for r in residuals.values() for e in (r if isinstance(r, sp.MatrixBase) else [r]))

    p = printed["23"]
    assert zero(S.inverse_round_trip(p))
    no_sign = {**p, S.theta: sp.atan2(S.Y[2][1] + S.g0, S.Y[2][0])}        # the branch of rho dropped
    rt = S.inverse_round_trip(no_sign)
    assert rt[S.theta][:2, :] == sp.zeros(2, 1) and rt[S.theta][2:, :] != sp.zeros(2, 1)
    swapped = {**p, S.theta: sp.atan2(S.sgn * S.Y[2][0], S.sgn * (S.Y[2][1] + S.g0))}
    assert not zero(S.inverse_round_trip(swapped))
    shifted = {**p, S.x: p[S.x] + S.K * sp.cos(S.theta)}
    assert not zero(S.inverse_round_trip(shifted))
