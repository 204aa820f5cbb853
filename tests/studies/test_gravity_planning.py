"""Section 5.2: the resultant under gravity, xi of any sign, phase I's energy, against hand values."""

import math

import numpy as np
import pytest
import sympy as sp

from passive_last_joint.planning.resultant import LAM, acceleration_polynomials
from passive_last_joint.studies import gravity as gc
from passive_last_joint.studies import gravity_planning as gp


def test_counterexample_common_root_at_two():
    cx = gp.resultant_counterexample()
    w1, w2 = cx["w"]
    assert w1.subs(LAM, 2) == 0 and w2.subs(LAM, 2) == 0
    assert cx["resultant"] == 0 and cx["roots_in_interval"] == 0
    assert cx["goal"] == (sp.Rational(617, 252), sp.Rational(-6257, 3150))
    # the float plan: the same quintics (to round-off), rho = 5 at both ends (xi_s = 5 at theta = 0,
    # xi_g = 5 - g0 at theta = 90 deg)
    p1, p2 = acceleration_polynomials(cx["plan"])
    lam = np.linspace(-0.5, 2.5, 7)
    f1, f2 = (sp.lambdify(LAM, e, "numpy") for e in (w1, w2))
    assert np.polynomial.polynomial.polyval(lam, p1) == pytest.approx(f1(lam), abs=1e-9)
    assert np.polynomial.polynomial.polyval(lam, p2) == pytest.approx(f2(lam), abs=1e-9)
    assert cx["min_abs_rho"] > 1.0


def test_resultant_sample_small():
    rows = {r.family: r for r in gp.resultant_sample(n=3, seed=2)}
    assert all(r.agree == r.n for r in rows.values())
    assert rows["root in (0, 1)"].interior_root == 3 and rows["root in (0, 1)"].resultant_zero == 3
    assert rows["root outside [0, 1]"].resultant_zero == 3 and rows["root outside [0, 1]"].interior_root == 0
    assert rows["rho changes sign"].sign_change == 3


def test_xi_kinds_rho_by_hand():
    v = gp.xi_kinds()
    assert v["zero"][1] == pytest.approx((9.81, 9.81))
    assert v["opposite signs"][1] == pytest.approx((11.81, 7.81))
    assert all(m > 1.0 for _, _, m, _, _, _ in v.values())
    assert all(status == "completed" and err < 1e-6 for *_, status, err in v.values())


def test_phase_one_energy_against_finite_differences():
    """Link 3's kinetic energy from its centre of mass, differentiated numerically from the joint motion."""
    e = gp.phase_one_energy()
    plan, arm = gc.case("swing")
    t = e.t[5:-5:25]
    h = 1e-6
    pts = [arm.joint_points(arm.joint_trajectory(plan, t + d)[0]) for d in (-h, 0.0, h)]
    com = [(p[:, 2] + p[:, 3]) / 2 for p in pts]
    v = (com[2] - com[0]) / (2 * h)
    ang = [np.arctan2(p[:, 3, 1] - p[:, 2, 1], p[:, 3, 0] - p[:, 2, 0]) for p in pts]
    w = np.angle(np.exp(1j * (ang[2] - ang[0]))) / (2 * h)
    m, l = arm.masses[2], arm.lengths[2]
    ke = 0.5 * m * (v**2).sum(axis=1) + 0.5 * m * l**2 / 12 * w**2
    assert np.interp(t, e.t, e.ke) == pytest.approx(ke, rel=1e-5, abs=1e-8)
    assert e.ke[0] == pytest.approx(0.0, abs=1e-12)
    assert e.ke_t_min > 0.1 * e.ke_peak
