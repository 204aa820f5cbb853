"""What planning.plan promises beyond the paper's equations: row counts, phases, windows, refusals.

Expected values are counted by hand (rows of a CSV at k / rate for k = 0, 1, ...), or come from the
plan itself through an independent route (a window replanned with plan_via must reproduce the
original polynomial; a phase's own side of an interior knot must meet the other side's states).
"""

import math

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint.planning import boundary_conditions, csv_rows
from passive_last_joint.planning.plan import CSV_MAX_ROWS


# ------------------------------------------------------------------ csv_rows

@pytest.mark.parametrize("T, rate, rows", [
    (1.0, 10.0, 11),        # t = 0, 0.1, ..., 1.0
    (2.3, 10.0, 24),        # 2.3 * 10 = 22.999999999999996 in doubles: the sample at T = 2.3 still counts
    (0.3, 10.0, 4),
    (1.05, 10.0, 11),       # 0, ..., 1.0 (then T is appended by to_csv)
    (1.0, 9_999_999.0, CSV_MAX_ROWS),   # exactly 10^7 rows: allowed
])
def test_csv_rows_counts_the_samples_up_to_T(T, rate, rows):
    assert csv_rows(T, rate) == rows
    assert csv_rows(T, rate) == sum(1 for k in range(rows + 2) if k / rate <= T * (1 + 1e-15))


@pytest.mark.parametrize("T, rate", [(1.0, 1e7), (1e4, 1e4), (1e300, 1e300), (1e300, 1e-290), (1e300, 1e10)])
def test_csv_rows_refuses_more_than_ten_million_rows(T, rate):
    with pytest.raises(ValueError, match=r"^rate .* Hz over T = .* s gives more than 10\^7 rows .*choose a rate <="):
        csv_rows(T, rate)


def test_csv_rows_says_how_many_rows_and_which_rate_fits():
    with pytest.raises(ValueError) as exc:
        csv_rows(2.0, 1e7)
    assert str(exc.value) == ("rate 1e+07 Hz over T = 2 s gives more than 10^7 rows (2e+07); "
                              "choose a rate <= 5e+06 Hz")


def test_csv_rows_names_its_arguments():
    with pytest.raises(ValueError, match=r"^rate must be finite and > 0 \(samples per second\), got -1"):
        csv_rows(1.0, -1.0)
    with pytest.raises(ValueError, match=r"^T must be finite and > 0, got 0"):
        csv_rows(0.0, 10.0)


# ------------------------------------------------------------------ phases

def test_phase_flat_gives_either_side_of_an_interior_knot(swing_up_plan):
    plan = swing_up_plan
    knot = plan.times[1]
    left = plan.phase_flat(0, [knot])
    right = plan.phase_flat(1, [knot])
    assert left.shape == right.shape == (1, 5, 2)
    # derivatives 0..3 are the knot's boundary values on both sides (plan_via's shared conditions) ...
    want = boundary_conditions(plan.states[1], plan.xi[1], plan.eta[1], K=plan.K, g0=plan.g0)
    assert np.abs(left[0, :4] - want).max() < 1e-9 * (1 + np.abs(want).max())
    assert np.abs(right[0, :4] - want).max() < 1e-9 * (1 + np.abs(want).max())
    # ... and flat() at the knot is the later phase, at the ends each phase alone
    assert np.array_equal(plan.flat([knot]), right)
    assert np.array_equal(plan.phase_flat(0, [0.0, 0.5], order=2), plan.flat([0.0, 0.5], order=2))
    assert np.array_equal(plan.phase_flat(1, [plan.T]), plan.flat([plan.T]))
    # the 4th derivative (the input v) jumps at the knot
    assert np.abs(left[0, 4] - right[0, 4]).max() > 1.0


def test_phase_flat_refuses_an_index_or_a_time_outside_the_phase(swing_up_plan):
    plan = swing_up_plan
    for index in (-1, 2):
        with pytest.raises(ValueError, match=r"^index must be in \[0, 1\], got " + str(index)):
            plan.phase_flat(index, [0.0])
    with pytest.raises(ValueError, match=r"^t must lie in phase 0: \[0, 1\] s"):
        plan.phase_flat(0, [1.1])
    with pytest.raises(ValueError, match=r"^t must lie in phase 1: \[1, 1\.6\] s"):
        plan.phase_flat(1, [0.9])
    assert plan.phase_flat(0, [1.0 + 1e-13]).shape == (1, 5, 2)   # round-off at the end is inside


@pytest.mark.parametrize("t_start, t_end", [(0.0, 5.0), (2.5, 10.0), (3.0, 7.0), (0.0, 10.0)])
def test_plan_window_is_the_same_polynomial(zero_gravity_plan, t_start, t_end):
    plan = zero_gravity_plan
    w = plj.planning.plan_window(plan, t_end, t_start)
    assert w.T == pytest.approx(t_end - t_start) and w.times[0] == 0.0
    t = np.linspace(0.0, t_end - t_start, 51)
    ref = plan.flat(t + t_start)
    assert np.abs(w.flat(t) - ref).max() < 1e-9 * (1 + np.abs(ref).max())
    s0, s = w.sample([0.0]), plan.sample([t_start])
    assert (s0.x[0], s0.theta[0], s0.xi[0]) == pytest.approx((s.x[0], s.theta[0], s.xi[0]), abs=1e-12)


def test_plan_window_keeps_interior_knots(swing_up_plan):
    plan = swing_up_plan
    w = plj.planning.plan_window(plan, 1.5, 0.5)
    assert w.n_phases == 2 and w.times == pytest.approx((0.0, 0.5, 1.0))
    t = np.linspace(0.0, 1.0, 61)
    ref = plan.flat(t + 0.5)
    assert np.abs(w.flat(t) - ref).max() < 1e-7 * (1 + np.abs(ref).max())
    assert plj.planning.plan_window(plan, 0.9, 0.2).n_phases == 1


@pytest.mark.parametrize("t_start, t_end", [(5.0, 5.0), (-1.0, 5.0), (0.0, 10.5), (6.0, 4.0)])
def test_plan_window_refuses_an_empty_or_outside_window(zero_gravity_plan, t_start, t_end):
    with pytest.raises(ValueError, match=r"^need 0 <= t_start < t_end <= T = 10, got"):
        plj.planning.plan_window(zero_gravity_plan, t_end, t_start)


def test_repr_reports_the_exact_minimum(zero_gravity_plan, swing_up_plan):
    for plan in (zero_gravity_plan, swing_up_plan):
        v, when = plan.min_abs_rho()
        assert repr(plan) == (f"Plan({plan.n_phases} phase(s), T={plan.T:g} s, K={plan.K:g}, g0={plan.g0:g}, "
                              f"min|rho|={v:.4g} at t={when:.4g} s)")


# ------------------------------------------------------------------ boundary conditions

def test_boundary_conditions_name_a_bad_compensator_value():
    st = plj.LinkState(0.5, 1.0, 0.3)
    for kwargs, name in (({"xi": math.nan}, "xi"), ({"xi": 1.0, "eta": math.inf}, "eta")):
        with pytest.raises(ValueError, match=rf"^{name} must be finite"):
            boundary_conditions(st, K=0.5, g0=0.0, **kwargs)
    # the CP and its rest acceleration (13), (16): y = p + K e, ydd = R(theta) (xi, -g0 cos theta) at rest
    bc = boundary_conditions(st, -0.4, 0.0, K=0.5, g0=9.81)
    c, s = math.cos(0.3), math.sin(0.3)
    assert bc[0] == pytest.approx([0.5 + 0.5 * c, 1.0 + 0.5 * s], abs=1e-15)
    assert bc[2] == pytest.approx([c * -0.4 + s * 9.81 * c, s * -0.4 - c * 9.81 * c], abs=1e-14)
    assert np.array_equal(bc[1], [0.0, 0.0])
    assert boundary_conditions(st, -0.4, K=0.5, g0=9.81) == pytest.approx(bc, abs=0)   # eta defaults to 0


def test_plan_via_refuses_bad_knots():
    s0, s1 = plj.LinkState(0, 0, 0), plj.LinkState(1, 1, 0.5)
    kw = dict(K=0.5, g0=0.0)
    with pytest.raises(ValueError, match=r"^states must hold at least two LinkStates .*got 1"):
        plj.plan_via([s0], [0.0], xi=[-0.1], **kw)
    with pytest.raises(ValueError, match=r"^states\[1\] must be a LinkState, got tuple"):
        plj.plan_via([s0, (1, 1, 0.5)], [0.0, 1.0], xi=[-0.1, -0.1], **kw)
    with pytest.raises(ValueError, match=r"^times\[0\] must be 0, got 0\.5"):
        plj.plan_via([s0, s1], [0.5, 1.0], xi=[-0.1, -0.1], **kw)
    with pytest.raises(ValueError, match=r"^times must be strictly increasing, got \[0\.0, 1\.0, 1\.0\]"):
        plj.plan_via([s0, s1, s0], [0.0, 1.0, 1.0], xi=[-0.1] * 3, **kw)
    with pytest.raises(ValueError, match=r"^xi must have 2 values \(one per knot\)"):
        plj.plan_via([s0, s1], [0.0, 1.0], xi=[-0.1], **kw)
    with pytest.raises(plj.SingularPlanError, match=r"^rho = xi \+ g0 sin\(theta\) is 0 at knot 1 \(t = 1 s\)"):
        plj.plan_via([s0, s1], [0.0, 1.0], xi=[-0.1, 0.0], **kw)
    with pytest.raises(plj.SingularPlanError, match=r"^rho = xi \+ g0 sin\(theta\) is 0 at knot 0 \(t = 0 s\)"):
        plj.plan_via([s0, s1], [0.0, 1.0], xi=[0.0, -0.1], **kw)
    with pytest.raises(plj.SingularPlanError, match=r"^rho changes sign on phase 1 \[1, 2\] s: rho = -0\.1 at the start "
                                                    r"and 0\.2 at the end"):
        plj.plan_via([s0, s1, s0], [0.0, 1.0, 2.0], xi=[-0.1, -0.1, 0.2], **kw)
    # check=False: the same plan, and rho's sign per phase from its start (or its end where rho starts at 0)
    p = plj.plan_via([s0, s1, s0], [0.0, 1.0, 2.0], xi=[0.0, -0.1, 0.2], check=False, **kw)
    assert p.rho_signs == (-1.0, -1.0)
    assert plj.plan_via([s0, s1], [0.0, 1.0], xi=[0.0, 0.3], check=False, **kw).rho_signs == (1.0,)


def test_eta_defaults_to_zero_at_every_knot():
    s0, s1, s2 = plj.LinkState(0, 0, 0), plj.LinkState(1, 1, 0.5), plj.LinkState(2, 0, 0.2)
    a = plj.plan_via([s0, s1, s2], [0.0, 1.0, 2.5], K=0.5, g0=0.0, xi=[-0.2, -0.3, -0.2])
    b = plj.plan_via([s0, s1, s2], [0.0, 1.0, 2.5], K=0.5, g0=0.0, xi=[-0.2, -0.3, -0.2], eta=[0.0] * 3)
    assert a.eta == (0.0, 0.0, 0.0)
    assert all(np.array_equal(x, y) for x, y in zip(a.coefficients, b.coefficients))


def test_singular_message_names_the_phase_and_the_tolerance():
    # the straight-line transfer of section 5.1: rho vanishes inside the phase
    s = plj.LinkState(0.0, 0.0, 0.3)
    g = plj.LinkState(math.cos(0.3), math.sin(0.3), 0.3)
    with pytest.raises(plj.SingularPlanError) as exc:
        plj.plan_transfer(s, g, 2.0, K=0.5, g0=0.0, xi=(-0.2, -0.3))
    p = plj.plan_transfer(s, g, 2.0, K=0.5, g0=0.0, xi=(-0.2, -0.3), check=False)
    value, when, top = p.rho_extrema()[0]
    floor = 0.5 / 2.0**2
    msg = str(exc.value)
    assert msg.startswith(f"rho vanishes at t = {when:.6g} s on phase 0 [0, 2] s, within the tolerance: "
                          f"min |rho| = {value:.3g} m/s^2 is not above {1e-9 * max(top, floor):.3g} m/s^2 ")
    assert f"max |rho| = {top:.3g} and K / T^2 = {floor:.3g})" in msg


# ------------------------------------------------------------------ to_csv

class _OverflowingArm:
    """A stand-in arm whose joint motion (q, dq) or torques overflow to inf at chosen samples, as a real arm's do
    when its lengths and masses are far from the plan's scale (the overflow raises numpy's RuntimeWarning)."""

    def __init__(self, q=(), dq=(), tau=()):
        self.rows = {"q": list(q), "dq": list(dq), "tau": list(tau)}

    def _column(self, name, n, width):
        scale = np.ones((n, width))
        scale[self.rows[name]] = 1e308
        return scale * 10.0             # inf (with an overflow warning) at the chosen rows

    def joint_trajectory(self, plan, t):
        n = len(t)
        return self._column("q", n, 3), self._column("dq", n, 3), None

    def nominal_torques(self, plan, t, sample=None):
        return self._column("tau", len(t), 2)


@pytest.mark.parametrize("rows", [dict(q=[2, 5]), dict(dq=[3]), dict(tau=[4, 6]), dict(q=[7], dq=[1], tau=[9, 10]),
                                  dict(tau=[0])])
def test_to_csv_refuses_non_finite_joints_or_torques_counting_them(tmp_path, zero_gravity_plan, rows):
    import warnings
    bad = sorted(set(sum(rows.values(), [])))
    t = np.arange(11) / 1.0                           # 1 Hz over T = 10 s
    path = tmp_path / "a.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("error")                # the overflow is reported as the one-line error, not a warning
        with pytest.raises(ValueError) as exc:
            zero_gravity_plan.to_csv(path, 1.0, arm=_OverflowingArm(**rows))
    assert str(exc.value) == (f"the arm's joint motion or torques are not finite in double precision at {len(bad)} "
                              f"of 11 samples (first t = {t[bad[0]]:g} s): its lengths and masses are too far from "
                              f"the scale of the plan")
    assert not path.exists()
    assert _OverflowingArm().nominal_torques(None, t).shape == (11, 2)
    assert zero_gravity_plan.to_csv(path, 1.0, arm=_OverflowingArm()) == 11     # all finite: written


def test_to_csv_names_the_rate_and_its_unit(tmp_path, zero_gravity_plan):
    with pytest.raises(ValueError, match=r"^rate must be finite and > 0 \(samples per second\), got -2"):
        zero_gravity_plan.to_csv(tmp_path / "p.csv", -2.0)


def test_to_csv_does_not_append_T_within_round_off_of_the_last_sample(tmp_path):
    # T = 1 + 1e-12 s at 10 Hz: the sample at t = 1 s is the end (within 1e-12 s), no second row at T
    plan = plj.plan_transfer(plj.LinkState(0, 0, 0), plj.LinkState(1, 1, 0.5), 1.0 + 1e-12, K=0.5, g0=0.0,
                             xi=(-0.2, -0.3))
    rows = plan.to_csv(tmp_path / "p.csv", 10)
    t = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)[:, 0]
    assert rows == t.size == 11 and np.diff(t).min() > 0.05
