"""The shared validators: each accepts good input unchanged and refuses bad input with one line naming it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from passive_last_joint.util import checks


def _one_line(excinfo, name):
    text = str(excinfo.value)
    assert "\n" not in text and name in text
    return text


def test_finite_and_vector():
    assert checks.finite("x", 2) == 2.0
    np.testing.assert_array_equal(checks.vector("xi", (1, 2.5), 2), [1.0, 2.5])
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError) as e:
            checks.finite("x", bad)
        _one_line(e, "x")
    with pytest.raises(ValueError) as e:
        checks.vector("xi", [1.0, 2.0, 3.0], 2)
    assert "2 values" in _one_line(e, "xi")


def test_broadcasting_checks_name_the_culprit():
    a, b = checks.broadcast_finite(x=[1.0, 2.0], y=3.0)
    assert a.shape == (2,) and b.shape == ()
    with pytest.raises(ValueError) as e:
        checks.broadcast_finite(x=[1.0, 2.0], y=[1.0, 2.0, 3.0])
    _one_line(e, "y")
    with pytest.raises(ValueError) as e:
        checks.trailing_vector(np.zeros((4, 2)), "q", 3)
    assert "(..., 3)" in _one_line(e, "q")


def test_parameters_and_durations():
    assert checks.check_K_g0(2, 0) == (2.0, 0.0)
    with pytest.raises(ValueError) as e:
        checks.check_K_g0(0.0, 9.81)
    _one_line(e, "K")
    assert checks.duration(10) == 10.0
    for bad in (0.0, -1.0, math.inf, "ten", "10", True):     # a string or a boolean is no number (issue 25)
        with pytest.raises(ValueError) as e:
            checks.duration(bad)
        _one_line(e, "T")
    with pytest.raises(ValueError) as e:
        checks.check_tolerances(1e-9, 0.0)
    _one_line(e, "atol")


def test_close_is_relative_to_the_larger_value():
    assert checks.close(2 / 3, 2.0 * 1.0 / 3.0)
    assert checks.close(0.0, 0.0)
    assert not checks.close(1.0, 1.0 + 1e-9)
    assert not checks.close(0.0, 1e-300)


def test_one_of():
    assert checks.one_of("case", "fast", ("fast", "slow")) == "fast"
    with pytest.raises(ValueError) as e:
        checks.one_of("case", "medium", ("fast", "slow"))
    assert _one_line(e, "case") == "case must be one of 'fast', 'slow', got 'medium'"


def test_positive_names_the_quantity_and_its_unit():
    assert checks.positive("rate", 100, "Hz") == 100.0
    for bad, words in (("x", "rate must be a number (Hz), got 'x'"), ("100", "rate must be a number (Hz), got '100'"), (0, "rate must be finite and > 0 (Hz), got 0.0"),
                       (float("inf"), "finite and > 0"), (-1e-300, "finite and > 0")):
        with pytest.raises(ValueError) as err:
            checks.positive("rate", bad, "Hz")
        assert words in str(err.value) and "\n" not in str(err.value)


def test_positive_number_refuses_what_is_not_a_number():
    assert checks.positive_number("timestep", 1e-3, "s") == 1e-3
    assert checks.positive_number("timestep", np.float32(0.5), "s") == 0.5
    for bad in ("1e-3", True, np.bool_(True), None, [1e-3], np.array(1e-3), "x" * 100_000):
        with pytest.raises(ValueError) as e:
            checks.positive_number("timestep", bad, "s")
        assert "timestep must be a number (s)" in _one_line(e, "timestep") and len(str(e.value)) < 100


def test_steps_for_counts_and_bounds_the_steps_of_a_run():
    assert checks.steps_for("timestep", 1e-3, 2.5) == (1e-3, 2500)
    assert checks.steps_for("timestep", 0.7, 2.5) == (0.7, 4)
    assert checks.steps_for("control_rate", 200, 2.5, rate=True, unit="Hz") == (200.0, 500)
    assert checks.steps_for("timestep", 1.0 / checks.MAX_STEPS, 1.0)[1] == checks.MAX_STEPS    # the bound itself
    for name, value, kw in (("timestep", 1e-300, {}), ("timestep", 0.99e-6, {}),
                            ("control_rate", 1e300, dict(rate=True, unit="Hz")),
                            ("control_rate", 1.01e6, dict(rate=True, unit="Hz"))):
        with pytest.raises(ValueError) as e:
            checks.steps_for(name, value, 1.0, **kw)
        assert "at most 1000000" in _one_line(e, name)
    for bad in (0, -1.0, math.nan, math.inf, "0.1", False):
        with pytest.raises(ValueError) as e:
            checks.steps_for("timestep", bad, 1.0)
        _one_line(e, "timestep")
