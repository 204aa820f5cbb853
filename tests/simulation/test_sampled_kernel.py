"""The sampled (zero-order-hold) clock on the numba kernel (issue 24), against independent computations.

The reference is scipy's sampled loop (:mod:`simulation.sampled`: the controller evaluated in
Python at each sample, ``solve_ivp`` over each period) and MuJoCo's plant under the same digital
controller.  The kernel shares neither its controller call nor its integrator loop with them.

Bound of the scipy comparison (rtol = atol = 1e-9 on both): over each period both integrate the
same held-torque ODE from the same state with an RK45 whose local error is below the tolerance,
and the tracking loop is exponentially stable, so the two runs differ by a few times the
tolerance: 1e-7 on the joint angles and the compensator, 1e-6 on the rates, 1e-6 of the peak
torque (the controller's gains multiply the state gap).  Observed: 1e-14 to 1e-11.
The continuous clock differs from the 1 kHz (500 Hz) one by far more than that (checked in each
test), so the comparison can tell a held torque from a recomputed one.
"""

import hashlib

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint import engines  # noqa: F401  (registers engine="mujoco")
from passive_last_joint import paper
from passive_last_joint.robots import Arm3R
from passive_last_joint.simulation import SensorNoise, TorqueDisturbance, simulate_tracking, simulate_tracking_batch
from passive_last_joint.simulation.sampled import sample_times
from passive_last_joint.studies.cases import tracking_start

TOL = 1e-9
BOUND = {"q": 1e-7, "xi": 1e-7, "eta": 1e-7, "dq": 1e-6}
#: ``(case, rate)``: the zero-gravity transfer (10 s) at 500 Hz (at 200 Hz it stops, singular, on both), the fast inverted one (1 s) at 1 kHz.
CASES = {"zero-gravity": (paper.ZERO_GRAVITY, 500.0), "inverted": (paper.INVERTED_FAST, 1000.0)}


def _case(data):
    plan, arm = paper.case_plan(data), paper.case_arm(data)
    q0, dq0, xi0, eta0 = plj.simulation.initial_state_on_plan(arm, plan)
    return plan, arm, dict(q0=q0, dq0=dq0, xi0=xi0, eta0=eta0)


def _heavier(arm, f):
    return Arm3R(lengths=arm.lengths, masses=tuple(m * f for m in arm.masses), g0=arm.g0, elbow=arm.elbow)


def _effects(name, plan, arm, rate):
    """The options of one run: none, every effect at once, or model mismatch with a torque limit."""
    T = plan.T
    if name == "none":
        return {}
    if name == "effects":
        return dict(delay=2 / rate, torque_response=0.9,
                    measurement_noise=SensorNoise(0.0, 0.05, 100.0, T, 11),
                    torque_disturbance=TorqueDisturbance(T, sigma=1.0, rate=100.0, pulses=2, pulse_width=0.05,
                                                         pulse_magnitude=5.0, seed=5))
    return dict(plant=_heavier(arm, 1.1), torque_limit=400.0)


def _run(arm, plan, start, **kw):
    return simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"], **kw)


@pytest.mark.parametrize("effects", ["none", "effects", "mismatch"])
@pytest.mark.parametrize("case", list(CASES))
def test_numba_sampled_equals_scipy_sampled_run_by_run(case, effects):
    """Same stop (status, time, sample) on both; the state within the bounds up to 20 ms before a stop (there
    |rho| falls to rho_min and the controller's 1 / rho magnifies any gap)."""
    data, rate = CASES[case]
    plan, arm, start = _case(data)
    opts = _effects(effects, plan, arm, rate)
    scipy = _run(arm, plan, start, control_rate=rate, rtol=TOL, atol=TOL, **opts)
    numba = _run(arm, plan, start, engine="numba", control_rate=rate, rtol=TOL, atol=TOL, **opts)
    assert numba.status == scipy.status and numba.stop_time == scipy.stop_time
    np.testing.assert_array_equal(numba.t, scipy.t)            # the sampling instants, up to the stop
    rows = scipy.t <= (plan.T if scipy.status == "completed" else scipy.stop_time - 0.02)
    assert rows.sum() > 200
    for name, bound in BOUND.items():
        gap = np.abs(getattr(numba, name)[rows] - getattr(scipy, name)[rows]).max()
        assert gap <= bound, (name, gap)
    peak = np.abs(scipy.tau[rows]).max()
    assert np.abs(numba.tau[rows] - scipy.tau[rows]).max() <= 1e-6 * peak
    assert np.abs(numba.cp_error[rows] - scipy.cp_error[rows]).max() <= 1e-7
    # the continuous clock (torques recomputed at every stage) is far outside these bounds
    continuous = _run(arm, plan, start, engine="numba", t_eval=scipy.t[rows], rtol=TOL, atol=TOL, **opts)
    common = continuous.t <= continuous.stop_time
    assert np.abs(continuous.q[common] - scipy.q[rows][common]).max() > 100 * BOUND["q"]


def test_a_stop_at_a_sample_is_the_scipy_loop_s_stop():
    """A delay of 25 ms at 1 kHz stops the zero-gravity run off the path, at the same sample on both."""
    plan, arm = paper.case_plan(paper.ZERO_GRAVITY), paper.case_arm(paper.ZERO_GRAVITY)
    start = dict(q0=tracking_start(arm), dq0=np.zeros(3), xi0=-0.1, eta0=0.0)
    kw = dict(control_rate=1000.0, delay=0.025, rtol=TOL, atol=TOL)
    scipy, numba = _run(arm, plan, start, **kw), _run(arm, plan, start, engine="numba", **kw)
    assert numba.status == scipy.status != "completed"
    assert numba.stop_time == scipy.stop_time
    assert numba.t.size == scipy.t.size
    assert np.abs(numba.q - scipy.q).max() <= BOUND["q"]


@pytest.mark.parametrize("effects", [{}, dict(delay=0.005, torque_response=0.8),
                                     dict(torque_disturbance="pulses")], ids=["none", "delay-k", "pulses"])
def test_numba_sampled_agrees_with_mujoco_at_1khz(effects):
    plan, arm, start = _case(paper.INVERTED_FAST)
    if effects.get("torque_disturbance") == "pulses":
        effects = dict(torque_disturbance=TorqueDisturbance(plan.T, rate=100.0, pulses=2, pulse_width=0.05,
                                                            pulse_magnitude=30.0, seed=2))
    mujoco = _run(arm, plan, start, engine="mujoco", control_rate=1000.0, **effects)
    numba = _run(arm, plan, start, engine="numba", control_rate=1000.0, **effects)
    continuous = _run(arm, plan, start, engine="numba", t_eval=numba.t, **effects)
    assert mujoco.status == numba.status == "completed"
    gap = np.linalg.norm(numba.cp - mujoco.cp, axis=1).max()
    assert gap < 1e-5                          # as scipy's sampled loop against MuJoCo (test_one_loop)
    assert np.linalg.norm(continuous.cp - mujoco.cp, axis=1).max() > 10 * gap


def test_a_batch_of_per_run_plants_and_effects_equals_each_single_run():
    plan, arm, start = _case(paper.INVERTED_SLOW)
    rate, T = 500.0, plan.T
    plants = [arm, _heavier(arm, 0.9), arm, _heavier(arm, 1.2)]
    delay, k = [0.0, 0.004, 0.01, 0.0], [1.0, 1.0, 0.7, 1.3]
    noise = [SensorNoise(0.0, s, 100.0, T, i) for i, s in enumerate((0.0, 0.1, 0.0, 0.2))]
    w = [None, TorqueDisturbance(T, sigma=2.0, rate=50.0, seed=1), None,
         TorqueDisturbance(T, rate=50.0, pulses=3, pulse_width=0.1, pulse_magnitude=20.0, seed=2)]
    t = sample_times(T, rate)
    batch = simulate_tracking_batch(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                                    plants=plants, t_eval=t, control_rate=rate, delay=delay, torque_response=k,
                                    measurement_noise=noise, torque_disturbance=w, torque_limit=300.0)
    assert batch.extra["control_rate"] == rate
    for i in range(len(plants)):
        one = _run(arm, plan, start, engine="numba", control_rate=rate, plant=plants[i], delay=delay[i],
                   torque_response=k[i], measurement_noise=noise[i], torque_disturbance=w[i], torque_limit=300.0,
                   rtol=plj.simulation.defaults.BATCH_RTOL, atol=plj.simulation.defaults.BATCH_ATOL)
        r = batch.run(i)
        assert r.status == one.status and r.stop_time == one.stop_time and r.nfev == one.nfev, i
        for name in ("q", "dq", "xi", "eta", "rho", "tau", "cp_error"):
            np.testing.assert_array_equal(getattr(r, name), getattr(one, name), err_msg=f"run {i}: {name}")
    assert len({float(np.abs(batch.q[i, -1]).sum()) for i in range(len(plants))}) == len(plants)   # four runs


def _continuous_digest():
    """The continuous clock's outputs of four batches and one run (every effect, noise, limits, stops), hashed."""
    plan, arm, s = _case(paper.INVERTED_FAST)
    T, t = plan.T, np.linspace(0.0, plan.T, 41)
    plants = [_heavier(arm, f) for f in (0.8, 1.0, 1.0, 1.0, 1.1, 1.0)]
    w = [None, TorqueDisturbance(T, sigma=2.0, rate=100.0, seed=3), None,
         TorqueDisturbance(T, rate=100.0, pulses=2, pulse_width=0.05, pulse_magnitude=20.0, seed=4), None, None]
    runs = [simulate_tracking_batch(arm, plan, s["q0"], s["dq0"], xi0=s["xi0"], eta0=s["eta0"], plants=plants,
                                    t_eval=t, rtol=1e-7, atol=1e-7, torque_limit=limit,
                                    delay=[0.0, 0.0, 0.01, 0.0, 0.0, 0.02], torque_response=[1.0, 1.0, 1.0, 1.0, 0.7, 1.0],
                                    torque_disturbance=w) for limit in (None, 150.0)]
    runs.append(simulate_tracking_batch(arm, plan, s["q0"], s["dq0"], xi0=s["xi0"], eta0=s["eta0"], plants=[arm] * 3,
                                        t_eval=t, measurement_noise=[SensorNoise(0.0, v, 100.0, T, i) for v, i in
                                                                     ((0.1, 1), (0.3, 2), (0.5, 3))],
                                        delay=[0.0, 0.004, 0.0]))
    runs.append(_run(arm, plan, s, engine="numba"))
    h = hashlib.sha256()
    for r in runs:
        for name in ("q", "dq", "xi", "eta", "rho", "tau", "stop_time", "nfev"):
            h.update(np.ascontiguousarray(getattr(r, name), dtype=float).tobytes())
        h.update(" ".join(np.atleast_1d(r.status).tolist()).encode())
    return h.hexdigest()


def test_the_continuous_clock_is_byte_for_byte_the_kernel_before_the_sampled_clock():
    """The digest was computed by the kernel of main at 293dd55, before the sampled clock existed (the same
    runs, that tree's ``src``; its statuses: diverged, completed, singular runs).  Floating-point results
    of compiled code are this platform's (x86-64, numba 0.6x without fastmath)."""
    assert _continuous_digest() == "6bf233a12f02d0d645166aabc81f21cee5340eaa6ecfa12d39e4a31396ad28ce"


def test_the_sampled_clock_s_refusals():
    plan, arm, s = _case(paper.INVERTED_FAST)
    kw = dict(xi0=s["xi0"], eta0=s["eta0"], plants=[arm])
    with pytest.raises(ValueError, match="control_rate: engine='numpy'"):
        simulate_tracking_batch(arm, plan, s["q0"], s["dq0"], engine="numpy", control_rate=1000.0, **kw)
    with pytest.raises(ValueError, match="whole number of periods"):
        simulate_tracking_batch(arm, plan, s["q0"], s["dq0"], control_rate=1000.0, delay=0.0015, **kw)
    with pytest.raises(ValueError, match="control_rate = 1 Hz gives"):
        simulate_tracking_batch(arm, plan, s["q0"], s["dq0"], control_rate=1.0, **kw)
