"""The inputs that once made a run hang (issue 25), fed to every engine of ``simulate_tracking``.

Run as a script by ``test_hostile_inputs.py`` in a subprocess under a hard time limit: it prints
one line per case and engine, ``<case> | <engine> | <status or error type> | <seconds> | <message>``.
"""

import sys
import time

import numpy as np

import passive_last_joint as plj
from passive_last_joint import engines  # noqa: F401  (registers engine="mujoco")
from passive_last_joint.paper import ZERO_GRAVITY, case_arm, case_plan
from passive_last_joint.simulation import SensorNoise

PLAN = case_plan(ZERO_GRAVITY)
ARM = case_arm(ZERO_GRAVITY)
Q_START = ARM.inverse_kinematics(0.5, 0.9, np.radians(15.0))

#: name -> keyword arguments of simulate_tracking (q0 and xi0 included)
CASES = {
    "straight arm q0 = 0": dict(q0=np.zeros(3), xi0=-0.1),
    "dq0 = 1e200": dict(q0=Q_START, dq0=[1e200, 0.0, 0.0], xi0=-0.1),
    "xi0 = 1e300": dict(q0=Q_START, xi0=1e300),
    "q0 = [1e300, 1, 0]": dict(q0=[1e300, 1.0, 0.0], xi0=-0.1),
    "poles = -1e78": dict(q0=Q_START, xi0=-0.1, poles=(-1e78,) * 4),
    "poles = -1e200": dict(q0=Q_START, xi0=-0.1, poles=(-1e200,) * 4),
    "poles = -1e30": dict(q0=Q_START, xi0=-0.1, poles=(-1e30,) * 4),
    "noise 1e300": dict(q0=Q_START, xi0=-0.1, measurement_noise=SensorNoise(1e300, 1e300, 50.0, PLAN.T, 1)),
}

ENGINES = {
    "scipy": dict(engine="scipy"),
    "numba": dict(engine="numba"),
    "mujoco": dict(engine="mujoco", control_rate=100.0),
    "scipy sampled": dict(engine="scipy", control_rate=100.0),
    "batch numba": None,
    "batch numpy": None,
}


def one(case, engine):
    kw = dict(CASES[case])
    q0 = kw.pop("q0")
    if engine.startswith("batch"):
        noise = kw.pop("measurement_noise", None)
        return plj.simulate_tracking_batch(ARM, PLAN, q0, plants=[ARM], engine=engine.split()[1],
                                           measurement_noise=None if noise is None else [noise], **kw)
    return plj.simulate_tracking(ARM, PLAN, q0, **kw, **ENGINES[engine])


def main(cases):
    for case in cases:
        for engine in ENGINES:
            start = time.perf_counter()
            try:
                r = one(case, engine)
                status, message = (str(r.status[0]), str(r.message[0])) if r.batched else (r.status, r.message)
                finite = all(np.all(np.isfinite(getattr(r, k))) for k in ("q", "dq", "xi", "eta", "rho", "tau", "cp"))
                outcome = status if finite else "NaN-in-result"
            except ValueError as exc:
                outcome, message = "ValueError", str(exc)
            except Exception as exc:            # noqa: BLE001 - reported, and the test fails on it
                outcome, message = type(exc).__name__, str(exc)
            print(f"{case} | {engine} | {outcome} | {time.perf_counter() - start:.2f} | {message}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or list(CASES))
