"""Every finite input gives a plan with finite samples or one true error line, and no numpy warning.

Inputs are drawn over the full range of finite doubles (mixed with moderate values, so that
accepted plans are drawn too): durations, coordinates, rates, compensator values, K and g0.
A refusal is a ``ValueError`` (``SingularPlanError`` is one) of one line; a "rho vanishes"
message must state a min |rho| that is within the tolerance it states.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import passive_last_joint as plj
from passive_last_joint.planning.precision import PLAN_LIMIT, duration_range

ANY = st.floats(allow_nan=False, allow_infinity=False)
MODERATE = st.floats(-5.0, 5.0)
NUMBER = st.one_of(ANY, MODERATE, MODERATE)
POSITIVE = st.one_of(st.floats(min_value=5e-324, allow_infinity=False), st.floats(0.05, 20.0),
                     st.floats(0.05, 20.0))
STATE = st.builds(plj.LinkState, NUMBER, NUMBER, NUMBER, NUMBER, NUMBER, NUMBER)
REST = st.builds(plj.LinkState, NUMBER, NUMBER, NUMBER)
MODERATE_STATE = st.builds(plj.LinkState, *[MODERATE] * 6)


def _sample_fields(s):
    return [s.t, s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.ddx, s.ddy, s.ddtheta, s.xi, s.eta, s.rho,
            s.flat, s.sigma]


def check_refusal(exc):
    message = str(exc)
    assert message and "\n" not in message, message
    m = re.search(r"min \|rho\| = (\S+) m/s\^2 is not above (\S+) m/s\^2", message)
    if message.startswith("rho vanishes"):
        assert m, message
        assert float(m.group(1)) <= float(m.group(2)), message      # it vanishes within what it says


def check_outcome(make):
    """``make()`` plans; the plan's samples and extrema are finite, or the refusal is one true line.

    Returns the plan, or ``"singular"`` / ``"refused"`` (beyond double precision, or bad input).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # a numpy RuntimeWarning fails the test
        try:
            plan = make()
        except ValueError as exc:
            check_refusal(exc)
            return "singular" if isinstance(exc, plj.SingularPlanError) else "refused"
        value, when = plan.min_abs_rho()
        assert math.isfinite(value) and 0 <= when <= plan.T
        t = np.concatenate([np.linspace(0.0, plan.T, 17), [when], np.array(plan.times)])
        s = plan.sample(np.clip(t, 0.0, plan.T))
        for a in _sample_fields(s):
            assert np.all(np.isfinite(a)), (plan, a)
        return plan


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(STATE, STATE, POSITIVE, POSITIVE, NUMBER, NUMBER, NUMBER, NUMBER, NUMBER)
@example(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4), 1e-9, 2 / 3, 0.0, -0.1, -0.1,
         0.0, 0.0)   # the self-contradicting refusal of issue 15: now its tolerance is stated
@example(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4), 1e-300, 2 / 3, 0.0, -0.1, -0.1,
         0.0, 0.0)
@example(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4), 1e300, 2 / 3, 0.0, -0.1, -0.1,
         0.0, 0.0)
@example(plj.LinkState(0.0, 0.0, 7.0), plj.LinkState(0.0, 0.0, 78.0), 9.0, 5e-324, 3.0, 0.0, 0.0, 0.0,
         0.0)   # a subnormal K: the maps divide by it (found by this test; now refused by K_RANGE)
def test_plan_transfer_over_all_finite_doubles(start, goal, T, K, g0, xs, xg, es, eg):
    check_outcome(lambda: plj.plan_transfer(start, goal, T, K=K, g0=g0, xi=(xs, xg), eta=(es, eg)))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(MODERATE_STATE, MODERATE_STATE, st.floats(0.1, 20.0), st.floats(0.1, 3.0), st.floats(-10.0, 10.0),
       MODERATE, MODERATE,
       MODERATE, MODERATE, st.integers(-40, 40), st.integers(-40, 40))
@example(plj.LinkState(0.0, 0.0, 0.0, 0.0, 0.0, 2.0), plj.LinkState(0.0, 0.0, 0.0, -1.0, 0.0, 0.0), 1.0, 1.0, 0.0,
         1.0, 1e-6, 0.0, 0.0, 0, 1)   # min |rho| = 8.8e-7 against max 10.3: 1.2 % apart at S = 10, 1 eps of top^2
def test_plans_at_any_scale_of_length_and_time(start, goal, T, K, g0, xs, xg, es, eg, length, time):
    """A moderate problem in units 10^length m and 10^time s: the same verdict, finite samples.

    Scaling lengths by L and times by S maps a plan onto a plan (rho scales by L / S^2), so within
    the range of double precision the verdict must not move; beyond it, the refusal says so.
    """
    L, S = 10.0 ** length, 10.0 ** time

    def scaled(st_):
        return plj.LinkState(st_.x * L, st_.y * L, st_.theta, st_.dx * L / S, st_.dy * L / S, st_.dtheta / S)

    def outcome(L_, S_, a, b):
        return check_outcome(lambda: plj.plan_transfer(a, b, T * S_, K=K * L_, g0=g0 * L_ / S_**2,
                                                       xi=(xs * L_ / S_**2, xg * L_ / S_**2),
                                                       eta=(es * L_ / S_**3, eg * L_ / S_**3)))

    base, other = outcome(1.0, 1.0, start, goal), outcome(L, S, scaled(start), scaled(goal))
    if "refused" in (base, other):          # beyond double precision (e.g. |rho| < 1e-60): one true line
        return
    if "singular" in (base, other):
        # equal verdicts, except within round-off of the tolerance
        if base != other:
            plan = plj.plan_transfer(start, goal, T, K=K, g0=g0, xi=(xs, xg), eta=(es, eg), check=False)
            (value, _, top), = plan.rho_extrema()
            assert value <= 1e-6 * max(top, K / T**2), (base, other, value, top)
        return
    (v0, _, top0), = base.rho_extrema()
    (v1, _, _), = other.rho_extrema()
    # min |rho| comes from |rho|^2, whose round-off is ~eps top^2: near a singular plan (min |rho| small
    # against max |rho|) its absolute error is eps top^2 / (2 min |rho|), so compare the squares.
    assert (v1 * S**2 / L) ** 2 == pytest.approx(v0**2, rel=2e-6, abs=1e-14 * top0**2)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(REST, min_size=3, max_size=3), st.lists(POSITIVE, min_size=2, max_size=2), POSITIVE,
       NUMBER, st.lists(NUMBER, min_size=3, max_size=3))
def test_plan_via_over_all_finite_doubles(states, durations, K, g0, xi):
    times = [0.0, durations[0], durations[0] + durations[1]]
    if not times[2] > times[1]:              # the second duration lost in round-off
        with pytest.raises(ValueError):
            plj.plan_via(states, times, K=K, g0=g0, xi=xi)
        return
    check_outcome(lambda: plj.plan_via(states, times, K=K, g0=g0, xi=xi))


@settings(max_examples=80, deadline=None)
@given(st.one_of(ANY, st.floats(0.01, 1e4)))
def test_csv_rates_over_all_finite_doubles(tmp_path_factory, rate):
    plan = plj.plan_transfer(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4), 10.0,
                             K=2 / 3, g0=0.0, xi=(-0.1, -0.1))
    path = tmp_path_factory.mktemp("csv") / "plan.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            rows = plan.to_csv(path, rate)
        except ValueError as exc:
            check_refusal(exc)
            return
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    assert data.shape[0] == rows >= 2 and np.all(np.isfinite(data))


def test_a_refused_duration_names_the_range_that_passes():
    s, g = plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4)
    with pytest.raises(ValueError, match=r"T = 1e-300 s: .* durations outside \[(\S+), (\S+)\] s cannot be planned "
                                         r"in double precision") as info:
        plj.plan_transfer(s, g, 1e-300, K=2 / 3, g0=0.0, xi=(-0.1, -0.1))
    lo, hi = (float(v) for v in re.search(r"outside \[(\S+), (\S+)\]", str(info.value)).groups())
    # both ends of the stated range plan (the range is not empty talk), just outside they do not
    for T in (lo * 1.01, hi * 0.99):
        try:
            check_outcome(lambda: plj.plan_transfer(s, g, T, K=2 / 3, g0=0.0, xi=(-0.1, -0.1)))
        except plj.SingularPlanError:
            pass                                       # a true verdict of the regularity test
    for T in (lo * 0.9, hi * 1.1):
        with pytest.raises(ValueError, match="cannot be planned in double precision"):
            plj.plan_transfer(s, g, T, K=2 / 3, g0=0.0, xi=(-0.1, -0.1))


def test_duration_range_is_a_bound_on_every_planned_derivative():
    """An independent check of the bound: the planned coefficients of derivatives 0..4 stay below the limit."""
    from passive_last_joint.maps.septic import FALLING, septic_solve

    rng = np.random.default_rng(15)
    for _ in range(200):
        b0, b1 = (rng.standard_normal((4, 2)) * 10.0 ** rng.uniform(-20, 20, (4, 1)) for _ in range(2))
        beta = np.maximum(np.abs(b0).max(axis=1), np.abs(b1).max(axis=1))
        lo, hi = duration_range(beta)
        if not lo < hi:
            continue
        D = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        a = septic_solve(b0, b1, D)                                # (8, 2), in lambda
        for m in range(5):
            coeff = FALLING[m, m:, None] * a[m:] / D**m
            assert np.abs(coeff).sum(axis=0).max() <= 32 * PLAN_LIMIT


def test_rho_tolerance_does_not_depend_on_units():
    """The same transfer in metres and in millimetres: the same verdict and the same (scaled) min |rho|."""
    s, g = plj.LinkState(0.0, 0.0, 0.3), plj.LinkState(1.0, 0.5, 0.9)
    for xi in ((-1e-10, -1e-10), (-0.1, -0.1), (-3.0, -2.0)):
        out = []
        for unit in (1.0, 1000.0):
            S = plj.LinkState(s.x * unit, s.y * unit, s.theta)
            G = plj.LinkState(g.x * unit, g.y * unit, g.theta)
            try:
                out.append(plj.plan_transfer(S, G, 2.0, K=unit * 2 / 3, g0=0.0,
                                             xi=(xi[0] * unit, xi[1] * unit)).min_abs_rho()[0] / unit)
            except plj.SingularPlanError:
                out.append(None)
        assert (out[0] is None) == (out[1] is None), (xi, out)
        if out[0] is not None:
            assert out[0] == pytest.approx(out[1], rel=1e-9)


TYPICAL = dict(xs=0.5, ys=1.0, ths=0.0, dxs=0.0, dys=0.0, dths=0.0, xg=1.5, yg=2.0, thg=math.pi / 4, dxg=0.0,
               dyg=0.0, dthg=0.0, T=10.0, K=2 / 3, g0=0.0, xis=-0.1, xig=-0.1, es=0.0, eg=0.0)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.fixed_dictionaries({k: st.one_of(st.just(v), st.floats(v - 1.0, v + 1.0)) for k, v in TYPICAL.items()}),
       st.sampled_from(sorted(TYPICAL)), ANY)
def test_plan_transfer_with_one_extreme_number(values, field, extreme):
    """Near the paper's zero-gravity case, with one input anywhere in the finite doubles."""
    v = dict(values, **{field: extreme})
    start = plj.LinkState(v["xs"], v["ys"], v["ths"], v["dxs"], v["dys"], v["dths"])
    goal = plj.LinkState(v["xg"], v["yg"], v["thg"], v["dxg"], v["dyg"], v["dthg"])
    check_outcome(lambda: plj.plan_transfer(start, goal, v["T"], K=v["K"], g0=v["g0"], xi=(v["xis"], v["xig"]),
                                            eta=(v["es"], v["eg"])))
