"""Claims of section 5 checked on an independent physics engine, MuJoCo, with the controller sampled
(chapter "An independent physics engine").

The paper simulates its own equations in continuous time.  Here the same arm is built in MuJoCo
(:mod:`engines`), its dynamics are compared with the project's at random states, the plans are
replayed open loop, and the controller runs as a digital controller with zero-order hold.
Measured on :mod:`studies.engine` (cached on disk).
"""

from __future__ import annotations

import math

from ..studies import engine as E
from .registry import NOT_REPRODUCED, PARTLY, REPRODUCED, Claim

#: Dynamics agreement (relative), tolerance on a fitted order, the final CP error called exact (m).
DYNAMICS_TOL = 1e-9
ORDER_TOL = 0.1
EXACT_CP = 1e-3
#: Engine step against a 10x finer one (m): engines.STEP_TOLERANCE.
STEP_TOL = 1e-6


def _dynamics(kind):
    def judge(value):
        worst = max(v for k, v in value.items() if k.startswith(kind))
        return (REPRODUCED if worst <= DYNAMICS_TOL else NOT_REPRODUCED,
                f"largest relative difference {worst:.1e} at 50 random states, g0 = 0 and 9.81 "
                f"(tolerance {DYNAMICS_TOL:g})")
    return judge


def _scale(factor):
    """A mutation: every number of a dict scaled (a measured difference moved outside its tolerance)."""
    return lambda value: {k: v * factor for k, v in value.items()}


def _orders(expected, what):
    def judge(value):
        orders = {name: entry[2] for name, entry in value.items()}
        ok = all(abs(p - expected) <= ORDER_TOL for p in orders.values())
        text = ", ".join(f"{name} {p:.3f}" for name, p in orders.items())
        return (REPRODUCED if ok else NOT_REPRODUCED), f"fitted order of the {what}: {text} (expected {expected})"
    return judge


def _shift_orders(value):
    return {name: (a, b, p + 0.5) for name, (a, b, p) in value.items()}


def _runs_at(rate):
    def measure():
        return {r.case: (r.status, r.final_cp_error) for r in E.rate_study() if r.rate == rate}
    return measure


def _tracking(value):
    failed = [f"{name} {status}" for name, (status, _) in value.items() if status != "completed"]
    errors = {name: err for name, (status, err) in value.items() if status == "completed"}
    worst = max(errors, key=errors.get) if errors else None
    text = (f"final CP error up to {errors[worst]:.2g} m ({worst})" if worst else "no run completed")
    if failed:
        return NOT_REPRODUCED, text + "; stopped: " + ", ".join(failed)
    if errors[worst] <= EXACT_CP:
        return REPRODUCED, text + f" (<= {EXACT_CP:g} m)"
    return PARTLY, text + f": every run completes, the error is first order in the period, not <= {EXACT_CP:g} m"


def _all_exact(value):
    return {name: ("completed", 0.0) for name in value}


def _step(value):
    worst = max((diff, name) for name, rows in value.items() for dt, diff, status in rows
                if dt == E.TIMESTEP and status == "completed")
    coarse = max((diff, name) for name, rows in value.items() for dt, diff, _ in rows
                 if dt != E.TIMESTEP and math.isfinite(diff))
    ok = worst[0] <= STEP_TOL
    return (REPRODUCED if ok else NOT_REPRODUCED,
            f"RK4 at {E.TIMESTEP:g} s vs 10x finer at 50 Hz: {worst[0]:.1e} m at most ({worst[1]}); "
            f"twice the step: {coarse[0]:.1e} m ({coarse[1]}) (tolerance {STEP_TOL:g} m)")


def _scale_steps(value):
    return {name: tuple((dt, diff * 1e3, status) for dt, diff, status in rows) for name, rows in value.items()}


CLAIMS = (
    Claim("engine-inverse-dynamics",
          "The 3R arm's equations of motion (6), derived here with sympy.physics.mechanics, are the rigid-body "
          "dynamics of an independent engine: MuJoCo's mj_inverse gives the same joint torques",
          "eq. (6), sec. 3", lambda: E.dynamics_agreement(), _dynamics("inverse"), REPRODUCED,
          evidence="independent computation", mutate=_scale(1e7)),
    Claim("engine-forward-dynamics",
          "MuJoCo's mj_forward gives the joint accelerations of the project's forward dynamics",
          "eq. (6), sec. 3", lambda: E.dynamics_agreement(), _dynamics("forward"), REPRODUCED,
          evidence="independent computation", mutate=_scale(1e7)),
    Claim("engine-open-loop",
          "Replayed on MuJoCo (torques held at each step's midpoint), the nominal torques move the arm as the "
          "project's continuous replay does, up to a difference of second order in the engine step",
          "secs. 5.1.1, 5.2.1", lambda: E.open_loop_orders(), _orders(2, "open-loop difference in the step"),
          REPRODUCED, evidence="independent computation", mutate=_shift_orders),
    Claim("engine-closed-loop-limit",
          "The controller (15)-(26), sampled with zero-order hold and driving MuJoCo, tends to the continuous "
          "closed loop as the control rate grows, at first order in the period as sample-and-hold predicts",
          "sec. 5", lambda: E.closed_loop_orders(), _orders(1, "gap in the period"), REPRODUCED,
          evidence="independent computation", mutate=_shift_orders),
    Claim("engine-step",
          "The engine's step (RK4 at 1 ms) is converged: the CP path agrees with a 10x finer step to 1e-6 m at "
          "the lowest control rate of the study, on every case that completes there",
          "secs. 5.1.1, 5.2.1 (the engine's step, chapter 12)", lambda: E.step_check(), _step, REPRODUCED,
          evidence="simulation",
          mutate=_scale_steps),
    Claim("engine-tracking-1khz",
          "The tracking of section 5 (exact in continuous time) on MuJoCo with a 1 kHz digital controller: all five "
          "runs (zero-gravity transfer, off-path start, both inverted transfers, swing-up) reach their goal",
          "secs. 5.1.1, 5.2.1", _runs_at(1000.0), _tracking, PARTLY, evidence="simulation",
          mutate=_all_exact),
    Claim("engine-tracking-50hz",
          "The same five runs with the controller sampled at 50 Hz",
          "secs. 5.1.1, 5.2.1", _runs_at(50.0), _tracking, NOT_REPRODUCED, evidence="simulation",
          mutate=_all_exact),
)
