"""No input makes a run hang (issue 25): each ends with a status or a one-line error, within seconds.

The cases that once hung (a straight arm, dq0 = 1e200, xi0 = 1e300, q0 = [1e300, 1, 0],
poles = -1e78 and -1e200, noise of 1e300) go to every engine of ``simulate_tracking`` and both
batch engines in a subprocess (``hostile_inputs.py``) under a hard time limit, since a spinning
compiled kernel cannot be interrupted from inside the process.  Then a property test over finite
inputs, each case under its own limit.  The limits are hang guards, not timings: a normal case
takes well under a second after the one-off compile.
"""

import functools
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import passive_last_joint as plj
from passive_last_joint import engines  # noqa: F401  (registers engine="mujoco")
from passive_last_joint import paper
from passive_last_joint.simulation import STATUSES

SCRIPT = Path(__file__).with_name("hostile_inputs.py")
#: The whole subprocess (its imports and the kernel's compile included) must end within this (s).
HARD_LIMIT = 900
#: One case on one engine, after the compile (s).
CASE_LIMIT = 30.0


def test_every_hanging_case_ends_on_every_engine():
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen([sys.executable, str(SCRIPT)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=HARD_LIMIT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"a case did not end within {HARD_LIMIT} s; the last lines:\n{out[-2000:]}")
    assert proc.returncode == 0, err[-2000:]
    rows = [line.split(" | ", 4) for line in out.splitlines() if " | " in line]
    assert len(rows) == 8 * 6, out
    compiled = False
    for case, engine, outcome, seconds, message in rows:
        assert outcome in STATUSES or outcome == "ValueError", (case, engine, outcome, message)
        assert message and "\n" not in message
        if "numba" in engine and not compiled:       # the first numba call compiles the kernel
            compiled = True
            continue
        assert float(seconds) < CASE_LIMIT, (case, engine, seconds)
    outcomes = {(c, e): o for c, e, o, _, _ in rows}
    # the hanging cases of issue 25 end as they should: refused, or diverged
    for engine in ("scipy", "numba", "mujoco", "scipy sampled", "batch numba", "batch numpy"):
        assert outcomes[("straight arm q0 = 0", engine)] == "ValueError"
        assert outcomes[("poles = -1e78", engine)] == "ValueError"
        assert outcomes[("poles = -1e200", engine)] == "ValueError"
        for case in ("dq0 = 1e200", "xi0 = 1e300", "q0 = [1e300, 1, 0]", "noise 1e300"):
            assert outcomes[(case, engine)] == "diverged", (case, engine)


@functools.lru_cache(maxsize=None)
def _case():
    """The plan, the arm and the start on the plan of the test below: built when it first runs, not
    at collection (every pytest worker collects this module; a cold one derives the maps)."""
    plan, arm = paper.case_plan(paper.INVERTED_FAST), paper.case_arm(paper.INVERTED_FAST)
    return plan, arm, plj.simulation.initial_state_on_plan(arm, plan)[0]


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(dq=st.lists(finite, min_size=3, max_size=3), dq_scale=st.sampled_from([0.0, 1.0, 1e3, 1e100]),
       xi0=finite, offset=st.lists(st.floats(-4, 4), min_size=3, max_size=3),
       pole=st.floats(-1e80, -1e-3), engine=st.sampled_from(["scipy", "numba", "mujoco", "sampled", "batch"]),
       blowup=st.sampled_from([1e6, 1e300]))
def test_any_finite_input_ends_with_a_status_or_one_line(dq, dq_scale, xi0, offset, pole, engine, blowup):
    plan, arm, q_plan = _case()
    q0 = q_plan + np.asarray(offset)
    dq0 = np.clip(np.asarray(dq) * dq_scale, -1e300, 1e300)
    kw = dict(xi0=xi0, poles=(pole,) * 4, blowup=blowup, max_nfev=5000)
    plj.simulation.batch.compiled_kernel()        # the one-off compile, outside the limit
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(int(CASE_LIMIT))
    try:
        if engine == "batch":
            r = plj.simulate_tracking_batch(arm, plan, q0, dq0, plants=[arm], **kw)
        else:
            options = {"scipy": {}, "numba": {"engine": "numba"}, "mujoco": {"engine": "mujoco", "control_rate": 100.0},
                       "sampled": {"control_rate": 100.0}}[engine]
            r = plj.simulate_tracking(arm, plan, q0, dq0, **kw, **options)
    except ValueError as exc:
        assert "\n" not in str(exc)
        return
    except _Timeout:
        pytest.fail(f"{engine} did not end within {CASE_LIMIT} s")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    status = r.status[0] if r.batched else r.status
    assert status in STATUSES
    for name in ("q", "dq", "xi", "eta", "rho", "tau", "cp", "cp_error", "pose_error"):
        assert np.all(np.isfinite(getattr(r, name))), name
