"""The lambdified maps: round trip of (13)-(19) and (23), control (21), feedback (15)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from passive_last_joint.maps import flat as F

angles = st.floats(-3.1, 3.1)
small = st.floats(-3, 3)


@settings(max_examples=200, deadline=None)
@given(st.tuples(small, small, angles, small, small, small, small, small),
       st.floats(0.1, 2.0), st.sampled_from([0.0, 4.0, 9.81]))
def test_round_trip(state, K, g0):
    x, y, th, dx, dy, dth, xi, eta = state
    rho = xi + g0 * np.sin(th)
    if abs(rho) < 1e-3:
        return
    fl = F.flat_from_state(*state, K=K, g0=g0)
    back = F.state_from_flat(fl, K=K, g0=g0, sign=np.sign(rho))
    np.testing.assert_allclose(
        [back.x, back.y, np.cos(back.theta), np.sin(back.theta), back.dx, back.dy, back.dtheta, back.xi, back.eta],
        [x, y, np.cos(th), np.sin(th), dx, dy, dth, xi, eta], atol=1e-8 * (1 + 1 / abs(rho)) * 10)
    assert np.isclose(back.rho, rho)


def test_wrong_sign_gives_the_other_branch():
    st = (0.1, 0.2, 0.5, 0.0, 0.0, 0.3, 2.0, 0.1)
    fl = F.flat_from_state(*st, K=0.5, g0=9.81)
    other = F.state_from_flat(fl, K=0.5, g0=9.81, sign=-1)
    assert np.isclose(np.cos(other.theta - 0.5), -1.0)
    assert other.rho < 0


def test_vectorised_shapes():
    n = 5
    z = np.random.default_rng(1).normal(size=(8, n))
    z[6] += 3.0
    fl = F.flat_from_state(*z, K=0.6, g0=0.0)
    assert fl.shape == (n, 4, 2)
    back = F.state_from_flat(fl, K=0.6, g0=0.0, sign=1.0)
    assert back.theta.shape == (n,)
    assert F.decoupling_matrix(z[2], z[6], K=0.6, g0=0.0).shape == (n, 2, 2)
    assert F.drift(z[2], z[5], z[6], z[7], K=0.6, g0=0.0).shape == (n, 2)


def test_control_inverts_A_sigma_plus_b():
    rng = np.random.default_rng(2)
    th, dth, xi, eta = rng.normal(size=(4, 6))
    xi = xi + 3.0
    v = rng.normal(size=(6, 2))
    K, g0 = 0.8, 9.81
    sigma = F.linearizing_control(th, dth, xi, eta, v, K=K, g0=g0)
    A = F.decoupling_matrix(th, xi, K=K, g0=g0)
    b = F.drift(th, dth, xi, eta, K=K, g0=g0)
    R = np.stack([np.stack([np.cos(th), -np.sin(th)], -1), np.stack([np.sin(th), np.cos(th)], -1)], -2)
    y4 = np.einsum("nij,nj->ni", R, np.einsum("nij,nj->ni", A, sigma) + b)
    np.testing.assert_allclose(y4, v, atol=1e-12)


def test_feedback_15_reproduces_model_12():
    th, dth, xi, s2, K, g0 = 0.7, -0.4, 1.3, 0.25, 0.6, 9.81
    ax, ay, ddth = F.base_accelerations(th, dth, xi, s2, K=K, g0=g0)
    assert np.isclose(ddth, (np.sin(th) * ax - np.cos(th) * (ay + g0)) / K)
    # xi + K dtheta^2 is the acceleration along the link, sigma2 the normal one
    assert np.isclose(np.cos(th) * ax + np.sin(th) * ay, xi + K * dth**2)
    assert np.isclose(-np.sin(th) * ax + np.cos(th) * ay, s2)


@pytest.mark.parametrize("kw, match", [
    (dict(K=0.0, g0=0.0, sign=1), "K must be > 0"),
    (dict(K=-1.0, g0=0.0, sign=1), "K must be > 0"),
    (dict(K=np.nan, g0=0.0, sign=1), "K must be finite"),
    (dict(K=1.0, g0=np.inf, sign=1), "g0 must be finite"),
    (dict(K=1.0, g0=0.0, sign=0.5), "sign must be"),
])
def test_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        F.state_from_flat(np.ones((4, 2)), **kw)


def test_bad_flat_shape():
    with pytest.raises(ValueError, match="flat must have shape"):
        F.state_from_flat(np.ones((3, 2)), K=1.0, g0=0.0, sign=1)


@pytest.mark.parametrize("call, match", [
    (lambda: F.rho(np.nan, 1.0, g0=9.81), "theta must be finite"),
    (lambda: F.rho(0.0, 1.0, g0=np.inf), "g0 must be finite"),
    (lambda: F.decoupling_matrix(0.0, 1.0, K=0.0, g0=0.0), "K must be > 0"),
    (lambda: F.drift(0.0, 0.0, np.inf, 0.0, K=1.0, g0=0.0), "xi must be finite"),
    (lambda: F.linearizing_control(0.0, 0.0, 1.0, 0.0, [1.0, 2.0, 3.0], K=1.0, g0=0.0), "v must have shape"),
    (lambda: F.linearizing_control(np.zeros(3), 0.0, 1.0, 0.0, np.zeros((4, 2)), K=1.0, g0=0.0), "broadcast"),
    (lambda: F.base_accelerations(0.0, 0.0, 1.0, np.nan, K=1.0, g0=0.0), "sigma2 must be finite"),
    (lambda: F.flat_from_state(0, 0, 0, 0, 0, 0, 1.0, 0.0, K=-1.0, g0=0.0), "K must be > 0"),
    (lambda: F.flat_from_state(np.zeros(2), np.zeros(3), 0, 0, 0, 0, 1.0, 0.0, K=1.0, g0=0.0), "broadcast"),
    (lambda: F.state_from_flat(np.full((4, 2), np.nan), K=1.0, g0=0.0, sign=1), "flat must be finite"),
    (lambda: F.linearizing_control(0.0, 0.0, 1.0, 0.0, [np.nan, 0.0], K=1.0, g0=0.0), "^v must be finite"),
    (lambda: F.state_from_flat(np.ones((4, 3)), K=1.0, g0=0.0, sign=1), r"shape \(\.\.\., 4, 2\).*got \(4, 3\)"),
    (lambda: F.state_from_flat(np.ones(2), K=1.0, g0=0.0, sign=1), r"got \(2,\)"),
])
def test_every_map_validates_its_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_decoupling_matrix_on_a_grid_is_the_printed_A():
    """On a (3, 4) grid of (theta, xi), entrywise the A printed before (20), typed from the paper:
    [[1, -g0 cos(theta) / K], [0, -(xi + g0 sin(theta)) / K]]."""
    th, xi = np.meshgrid(np.linspace(-2.0, 2.5, 4), np.linspace(-1.0, 3.0, 3))
    K, g0 = 0.7, 9.81
    A = F.decoupling_matrix(th, xi, K=K, g0=g0)
    assert A.shape == (3, 4, 2, 2)
    np.testing.assert_allclose(A[..., 0, 0], 1.0, atol=1e-15)
    np.testing.assert_allclose(A[..., 0, 1], -g0 * np.cos(th) / K, rtol=1e-13)
    np.testing.assert_allclose(A[..., 1, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(A[..., 1, 1], -(xi + g0 * np.sin(th)) / K, rtol=1e-13)


def _singular_flat():
    """Flat coordinates where rho = 0: the CP in free fall (second derivative (0, -g0), so theta = xi = 0 and
    rho = xi + g0 sin(theta) = 0 exactly) with a nonzero third derivative, so that dtheta is x / 0."""
    return np.array([[0.3, -0.2], [0.1, 0.0], [0.0, -9.81], [1.0, 0.5]])


def test_singular_points_give_the_documented_inf_or_nan_without_a_warning():
    """At rho = 0 the maps divide by zero (x / 0, and 0 * inf or 0 / 0 after it): the documented result is
    inf / nan, quietly (np.errstate inside each map), where numpy by default would warn.  Warnings are errors
    here (without the errstate, each call below warns: checked by removing it)."""
    import warnings

    flat = _singular_flat()
    b = F.drift(0.0, 0.5, 0.0, 0.2, K=0.7, g0=9.81)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = F.state_from_flat(flat, K=0.7, g0=9.81, sign=1)
        assert s.rho == 0.0 and s.theta == 0.0 and s.dtheta == np.inf
        assert np.isnan(F.state_from_flat(np.concatenate([flat[:3], [[0.0, 0.0]]]), K=0.7, g0=9.81, sign=1).dtheta)
        assert F.theta_from_flat(flat[None], np.array([1.0]), 9.81).shape == (1,)
        sigma = F.linearizing_control(0.0, 0.5, 0.0, 0.2, [1.0, 2.0], K=0.7, g0=9.81)          # x / 0
        assert not np.all(np.isfinite(sigma))
        sigma = F.linearizing_control(0.0, 0.5, 0.0, 0.2, [1.0, float(b[1])], K=0.7, g0=9.81)  # 0 / 0
        assert np.all(np.isnan(sigma))


def test_motion_from_flat_at_a_singular_point_is_quiet():
    import warnings

    flat = np.concatenate([_singular_flat(), np.zeros((1, 2))])[None]     # (1, 5, 2), fourth derivative 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = F.motion_from_flat(np.array([0.0]), flat, 0.7, 9.81)
    assert len(out) == 13 and not all(np.all(np.isfinite(a)) for a in out)
