"""The linear error dynamics with python-control (tracking.error_dynamics), and plan windows."""

from math import radians

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from passive_last_joint import paper, tracking
from passive_last_joint.planning import plan_window
from passive_last_joint.simulation import simulate_tracking
from passive_last_joint.tracking import error_dynamics as an

PAPER_GAINS = np.array(paper.TRACKING_GAINS)


# ----------------------------------------------------------------- gains and polynomial

def test_paper_gains_and_polynomial():
    gains = tracking.tracking_gains(paper.TRACKING_POLES)
    np.testing.assert_allclose(gains, PAPER_GAINS, atol=1e-9)
    # (s + 2)^4 = s^4 + 8 s^3 + 24 s^2 + 32 s + 16, from the closed-loop matrix
    np.testing.assert_allclose(an.closed_loop_polynomial(gains), [1, 8, 24, 32, 16], atol=1e-9)
    np.testing.assert_allclose(an.closed_loop_polynomial(gains), tracking.characteristic_polynomial(gains), atol=1e-9)
    np.testing.assert_array_equal(np.poly([-2.0] * 4), [1, 8, 24, 32, 16])


def test_fourfold_root_comes_back_split():
    # the reason to compare polynomials, not roots
    eig = np.linalg.eigvals(an.closed_loop_matrix(PAPER_GAINS))
    assert np.abs(eig + 2).max() < 1e-3
    assert np.abs(eig + 2).max() > 1e-6


def test_closed_loop_matrix_is_companion():
    A = an.closed_loop_matrix([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(A[:3], np.eye(4)[1:])
    np.testing.assert_array_equal(A[3], [-4.0, -3.0, -2.0, -1.0])


@pytest.mark.parametrize("bad", [[1, 2, 3], [1, 2, 3, np.nan], [[1, 2], [3, 4]]])
def test_gains_validated(bad):
    with pytest.raises(ValueError, match="gains"):
        an.closed_loop_matrix(bad)


# ----------------------------------------------------------------- error system

def test_error_system_shape():
    sys = an.error_system(PAPER_GAINS)
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (4, 1, 1)
    np.testing.assert_array_equal(sys.C, [[1, 0, 0, 0]])
    np.testing.assert_allclose(np.sort(np.real(sys.poles())), [-2] * 4, atol=1e-3)


def test_initial_response_matches_closed_form():
    # (D + 2)^4 e = 0 with e(0) = (1, 0, 0, 0): e = exp(-2t) (1 + 2t + 2t^2 + 4t^3/3)
    t = np.linspace(0, 6, 301)
    e0 = np.zeros((4, 2))
    e0[0, 0] = 1.0
    e0[0, 1] = -0.5
    pred = an.predicted_error(PAPER_GAINS, e0, t)
    exact = np.exp(-2 * t) * (1 + 2 * t + 2 * t**2 + 4 * t**3 / 3)
    np.testing.assert_allclose(pred[:, 0], exact, atol=1e-12)
    np.testing.assert_allclose(pred[:, 1], -0.5 * exact, atol=1e-12)


def test_predicted_error_counts_time_from_first_sample():
    e0 = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]])
    a = an.predicted_error(PAPER_GAINS, e0, np.linspace(0, 2, 21))
    b = an.predicted_error(PAPER_GAINS, e0, np.linspace(3, 5, 21))
    np.testing.assert_allclose(a, b, atol=1e-14)


def test_predicted_error_state():
    e0 = np.array([[0.02, -0.07], [0.01, 0.0], [-0.003, 0.026], [0.0, 0.1]])
    t = np.linspace(0, 4, 4001)
    x = an.predicted_error_state(PAPER_GAINS, e0, t)
    assert x.shape == (t.size, 4, 2)
    np.testing.assert_allclose(x[0], e0, atol=1e-15)
    for k in range(3):   # each state is the derivative of the previous one
        np.testing.assert_allclose(np.gradient(x[:, k], t, axis=0)[5:-5], x[5:-5, k + 1], atol=1e-5)
    np.testing.assert_array_equal(an.predicted_error(PAPER_GAINS, e0, t), x[:, 0])


def test_predicted_error_on_uneven_times():
    e0 = np.array([[0.02, -0.07], [0.0, 0.0], [-0.003, 0.026], [0.0, 0.0]])
    even = np.linspace(0, 6, 61)
    uneven = np.concatenate([even, [6.0137]])
    a = an.predicted_error(PAPER_GAINS, e0, even)
    b = an.predicted_error(PAPER_GAINS, e0, uneven)
    np.testing.assert_allclose(b[:-1], a, atol=1e-13)
    c = an.predicted_error(PAPER_GAINS, e0, np.linspace(0, 6.0137, 3))
    np.testing.assert_allclose(b[-1], c[-1], atol=1e-13)


def test_predicted_error_validates_e0():
    with pytest.raises(ValueError, match="shape"):
        an.predicted_error(PAPER_GAINS, np.zeros(4), np.linspace(0, 1, 3))


def test_reference_step_is_complement_of_error():
    t = np.linspace(0, 10, 1001)
    y = np.asarray(ct.step_response(an.reference_system(PAPER_GAINS), t).outputs).ravel()
    e0 = np.zeros((4, 2))
    e0[0] = 1.0
    np.testing.assert_allclose(y, 1 - an.predicted_error(PAPER_GAINS, e0, t)[:, 0], atol=1e-12)
    assert ct.dcgain(an.reference_system(PAPER_GAINS)) == pytest.approx(1.0)


def test_step_info_needs_an_explicit_horizon():
    sys = an.reference_system(PAPER_GAINS)
    auto = ct.step_info(sys)
    explicit = ct.step_info(sys, np.linspace(0, 10, 10001))
    assert np.isnan(auto["SettlingTime"])          # the python-control 0.10.2 trap: step_info stops at 3.45 s
    assert explicit["SettlingTime"] == pytest.approx(4.543, abs=2e-3)
    assert explicit["Overshoot"] == pytest.approx(0.0, abs=1e-9)


# ----------------------------------------------------------------- decay, thresholds

@settings(max_examples=25, deadline=None)
@given(rate=st.floats(0.5, 4.0), c=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
       c3=st.floats(0.2, 1.0), sign=st.sampled_from([-1.0, 1.0]))
def test_decay_fit_recovers_rate(rate, c, c3, sign):
    # a generic error of a fourfold pole: a genuine cubic (a near-lower-degree one is ill-conditioned:
    # t^2 exp(-a t) is mimicked by a cubic times exp(-(a - d) t) to 1e-6)
    coeffs = np.array([*c, sign * c3])
    t = np.linspace(0, 24 / rate, 601)          # enough time constants to see the decay
    e = np.polynomial.polynomial.polyval(t, coeffs) * np.exp(-rate * t)
    fit = an.decay_fit(t, e)
    assert fit.rate == pytest.approx(rate, rel=1e-6)
    # exact data: the residual is the fit's round-off, up to ~1e-8 for ill-conditioned cubics
    # (seen: 1.1e-8 at rate 1.34, c3 0.21); the rate above is the claim under test
    assert fit.relative_residual < 1e-6


def test_envelope_ratio():
    t = np.linspace(0, 10, 1001)
    e = np.exp(-2 * t) * (1 + t**3)
    assert an.envelope_ratio(t, e) == pytest.approx(1.0)
    slow = np.linspace(0, 40, 4001)
    assert an.envelope_ratio(slow, np.exp(-1.5 * slow)) > 100       # slower than rate 2: unbounded


def test_time_below():
    t = np.linspace(0, 4, 401)
    e = np.exp(-t)
    assert an.time_below(t, e, np.exp(-2.0)) == pytest.approx(2.0, abs=1e-4)
    assert an.time_below(t, e, 2.0) == 0.0
    assert np.isnan(an.time_below(t, e, 1e-6))
    # a second excursion above counts: the last downward crossing
    e2 = e.copy()
    e2[300] = 1.0
    assert an.time_below(t, e2, 0.5) > 3.0


# ----------------------------------------------------------------- other designs

def test_conjugate_pairs():
    p = np.array([-1 + 2j + 1e-15, -3.0 + 1e-14j, -1 - 2j, -4.0])
    out = an.conjugate_pairs(p)
    np.testing.assert_array_equal(out[:2], [-4.0, -3.0])
    assert out[2] == np.conj(out[3])
    with pytest.raises(ValueError, match="conjugation"):
        an.conjugate_pairs([-1 + 1j, -2.0])


def test_butterworth_poles():
    p = an.butterworth_poles(2.0)
    np.testing.assert_allclose(np.abs(p), 2.0)
    np.testing.assert_allclose(np.sort(np.degrees(np.abs(np.angle(-p)))), [22.5, 22.5, 67.5, 67.5])
    tracking.tracking_gains(p)   # exact pairs: accepted
    with pytest.raises(ValueError):
        an.butterworth_poles(0.0)


@pytest.mark.parametrize("Q", [np.diag([256.0, 0, 0, 0]), 100 * np.eye(4), np.diag([6561.0, 10, 1, 0.1])])
def test_lqr_gains_equal_acker_on_their_poles(Q):
    gains, poles = an.lqr_gains(Q, 1.0)
    np.testing.assert_allclose(tracking.tracking_gains(poles), gains, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(an.closed_loop_matrix(gains))),
                               np.sort_complex(poles), atol=1e-6)
    assert gains[3] == pytest.approx(np.sqrt(Q[0, 0]))     # k0 = sqrt(q/R) for a chain of integrators


def test_lqr_position_weight_gives_butterworth():
    for radius in (2.0, 3.0):
        _, poles = an.lqr_gains(np.diag([radius**8, 0, 0, 0]), 1.0)
        np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(an.butterworth_poles(radius)), atol=1e-9)



# ----------------------------------------------------------------- plan windows and initial error

@pytest.fixture(scope="module")
def case(zero_gravity):
    return zero_gravity


def test_plan_window(case):
    plan, _ = case
    w = plan_window(plan, 6.5, 2.0)
    assert w.T == pytest.approx(4.5) and w.times == (0.0, 4.5) and (w.K, w.g0) == (plan.K, plan.g0)
    t = np.linspace(0, 4.5, 7)
    np.testing.assert_allclose(w.flat(t), plan.flat(t + 2.0), atol=1e-12)
    np.testing.assert_allclose(w.sample(t).theta, plan.sample(t + 2.0).theta, atol=1e-11)
    for bad in ((11.0, 0.0), (3.0, 3.0), (3.0, -1.0)):
        with pytest.raises(ValueError):
            plan_window(plan, *bad)


def test_plan_window_across_a_knot():
    plan = paper.case_plan(paper.SWING_UP)
    w = plan_window(plan, 1.4, 0.5)
    assert w.n_phases == 2 and w.times == pytest.approx((0.0, 0.5, 0.9))
    t = np.linspace(0, 0.9, 31)
    np.testing.assert_allclose(w.flat(t), plan.flat(t + 0.5), atol=1e-9)


def test_initial_error_zero_on_plan(case):
    plan, _ = case
    s = plan.states[0]
    np.testing.assert_allclose(an.initial_error(plan, s.x, s.y, s.theta, xi0=plan.xi[0], eta0=plan.eta[0]), 0,
                               atol=1e-15)


def test_initial_error_of_paper_start(case):
    plan, _ = case
    x, y, th = paper.TRACKING_START
    e0 = an.initial_error(plan, x, y, radians(th), xi0=-0.1)
    K = plan.K
    # position: CP of (0.5, 1, 0) minus CP of (0.5, 0.9, 15 deg); acceleration: xi (1, 0) - xi (c15, s15)
    np.testing.assert_allclose(e0[0], [0.5 + K - 0.5 - K * np.cos(radians(15)), 1.0 - 0.9 - K * np.sin(radians(15))])
    np.testing.assert_allclose(e0[2], [-0.1 + 0.1 * np.cos(radians(15)), 0.1 * np.sin(radians(15))])
    np.testing.assert_allclose(e0[[1, 3]], 0, atol=1e-15)


def test_short_simulation_follows_linear_prediction(case):
    """The nonlinear closed loop on the first second: CP error = linear prediction (cheap version of Fig. 7)."""
    plan, arm = case
    w = plan_window(plan, 1.0)
    x, y, th = paper.TRACKING_START
    q0 = arm.inverse_kinematics(x, y, radians(th))
    r = simulate_tracking(arm, w, q0, xi0=-0.1, t_eval=np.linspace(0, 1, 21), rtol=1e-9, atol=1e-9)
    assert r.status == "completed"
    e0 = an.initial_error(plan, x, y, radians(th), xi0=-0.1)
    np.testing.assert_allclose(r.cp_error, an.predicted_error(PAPER_GAINS, e0, r.t), atol=1e-7)
