"""Moving-state transfers and the compensator reset, in closed loop on the full arm."""

import math

import pytest

from passive_last_joint.studies import transfers as tr


def test_moving_transfers_reach_their_moving_goals():
    runs = tr.moving_transfers()
    assert set(runs) == set(tr.MOVING_TASKS)
    for r in runs.values():
        assert max(abs(v) for v in r.start[3:]) > 0.05 and max(abs(v) for v in r.goal[3:]) > 0.05   # moving
        assert r.status == "completed" and r.start_error < 1e-12 and r.goal_error < 1e-6


def test_the_reset_changes_the_sign_of_rho_and_is_needed():
    r = tr.reset_swing_up()
    assert r.rho_knot[0] < 0 < r.rho_knot[1]
    assert r.rho_knot == pytest.approx(tr.RESET_XI[:2], abs=1e-9)     # theta = 0 at the knot: rho = xi
    assert r.status == ("completed", "completed") and r.goal_error < 1e-6
    status, err, theta_off = r.without_reset
    assert err > 1.0 and theta_off > 90.0 and not math.isnan(theta_off)
