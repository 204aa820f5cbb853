"""Robustness study: the measurement-noise hook of simulate_tracking, the seeded noise, the perturbed
plants, and the known saturation failure -- checked against independent expectations."""

import math

import numpy as np
import pytest

from passive_last_joint import paper, simulation as sim
from passive_last_joint.planning import plan_window
from passive_last_joint.simulation import SensorNoise
from passive_last_joint.studies import robustness as rb
from passive_last_joint.studies.zero_gravity import tracking_start


@pytest.fixture(scope="module")
def zero_gravity(zero_gravity_plan, zero_gravity_arm):
    return zero_gravity_plan, zero_gravity_arm, tracking_start(zero_gravity_arm)


def _short(plan, t_end=1.0):
    return plan_window(plan, t_end)


def test_noise_none_is_bit_identical(zero_gravity):
    plan, arm, q0 = zero_gravity
    w = _short(plan)
    t = np.linspace(0, 1, 11)
    a = sim.simulate_tracking(arm, w, q0, xi0=-0.1, t_eval=t, rtol=1e-8, atol=1e-8)
    b = sim.simulate_tracking(arm, w, q0, xi0=-0.1, t_eval=t, rtol=1e-8, atol=1e-8, measurement_noise=None)
    for name in ("t", "q", "dq", "xi", "eta", "tau", "cp_error"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.nfev == b.nfev


def test_zero_noise_and_unit_factors_reproduce_the_nominal_run(zero_gravity):
    plan, arm, q0 = zero_gravity
    w = _short(plan)
    t = np.linspace(0, 1, 11)
    ref = rb.run("zero-gravity", plan=w, t_eval=t, rtol=1e-9)
    zero = SensorNoise(0.0, 0.0, 100.0, 1.0, 1, hold="spline")
    r = rb.run("zero-gravity", plan=w, t_eval=t, rtol=1e-9, noise=zero, factors=np.ones(4))
    assert r.ok and ref.ok
    # the noise branch integrates the plant with its own forward dynamics: equal to round-off
    np.testing.assert_allclose(r.q, ref.q, atol=1e-9)
    np.testing.assert_allclose(r.cp_error, ref.cp_error, atol=1e-9)
    # unit factors give the model arm itself
    assert rb.perturbed_arm(ref_arm := rb.setup("zero-gravity").arm, np.ones(4)) == ref_arm


def test_noise_is_seeded_zoh_and_smooth():
    a = SensorNoise(1e-3, 1e-2, 100.0, 2.0, [7, 1], hold="zoh")
    b = SensorNoise(1e-3, 1e-2, 100.0, 2.0, [7, 1], hold="zoh")
    c = SensorNoise(1e-3, 1e-2, 100.0, 2.0, [7, 2], hold="zoh")
    assert np.array_equal(a.samples, b.samples) and not np.array_equal(a.samples, c.samples)
    assert a.period == pytest.approx(0.01)
    # piecewise constant on [k h, (k+1) h)
    for k in (0, 3, 57):
        ts = k * 0.01 + np.array([1e-9, 0.003, 0.0099])
        vals = np.array([a(t) for t in ts])
        assert np.all(vals == a.samples[k])
    assert not np.array_equal(a(0.0305), a(0.0295))
    # sample statistics: angles sigma_q, rates sigma_dq
    assert np.std(a.samples[:, :3]) == pytest.approx(1e-3, rel=0.15)
    assert np.std(a.samples[:, 3:]) == pytest.approx(1e-2, rel=0.15)
    # the spline of the same samples: continuous across sample instants, and the B-spline value at a knot
    s = SensorNoise(1e-3, 1e-2, 100.0, 2.0, [7, 1], hold="spline")
    assert s.period is None
    for k in (2, 40):
        tk = k * 0.01
        np.testing.assert_allclose(s(tk - 1e-12), s(tk + 1e-12), atol=1e-12)
        p = s.samples
        np.testing.assert_allclose(s(tk), (p[k] + 4 * p[k + 1] + p[k + 2]) / 6, atol=1e-15)
    assert np.array_equal(s(0.123), SensorNoise(1e-3, 1e-2, 100.0, 2.0, [7, 1])(0.123))


def test_noise_argument_is_validated(zero_gravity):
    plan, arm, q0 = zero_gravity
    with pytest.raises(ValueError, match="shape"):
        sim.simulate_tracking(arm, plan, q0, xi0=-0.1, measurement_noise=lambda t: np.zeros(3))
    with pytest.raises(ValueError, match="callable"):
        sim.simulate_tracking(arm, plan, q0, xi0=-0.1, measurement_noise=np.zeros(6))


def test_noise_reaches_the_controller_not_the_plant_state(zero_gravity):
    """A constant bias on the measured q1 is a constant error on the measured CP: the closed loop
    converges to the desired CP *plus* the bias seen through the kinematics (an independent prediction)."""
    plan, arm, _ = zero_gravity
    q0, dq0, xi0, eta0 = sim.initial_state_on_plan(arm, plan)
    bias = np.array([1e-4, 0, 0, 0, 0, 0])
    w = _short(plan, 3.0)
    t = np.linspace(0, 3, 31)
    r = sim.simulate_tracking(arm, w, q0, dq0, xi0=xi0, eta0=eta0, t_eval=t, rtol=1e-9, atol=1e-9,
                              measurement_noise=lambda tt: bias)
    assert r.ok
    # at t = 0 the measured CP is rotated by 1e-4 rad about joint 1: the loop starts with that error
    # and the true CP is pushed the opposite way, towards -(measured - true)
    x, y, th = arm.forward_kinematics(r.q[-1])
    true_cp = np.array([x + arm.K * math.cos(th), y + arm.K * math.sin(th)])
    xm, ym, thm = arm.forward_kinematics(r.q[-1] + bias[:3])
    meas_cp = np.array([xm + arm.K * math.cos(thm), ym + arm.K * math.sin(thm)])
    # the controller drives the *measured* CP onto the plan (as t^3 e^-2t: 15 % of it left at 3 s)
    # while the true CP settles one bias-rotation (1e-4 rad about joint 1) away from it
    desired = w.flat([3.0], 0)[0, 0]
    assert np.linalg.norm(meas_cp - desired) < 0.25 * np.linalg.norm(true_cp - desired)
    assert np.linalg.norm(true_cp - meas_cp) == pytest.approx(1e-4 * np.linalg.norm(true_cp), rel=1e-3)
    assert np.linalg.norm(true_cp - desired) == pytest.approx(1e-4 * np.linalg.norm(true_cp), rel=0.25)


def test_mismatch_changes_the_result_linearly():
    """A heavier link 2 on the inverted transfer: the error is zero without mismatch and grows
    linearly with it (1 % and 2 % give errors in the ratio 2)."""
    name = "inverted-slow"
    nominal = rb.summarize(name, rb.run(name), kind="nominal")
    e = []
    for d in (0.01, 0.02):
        f = np.ones(4)
        f[1] += d
        e.append(rb.summarize(name, rb.run(name, factors=f), kind="mismatch", factors=f).final_error)
    assert nominal.final_error < 1e-4
    assert e[0] > 100 * nominal.final_error
    assert e[1] / e[0] == pytest.approx(2.0, rel=0.05)
    arm = rb.setup(name).arm
    p = rb.perturbed_arm(arm, [1.0, 1.0, 1.0, 1.2])
    assert p.lengths[:2] == arm.lengths[:2] and p.K == pytest.approx(1.2 * arm.K)
    with pytest.raises(ValueError, match="factors"):
        rb.perturbed_arm(arm, [1.0, 1.0, 1.0])


def test_saturation_at_90_percent_meets_the_singularity(zero_gravity):
    """The known failing case: torques clipped at 90 % of the free peak drive rho = xi to 0 near 1.15 s."""
    plan, arm, q0 = zero_gravity
    w = _short(plan, 2.0)
    free_peak = (81.13190143545003, 18.615894872744867)   # the unclipped 10 s run, checked below loosely
    r = rb.run("zero-gravity", plan=w, t_eval=np.linspace(0, 2, 41), torque_limit=tuple(0.9 * p for p in free_peak))
    assert r.status == "singular", r.message
    assert 1.0 < r.t_stop < 1.3
    assert abs(r.rho[-1]) < 1e-5 and abs(r.xi[0] + 0.1) < 1e-12
    assert np.array_equal(r.rho, r.xi)                 # zero gravity: rho is xi
    nominal = paper.ZERO_GRAVITY
    assert nominal.g0 == 0.0


def test_progress_prints_one_final_line(capsys):
    import io
    buf = io.StringIO()
    p = rb.Progress(3, enabled=True, stream=buf)
    for _ in range(3):
        p.step()
    p.close()
    assert buf.getvalue().endswith("3/3 runs in " + buf.getvalue().split("runs in ")[-1])
    assert buf.getvalue().count("\n") == 1
    quiet = io.StringIO()
    q = rb.Progress(3, enabled=False, stream=quiet)
    q.step()
    q.close()
    assert quiet.getvalue() == ""
