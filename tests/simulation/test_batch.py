"""simulate_tracking_batch against simulate_tracking run by run, and its two engines against each other.

Expected values come from a second, independent computation: scipy's solve_ivp inside
simulate_tracking (RK45 at the same tolerance for the step-for-step check, DOP853 at 1e-9 for the
accuracy check).
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import passive_last_joint as plj
from passive_last_joint.simulation import batch as bt
from passive_last_joint.simulation import initial_state_on_plan, simulate_tracking
from passive_last_joint.studies import gravity as gc
from passive_last_joint.studies import robustness as rb


def zero_g():
    s = rb.setup("zero-gravity")
    return s.arm, s.plan, dict(q0=s.q0, dq0=s.dq0, xi0=s.xi0, eta0=s.eta0)


def swing():
    plan, arm = gc.case("swing")             # two phases: the integration restarts at the knot
    q0, dq0, xi0, eta0 = initial_state_on_plan(arm, plan)
    return arm, plan, dict(q0=q0, dq0=dq0, xi0=xi0, eta0=eta0)


def mix(arm, n=8, level=0.1, seed=1):
    """Seeded plants at +-10 %: some complete, some meet rho = 0, the elbow singularity or diverge."""
    return [rb.perturbed_arm(arm, f) for f in rb.mismatch_factors(level, n, seed)]


def single(arm, plan, start, plant, t, **kw):
    return simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"], plant=plant,
                             t_eval=t, **kw)


def compare(batch, i, ref, cp_tol, t_tol):
    """Status, stop time, the CP error on the output times both have (before the stop) and at the stop."""
    assert batch.status[i] == ref.status, (i, batch.status[i], ref.status)
    assert abs(batch.stop_time[i] - ref.t_stop) <= t_tol, (i, batch.stop_time[i], ref.t_stop)
    kept = ref.t if ref.ok else ref.t[:-1]          # a stopped single run appends its stop
    m = min(kept.size, int(np.searchsorted(batch.t, batch.stop_time[i], side="right")))
    assert m >= 1 and np.array_equal(kept[:m], batch.t[:m])
    assert np.abs(batch.cp_error[i, :m] - ref.cp_error[:m]).max() <= cp_tol
    assert np.abs(batch.cp_error[i, -1] - ref.cp_error[-1]).max() <= cp_tol


@pytest.fixture(scope="module")
def zg_mix():
    arm, plan, start = zero_g()
    plants = mix(arm)
    return arm, plan, start, plants, plj.simulate_tracking_batch(arm, plan, **start, plants=plants, rtol=1e-7,
                                                                 atol=1e-7)


def test_the_mix_has_every_kind_of_stop(zg_mix):
    *_, r = zg_mix
    assert {"completed", "singular", "elbow singular", "diverged"} <= set(r.status)


def test_step_for_step_solve_ivp_rk45(zg_mix):
    """The compiled engine is RK45 as solve_ivp runs it: the same evaluations, the same numbers to round-off."""
    arm, plan, start, plants, r = zg_mix
    for i, p in enumerate(plants):
        ref = single(arm, plan, start, p, r.t, rtol=1e-7, atol=1e-7, method="RK45")
        assert r.nfev[i] == ref.nfev
        compare(r, i, ref, cp_tol=1e-10, t_tol=1e-9)


def test_against_simulate_tracking_at_1e_9():
    """The issue's check: status, stop time, CP error <= 1e-6 m against the default DOP853 single runs."""
    arm, plan, start = zero_g()
    plants = mix(arm, n=6, seed=3)
    r = plj.simulate_tracking_batch(arm, plan, **start, plants=plants, rtol=1e-9, atol=1e-9)
    assert len(set(r.status)) >= 2
    for i, p in enumerate(plants):
        compare(r, i, single(arm, plan, start, p, r.t), cp_tol=1e-6, t_tol=1e-6)


def test_two_phases_and_gravity():
    arm, plan, start = swing()
    plants = mix(arm, n=4, level=0.05, seed=5)
    r = plj.simulate_tracking_batch(arm, plan, **start, plants=plants, t_eval=np.linspace(0, plan.T, 81), rtol=1e-9,
                                    atol=1e-9)
    for i, p in enumerate(plants):
        compare(r, i, single(arm, plan, start, p, r.t), cp_tol=1e-6, t_tol=1e-6)
        assert r.nfev[i] == single(arm, plan, start, p, r.t, rtol=1e-9, atol=1e-9, method="RK45").nfev


def test_numpy_reference_engine_agrees(zg_mix):
    arm, plan, start, plants, _ = zg_mix
    kw = dict(plants=plants[:5], rtol=1e-9, atol=1e-9, t_eval=np.linspace(0, plan.T, 51))
    a = plj.simulate_tracking_batch(arm, plan, **start, **kw)
    b = plj.simulate_tracking_batch(arm, plan, **start, **kw, engine="numpy")
    assert list(a.status) == list(b.status)
    assert np.abs(a.stop_time - b.stop_time).max() < 1e-6
    assert np.abs(a.cp_error - b.cp_error).max() < 1e-6
    assert np.abs(a.min_abs_rho - b.min_abs_rho).max() < 1e-6


def test_torque_limits_per_run():
    arm, plan, start = zero_g()
    plants = [arm] * 3
    limits = np.array([[1e9, 1e9], [120.0, 30.0], [60.0, 15.0]])
    r = plj.simulate_tracking_batch(arm, plan, **start, plants=plants, torque_limit=limits,
                                    t_eval=np.linspace(0, 10, 51))
    for i in range(3):
        ref = single(arm, plan, start, arm, r.t, rtol=1e-7, atol=1e-7, method="RK45", torque_limit=tuple(limits[i]))
        compare(r, i, ref, cp_tol=1e-9, t_tol=1e-9)
        assert np.all(np.abs(r.tau[i]) <= limits[i] + 1e-12)


def test_stopped_runs_freeze_no_nan(zg_mix):
    *_, r = zg_mix
    for name in ("q", "dq", "xi", "eta", "rho", "tau", "cp_error", "min_abs_rho", "stop_time"):
        assert np.all(np.isfinite(getattr(r, name)))
    for i in np.flatnonzero(~r.completed):
        after = r.t > r.stop_time[i]
        assert after.sum() >= 2 and np.all(r.q[i, after] == r.q[i, after][0])
    sing = r.status == "singular"
    assert np.all(r.min_abs_rho[sing] < 2e-6)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(*[st.floats(0.8, 1.2)] * 4), min_size=1, max_size=4),
       st.sampled_from([1e-6, 1e-7, 1e-8]))
def test_property_rk45_equivalence(factors, tol):
    arm, plan, start = zero_g()
    plants = [rb.perturbed_arm(arm, f) for f in factors]
    t = np.linspace(0, plan.T, 21)
    r = plj.simulate_tracking_batch(arm, plan, **start, plants=plants, rtol=tol, atol=tol, t_eval=t)
    for i, p in enumerate(plants):
        ref = single(arm, plan, start, p, t, rtol=tol, atol=tol, method="RK45")
        assert r.nfev[i] == ref.nfev
        compare(r, i, ref, cp_tol=1e-8, t_tol=1e-8)


def test_measurement_noise_against_simulate_tracking():
    """Spline noise on the readings: the same closed loop as simulate_tracking(measurement_noise=...)."""
    from passive_last_joint.planning import plan_window
    from passive_last_joint.simulation import SensorNoise

    arm, plan, start = zero_g()
    w = plan_window(plan, 1.0)
    noises = [SensorNoise(1e-3, 1e-2, 100.0, 1.0, [7, k]) for k in range(3)]
    plants = [arm, *mix(arm, n=2, level=0.01)]
    t = np.linspace(0, 1.0, 11)
    r = plj.simulate_tracking_batch(arm, w, **start, plants=plants, measurement_noise=noises, t_eval=t, rtol=1e-9,
                                    atol=1e-9)
    b = plj.simulate_tracking_batch(arm, w, **start, plants=plants, measurement_noise=noises, t_eval=t, rtol=1e-9,
                                    atol=1e-9, engine="numpy")
    quiet = plj.simulate_tracking_batch(arm, w, **start, plants=plants, t_eval=t, rtol=1e-9, atol=1e-9)
    for i, p in enumerate(plants):
        ref = single(arm, w, start, p, t, measurement_noise=noises[i])
        compare(r, i, ref, cp_tol=1e-6, t_tol=1e-6)
        compare(b, i, ref, cp_tol=1e-6, t_tol=1e-6)
        assert np.abs(r.rho[i] - ref.rho).max() < 1e-6
    assert np.abs(quiet.cp_error - r.cp_error).max() > 1e-5       # the noise does act
    with pytest.raises(ValueError, match="spline"):
        plj.simulate_tracking_batch(arm, w, **start, plants=[arm],
                                    measurement_noise=[SensorNoise(1e-3, 1e-2, 100.0, 1.0, 0, hold="zoh")])
    with pytest.raises(ValueError, match="one per plant"):
        plj.simulate_tracking_batch(arm, w, **start, plants=[arm, arm], measurement_noise=noises[:1])


# ----------------------------------------------------------------------------- bad input

@pytest.mark.parametrize("plants, match", [([], "empty"), ((None,), "Arm3R"), (plj.Arm3R(), "sequence")])
def test_bad_plants(plants, match):
    arm, plan, start = zero_g()
    with pytest.raises(ValueError, match=match):
        plj.simulate_tracking_batch(arm, plan, **start, plants=plants)


def test_model_K_must_be_the_plan_s_a_plant_s_need_not():
    arm, plan, start = zero_g()
    other = rb.perturbed_arm(arm, (1, 1, 1, 1.1))
    with pytest.raises(ValueError, match="plan.K"):
        plj.simulate_tracking_batch(other, plan, **start, plants=[arm])
    r = plj.simulate_tracking_batch(arm, plan, **start, plants=[other], t_eval=[0.0, 1.0])
    assert r.status[0] in bt.STATUSES


def test_bad_shapes_and_memory(monkeypatch):
    arm, plan, start = zero_g()
    with pytest.raises(ValueError, match="q0 must have shape"):
        plj.simulate_tracking_batch(arm, plan, **{**start, "q0": np.zeros((3, 3))}, plants=[arm, arm])
    with pytest.raises(ValueError, match="xi0 must have shape"):
        plj.simulate_tracking_batch(arm, plan, **{**start, "xi0": [-0.1, -0.1, -0.1]}, plants=[arm, arm])
    with pytest.raises(ValueError, match="torque_limit"):
        plj.simulate_tracking_batch(arm, plan, **start, plants=[arm], torque_limit=(1.0, -1.0))
    monkeypatch.setattr(bt, "_available_memory", lambda: 2**20)
    with pytest.raises(ValueError, match=r"need 0\.\d+ GiB"):
        plj.simulate_tracking_batch(arm, plan, **start, plants=[arm] * 100, t_eval=np.linspace(0, 10, 1001))
    assert bt.batch_memory(10_000, 201) == 10_000 * 201 * 216      # 27 doubles: 11 kernel, 9 outputs (cp, cp_error, cp_model, pose_error), 7 temporaries
