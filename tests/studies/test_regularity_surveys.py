"""Surveys of chapter 3 that the claims read: straight-line tasks and opposite signs of xi."""

import math

import pytest

from passive_last_joint import paper
from passive_last_joint.planning import LinkState, plan_transfer
from passive_last_joint.studies import regularity as R


def test_straight_lines_are_singular_inside_and_generic_tasks_are_not():
    s = R.straight_line_survey(n=30, seed=1)
    assert s["interior_zero"] == s["n"] == 30
    assert s["sign_change"] == 0
    assert 0 < s["reversed"] < 30 and s["reversed_interior_zero"] == s["reversed"]
    assert s["generic_singular"] < 30


def test_opposite_signs_end_reversed_or_meet_rho_zero():
    s = R.opposite_sign_survey(n=30, seed=1)
    assert s["opposite_ends"] == 30
    assert s["zero_inside"] + s["reversed_end"] == 30
    assert s["end_error"] < 1e-9


def test_a_reversed_end_is_the_goal_turned_by_pi():
    """The paper's task with xi = (-0.1, +0.1): the plan keeps |rho| > 0 and ends at theta_g + pi."""
    c = paper.ZERO_GRAVITY
    start, goal = (LinkState(x, y, math.radians(th)) for x, y, th in c.states)
    plan = plan_transfer(start, goal, c.T, K=c.K, g0=0.0, xi=(-0.1, 0.1), check=False)
    theta_end = plan.sample([c.T]).theta[0]
    assert (theta_end - goal.theta) % (2 * math.pi) == pytest.approx(math.pi, abs=1e-9)
