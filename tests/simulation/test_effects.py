"""The effects of issue 24 (delay, torque response, torque disturbance) on every plant kind.

Expected values come from hand derivations, not from the loop: over a first short interval from
a state where the controller's reading is the same with and without the effect, the difference
of the joint rates is ``h M(q0)^-1 [delta_tau; 0]`` (the passive joint gets no torque) to first
order in ``h``, with ``M`` the arm's mass matrix (``robots``, not the plant's forward dynamics);
a delayed sampled controller applies, at sample ``k``, the controller of the reading of sample
``k - lag`` (recomputed here from the run's rows through the controller).
"""

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint import engines  # noqa: F401  (registers engine="mujoco")
from passive_last_joint import paper
from passive_last_joint.simulation import TorqueDisturbance, simulate_tracking, simulate_tracking_batch
from passive_last_joint.simulation.controller import controller
from passive_last_joint.simulation.reference import desired_flat_function
from passive_last_joint.tracking import tracking_gains

RATE = 1000.0


def _case(case=paper.INVERTED_FAST):
    plan, arm = paper.case_plan(case), paper.case_arm(case)
    q0, dq0, xi0, eta0 = plj.simulation.initial_state_on_plan(arm, plan)
    return plan, arm, dict(q0=q0, dq0=dq0, xi0=xi0, eta0=eta0)


def _run(engine, plan, arm, start, **effects):
    opts = {"engine": engine}
    if engine == "numba":
        opts["t_eval"] = np.array([0.0, 1.0 / RATE, plan.T])
    else:
        opts["control_rate"] = RATE
    return simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                             **opts, **effects)


def _rate_change(arm, q0, delta_tau, h):
    """``h M(q0)^-1 [delta_tau; 0]``: the first-order change of the joint rates after ``h``."""
    return h * np.linalg.solve(arm.mass_matrix(q0), np.append(delta_tau, 0.0))


@pytest.mark.parametrize("engine", ["scipy", "numba", "mujoco"])
def test_defaults_reproduce_the_runs_without_effects(engine):
    plan, arm, start = _case()
    plain = _run(engine, plan, arm, start)
    explicit = _run(engine, plan, arm, start, delay=0.0, torque_response=1.0, torque_disturbance=None)
    for name in ("t", "q", "dq", "xi", "eta", "tau", "cp_error"):
        assert np.array_equal(getattr(plain, name), getattr(explicit, name)), name


@pytest.mark.parametrize("engine", ["scipy", "numba", "mujoco"])
def test_a_constant_bias_accelerates_by_the_inverse_mass_matrix(engine):
    plan, arm, start = _case()
    bias = np.array([3.0, -2.0])
    plain = _run(engine, plan, arm, start)
    biased = _run(engine, plan, arm, start, torque_disturbance=TorqueDisturbance(plan.T, bias=bias))
    h = 1.0 / RATE
    change = biased.dq[1] - plain.dq[1]
    expected = _rate_change(arm, start["q0"], bias, h)
    assert np.allclose(change, expected, rtol=2e-2, atol=1e-9), (change, expected)
    assert not np.allclose(change, 2 * expected, rtol=2e-2)          # the check can fail


@pytest.mark.parametrize("engine", ["scipy", "numba", "mujoco"])
def test_torque_response_scales_the_applied_torque(engine):
    plan, arm, start = _case()
    k = 0.6
    plain = _run(engine, plan, arm, start)
    scaled = _run(engine, plan, arm, start, torque_response=k)
    change = scaled.dq[1] - plain.dq[1]
    expected = _rate_change(arm, start["q0"], (k - 1.0) * plain.tau[0], 1.0 / RATE)
    assert np.allclose(change, expected, rtol=2e-2, atol=1e-9), (change, expected)
    assert np.array_equal(scaled.tau[0], plain.tau[0])      # the command is the controller's; k acts after it


def test_a_delayed_sampled_controller_reads_the_state_lag_periods_back():
    plan, arm, start = _case()
    lag = 3
    r = _run("scipy", plan, arm, start, delay=lag / RATE)
    ctrl = controller(arm, desired_flat_function(plan), tracking_gains(plj.simulation.defaults.POLES), plan.K,
                      plan.g0)
    for k in (0, 1, 2, 3, 10, 200):
        j = max(0, k - lag)
        tau, _ = ctrl(r.t[k], r.q[j].tolist(), r.dq[j].tolist(), r.xi[k], r.eta[k])
        assert np.allclose(tau, r.tau[k], rtol=1e-12, atol=1e-12), k
    plain = _run("scipy", plan, arm, start)
    assert not np.allclose(r.tau[10], plain.tau[10], rtol=1e-6)     # the delay changed what was read


def test_a_delay_on_the_kernel_agrees_with_the_sampled_loop():
    """numba (continuous, the dense output read back) against scipy sampled at 2 kHz, 20 ms late."""
    plan, arm, start = _case(paper.INVERTED_SLOW)
    delay = 0.02
    sampled = simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                                control_rate=2000.0, delay=delay, rtol=1e-9, atol=1e-9)
    kernel = simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                               engine="numba", delay=delay, t_eval=sampled.t)
    none = simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                             engine="numba", t_eval=sampled.t)
    assert sampled.status == kernel.status == "completed"
    gap = np.abs(kernel.q - sampled.q).max()
    effect = np.abs(kernel.q - none.q).max()
    assert effect > 1e-3            # the delay moves the run
    assert gap < 0.05 * effect      # both engines move it the same way (the sampling itself adds ~1 period)


def test_noise_and_pulses_agree_across_engines_and_are_seeded():
    plan, arm, start = _case(paper.INVERTED_SLOW)
    w = TorqueDisturbance(plan.T, sigma=2.0, rate=100.0, pulses=3, pulse_magnitude=5.0, pulse_width=0.1, seed=7)
    again = TorqueDisturbance(plan.T, sigma=2.0, rate=100.0, pulses=3, pulse_magnitude=5.0, pulse_width=0.1, seed=7)
    assert np.array_equal(w.held, again.held) and np.array_equal(w.pulse_table, again.pulse_table)
    # the mean over an interval is the integral of the piecewise constant signal, by hand on one pulse
    s, e, j, a = w.pulse_table[0]
    lo, hi = s - 0.003, s + 0.004
    k = int(lo * w.rate)
    held = w.held[k] if int(hi * w.rate) == k else None
    if held is not None:
        expected = held.copy()
        expected[int(j)] += a * 0.004 / 0.007
        assert np.allclose(w.mean(lo, hi), expected)
    sampled = simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                                control_rate=1000.0, torque_disturbance=w)
    kernel = simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                               engine="numba", torque_disturbance=w, t_eval=sampled.t)
    none = simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], eta0=start["eta0"],
                             engine="numba", t_eval=sampled.t)
    effect = np.abs(kernel.cp_error - none.cp_error).max()
    assert effect > 1e-3
    assert np.abs(kernel.cp_error - sampled.cp_error).max() < 0.05 * effect


def test_batch_effects_are_per_run():
    plan, arm, start = _case()
    s = start
    batch = simulate_tracking_batch(arm, plan, s["q0"], s["dq0"], xi0=s["xi0"], eta0=s["eta0"], plants=[arm] * 3,
                                    delay=[0.0, 0.01, 0.0], torque_response=[1.0, 1.0, 0.5])
    for i, opts in enumerate([{}, {"delay": 0.01}, {"torque_response": 0.5}]):
        one = simulate_tracking(arm, plan, s["q0"], s["dq0"], xi0=s["xi0"], eta0=s["eta0"], engine="numba",
                                t_eval=batch.t, rtol=1e-7, atol=1e-7, **opts)
        assert one.status == batch.status[i] and np.array_equal(one.q, batch.q[i][:len(one.q)]), i


@pytest.mark.parametrize("options, match", [
    ({"delay": -0.01}, "delay must be >= 0"),
    ({"delay": float("nan")}, "delay must be finite"),
    ({"delay": 0.0015}, "whole number of periods"),
    ({"delay": 5.0}, "delay must be shorter"),
    ({"torque_response": 0.0}, "torque_response must be finite and > 0"),
    ({"torque_response": "1"}, "torque_response must be a number"),
    ({"torque_disturbance": 3.0}, "torque_disturbance must be a TorqueDisturbance"),
    ({"torque_disturbance": TorqueDisturbance(0.5)}, "covers \\[0, 0.5\\] s only"),
])
def test_bad_effects_are_refused_in_one_line(options, match):
    plan, arm, start = _case()
    with pytest.raises(ValueError, match=match) as err:
        _run("scipy", plan, arm, start, **options)
    assert "\n" not in str(err.value)


def test_the_continuous_scipy_loop_refuses_effects():
    plan, arm, start = _case()
    with pytest.raises(ValueError, match="continuous scipy loop runs without effects"):
        simulate_tracking(arm, plan, start["q0"], start["dq0"], xi0=start["xi0"], torque_response=0.5)


@pytest.mark.parametrize("kwargs, match", [
    ({"sigma": -1.0}, "sigma must be finite and >= 0"),
    ({"pulses": 2, "pulse_width": 0.0}, "pulse_width must be > 0"),
    ({"pulses": 1.5}, "pulses must be a whole number"),
    ({"bias": [1.0, 2.0, 3.0]}, "bias must be a number or 2 numbers"),
    ({"rate": 0.0}, "rate must be finite and > 0"),
])
def test_bad_disturbances_are_refused_in_one_line(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TorqueDisturbance(1.0, **kwargs)
