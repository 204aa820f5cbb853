"""The exact minimum of |rho| along a phase (planning.rho), against independent computations.

Expected values come from curves whose minimum is known in closed form (w1 = (lambda - a) f,
w2 = eps + c (lambda - a)^2 has min |w| = |eps| at lambda = a when eps c > 0), from a bounded
scalar minimisation (scipy) refined from a dense grid, and from exact scaling by powers of 2.
"""

import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as P
from scipy.optimize import minimize_scalar

from passive_last_joint.planning.rho import RHO_RTOL, certainly_regular, min_abs_rho, min_abs_rho_batch


def _known_minimum(a, eps, c, f):
    """(w1, w2) of degree 5 with min |w| = |eps| at lambda = a (eps c > 0)."""
    w1 = P.polymul([-a, 1.0], f)                            # (lambda - a) f, f of degree 4
    w2 = P.polyadd([eps], c * P.polypow([-a, 1.0], 2))
    return np.pad(w1, (0, 6 - w1.size)), np.pad(w2, (0, 6 - w2.size))


def _independent(w1, w2):
    """(min, argmin, max) of |w| on [0, 1]: a 4001-point grid, then a bounded scalar search around its best."""
    f = lambda lam: math.hypot(P.polyval(lam, w1), P.polyval(lam, w2))
    lam = np.linspace(0.0, 1.0, 4001)
    vals = np.hypot(P.polyval(lam, w1), P.polyval(lam, w2))
    i = int(np.argmin(vals))
    r = minimize_scalar(f, bounds=(lam[max(i - 1, 0)], lam[min(i + 1, lam.size - 1)]), method="bounded",
                        options={"xatol": 1e-13})
    best = (r.fun, r.x) if r.fun < vals[i] else (vals[i], lam[i])
    return best[0], best[1], vals.max()


CASES = [  # a, eps, c, f (degree 4): minima inside, at an end, tiny, of either sign
    (0.37, 1e-3, 2.0, [1.0, 0.5, -0.3, 0.2, 0.7]),
    (0.81, -2e-9, -5.0, [2.0, -1.0, 0.4, 0.0, 1.5]),
    (0.5, 1e-12, 1.0, [1.0, 1.0, 1.0, 1.0, 1.0]),
    (0.0, 0.3, 4.0, [1.0, 0.0, 0.0, 0.0, 3.0]),
    (1.0, 0.05, 1.0, [-1.0, 2.0, 0.0, 1.0, 0.5]),
    (0.37, 1e-3, 0.0, [1.0, 0.0, 0.0, 0.0, 0.0]),   # a straight line at distance 1e-3: |w|^2 quadratic
]


@pytest.mark.parametrize("a, eps, c, f", CASES)
def test_min_abs_rho_finds_a_known_minimum(a, eps, c, f):
    w1, w2 = _known_minimum(a, eps, c, f)
    value, lam, top = min_abs_rho(w1, w2)
    assert value == pytest.approx(abs(eps), rel=1e-9)
    assert lam == pytest.approx(a, abs=1e-7)
    assert top == pytest.approx(_independent(w1, w2)[2], rel=1e-6)
    bv, bl, bt = min_abs_rho_batch(w1, w2)
    assert float(bv) == pytest.approx(abs(eps), rel=1e-9) and float(bl) == pytest.approx(a, abs=1e-7)
    assert float(bt) == pytest.approx(top, rel=1e-12)


def test_both_minima_agree_with_a_bounded_search_on_random_curves():
    rng = np.random.default_rng(20)
    W = rng.normal(size=(200, 2, 6)) * rng.choice([1e-3, 1.0, 1e3], size=(200, 1, 1))
    bv, bl, bt = min_abs_rho_batch(W[:, 0], W[:, 1])
    assert bv.shape == bl.shape == bt.shape == (200,)
    for k, (w1, w2) in enumerate(W):
        ref, ref_lam, ref_top = _independent(w1, w2)
        value, lam, top = min_abs_rho(w1, w2)
        scale = ref_top
        for v, t in ((value, top), (bv[k], bt[k])):
            assert v <= ref + 1e-12 * scale          # an exact minimum is never above a searched one
            assert ref - v <= 1e-9 * scale           # and the search finds it to its tolerance
            assert t >= ref_top * (1 - 1e-12)        # the maximum is at least the grid's
        assert abs(P.polyval(lam, w1) ** 2 + P.polyval(lam, w2) ** 2 - value**2) <= 1e-9 * scale**2
        assert abs(math.hypot(P.polyval(bl[k], w1), P.polyval(bl[k], w2)) - bv[k]) <= 1e-12 * scale


def test_batch_keeps_the_batch_shape_and_broadcasts():
    w1, w2 = _known_minimum(*CASES[0])
    W1 = np.stack([w1, 2 * w1, 4 * w1]).reshape(3, 1, 6) * np.ones((3, 2, 6))
    v, lam, top = min_abs_rho_batch(W1, w2)          # w2 broadcast against (3, 2, 6)
    assert v.shape == lam.shape == top.shape == (3, 2)
    for i in range(3):
        ref = min_abs_rho((2**i) * w1, w2)
        assert np.allclose(v[i], ref[0], rtol=1e-9) and np.allclose(top[i], ref[2], rtol=1e-12)


@pytest.mark.parametrize("e", [-1000, -60, 0, 60, 990])
def test_scaling_by_a_power_of_two_scales_the_extrema_exactly(e):
    # 2^e w: the minimum and maximum scale by 2^e, the minimiser does not move (no overflow near 1e300)
    w1, w2 = _known_minimum(*CASES[1])
    v0, l0, t0 = min_abs_rho(w1, w2)
    v, lam, top = min_abs_rho(np.ldexp(w1, e), np.ldexp(w2, e))
    assert (v, lam, top) == (math.ldexp(v0, e), l0, math.ldexp(t0, e))
    assert math.isfinite(v) and v > 0


def test_round_off_leading_coefficients_do_not_move_the_minimum():
    # a leading coefficient at 1e-15 of the others (straight-line tasks): both minima stay exact
    w1, w2 = _known_minimum(0.42, 1e-6, 3.0, [1.0, -0.5, 0.25, 0.0, 0.0])
    w1 = w1.copy()
    w1[5] = 1e-15
    for value, lam, _ in (min_abs_rho(w1, w2), tuple(map(float, min_abs_rho_batch(w1, w2)))):
        assert value == pytest.approx(1e-6, rel=1e-6) and lam == pytest.approx(0.42, abs=1e-6)


def test_a_zero_and_a_constant_curve():
    z = np.zeros(6)
    assert min_abs_rho(z, z) == (0.0, 0.0, 0.0)
    assert tuple(map(float, min_abs_rho_batch(z, z)))[::2] == (0.0, 0.0)
    c = np.array([3.0, 0, 0, 0, 0, 0]), np.array([-4.0, 0, 0, 0, 0, 0])
    assert min_abs_rho(*c)[::2] == (5.0, 5.0)
    assert tuple(map(float, min_abs_rho_batch(*c)))[::2] == (5.0, 5.0)


@pytest.mark.parametrize("a, eps, c, f", CASES)
def test_certainly_regular_is_sufficient_and_decides_clear_cases(a, eps, c, f):
    w1, w2 = _known_minimum(a, eps, c, f)
    value, _, top = min_abs_rho(w1, w2)
    verdict = certainly_regular(w1, w2)
    if verdict:
        assert value > RHO_RTOL * max(top, 1.0)
    # clear of zero by far more than the grid spacing times the speed: proven at once
    if abs(eps) > 1e-2:
        assert verdict
    # through zero: never proven
    z1, z2 = _known_minimum(a, 0.0, c, f)
    assert not certainly_regular(z1, z2)


def test_certainly_regular_uses_the_floor_and_the_tolerance():
    # |w| = 1e-12 everywhere: regular relative to itself, not against the floor of 1 (m/s^2)
    w1, w2 = np.array([1e-12, 0, 0, 0, 0, 0]), np.zeros(6)
    assert not certainly_regular(w1, w2)
    assert certainly_regular(w1, w2, floor=1e-12)
    assert not certainly_regular(w1, w2, rtol=2.0, floor=1e-12)
    # min |w| = 0.005 at a speed bound L = 30: the 257-point grid's margin L h / 2 = 0.059 cannot
    # prove it, the 4097-point grid's 0.0037 can
    w1, w2 = _known_minimum(0.5, 0.005, 1.0, [30.0, 0, 0, 0, 0])
    value, _, top = min_abs_rho(w1, w2)
    assert value > RHO_RTOL * top and certainly_regular(w1, w2)


def test_batch_rows_of_very_different_sizes_are_each_exact():
    # min |w| is homogeneous: a row scaled by 1e-15 next to one of size 1 has its minimum scaled by 1e-15
    # (round-off trimming is relative to each row, not to the batch: a threshold 1e-13 / size instead of
    # 1e-13 * size would drop every coefficient of the small row). abs=0: pytest.approx's default absolute
    # tolerance of 1e-12 would accept any value of a row of size 1e-15.
    w1, w2 = _known_minimum(*CASES[0])
    for scale in (1e-15, 1e-30, 1e15):
        v, lam, top = min_abs_rho_batch(np.stack([w1, scale * w1]), np.stack([w2, scale * w2]))
        assert v[1] == pytest.approx(scale * v[0], rel=1e-9, abs=0) and lam[1] == pytest.approx(lam[0], abs=1e-9)
        assert top[1] == pytest.approx(scale * top[0], rel=1e-12, abs=0)
