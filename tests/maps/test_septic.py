"""The interpolation (25): derived coefficients against the printed ones, boundary values."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from passive_last_joint import paper
from passive_last_joint.derivation.septic import symbolic_coefficients
from passive_last_joint.maps.septic import septic_coefficients, septic_derivatives


def _derived(s):
    return symbolic_coefficients([s[k] for k in ("ys", "dys", "ddys", "d3ys")],
                                 [s[k] for k in ("yg", "dyg", "ddyg", "d3yg")], s["T"])


def test_derived_coefficients_equal_printed():
    printed, v, s = paper.printed_septic()
    derived = _derived(s)
    for j in range(8):
        assert sp.expand(derived[j] - printed[j]) == 0, f"a{j}"


def test_printed_nominal_input_is_the_fourth_derivative():
    printed, v, s = paper.printed_septic()
    lam, T = s["lam"], s["T"]
    y = sum(a * lam**j for j, a in enumerate(printed))
    assert sp.expand(sp.diff(y, lam, 4) / T**4 - v) == 0


def test_a_wrong_coefficient_is_detected():
    printed, _, s = paper.printed_septic()
    T = s["T"]
    derived = _derived(s)
    assert sp.expand(derived[5] - (printed[5] + s["dyg"] * T)) != 0


finite = st.floats(-10, 10, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(finite, min_size=16, max_size=16), st.floats(0.1, 20))
def test_boundary_values_are_met(values, T):
    start = np.array(values[:8]).reshape(4, 2)
    goal = np.array(values[8:]).reshape(4, 2)
    a = septic_coefficients(start, goal, T)
    d = septic_derivatives(a, T, [0.0, T], order=3)
    # Round-off bound: coefficients are up to 84 times the scaled boundary values
    # T^k y^(k), the 3rd derivative sums 8 of them times up to 210 and divides by
    # T^3: 8 * 84 * 210 * eps ~ 3e-11, relative to size / T^k.
    size = np.abs(np.concatenate([start, goal]) * np.tile(T ** np.arange(4), 2)[:, None]).max()
    atol = 1e-10 * (1 + size) / T ** np.arange(4)[:, None]
    assert np.all(np.abs(d[0] - start) <= atol)
    assert np.all(np.abs(d[1] - goal) <= atol)


def test_derivatives_match_numpy_polynomial():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(8, 2))
    T = 2.5
    t = np.linspace(0, T, 7)
    d = septic_derivatives(a, T, t, order=4)
    for i in range(2):
        p = np.polynomial.Polynomial(a[:, i]) 
        for k in range(5):
            np.testing.assert_allclose(d[:, k, i], p.deriv(k)(t / T) / T**k, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("T", [0.0, -1.0, np.inf, np.nan])
def test_bad_duration(T):
    with pytest.raises(ValueError, match="T must be"):
        septic_coefficients(np.zeros((4, 2)), np.zeros((4, 2)), T)


def test_bad_shapes():
    with pytest.raises(ValueError, match="shape"):
        septic_coefficients(np.zeros((3, 2)), np.zeros((3, 2)), 1.0)


def test_start_and_goal_of_different_shapes_are_refused():
    # start of the right shape, goal not: the check needs both (4, ...) and equal shapes
    with pytest.raises(ValueError, match=r"start and goal must both have shape \(4, ...\), got \(4, 2\) and \(4, 3\)"):
        septic_coefficients(np.zeros((4, 2)), np.zeros((4, 3)), 1.0)


def test_derivatives_default_to_orders_0_to_4():
    # the documented default order = 4: derivatives 0..4 (the output, three rates and the input v of (22))
    a = septic_coefficients(np.array([0.0, 0.1, 0.0, 0.0]), np.array([1.0, 0.0, 0.0, 0.0]), 2.0)
    t = np.linspace(0.0, 2.0, 5)
    assert septic_derivatives(a, 2.0, t).shape == (5, 5)
    assert np.array_equal(septic_derivatives(a, 2.0, t), septic_derivatives(a, 2.0, t, 4))
