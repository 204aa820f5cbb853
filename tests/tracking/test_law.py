"""Gains of (26) and the reduced closed loop under the dynamic controller."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from passive_last_joint import paper, tracking
from passive_last_joint.maps import flat as F


def test_paper_gains():
    # Section 5.1.1: all error eigenvalues at -2 give F = [8 24 32 16].
    np.testing.assert_allclose(tracking.tracking_gains((-2, -2, -2, -2)), paper.TRACKING_GAINS, atol=1e-9)


def test_characteristic_polynomial_has_the_requested_roots():
    poles = (-1.0, -3.0, -2 + 1j, -2 - 1j)
    gains = tracking.tracking_gains(poles)
    np.testing.assert_allclose(tracking.characteristic_polynomial(gains), np.real(np.poly(poles)), atol=1e-9)


@pytest.mark.parametrize("poles, match", [
    ((-2, -2, -2), "4 values"), ((-2, -2, -2, 0.5), "negative real parts"),
    ((-2, -2, -1 + 1j, -1 + 2j), "conjugate pairs"), ((-2, -2, -2, np.nan), "finite"),
])
def test_bad_poles(poles, match):
    with pytest.raises(ValueError, match=match):
        tracking.tracking_gains(poles)


def test_reduced_closed_loop_tracks_a_constant_fourth_derivative():
    """Under the controller, y'''' = v: with constant v the CP is a quartic in t."""
    K, g0 = 0.5, 9.81
    v = np.array([0.3, -0.2])
    z0 = np.array([0.0, 0.5, 0.8, 0.1, 0.0, -0.2, 1.0, 0.0])
    rhs = tracking.reduced_closed_loop_rhs(lambda t, z: v, K=K, g0=g0)
    t = np.linspace(0, 1.0, 21)
    sol = solve_ivp(rhs, (0, 1.0), z0, t_eval=t, rtol=1e-11, atol=1e-11)
    cp = np.stack([sol.y[0] + K * np.cos(sol.y[2]), sol.y[1] + K * np.sin(sol.y[2])], axis=1)
    f0 = F.flat_from_state(*z0, K=K, g0=g0)
    quartic = sum(np.outer(t**k, f0[k]) / [1, 1, 2, 6][k] for k in range(4)) + np.outer(t**4, v) / 24
    np.testing.assert_allclose(cp, quartic, atol=1e-8)


def test_poles_conjugate_to_round_off_are_accepted():
    # Butterworth pattern at radius 2 built with exp: pairs conjugate only to round-off
    k = np.arange(4)
    poles = 2 * np.exp(1j * np.pi * (2 * k + 5) / 8)
    gains = tracking.tracking_gains(poles)
    np.testing.assert_allclose(tracking.characteristic_polynomial(gains), np.real(np.poly(poles)), atol=1e-9)
