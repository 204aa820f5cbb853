"""planning.zero_gravity's closed-form resultant at its edges (issue 20, the library under mutation).

Expected values: SymPy's exact F, a hand-derived Pluecker vector of a straight-line transfer
(``c = (0, xi_g delta / T^2, -xi_s delta / T^2)`` for a lateral offset ``delta``), and the
homogeneity of F (degree 5) under a scaling of the task.
"""

import math
import warnings

import numpy as np
import pytest
import sympy as sp

import passive_last_joint as plj
from passive_last_joint import paper
from passive_last_joint.planning import zero_gravity as ZG

K = paper.K_PAPER
START = plj.LinkState(0.5, 1.0, 0.0)
GOAL = plj.LinkState(1.5, 2.0, math.pi / 4)


def test_quintic_form_of_large_integers_against_sympy():
    F, cs = ZG.resultant_quintic()
    c = (100, -300, 200)                 # F's coefficients reach 5e10: c^5 F overflows int64
    exact = float(F.subs(dict(zip(cs, c))))
    assert float(ZG.quintic_form(np.array(c))) == pytest.approx(exact, rel=1e-12)


def test_generic_task_is_far_from_the_curve_and_scales_as_a_quintic():
    xi = (-0.1, -0.2)
    r = ZG.zero_gravity_resultant(START, GOAL, 10.0, xi, K=K)
    assert r.vanishes is False and r.distance > 1e-3
    # positions, K and xi times k: c times k^2, so Res times k^10 and the (angular) distance the same
    k = 3.0
    s2, g2 = (plj.LinkState(k * s.x, k * s.y, s.theta) for s in (START, GOAL))
    r2 = ZG.zero_gravity_resultant(s2, g2, 10.0, (k * xi[0], k * xi[1]), K=k * K)
    np.testing.assert_allclose(r2.c, k**2 * r.c, rtol=1e-12)
    assert r2.value == pytest.approx(k**10 * r.value, rel=1e-9)
    assert r2.distance == pytest.approx(r.distance, rel=1e-9) and type(r2.distance) is float


def _offset_line(delta, xs=0.01, xg=0.03, T=2.0):
    """Along the link (theta = 0), with a lateral offset delta: c by hand, and the round-off scale."""
    start, goal = plj.LinkState(1.0, 0.0, 0.0), plj.LinkState(1.4, delta, 0.0)
    c = np.array([0.0, xg * delta / T**2, -xs * delta / T**2])
    scale = xs * xg + (xs + xg) * math.hypot(0.4, delta) / T**2
    return ZG.zero_gravity_resultant(start, goal, T, (xs, xg), K=K), c, scale


@pytest.mark.parametrize("ratio", [1.3, 5.0])
def test_a_small_pluecker_vector_above_round_off_is_measured(ratio):
    # |c| = ratio * 1e-12 * scale: not zero "relative to its terms", so its direction is measured
    delta = ratio * 1e-12 * (0.01 * 0.03 + 0.04 * 0.4 / 4) / (math.hypot(0.01, 0.03) / 4)
    r, c, scale = _offset_line(delta)
    assert np.linalg.norm(c) / scale == pytest.approx(ratio * 1e-12, rel=1e-6)
    np.testing.assert_allclose(r.c, c, rtol=1e-3, atol=1e-30)
    assert r.distance > 0.0


def test_a_pluecker_vector_below_round_off_counts_as_zero():
    delta = 0.7e-12 * (0.01 * 0.03 + 0.04 * 0.4 / 4) / (math.hypot(0.01, 0.03) / 4)
    r, c, scale = _offset_line(delta)
    assert np.linalg.norm(c) / scale == pytest.approx(0.7e-12, rel=1e-6)
    np.testing.assert_allclose(r.c, c, rtol=1e-3, atol=1e-30)
    assert r.distance == 0.0 and r.vanishes is True
    assert type(r.value) is float and abs(r.value) < 1e-40       # -3528 F(c), |c| ~ 1e-16: ~1e-70


def test_singular_xi_curve_is_quiet_at_the_ends():
    # lambda = 0: p = q_g = 0 (0/0, nan for xi_g) and q_s = 1 (xi_s = 0), with no floating-point warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        xs, xg = ZG.singular_xi_curve(START, GOAL, 10.0, [0.0, 1.0], K=K)
    assert xs[0] == 0.0 and np.isnan(xg[0]) and np.isnan(xs[1]) and xg[1] == 0.0


def test_singular_xi_curve_refuses_complex_instants():
    with pytest.raises(TypeError):
        ZG.singular_xi_curve(START, GOAL, 10.0, [0.5j], K=K)


def test_family_resultant_is_sympys_resultant_of_its_quintics():
    # Res = -3528 F(c) in the task symbols, against SymPy's resultant of ydd1, ydd2 on an exact task
    fam = ZG.zero_gravity_family()
    s = fam.symbols
    r = sp.Rational
    task = {s["xs"]: r(1, 2), s["ys"]: 1, s["ths"]: 0, s["xg"]: r(3, 2), s["yg"]: 2, s["thg"]: sp.pi / 2,
            s["xis"]: r(-1, 10), s["xig"]: r(-1, 5), s["T"]: 10, s["K"]: r(2, 3)}
    exact = sp.resultant(*[sp.Poly(sp.expand(e.subs(task)), s["lam"]) for e in fam.ydd])
    assert sp.nsimplify(sp.expand(fam.resultant().subs(task))) == exact and exact != 0


def test_singular_xi_curve_is_inf_without_a_warning_where_q_s_is_zero():
    # a double next to the root 0.1803 of q_s at which numpy's polyval gives exactly 0.0 (p = 5.87 there)
    from passive_last_joint.planning.resultant import basis_coefficients
    B = basis_coefficients()
    near = 0.18029810798415577 + np.arange(-20000, 20000) * np.spacing(0.18029810798415577)
    lam = near[np.polynomial.polynomial.polyval(near, B[1]) == 0.0]
    assert lam.size
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        xs, xg = ZG.singular_xi_curve(START, GOAL, 10.0, lam[:1], K=K)
    assert np.isinf(xs[0]) and np.isfinite(xg[0])
