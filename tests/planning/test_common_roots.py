"""planning.resultant at its edges: exact and floating common roots, the resultant test, bad input.

Issue 20 (the library under mutation): each case here has its expected value from a hand
factorisation (polynomials built from their roots), SymPy's exact ``resultant`` or ``gcd``, or a
numpy fit of the plan's own samples, never from the function under test.
"""

from fractions import Fraction

import math

import numpy as np
import pytest
import sympy as sp

import passive_last_joint as plj
from passive_last_joint import paper
from passive_last_joint.planning import boundary_conditions
from passive_last_joint.planning import resultant as RES

LAM = RES.LAM
R = sp.Rational
S2 = sp.sqrt(2)
P = np.polynomial.polynomial
K = paper.K_PAPER
START = plj.LinkState(0.5, 1.0, 0.0)
GOAL = plj.LinkState(1.5, 2.0, math.pi / 4)


def _from_roots(*roots, scale=1.0):
    """Coefficients (constant first) of scale * prod (lambda - r)."""
    return scale * P.polyfromroots(roots)


# --- exact_common_roots ---------------------------------------------------------------------

def test_exact_roots_at_both_ends_of_the_interval_count():
    ex = RES.exact_common_roots(LAM * (LAM - 1) * (LAM + 2), LAM * (LAM - 1) * (LAM - 3))
    assert ex.roots == [0, 1] and ex.n_in_interval == 2 and ex.singular is True
    assert ex.gcd.as_expr() == LAM**2 - LAM


def test_exact_roots_over_q_sqrt2_at_the_ends_and_inside():
    # gcd lambda (lambda - 1) (lambda - sqrt2/2): an algebraic gcd, its roots 0, sqrt2/2, 1 all in [0, 1]
    common = LAM * (LAM - 1) * (LAM - S2 / 2)
    ex = RES.exact_common_roots(sp.expand(common * (LAM + 5)), sp.expand(common * (LAM - 7)))
    assert ex.roots == [0, S2 / 2, 1] and ex.n_in_interval == 3 and ex.singular is True
    assert sp.expand(ex.gcd.as_expr() - sp.expand(common)) == 0


def test_exact_roots_keep_a_root_of_the_gcd_not_its_conjugate():
    # lambda - (1/2 + sqrt2/4): its conjugate 1/2 - sqrt2/4 = 0.146 is in [0, 1] too, but no root of f or g
    r0 = R(1, 2) + S2 / 4
    ex = RES.exact_common_roots(sp.expand((LAM - r0) * (LAM + 1)), sp.expand((LAM - r0) * (LAM + 3)))
    assert ex.n_in_interval == 1 and len(ex.roots) == 1
    assert sp.simplify(ex.roots[0] - r0) == 0


def test_exact_roots_need_the_extension_when_only_one_coefficient_is_irrational():
    # lambda^2 - 1/2 = (lambda - sqrt2/2)(lambda + sqrt2/2) is rational; the common root sqrt2/2 is not
    ex = RES.exact_common_roots(LAM**2 - R(1, 2), LAM - S2 / 2)
    assert ex.roots == [S2 / 2] and ex.singular is True
    ex = RES.exact_common_roots(LAM - S2 / 2, LAM**2 - R(1, 2))
    assert ex.roots == [S2 / 2] and ex.singular is True


def test_exact_roots_with_nested_radicals_and_no_rational_coefficient():
    # sqrt(2 + sqrt3) / 4 = (sqrt6 + sqrt2) / 8 (square both): one common root, written two ways; SymPy's
    # default domain (EX) cannot see it (NotInvertible), the algebraic extension can
    a, b = sp.sqrt(2 + sp.sqrt(3)) / 4, (sp.sqrt(6) + sp.sqrt(2)) / 8
    for f, g in ((sp.expand((LAM - a) * (LAM + 5)), sp.expand((LAM - b) * (LAM - 7))),
                 (sp.expand(S2 * (LAM - a) * (LAM + 5)), sp.expand(sp.sqrt(3) * (LAM - b) * (LAM - 7)))):
        ex = RES.exact_common_roots(f, g)
        assert ex.n_in_interval == 1 and ex.singular is True
        assert abs(sp.N(ex.roots[0] - b, 50)) < 1e-45


def test_exact_roots_tell_a_root_from_a_conjugate_1e_20_away():
    # gcd lambda - (1/2 + sqrt2 1e-20): its conjugate, 2.8e-20 away, is no root of f or g
    r0 = R(1, 2) + S2 / 10**20
    ex = RES.exact_common_roots(sp.expand((LAM - r0) * (LAM + 1)), sp.expand((LAM - r0) * (LAM + 3)))
    assert ex.n_in_interval == 1 and len(ex.roots) == 1
    assert abs(sp.N(ex.roots[0] - r0, 60)) < 1e-50


def test_exact_roots_when_one_polynomial_is_zero():
    g = (LAM - R(1, 2)) * (LAM + 1)                   # the roots of g in [0, 1]: 1/2
    for f, h in ((sp.Integer(0), g), (g, sp.Integer(0))):
        ex = RES.exact_common_roots(f, h)
        assert ex.roots == [R(1, 2)] and ex.n_in_interval == 1 and ex.singular is True
        assert ex.gcd == sp.Poly(sp.expand(g), LAM)
    ga = sp.expand((LAM - S2 / 2) * (LAM + 1))        # the same over Q(sqrt 2)
    for f, h in ((sp.Integer(0), ga), (ga, sp.Integer(0))):
        assert RES.exact_common_roots(f, h).roots == [S2 / 2]
    with pytest.raises(ValueError, match="^both polynomials are identically zero: every instant is singular$"):
        RES.exact_common_roots(sp.Integer(0), sp.Integer(0))


def test_exact_roots_without_a_common_factor():
    ex = RES.exact_common_roots((LAM - R(1, 3)) * (LAM + 2), (LAM - R(1, 4)) * (LAM - 5))
    assert ex.gcd.degree() == 0
    assert ex.n_in_interval == 0 and ex.roots == [] and ex.singular is False
    ex = RES.exact_common_roots(LAM - S2 / 2, LAM + S2 / 2)
    assert ex.n_in_interval == 0 and ex.roots == [] and ex.singular is False


# --- _real_roots_in and direct_common_roots -------------------------------------------------

def test_real_roots_at_and_next_to_the_ends():
    roots = RES._real_roots_in
    assert roots(_from_roots(0.0, 0.5)).tolist() == [0.0, 0.5]           # a root at 0 (trim only the back)
    assert roots(_from_roots(0.25)).tolist() == [0.25]                   # a linear polynomial
    assert roots(_from_roots(1.0, 3.0)).tolist() == [1.0]                 # a root at 1
    assert roots(_from_roots(-1e-10)).tolist() == [0.0]                   # within the edge: clipped
    assert roots(_from_roots(1 + 1e-10)).tolist() == [1.0]
    assert roots(_from_roots(1.0005)).tolist() == []                      # beyond the edge
    assert roots(_from_roots(-0.0005)).tolist() == []
    assert roots(np.array([3.0, 0.0, 0.0])).tolist() == []                # a constant
    assert roots(_from_roots(-1e-9)).tolist() == [0.0]                    # exactly at the edges: kept
    assert roots(_from_roots(1 + 1e-9)).tolist() == [1.0]


def test_real_roots_are_polished_when_the_leading_coefficient_is_tiny():
    # (lambda - 0.3)(1 + 1e-13 lambda^5): the other roots 400 away; polyroots alone misses 0.3 by 6e-15
    c = P.polymul(_from_roots(0.3, scale=100.0), [1.0, 0, 0, 0, 0, 1e-13])     # slope 100 at the root
    r = RES._real_roots_in(c)
    assert r.size == 1 and abs(r[0] - 0.3) <= 1e-15


def test_direct_roots_of_one_identically_zero_polynomial():
    g = _from_roots(0.5, -1.0)
    assert RES.direct_common_roots(np.zeros(6), g).tolist() == [0.5]
    assert RES.direct_common_roots(g, np.zeros(6)).tolist() == [0.5]
    assert RES.direct_common_roots(np.zeros(6), np.zeros(6)).tolist() == [0.0, 1.0]


def test_direct_roots_keep_the_first_one_and_exact_values():
    w1 = _from_roots(0.5)                                   # largest coefficient exactly 1
    w2 = _from_roots(0.5, -2.0)
    assert RES.direct_common_roots(w1, w2).tolist() == [0.5]
    assert RES.direct_common_roots(_from_roots(0.2, 0.7), _from_roots(0.7, 0.2, 3.0)) == pytest.approx([0.2, 0.7])


def test_direct_roots_relative_to_the_scale_of_small_polynomials():
    # everything of size 1e-6: nothing here is round-off, the common root is 0.05
    w1 = _from_roots(0.05, scale=1e-6)
    w2 = _from_roots(0.05, 0.5, scale=1e-6)
    assert RES.direct_common_roots(w1, w2) == pytest.approx([0.05])
    assert RES.direct_common_roots(w2, w1) == pytest.approx([0.05])


def test_direct_roots_near_but_not_equal_are_common():
    # roots 5e-7 apart (within tol = 1e-6); |w2(0.5)| = 5e-7 is far above rtol * max|w|
    w1, w2 = _from_roots(0.5, scale=100.0), _from_roots(0.5 + 5e-7, scale=100.0)
    assert RES.direct_common_roots(w1, w2) == pytest.approx([0.5], abs=1e-6)
    assert RES.direct_common_roots(w1, _from_roots(0.5 + 5e-6, scale=100.0)).size == 0


def test_direct_roots_where_the_other_only_touches_zero():
    # w2 = (lambda - 1/2)^2 + 1e-12 has no real root (a complex pair 1e-6 off the axis), but
    # |w2(1/2)| = 1e-12 is below rtol (1e-9) times max |(w1, w2)| on [0, 1] (0.5): a common root.
    w1, w2 = _from_roots(0.5), P.polyadd(_from_roots(0.5, 0.5), [1e-12])
    assert RES.direct_common_roots(w1, w2) == pytest.approx([0.5])
    assert RES.direct_common_roots(w2, w1) == pytest.approx([0.5])
    # ... and 1e-8 is not against w4 (above 1e-9 * 5.5, max |(w4, w3)| on [0, 1], though below 1e-9 * 241,
    # the max on [0, 2])
    w3 = P.polyadd(_from_roots(0.5, 0.5), [1e-8])
    w4 = P.polymul(_from_roots(0.5), [1.0, 0, 0, 0, 10.0])    # max |w4| 5.5 on [0, 1], 241 at lambda = 2
    assert RES.direct_common_roots(w4, w3).size == 0
    assert RES.direct_common_roots(w4, w2) == pytest.approx([0.5])
    # the threshold scales with max |w| (here 0.0056): 1e-9 is above 1e-9 * 0.0056
    assert RES.direct_common_roots(0.01 * w1, P.polyadd(0.01 * _from_roots(0.5, 0.5), [1e-9])).size == 0


def test_direct_roots_scale_by_the_largest_value_on_the_interval():
    # both vanish at lambda = 1 (a common root, found by nearness); at 1/2, |w2| = 5e-13 against
    # max |(w1, w2)| = 0.56 at lambda = 0: a common root as well
    w1 = _from_roots(0.5, 1.0)
    w2 = P.polymul(P.polyadd(_from_roots(0.5, 0.5), [1e-12]), _from_roots(1.0))
    assert RES.direct_common_roots(w1, w2) == pytest.approx([0.5, 1.0])


def test_direct_roots_accept_exact_fractions():
    w1 = [Fraction(-1, 2), Fraction(1)]
    w2 = [Fraction(-1, 4), Fraction(0), Fraction(1)]        # (lambda - 1/2)(lambda + 1/2)
    assert RES.direct_common_roots(w1, w2).tolist() == [0.5]


# --- the Sylvester matrix and the resultant test --------------------------------------------

def test_sylvester_matrix_broadcasts_either_argument():
    f = np.array([1.0, -3.0, 0.0, 2.0])
    gs = np.array([[2.0, 1.0, 5.0], [-1.0, 0.0, 4.0]])
    for fa, ga, k in ((f, gs, 1), (np.stack([f, 2 * f]), gs[0], 0)):
        out = RES.sylvester_matrix(fa, ga)
        assert out.shape == (2, 5, 5)
        for i in range(2):
            fi = fa if fa.ndim == 1 else fa[i]
            gi = ga if ga.ndim == 1 else ga[i]
            exact = sp.resultant(sp.Poly(list(map(int, fi[::-1])), LAM), sp.Poly(list(map(int, gi[::-1])), LAM))
            assert np.linalg.det(out[i]) == pytest.approx(float(exact), rel=1e-9)


def test_sylvester_matrix_refuses_complex_coefficients():
    with pytest.raises(TypeError):
        RES.sylvester_matrix([1.0, 1j], [1.0, 2.0])
    with pytest.raises(TypeError):
        RES.sylvester_matrix([1.0, 2.0], [1.0, 1j])


def _two_phase_plan(xi, times=(0.0, 4.0, 14.0)):
    mid = plj.LinkState(1.0, 1.2, 0.2)
    return plj.plan_via([START, mid, GOAL], list(times), K=K, g0=0.0, xi=list(xi), check=False)


def _fit_quintic(plan, phase, n=41):
    """The acceleration of a phase fitted by numpy (degree 5 in lambda) from plan.flat's samples."""
    t0, t1 = plan.times[phase], plan.times[phase + 1]
    lam = np.linspace(0, 1, n)
    acc = plan.flat(t0 + lam * (t1 - t0), 2)[:, 2]
    return [P.polyfit(lam, acc[:, k], 5) for k in range(2)]


def test_acceleration_polynomials_of_a_later_phase_and_with_a_given_g0():
    plan = _two_phase_plan((-0.2, -0.3, -0.1))
    w1, w2 = RES.acceleration_polynomials(plan, phase=1)
    f1, f2 = _fit_quintic(plan, 1)
    np.testing.assert_allclose(w1, f1, atol=1e-9)
    np.testing.assert_allclose(w2, f2, atol=1e-9)
    v1, v2 = RES.acceleration_polynomials(plan, phase=1, g0=5.0)
    np.testing.assert_allclose(v1, f1, atol=1e-9)
    np.testing.assert_allclose(v2 - f2, [5.0, 0, 0, 0, 0, 0], atol=1e-9)


def test_acceleration_polynomials_refuse_bad_arguments_in_one_line():
    plan = _two_phase_plan((-0.2, -0.3, -0.1))
    with pytest.raises(ValueError, match=r"^phase must be in 0\.\.1, got 2$"):
        RES.acceleration_polynomials(plan, phase=2)
    with pytest.raises(ValueError, match=r"^pass either a Plan or \(start, goal, T\), not both$"):
        RES.acceleration_polynomials(plan, None, 3.0)
    with pytest.raises(ValueError, match=r"^pass either a Plan or \(start, goal, T\), not both$"):
        RES.acceleration_polynomials(plan, np.zeros((4, 2)))
    bs = boundary_conditions(START, -0.1, 0.0, K=K, g0=0.0)
    with pytest.raises(ValueError, match="^boundary values need both goal and T$"):
        RES.acceleration_polynomials(bs, bs)
    with pytest.raises(ValueError, match="^boundary values need both goal and T$"):
        RES.acceleration_polynomials(bs, None, 2.0)
    with pytest.raises(ValueError, match=r"^start and goal must have shape \(\.\.\., 4, 2\), got \(4, 3\)$"):
        RES.acceleration_polynomials(np.zeros((4, 3)), np.zeros((4, 3)), 2.0)


def test_acceleration_polynomials_refuse_complex_boundary_values():
    real = np.zeros((4, 2)).tolist()
    cplx = np.zeros((4, 2)).tolist()
    cplx[0][0] = 1j
    for start, goal in ((cplx, real), (real, cplx)):
        with pytest.raises(TypeError):
            RES.acceleration_polynomials(start, goal, 2.0)


def _orthonormal_resultant(w1, w2):
    """|Res| of an orthonormal basis of span(w1, w2) (numpy QR, then SymPy's exact resultant)."""
    q, _ = np.linalg.qr(np.stack([w1, w2]).T)
    return abs(float(sp.resultant(*[sp.Poly([sp.nsimplify(c, rational=True) for c in q[::-1, k]], LAM)
                                    for k in range(2)])))


def test_resultant_condition_against_sympy_and_an_orthonormal_basis():
    plan = _two_phase_plan((-0.2, -0.3, -0.1))
    for phase in (0, 1):
        w1, w2 = _fit_quintic(plan, phase)
        w1, w2 = np.round(w1, 9), np.round(w2, 9)
        rc = RES.resultant_condition(plan, phase=phase)
        exact = sp.resultant(*[sp.Poly([sp.nsimplify(c, rational=True) for c in w[::-1]], LAM) for w in (w1, w2)])
        assert rc.value == pytest.approx(float(exact), rel=1e-5)
        assert abs(rc.normalized) == pytest.approx(_orthonormal_resultant(w1, w2), rel=1e-4)
        assert 0 < abs(rc.normalized) <= 1 and type(rc.normalized) is float
        assert rc.vanishes is False
        assert rc.leading == pytest.approx((w1[5], w2[5]), rel=1e-6)


def test_resultant_condition_with_gravity_from_boundary_values():
    bs = boundary_conditions(START, -0.1, 0.0, K=K, g0=0.0)
    bg = boundary_conditions(GOAL, -0.2, 0.0, K=K, g0=0.0)
    w1, w2 = RES.acceleration_polynomials(bs, bg, 10.0)
    w2g = w2.copy()
    w2g[0] += 9.81
    exact = sp.resultant(*[sp.Poly([sp.nsimplify(c, rational=True) for c in w[::-1]], LAM) for w in (w1, w2g)])
    rc = RES.resultant_condition(bs, bg, 10.0, g0=9.81)
    assert rc.value == pytest.approx(float(exact), rel=1e-6)
    # small accelerations (det W W^T < 1): normalised all the same
    bs = boundary_conditions(START, -0.01, 0.0, K=K, g0=0.0)
    bg = boundary_conditions(GOAL, -0.02, 0.0, K=K, g0=0.0)
    w1, w2 = RES.acceleration_polynomials(bs, bg, 30.0)
    assert np.linalg.det(np.stack([w1, w2]) @ np.stack([w1, w2]).T) < 1
    assert abs(RES.resultant_condition(bs, bg, 30.0).normalized) == pytest.approx(_orthonormal_resultant(w1, w2),
                                                                                  rel=1e-4)


def test_resultant_condition_of_a_vertical_motion_is_zero():
    # y1 constant: w1 = 0 identically, Res(0, w2) = 0, and the span has rank 1 (gram = 0)
    start, goal = np.zeros((4, 2)), np.zeros((4, 2))
    goal[0, 1] = 1.0
    rc = RES.resultant_condition(start, goal, 2.0)
    assert rc.value == 0.0 and rc.normalized == 0.0 and rc.vanishes is True


# --- singular_times and plan_regularity on two phases ---------------------------------------

def _xi_singular_at(lam0, T=10.0):
    """(xi_s, xi_g) making the START -> GOAL phase singular at lam0: ydd(lam0) = 0, linear in xi (numpy)."""
    cols = []
    for xi in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]:
        plan = plj.plan_transfer(START, GOAL, T, K=K, g0=0.0, xi=xi, check=False)
        cols.append(np.array([P.polyval(lam0, w) for w in RES.acceleration_polynomials(plan)]))
    A = np.stack([cols[1] - cols[0], cols[2] - cols[0]], axis=1)
    return np.linalg.solve(A, -cols[0])


def test_singular_times_in_the_second_phase_and_at_the_first_knot():
    xs, xg = _xi_singular_at(0.7)
    # phase 2 (START -> GOAL, 10 s from t = 3) singular at lambda = 0.7, i.e. t = 10;
    before = plj.LinkState(0.2, 0.8, -0.1)
    plan = plj.plan_via([before, START, GOAL], [0.0, 3.0, 13.0], K=K, g0=0.0, xi=[1.5 * xs, xs, xg], check=False)
    assert RES.singular_times(plan) == pytest.approx([10.0], abs=1e-6)
    reg = RES.plan_regularity(plan)
    assert reg.singular is True and reg.sign_change is False
    assert reg.times == pytest.approx([10.0], abs=1e-6) and isinstance(reg.times, np.ndarray)
    assert reg.min_abs_rho < 1e-9 and type(reg.min_abs_rho) is float
    assert reg.t_min == pytest.approx(10.0, abs=1e-6) and type(reg.t_min) is float
    # rho = xi = 0 at t = 0 as well: two singular instants, 10 s apart on a 13 s plan
    plan = plj.plan_via([before, START, GOAL], [0.0, 3.0, 13.0], K=K, g0=0.0, xi=[0.0, xs, xg], check=False)
    assert RES.singular_times(plan) == pytest.approx([0.0, 10.0], abs=1e-6)


def test_singular_times_finds_three_instants_on_one_phase():
    # a vertical swing-up (y1 constant, w1 = 0): rho = 0 wherever ydd2 = -g0, three times here
    s, g = plj.LinkState(0.75, 1.0, -math.pi / 2), plj.LinkState(0.75, 1.0, math.pi / 2)
    T = 1.6
    plan = plj.plan_transfer(s, g, T, K=K, g0=paper.G, xi=(-40.0, -40.0), check=False)
    lam = np.linspace(0, 1, 41)
    fit = P.polyfit(lam, plan.flat(lam * T, 2)[:, 2, 1] + paper.G, 5)     # ydd2 + g0 by numpy
    r = np.roots(fit[::-1])
    expected = np.sort(r[(abs(r.imag) < 1e-9) & (r.real > 0) & (r.real < 1)].real) * T
    assert expected.size == 3
    assert RES.singular_times(plan) == pytest.approx(expected, abs=1e-7)


def test_plan_regularity_sees_a_sign_change_in_any_phase_and_a_zero_knot():
    plan = _two_phase_plan((-0.2, -0.3, 0.1))
    assert RES.plan_regularity(plan).sign_change is True
    assert RES.plan_regularity(_two_phase_plan((-0.2, 0.3, 0.1))).sign_change is True
    for xi in ((0.0, -0.3, -0.1), (-0.2, -0.3, 0.0)):
        reg = RES.plan_regularity(_two_phase_plan(xi))
        assert reg.sign_change is True and reg.singular is True


def test_plan_regularity_passes_its_tolerance_on():
    xs, xg = _xi_singular_at(0.7)
    plan = plj.plan_transfer(START, GOAL, 10.0, K=K, g0=0.0, xi=(xs * (1 + 1e-4), xg), check=False)
    lam = np.linspace(0, 1, 20001)
    w1, w2 = RES.acceleration_polynomials(plan)
    rho = np.hypot(P.polyval(lam, w1), P.polyval(lam, w2))       # |rho| on a dense grid (numpy)
    ratio = rho.min() / rho.max()
    assert 1e-8 < ratio < 1e-2 and rho.max() < 0.5
    assert RES.plan_regularity(plan).times.size == 0
    assert RES.plan_regularity(plan, rtol=2 * ratio).times == pytest.approx([7.0], abs=1e-2)
    assert RES.singular_times(plan, rtol=ratio / 2).size == 0
