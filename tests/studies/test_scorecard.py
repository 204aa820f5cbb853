"""studies.scorecard (issue 24): its levels, its runs' effects, its success rule and its limits table.

The expected values are set by hand here (the protocol's grid, a synthetic scorecard whose answer
is read off by eye), not taken from the study's output.
"""

import numpy as np
import pytest

from passive_last_joint.studies import scorecard as sc


def test_every_axis_has_21_levels_over_the_protocols_range():
    assert sc.LEVELS == 21
    assert np.allclose(sc.levels("delay"), np.arange(21) * 0.002)
    assert np.allclose(sc.levels("torque response")[[0, -1]], (0.1, 2.0))
    assert np.allclose(sc.levels("model")[[0, 10, -1]], (0.75, 1.0, 1.25))
    with pytest.raises(ValueError, match="axis"):
        sc.levels("wind")


def test_the_runs_carry_the_axis_effect_at_its_level():
    c, peak = sc.case("inverted-fast"), sc.peak_torques("inverted-fast")
    lv = np.array([0.0, 0.1, 0.2])
    plants, opts = sc.run_plan("inverted-fast", "torque noise", lv, 2)
    w = opts["torque_disturbance"]
    assert len(plants) == len(w) == 6
    assert np.allclose(w[5].sigma, 0.2 * peak)
    assert np.allclose(w[3].held, 0.5 * w[5].held)          # the same seed at every level: common random numbers
    assert not np.allclose(w[4].held, w[5].held)            # two seeds differ
    plants, _ = sc.run_plan("inverted-fast", "model", np.array([0.8]), 1)
    assert np.allclose(plants[0].masses, 0.8 * np.asarray(c.arm.masses))
    assert plants[0].lengths == c.arm.lengths
    _, opts = sc.run_plan("inverted-fast", "torque pulses", np.array([0.5]), 1)
    table = opts["torque_disturbance"][0].pulse_table
    assert table.shape == (sc.PULSES, 4)
    assert np.allclose(np.abs(table[:, 3]), 0.5 * peak[table[:, 2].astype(int)])
    assert np.allclose(table[:, 1] - table[:, 0], sc.PULSE_WIDTH)


def _card(status, error):
    keys = ("delay", "torque response")
    return sc.Scorecard(("a",), keys, {k: sc.levels(k) for k in keys},
                        {f"a|{k}": np.asarray(status[k]).reshape(21, 1) for k in keys},
                        {f"a|{k}": np.asarray(error[k], dtype=float).reshape(21, 1) for k in keys}, 0.0, 42, {})


def test_success_needs_no_stop_and_a_small_true_error():
    ok = ["completed"] * 21
    err = [0.0] * 21
    status = {"delay": ["completed"] * 3 + ["singular"] + ["completed"] * 17, "torque response": ok}
    error = {"delay": [0.01, 0.04, 0.06] + [0.0] * 18, "torque response": err}
    card = _card(status, error)
    k, n = card.success("a", "delay")
    assert k[:4].tolist() == [1, 1, 0, 0] and n[0] == 1              # 6 cm fails; a stop with no error fails
    assert card.success("a", "delay", sc.STRICT)[0][:2].tolist() == [1, 0]
    assert card.axis_score("a", "delay") == pytest.approx(19 / 21)


def test_the_limits_table_reads_the_extreme_passing_levels():
    status = {"delay": ["completed"] * 21, "torque response": ["completed"] * 21}
    error = {"delay": [0.0] * 6 + [1.0] * 15,
             "torque response": [1.0] * 4 + [0.0] * 10 + [1.0] * 7}
    row = sc.limits_table(_card(status, error))["a"]
    assert row["largest delay"] == pytest.approx(0.010)
    assert row["smallest k"] == pytest.approx(0.1 + 4 * 0.095)
    assert row["largest k"] == pytest.approx(0.1 + 13 * 0.095)
    none = sc.limits_table(_card(status, {"delay": [1.0] * 21, "torque response": [1.0] * 21}))["a"]
    assert np.isnan(none["largest delay"]) and np.isnan(none["smallest k"])
