"""Free parameters (chapter 9): the optimiser and the via-point fix (the time-scaled planner: tests/planning/test_time_scaling.py).

Expected values come from independent routes: a grid search done here, the
planner's own boundary conditions, joint-space inverse dynamics on joint
motion differentiated numerically, and the septic planner.
"""

import math

import numpy as np
import pytest

import passive_last_joint as plj
from passive_last_joint import optimize as O, paper
from passive_last_joint.studies import free_parameters as FP

ZG = paper.ZERO_GRAVITY
START, GOAL = plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4)


@pytest.fixture(scope="module")
def zg(zero_gravity):
    return zero_gravity


@pytest.fixture(scope="module")
def xi_only(zg):
    plan, arm = zg
    return O.optimize_plan(plan, arm, free=("xi",), n_grid=101, maxiter=60)


def _grid_objective(plan, arm, n=101):
    t = np.linspace(0.0, plan.T, n)
    return float(np.abs(arm.nominal_torques(plan, t)).max())


def test_optimum_beats_start_and_a_grid_search(zg, xi_only):
    plan, arm = zg
    r = xi_only
    assert r.value <= r.start_value
    assert abs(r.start_value - _grid_objective(plan, arm)) < 1e-9 * r.start_value
    best = math.inf
    for a in np.linspace(-0.6, -0.03, 9):
        for b in np.linspace(-0.6, -0.03, 9):
            p = plj.plan_transfer(START, GOAL, ZG.T, K=ZG.K, g0=0.0, xi=(a, b), check=False)
            if p.min_abs_rho()[0] < r.rho_margin:
                continue
            best = min(best, _grid_objective(p, arm))
    assert best < r.start_value            # the grid search itself improves on the paper's choice
    assert r.value <= best * (1 + 1e-6)
    # the reported value is the grid peak of the returned plan, recomputed by the public route
    assert abs(r.value - _grid_objective(r.plan, arm)) < 1e-9 * r.value


def test_constraints_hold_at_the_optimum(zg):
    _, arm = zg
    r = FP.case_optimum("zero", "peak")
    p = r.plan
    value, _ = p.min_abs_rho()
    assert value >= r.rho_margin * (1 - 1e-8)
    # independent fine grid: |rho| from (24) and |sin q2| from the arm's inverse kinematics
    t = np.linspace(0.0, p.T, 20001)
    f = p.flat(t, 2)
    assert np.hypot(f[:, 2, 0], f[:, 2, 1] + p.g0).min() >= value * (1 - 1e-9)
    s = p.sample(t)
    q = arm.inverse_kinematics(s.x, s.y, s.theta)
    assert np.abs(np.sin(q[:, 1])).min() >= r.sin_q2_min
    plj.plan_via(p.states, p.times, K=p.K, g0=p.g0, xi=p.xi, eta=p.eta)   # check=True: regular
    tau = arm.nominal_torques(p, t)
    assert np.abs(tau).max() <= r.metrics.peak * 1.01       # fine-grid verification is not fooled
    assert r.metrics.peak < 0.5 * r.start_metrics.peak
    assert set(r.parameters) == {"xi[0]", "xi[1]", "eta[0]", "eta[1]"}
    assert r.start_parameters["xi[0]"] == -0.1


def test_squared_objective_is_no_worse_than_start(zg):
    plan, arm = zg
    r = FP.case_optimum("zero", "squared")
    t = np.linspace(0.0, plan.T, 201)
    sq = lambda p: float(np.trapezoid((arm.nominal_torques(p, t) ** 2).sum(axis=1), t))  # noqa: E731
    assert sq(r.plan) <= sq(plan)
    assert abs(r.value - sq(r.plan)) < 1e-9 * r.value


def test_deterministic(zg, xi_only):
    plan, arm = zg
    again = O.optimize_plan(plan, arm, free=("xi",), n_grid=101, maxiter=60)
    assert again.parameters == xi_only.parameters and again.nfev == xi_only.nfev


def test_multiphase_times_are_reported_as_times():
    c = paper.SWING_UP
    r = O.optimize_plan(paper.case_plan(c), paper.case_arm(c), free=("times",), n_grid=61, maxiter=5)
    assert r.start_parameters["t[1]"] == pytest.approx(1.0)
    assert 0.0 < r.parameters["t[1]"] < c.T
    assert r.plan.times[1] == pytest.approx(r.parameters["t[1]"])
    assert r.value <= r.start_value


# ------------------------------------------------------------------ via point (time scaling: tests/planning)

def test_straight_line_needs_a_via_point():
    s = FP.straight_line_study()
    (a, b, T) = FP.STRAIGHT_LINE
    with pytest.raises(plj.SingularPlanError):
        plj.plan_transfer(plj.LinkState(*a), plj.LinkState(*b), T, K=ZG.K, g0=0.0, xi=(-0.1, -0.1))
    v, _ = s["via"].min_abs_rho()
    t = np.linspace(0, T, 20001)
    assert np.abs(s["via"].sample(t).rho).min() >= v * (1 - 1e-9) > 1e-3


# ------------------------------------------------------------------ bad input

@pytest.mark.parametrize("kwargs, match", [
    ({"objective": "max"}, "objective"),
    ({"free": ("foo",)}, "free"),
    ({"free": ()}, "free"),
    ({"free": ("times",)}, "intermediate"),
    ({"free": ("via",)}, "intermediate"),
    ({"rho_margin": -1.0}, "rho_margin"),
    ({"rho_margin": float("nan")}, "rho_margin"),
    ({"sin_q2_min": 1.5}, "sin_q2_min"),
    ({"n_grid": 3}, "n_grid"),
    ({"maxiter": 0}, "maxiter"),
])
def test_optimize_plan_bad_input(zg, kwargs, match):
    plan, arm = zg
    with pytest.raises(ValueError, match=match):
        O.optimize_plan(plan, arm, **kwargs)


def test_optimize_plan_bad_objects(zg):
    plan, arm = zg
    with pytest.raises(ValueError, match="Plan"):
        O.optimize_plan("plan", arm)
    with pytest.raises(ValueError, match="g0"):
        O.optimize_plan(plan, plj.Arm3R(g0=9.81))
    with pytest.raises(ValueError, match="Arm3R"):
        O.plan_metrics(plan, object())

