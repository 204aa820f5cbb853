"""Figs. 3, 10, 14 and the tracking start of 5.1.1: the measurements against hand values."""

import math

import numpy as np
import pytest

from passive_last_joint.studies import figure_checks as fc


def test_controller_loop_is_a_chain_of_integrators():
    assert max(fc.controller_loop()) < 1e-9
    # under gravity too, from an upright start (rho = xi + g0 > 0)
    assert max(fc.controller_loop(g0=9.81, inits=((0.5, 0.0),))) < 1e-8


def test_the_printed_controller_is_a_chain_of_integrators_and_a_broken_one_is_not(monkeypatch):
    errors = fc.printed_controller_loops()
    assert set(errors) == {0.0, 9.81} and max(max(e) for e in errors.values()) < 1e-9
    # the printed (15) with the sign of K dtheta^2 flipped: the loop no longer linearizes (12)
    import sympy as sp

    from passive_last_joint import paper
    from passive_last_joint.derivation import linearization as S

    printed = paper.printed()
    broken = {**printed, "15": S.rotation(S.theta) * sp.Matrix([S.xi - S.K * S.dtheta**2, S.sigma2])}
    monkeypatch.setattr(paper, "printed", lambda: broken)
    fc._printed_controller.cache_clear()
    try:
        assert max(fc.controller_loop(g0=9.81, printed=True)) > 1e-3
    finally:
        monkeypatch.undo()
        fc._printed_controller.cache_clear()


def test_inverse_dynamics_agreement():
    diff, peak, passive = fc.inverse_dynamics_agreement()
    assert diff < 1e-9 * peak and passive < 1e-9 * peak and peak > 100


def test_arm_motion():
    m = fc.arm_motion()
    assert m["round_trip"] < 1e-9 and m["min_sin_q2"] > 0.05 and m["reach"] < 1 and m["passive"] < 1e-9


def test_tracking_start_error_by_hand():
    # K (1 - cos 15 deg) and 0.1 - K sin 15 deg with K = 2/3, evaluated by hand:
    # 2/3 * 0.0340741737 = 0.0227161158; 0.1 - 2/3 * 0.2588190451 = -0.0725460301
    simulated, e0 = fc.tracking_start_error()
    assert simulated == pytest.approx([0.0227161158, -0.0725460301], abs=1e-9)
    # e'' = xi (1 - cos 15, -sin 15) with xi = -0.1
    assert e0[2] == pytest.approx([-0.00340741737, 0.02588190451], abs=1e-10)
    assert np.abs(e0[[1, 3]]).max() < 1e-15
