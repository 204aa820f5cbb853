"""The command line over the full range of finite doubles: status 0 and finite output, or one line and 2.

In-process through ``main(argv)`` for speed (hypothesis), plus a few runs in a subprocess,
where a traceback or a warning would show on stderr.  Angles beyond +-1e6 degrees are
refused (the rule of ``__main__``'s docstring).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from in_process import run_in_process   # tests/cli/in_process.py

from passive_last_joint.__main__ import MAX_ANGLE_DEG

ANY = st.floats(allow_nan=False, allow_infinity=False)
MODERATE = st.floats(-5.0, 5.0)
NUMBER = st.one_of(ANY, MODERATE, MODERATE)
POSITIVE = st.one_of(ANY, st.floats(0.1, 20.0), st.floats(0.1, 20.0))
ANGLE = st.one_of(ANY, st.floats(-720.0, 720.0), st.floats(-720.0, 720.0))


def _triple(a, b, c):
    return ",".join(repr(v) for v in (a, b, c))


def check(argv, csv=None):
    status, out, err, caught = run_in_process(argv)
    assert not caught, caught
    assert status in (0, 2), (status, err)
    assert "Traceback" not in err and "Warning" not in err
    if status == 2:
        assert len(err.strip().splitlines()) == 1, err
        return status
    assert err == "" and "min |rho| =" in out
    assert "nan" not in out and "inf" not in out, out
    if csv is not None:
        data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
        assert data.shape[0] >= 2 and np.all(np.isfinite(data))
    return status


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(NUMBER, NUMBER, ANGLE, NUMBER, NUMBER, ANGLE, POSITIVE, NUMBER, NUMBER, NUMBER, NUMBER, NUMBER,
       POSITIVE)
def test_plan_over_all_finite_doubles(xs, ys, ths, xg, yg, thg, T, xis, xig, es, eg, g0, K):
    argv = ["plan", "--start", _triple(xs, ys, ths), "--goal", _triple(xg, yg, thg), "--T", repr(T),
            "--xi", f"{xis!r},{xig!r}", "--eta", f"{es!r},{eg!r}", "--g0", repr(g0), "--K", repr(K)]
    status = check(argv)
    if abs(ths) > MAX_ANGLE_DEG or abs(thg) > MAX_ANGLE_DEG:
        assert status == 2


FIELDS = ["xs", "ys", "ths", "xg", "yg", "thg", "T", "xis", "xig", "es", "eg", "g0", "K"]
TYPICAL = dict(xs=0.5, ys=1.0, ths=0.0, xg=1.5, yg=2.0, thg=45.0, T=10.0, xis=-0.1, xig=-0.1, es=0.0, eg=0.0,
               g0=0.0, K=2.0 / 3.0)


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.fixed_dictionaries({k: st.one_of(st.just(v), st.floats(v - 1.0, v + 1.0)) for k, v in TYPICAL.items()}),
       st.sampled_from(FIELDS), ANY)
def test_plan_with_one_extreme_number(values, field, extreme):
    """Near the paper's case, with one number anywhere in the finite doubles."""
    v = dict(values, **{field: extreme})
    argv = ["plan", "--start", _triple(v["xs"], v["ys"], v["ths"]), "--goal", _triple(v["xg"], v["yg"], v["thg"]),
            "--T", repr(v["T"]), "--xi", f"{v['xis']!r},{v['xig']!r}", "--eta", f"{v['es']!r},{v['eg']!r}",
            "--g0", repr(v["g0"]), "--K", repr(v["K"])]
    check(argv)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(st.one_of(ANY, st.floats(0.5, 50.0)), st.lists(st.one_of(ANY, st.floats(0.3, 3.0)), min_size=3, max_size=3),
       st.lists(st.one_of(ANY, st.floats(0.1, 20.0)), min_size=3, max_size=3), st.booleans())
def test_csv_rates_lengths_and_masses_over_all_finite_doubles(tmp_path, rate, lengths, masses, with_arm):
    csv = tmp_path / "plan.csv"
    argv = ["plan", "--start", "1.2,0.8,-60", "--goal", "1.8,1.0,-30", "--T", "5", "--xi", "-2,-2",
            "--csv", str(csv), "--rate", repr(rate)]
    if with_arm:
        K = 2.0 * lengths[2] / 3.0
        argv += ["--arm", ",".join(map(repr, lengths)), "--masses", ",".join(map(repr, masses)),
                 "--K", repr(K)]
    if csv.exists():
        csv.unlink()
    check(argv, csv)


@pytest.mark.parametrize("theta, status", [(359.0, 0), (-720.0, 0), (1e6, 0), (1.0000001e6, 2), (1e300, 2)])
def test_angle_rule(theta, status, tmp_path):
    csv = tmp_path / "plan.csv"
    argv = ["plan", "--start", f"0.5,1,{theta!r}", "--goal", f"1.5,2,{theta - math.copysign(45.0, theta)!r}", "--T", "10",
            "--xi", "-0.1,-0.1", "--csv", str(csv), "--rate", "10"]
    got, out, err, _ = run_in_process(argv)
    assert got == status, err
    if status == 0:   # the angle is used as given: theta starts there, it is not reduced
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        assert data[0, 3] == pytest.approx(math.radians(theta), rel=1e-11)   # %.12g in the file
    else:
        assert "beyond +-1e+06 degrees" in err


@pytest.mark.parametrize("args", [
    ["--T", "1e-300"], ["--T", "1e300"], ["--T", "5e-324"], ["--xi", "-1e300,-1e300"],
    ["--K", "1e300"], ["--g0", "1e308"], ["--start", "0.5,1e300,0"], ["--T", "1e-9"],
])
def test_subprocess_extremes_one_line_no_traceback(args):
    base = {"--start": "0.5,1,0", "--goal": "1.5,2,45", "--T": "10", "--xi": "-0.1,-0.1"}
    base.update(dict(zip(args[::2], args[1::2])))
    argv = [a for kv in base.items() for a in kv]
    r = subprocess.run([sys.executable, "-m", "passive_last_joint", "plan", *argv], capture_output=True, text=True)
    assert r.returncode == 2, r.stdout
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
