"""Regularity of the septic plans, section 5.1-5.2 and eqs. (27)-(29).

Expected values come from independent computations (a numpy solve of the
septic boundary problem, SymPy's own resultant and gcd, numpy roots, the
exact minimum of Plan.min_abs_rho) or from the paper; none is copied from
the module's output.
"""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import example, given, settings, strategies as st

import passive_last_joint as plj
from passive_last_joint import paper
from passive_last_joint.derivation import boundary
from passive_last_joint.derivation import linearization as S
from passive_last_joint.planning import boundary_conditions
from passive_last_joint.planning import resultant as RES
from passive_last_joint.planning import rho
from passive_last_joint.planning import zero_gravity as ZG
from passive_last_joint.studies import regularity as SR

K = paper.K_PAPER
LAM = RES.LAM
ZG_START = plj.LinkState(0.5, 1.0, 0.0)
ZG_GOAL = plj.LinkState(1.5, 2.0, math.pi / 4)
ZG_T = 10.0


def _plan(s, g, T, xi, g0=0.0):
    return plj.plan_transfer(s, g, T, K=K, g0=g0, xi=xi, check=False)


def _numpy_common_root(w1, w2, tol=1e-6):
    """Independent direct check: np.roots (highest first) of both, a real pair in [0, 1].

    Coefficients below 1e-12 of the largest are round-off (dropped); a polynomial that is
    then identically zero shares every root of the other.
    """
    w1, w2 = np.array(w1, dtype=float), np.array(w2, dtype=float)
    scale = max(abs(w1).max(), abs(w2).max())
    w1[abs(w1) <= 1e-12 * scale] = 0.0
    w2[abs(w2) <= 1e-12 * scale] = 0.0

    def real_roots(w):
        r = np.roots(np.trim_zeros(w[::-1], "f"))
        return r[(abs(r.imag) < 1e-7) & (r.real > -1e-9) & (r.real < 1 + 1e-9)].real

    if not w1.any() or not w2.any():
        return list(real_roots(w2 if not w1.any() else w1))
    r1, r2 = real_roots(w1), real_roots(w2)
    return [a for a in r1 if np.any(abs(r2 - a) < tol)]


# --- the quintics ----------------------------------------------------------------------------

def test_basis_quintics_against_a_numpy_solve_and_the_hint():
    # Septic with one unit boundary value, solved numerically: rows d^k/dlam^k lam^j at 0, 1.
    A = np.array([[math.perm(j, k) * (end ** (j - k) if j >= k else 0) for j in range(8)]
                  for end in (0.0, 1.0) for k in range(4)])
    lam = np.linspace(0, 1, 11)
    for sym, unit in zip(RES.basis_quintics(), (4, 2, 6)):
        a = np.linalg.solve(A, np.eye(8)[unit])
        second = np.polynomial.Polynomial(a).deriv(2)(lam)
        np.testing.assert_allclose(sp.lambdify(LAM, sym)(lam), second, atol=1e-9)
    p = RES.basis_quintics()[0]
    assert sp.expand(p - 420 * LAM**2 * (1 - LAM) ** 2 * (1 - 2 * LAM)) == 0


def test_acceleration_polynomials_equal_the_plan_second_derivative():
    plan = _plan(ZG_START, ZG_GOAL, ZG_T, (-0.1, -0.1))
    w1, w2 = RES.acceleration_polynomials(plan)
    t = np.linspace(0, ZG_T, 9)
    acc = plan.flat(t, 2)[:, 2]
    np.testing.assert_allclose(np.polynomial.polynomial.polyval(t / ZG_T, w1), acc[:, 0], atol=1e-12)
    np.testing.assert_allclose(np.polynomial.polynomial.polyval(t / ZG_T, w2), acc[:, 1], atol=1e-12)
    bs = boundary_conditions(ZG_START, -0.1, 0.0, K=K, g0=0.0)
    bg = boundary_conditions(ZG_GOAL, -0.1, 0.0, K=K, g0=0.0)
    v1, v2 = RES.acceleration_polynomials(bs, bg, ZG_T)
    np.testing.assert_allclose(v1, w1, atol=1e-12)
    np.testing.assert_allclose(v2, w2, atol=1e-12)


def test_family_structure_and_the_paper_quantities():
    fam = ZG.zero_gravity_family()
    s = fam.symbols
    # c1 = xi_s xi_g sin(theta_g - theta_s)
    assert sp.expand(sp.expand_trig(fam.c[0] - s["xis"] * s["xig"] * sp.sin(s["thg"] - s["ths"]))) == 0
    y1s, y2s = s["xs"] + s["K"] * sp.cos(s["ths"]), s["ys"] + s["K"] * sp.sin(s["ths"])
    y1g, y2g = s["xg"] + s["K"] * sp.cos(s["thg"]), s["yg"] + s["K"] * sp.sin(s["thg"])
    c27, c28, c29 = paper.printed_regularity(y1s, y2s, y1g, y2g, s["ths"], s["thg"], s["xis"], s["xig"], s["T"])
    # (27) is the line c1 - 10 c3 (times T^2 / xi_s); (28), (29) are the leading coefficients.
    assert sp.expand(sp.expand_trig(c27 * s["xis"] / s["T"] ** 2 - (fam.c[0] - 10 * fam.c[2]))) == 0
    assert sp.expand(fam.leading[0] - 84 * c28 / s["T"] ** 2) == 0
    assert sp.expand(fam.leading[1] - 84 * c29 / s["T"] ** 2) == 0


# --- the resultant ---------------------------------------------------------------------------

def test_resultant_is_minus_3528_F_of_the_cross_product():
    F, cs = ZG.resultant_quintic()
    w = sp.Matrix(RES.basis_quintics())
    rng = np.random.default_rng(7)
    for _ in range(3):
        m = sp.Matrix(rng.integers(-9, 10, size=(2, 3)).tolist())
        f1 = sp.Poly((m[0, :] * w)[0], LAM)
        f2 = sp.Poly((m[1, :] * w)[0], LAM)
        assert f1.degree() == 5 and f2.degree() == 5
        c = m[0, :].cross(m[1, :])
        assert sp.resultant(f1, f2) == -3528 * F.subs(dict(zip(cs, c)))


def test_F_is_irreducible_and_27_is_not_a_factor():
    F, (c1, c2, c3) = ZG.resultant_quintic()
    _, factors = sp.factor_list(F)
    assert len(factors) == 1 and factors[0][1] == 1
    assert sp.rem(sp.Poly(F, c1), sp.Poly(c1 - 10 * c3, c1)) != 0


def test_point_at_infinity_is_the_only_one_for_28_29():
    p, qs, qg = RES.basis_quintics()
    w5 = sp.Matrix([-840, 84, -84])          # lambda^5 coefficients of (p, q_s, q_g)
    cross = sp.Matrix([p, qs, qg]).cross(w5)
    g = sp.gcd(sp.gcd(sp.Poly(cross[0], LAM), sp.Poly(cross[1], LAM)), sp.Poly(cross[2], LAM))
    assert g.degree() == 0


def test_numeric_sylvester_against_sympy():
    rng = np.random.default_rng(1)
    f = rng.integers(-5, 6, size=6)
    g = rng.integers(-5, 6, size=6)
    exact = sp.resultant(sp.Poly(list(map(int, f[::-1])), LAM), sp.Poly(list(map(int, g[::-1])), LAM))
    assert RES.resultant(f, g) == pytest.approx(float(exact), rel=1e-9)


# positions and angles on a 1e-6 grid: sub-micron displacements or 1e-12 rad rotations (which
# hypothesis likes to try) make "singular" a matter of tolerance, not of geometry
angles = st.floats(-math.pi, math.pi).map(lambda v: round(v, 6))
pos = st.floats(-1.5, 1.5).map(lambda v: round(v, 6))
mag = st.floats(0.05, 1.0)


@settings(max_examples=40, deadline=None)
@given(pos, pos, angles, pos, pos, angles, st.floats(1, 10), mag, mag, st.sampled_from([-1.0, 1.0]))
@example(0.0, 0.242188, 0.0, 0.0, 0.242188, 0.0, 1.0, 1.0, 1.0, -1.0)      # goal = start: ydd2 is round-off
def test_sylvester_equals_closed_form_on_random_tasks(x1, y1, t1, x2, y2, t2, T, a, b, sign):
    s, g = plj.LinkState(x1, y1, t1), plj.LinkState(x2, y2, t2)
    xi = (sign * a, sign * b)
    bs = boundary_conditions(s, xi[0], 0.0, K=K, g0=0.0)
    bg = boundary_conditions(g, xi[1], 0.0, K=K, g0=0.0)
    syl = RES.resultant_condition(bs, bg, T).value
    closed = ZG.zero_gravity_resultant(s, g, T, xi, K=K).value
    W = np.stack(RES.acceleration_polynomials(bs, bg, T))
    rows = np.linalg.norm(W, axis=1)
    if np.linalg.det(W @ W.T) <= 1e-20 * rows.max() ** 4:
        # ydd1, ydd2 parallel, or one of them round-off (goal = start at theta = 0, found by
        # hypothesis: ydd2 ~ 1e-14 m/s^2 from the septic's coefficients): the resultant is exactly 0,
        # and the Sylvester determinant is the round-off of that quintic to the 5th power (1.5e-66
        # there), which no bound in its own rows covers; only the closed form is meaningful.
        assert ZG.zero_gravity_resultant(s, g, T, xi, K=K).vanishes
        return
    # Rounding bound of the 10 x 10 determinant: eps times the Hadamard product of its rows.
    bound = 1e-12 * np.prod(rows**5)
    assert abs(syl - closed) <= 1e-9 * abs(closed) + bound


@settings(max_examples=40, deadline=None)
@given(angles, st.floats(0.3, math.pi - 0.3), st.sampled_from([-1.0, 1.0]), st.floats(1, 10), mag, mag,
       st.sampled_from([-1.0, 1.0]), st.floats(0.05, 0.95), st.booleans())
def test_resultant_versus_direct_roots_on_the_curve(ths, dth, sgn, T, a, b, sign, lam0, inside):
    """Tasks built with c parallel to w(lam0): the resultant vanishes; rho = 0 iff lam0 in [0, 1]."""
    thg = ths + sgn * dth
    xi = (sign * a, sign * b)
    lam0 = lam0 if inside else (-lam0 if lam0 < 0.5 else 1 + lam0)
    # independent construction: xi-linear equations ydd(lam0) = 0 solved for D with numpy
    p, qs, qg = (float(e.subs(LAM, lam0)) for e in RES.basis_quintics())
    ns = np.array([math.cos(ths), math.sin(ths)])
    ng = np.array([math.cos(thg), math.sin(thg)])
    if abs(p) < 1e-3:
        return
    D = -(xi[0] * ns * qs + xi[1] * ng * qg) * T**2 / p       # so that D p / T^2 + ... = 0
    if np.linalg.norm(D) > 20:
        return
    s = plj.LinkState(0.1 - K * ns[0], 0.2 - K * ns[1], ths)
    g = plj.LinkState(0.1 + D[0] - K * ng[0], 0.2 + D[1] - K * ng[1], thg)
    assert ZG.zero_gravity_resultant(s, g, T, xi, K=K).vanishes
    plan = _plan(s, g, T, xi)
    w1, w2 = RES.acceleration_polynomials(plan)
    roots = _numpy_common_root(w1, w2)
    value, when = plan.min_abs_rho()
    top = np.abs(np.concatenate([w1, w2])).sum()
    if inside:
        assert any(abs(r - lam0) < 1e-6 for r in roots)
        assert value <= 1e-10 * top and when == pytest.approx(lam0 * T, abs=1e-5 * T)
        assert RES.singular_times(plan) == pytest.approx([lam0 * T], abs=1e-5 * T)
    else:
        # lam0 is outside; a second singular instant inside [0, 1] would need a double point
        assert (len(roots) == 0) == (value > 1e-9 * top)
        assert (RES.singular_times(plan).size == 0) == (len(roots) == 0)


@settings(max_examples=40, deadline=None)
@given(pos, pos, angles, pos, pos, angles, st.floats(1, 10), mag, mag, st.sampled_from([-1.0, 1.0]))
def test_direct_roots_agree_with_min_abs_rho_on_random_tasks(x1, y1, t1, x2, y2, t2, T, a, b, sign):
    s, g = plj.LinkState(x1, y1, t1), plj.LinkState(x2, y2, t2)
    plan = _plan(s, g, T, (sign * a, sign * b))
    w1, w2 = RES.acceleration_polynomials(plan)
    vmin, lmin, vmax = rho.min_abs_rho_batch(w1, w2)
    # against a dense grid: never above it, and within its resolution (|d|w|/dlam| <= |w'|)
    lam = np.linspace(0, 1, 2001)
    P = np.polynomial.polynomial
    grid = np.hypot(P.polyval(lam, w1), P.polyval(lam, w2))
    slope = np.hypot(P.polyval(lam, P.polyder(w1)), P.polyval(lam, P.polyder(w2))).max()
    assert vmin <= grid.min() + 1e-12 * vmax
    assert grid.min() - vmin <= slope * (lam[1] - lam[0]) / 2 + 1e-12 * vmax
    singular = vmin <= 1e-9 * vmax
    assert singular == bool(_numpy_common_root(w1, w2))
    assert singular == bool(RES.direct_common_roots(w1, w2).size)


# --- counterexamples on the paper's own task 5.1.1 -------------------------------------------

def _exact_task():
    r = sp.Rational
    return (r(1, 2), 1, 0), (r(3, 2), 2, sp.pi / 4), 10, r(2, 3)


def _exact_ydd(xi_s, xi_g):
    fam = ZG.zero_gravity_family()
    s = fam.symbols
    (xs, ys, ths), (xg, yg, thg), T, k = _exact_task()
    sub = {s["xs"]: xs, s["ys"]: ys, s["ths"]: ths, s["xg"]: xg, s["yg"]: yg, s["thg"]: thg,
           s["T"]: T, s["K"]: k, s["xis"]: xi_s, s["xig"]: xi_g}
    return [sp.expand(e.subs(sub)) for e in fam.ydd]


def _xi_singular_at(lam0):
    """Independent: solve ydd(lam0) = 0 (linear in xi) with numpy from the plan's boundary values."""
    cols = []
    for xi in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]:
        cols.append(np.array([np.polynomial.polynomial.polyval(lam0, w)
                              for w in RES.acceleration_polynomials(_plan(ZG_START, ZG_GOAL, ZG_T, xi))]))
    A = np.stack([cols[1] - cols[0], cols[2] - cols[0]], axis=1)
    return np.linalg.solve(A, -cols[0])


def test_counterexample_conditions_hold_but_plan_is_singular():
    xi = _xi_singular_at(0.7)
    assert xi[0] < 0 and xi[1] < 0                      # same sign, as the paper requires
    pc = SR.paper_conditions(ZG_START, ZG_GOAL, ZG_T, tuple(xi), K=K)
    assert pc.nonzero27 and pc.nonzero28 and pc.nonzero29 and pc.regular is True
    plan = _plan(ZG_START, ZG_GOAL, ZG_T, tuple(xi))
    value, when = plan.min_abs_rho()
    assert value < 1e-12 and when == pytest.approx(7.0, abs=1e-6)
    w1, w2 = RES.acceleration_polynomials(plan)
    assert _numpy_common_root(w1, w2) == [pytest.approx(0.7, abs=1e-6)]
    with pytest.raises(plj.SingularPlanError):
        plj.plan_transfer(ZG_START, ZG_GOAL, ZG_T, K=K, g0=0.0, xi=tuple(xi))
    # exactly: the xi solving ydd(7/10) = 0 over Q(sqrt 2) give gcd = lambda - 7/10
    xs, xg = sp.symbols("a b")
    f1, f2 = _exact_ydd(xs, xg)
    sol = sp.solve([f1.subs(LAM, sp.Rational(7, 10)), f2.subs(LAM, sp.Rational(7, 10))], [xs, xg], dict=True)[0]
    assert float(sol[xs]) == pytest.approx(xi[0], rel=1e-9) and float(sol[xg]) == pytest.approx(xi[1], rel=1e-9)
    ex = RES.exact_common_roots(*[sp.expand(e.subs(sol)) for e in (f1, f2)])
    assert ex.singular and ex.roots == [sp.Rational(7, 10)]
    pce = SR.paper_conditions(*_exact_task()[:2], 10, (sol[xs], sol[xg]), K=sp.Rational(2, 3))
    assert pce.regular is True


def test_counterexample_27_vanishes_but_plan_is_regular():
    # (27) = xi_g sin(45 deg) 100 + 10 (y2g - y2s) = 0 with y2g - y2s = 1 + sqrt(2)/3 (from the paper's data)
    xi_g = -10 * (1 + math.sqrt(2) / 3) / (100 * math.sin(math.pi / 4))
    xi = (-0.1, xi_g)
    pc = SR.paper_conditions(ZG_START, ZG_GOAL, ZG_T, xi, K=K)
    assert not pc.nonzero27 and pc.nonzero28 and pc.regular is False
    plan = plj.plan_transfer(ZG_START, ZG_GOAL, ZG_T, K=K, g0=0.0, xi=xi)   # check=True: no error
    value, _ = plan.min_abs_rho()
    assert value > 0.01
    w1, w2 = RES.acceleration_polynomials(plan)
    assert _numpy_common_root(w1, w2) == []
    # exactly: no common root at all (gcd 1 over Q(sqrt 2))
    xg = -(sp.sqrt(2) + sp.Rational(2, 3)) / 10
    ex = RES.exact_common_roots(*_exact_ydd(sp.Rational(-1, 10), xg))
    assert ex.gcd.degree() == 0 and not ex.singular
    assert SR.paper_conditions(*_exact_task()[:2], 10, (sp.Rational(-1, 10), xg), K=sp.Rational(2, 3)).regular is False


def test_28_and_29_both_zero_is_regular():
    # -10 D + (xi_s n_s - xi_g n_g) T^2 = 0 solved with numpy for the paper's task
    ys = np.array([0.5 + K, 1.0])
    yg = np.array([1.5 + K * math.cos(math.pi / 4), 2 + K * math.sin(math.pi / 4)])
    A = np.array([[1.0, -math.cos(math.pi / 4)], [0.0, -math.sin(math.pi / 4)]]) * ZG_T**2
    xi = tuple(np.linalg.solve(A, 10 * (yg - ys)))
    pc = SR.paper_conditions(ZG_START, ZG_GOAL, ZG_T, xi, K=K)
    assert not pc.nonzero28 and not pc.nonzero29 and pc.regular is None
    plan = plj.plan_transfer(ZG_START, ZG_GOAL, ZG_T, K=K, g0=0.0, xi=xi)
    assert plan.min_abs_rho()[0] > 0.01
    assert RES.resultant_condition(plan).leading == pytest.approx((0.0, 0.0), abs=1e-12)


def test_27_vanishing_at_lambda_two_thirds_is_singular():
    # the line (27) = 0 meets the singular arc at lambda = 2/3: p - 10 q_g = 10 lam^2 (3 lam - 2)(5 lam - 6)
    p, _, qg = RES.basis_quintics()
    assert sp.expand(p - 10 * qg - 10 * LAM**2 * (3 * LAM - 2) * (5 * LAM - 6)) == 0
    xi = _xi_singular_at(2 / 3)
    assert SR.paper_conditions(ZG_START, ZG_GOAL, ZG_T, tuple(xi), K=K).regular is False
    assert _plan(ZG_START, ZG_GOAL, ZG_T, tuple(xi)).min_abs_rho()[1] == pytest.approx(20 / 3, abs=1e-6)


def test_exact_common_roots_on_rational_polynomials():
    r = sp.Rational
    assert RES.exact_common_roots((LAM - r(1, 3)) * (LAM + 2), (LAM - r(1, 3)) * (LAM - 5)).roots == [r(1, 3)]
    outside = RES.exact_common_roots((LAM - 3) * (LAM + 2), (LAM - 3) * LAM)
    assert outside.gcd.degree() == 1 and not outside.singular
    assert not RES.exact_common_roots(LAM**2 + 1, LAM - r(1, 2)).singular


# --- straight lines, parallel transfers, sign condition -------------------------------------

@settings(max_examples=25, deadline=None)
@given(angles, st.floats(0.2, 2), st.sampled_from([-1.0, 1.0]), st.booleans(), st.floats(1, 10), mag, mag,
       st.sampled_from([-1.0, 1.0]))
# Found by hypothesis (a mutation run's clean pass): D = -0.2 along a reversed link, xi = (-1, -1), T = 1
# make (28) = (29) = 0 exactly, where the paper's conditions say nothing (regular is None).
@example(th=0.0, d=0.2, dsign=-1.0, flip=True, T=1.0, a=1.0, b=1.0, sign=-1.0)
def test_straight_line_transfers_are_always_singular(th, d, dsign, flip, T, a, b, sign):
    n = np.array([math.cos(th), math.sin(th)])
    thg = th + (math.pi if flip else 0.0)
    ng = np.array([math.cos(thg), math.sin(thg)])
    D = dsign * d * n
    s = plj.LinkState(-K * n[0], -K * n[1], th)
    g = plj.LinkState(D[0] - K * ng[0], D[1] - K * ng[1], thg)
    xi = (sign * a, sign * b)
    plan = _plan(s, g, T, xi)
    assert plan.min_abs_rho()[0] <= 1e-9 * (a + b)
    assert RES.plan_regularity(plan).singular
    # the paper's conditions never call a straight line regular: (27) = 0, or (28) = (29) = 0 (no claim)
    assert SR.paper_conditions(s, g, T, xi, K=K).regular is not True


def test_opposite_signs_of_xi_are_singular_in_zero_gravity():
    plan = _plan(ZG_START, ZG_GOAL, ZG_T, (0.1, -0.1))
    assert RES.plan_regularity(plan).sign_change and RES.plan_regularity(plan).singular


# --- section 5.2 -------------------------------------------------------------------------------

@pytest.mark.parametrize("kind, theta, moving, g0", [
    ("rest_zero_gravity", S.theta, False, 0),
    ("inverted", sp.pi / 2, False, S.g0),
    ("hanging", -sp.pi / 2, False, S.g0),
    ("intermediate_theta0", 0, True, S.g0),
])
def test_printed_boundary_conditions(kind, theta, moving, g0):
    rates = (S.dx, S.dy, S.dtheta) if moving else (0, 0, 0)
    derived = boundary.derived_boundary_conditions(S.x, S.y, theta, *rates, g0=g0)
    printed = paper.printed_boundary_conditions(kind).subs(S.theta, theta)
    assert sp.expand(derived - printed) == sp.zeros(4, 2)


def test_a_wrong_printed_entry_would_be_caught():
    derived = boundary.derived_boundary_conditions(S.x, S.y, 0, S.dx, S.dy, S.dtheta)
    wrong = paper.printed_boundary_conditions("intermediate_theta0").copy()
    wrong[3, 0] = S.eta
    assert sp.expand(derived - wrong) != sp.zeros(4, 2)


@settings(max_examples=20, deadline=None)
@given(st.floats(-25, 25), st.floats(-25, 25), st.floats(0.5, 5))
def test_swing_up_with_equal_x_is_always_singular(xs, xg, T):
    s, g = plj.LinkState(0.75, 1.0, -math.pi / 2), plj.LinkState(0.75, 1.0, math.pi / 2)
    plan = _plan(s, g, T, (xs, xg), g0=paper.G)
    y1 = plan.flat(np.linspace(0, T, 7), 0)[:, 0, 0]
    np.testing.assert_allclose(y1, 0.75, atol=1e-12)          # y1 constant (= x_s), not 0
    assert RES.plan_regularity(plan).singular


def test_swing_up_paper_values_meet_rho_zero_where_ydd2_equals_minus_g0():
    s, g = plj.LinkState(0.75, 1.0, -math.pi / 2), plj.LinkState(0.75, 1.0, math.pi / 2)
    plan = _plan(s, g, 1.6, (0.0, -20.0), g0=paper.G)
    times = RES.singular_times(plan)
    assert times.size == 1
    assert plan.flat(times, 2)[0, 2, 1] == pytest.approx(-paper.G, abs=1e-9)
    assert plan.min_abs_rho()[1] == pytest.approx(times[0], abs=1e-6)


def test_inverted_transfers_keep_the_cp_height_and_rho_at_least_g0():
    for case in (paper.INVERTED_FAST, paper.INVERTED_SLOW):
        plan = paper.case_plan(case)
        y2 = plan.flat(np.linspace(0, case.T, 11), 2)[:, 0, 1]
        np.testing.assert_allclose(y2, 1.0 + K, atol=1e-12)
        assert plan.min_abs_rho()[0] == pytest.approx(paper.G, rel=1e-12)


def test_inverted_transfer_singular_where_xi_s_plus_xi_g_is_16_g0_over_7():
    # at lambda = 1/2, p = 0 and q_s = q_g = -7/16 (evaluated from the basis here)
    _, qs, qg = RES.basis_quintics()
    assert qs.subs(LAM, sp.Rational(1, 2)) == qg.subs(LAM, sp.Rational(1, 2)) == sp.Rational(-7, 16)
    s, g = plj.LinkState(0.75, 1.0, math.pi / 2), plj.LinkState(1.75, 1.0, math.pi / 2)
    xi = (5.0, 16 * paper.G / 7 - 5.0)
    plan = _plan(s, g, 1.0, xi, g0=paper.G)
    assert RES.singular_times(plan) == pytest.approx([0.5], abs=1e-9)


def test_paper_cases_are_regular():
    for case in paper.CASES:
        assert not RES.plan_regularity(paper.case_plan(case)).singular


# --- maps ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("g0, start, goal, T, grid", [
    (0.0, ZG_START, ZG_GOAL, ZG_T, np.linspace(-0.6, 0.6, 13)),
    (paper.G, plj.LinkState(0.75, 1.0, math.pi / 2), plj.LinkState(1.75, 1.0, math.pi / 2), 1.0,
     np.linspace(-30, 30, 11)),
])
def test_singularity_map_against_plans(g0, start, goal, T, grid):
    m = SR.singularity_map(start, goal, T, grid, grid[::-1], K=K, g0=g0)
    for i, j in [(0, 0), (3, 7), (9, 2), (6, 10)]:
        plan = _plan(start, goal, T, (grid[i], grid[::-1][j]), g0=g0)
        v, tm = plan.min_abs_rho()
        assert m.min_abs_rho[j, i] == pytest.approx(v, rel=1e-9, abs=1e-12)
        # the minimiser may be one of two symmetric instants: check |rho| there instead
        acc = plan.flat([m.t_min[j, i]], 2)[0, 2]
        assert math.hypot(acc[0], acc[1] + g0) == pytest.approx(v, rel=1e-9, abs=1e-12)


def test_goal_position_map_against_plans():
    xg, yg = np.linspace(0.5, 2.0, 4), np.linspace(1.0, 2.5, 3)
    m = SR.goal_position_map(ZG_START, math.pi / 4, ZG_T, xg, yg, K=K, g0=0.0, xi=(-0.1, -0.1))
    for i in range(4):
        for j in range(3):
            plan = _plan(ZG_START, plj.LinkState(xg[i], yg[j], math.pi / 4), ZG_T, (-0.1, -0.1))
            assert m.min_abs_rho[j, i] == pytest.approx(plan.min_abs_rho()[0], rel=1e-9, abs=1e-12)


def test_singular_curve_points_are_singular_plans():
    lam = np.array([0.3, 0.7, 0.85])
    xs, xg = ZG.singular_xi_curve(ZG_START, ZG_GOAL, ZG_T, lam, K=K)
    for l, a, b in zip(lam, xs, xg):
        v, tm = _plan(ZG_START, ZG_GOAL, ZG_T, (a, b)).min_abs_rho()
        assert v < 1e-10 and tm == pytest.approx(l * ZG_T, abs=1e-6)


@pytest.mark.parametrize("start, goal, T", [
    (plj.LinkState(0.3, 0.8, 0.4), plj.LinkState(1.6, 1.9, 1.9), 4.0),      # no axis-aligned direction
    (plj.LinkState(-0.7, 1.2, -2.6), plj.LinkState(0.9, 0.1, 0.7), 7.0),
])
def test_singular_curve_points_are_singular_plans_on_generic_tasks(start, goal, T):
    """Both link directions off the axes (every term of n_s x n_g, n_g x D, D x n_s counts): the planner's
    exact minimum of |rho|, another route, finds the zero at t = lam T."""
    lam = np.array([0.2, 0.55])
    xs, xg = ZG.singular_xi_curve(start, goal, T, lam, K=K)
    for l, a, b in zip(lam, xs, xg):
        assert np.isfinite(a) and np.isfinite(b)
        v, tm = _plan(start, goal, T, (a, b)).min_abs_rho()
        assert v < 1e-9 * (abs(a) + abs(b)) and tm == pytest.approx(l * T, abs=1e-6)


def test_singular_curve_of_parallel_links_is_refused():
    with pytest.raises(ValueError, match=r"^theta_g = theta_s \(mod pi\): the singular set is not a curve in xi$"):
        ZG.singular_xi_curve(ZG_START, plj.LinkState(1.0, 2.0, math.pi), ZG_T, [0.5], K=K)


def test_paper_line_value():
    # (27) = 0 solved by hand from the printed formula with the paper's data
    expected = -10 * (1 + math.sqrt(2) / 3) / (100 * math.sin(math.pi / 4))
    assert SR.paper_line_xi_g(ZG_START, ZG_GOAL, ZG_T, K=K) == pytest.approx(expected, rel=1e-12)
