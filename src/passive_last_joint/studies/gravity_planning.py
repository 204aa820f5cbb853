"""Section 5.2 under gravity: the resultant of ydd1 and ydd2 + g0, xi of any sign, the energy of phase I.

- :func:`resultant_sample`: rest-to-rest tasks with exact (rational) data, the exact resultant
  and the exact common roots in [0, 1] against the exact min |rho| of the float plan.
- :func:`resultant_counterexample`: the exact task of the Errata (resultant 0, regular plan).
- :func:`xi_kinds`: regular plans with ``xi_s = xi_g = 0`` and with ``xi_s, xi_g`` of opposite signs.
- :func:`phase_one_energy`: the third link's kinetic energy along phase I of the swing-up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .. import paper
from ..planning import RHO_RTOL, LinkState, plan_transfer
from ..planning.resultant import LAM, basis_quintics, exact_common_roots
from ..planning.rho import min_abs_rho_batch
from ..util.cache import disk_cached
from . import gravity as gc

__all__ = ["RESULTANT_FAMILIES", "G0_EXACT", "ExactTask", "exact_task", "resultant_sample", "resultant_counterexample",
           "ResultantRow", "xi_kinds", "PhaseOneEnergy", "phase_one_energy"]

#: g0 = 9.81 as an exact rational.
G0_EXACT = sp.Rational(981, 100)

RESULTANT_FAMILIES = {
    "generic": "random rest states, rho of one sign",
    "root in (0, 1)": "CP displacement chosen so that ydd1 = ydd2 + g0 = 0 at lambda0 in (0, 1)",
    "root outside [0, 1]": "the same with lambda0 in (-1, 0) or (1, 2)",
    "rho changes sign": "random rest states, rho of opposite signs at the ends",
}


@dataclass(frozen=True)
class ExactTask:
    """A rest-to-rest task under gravity (``eta = 0``) in exact numbers, by its flat data.

    ``n_s, n_g``: unit vectors of the link (rational points of the circle); ``rho_s, rho_g``;
    ``D``: CP displacement; ``T``.  At rest ``ydd = rho n - g0 e2`` and ``y^[3] = 0``.
    """

    n_s: tuple
    n_g: tuple
    rho_s: object
    rho_g: object
    D: tuple
    T: object

    def accelerations(self):
        """``(w1, w2) = (ydd1, ydd2 + g0)`` as exact polynomials in lambda."""
        p, qs, qg = basis_quintics()
        g0 = G0_EXACT
        ydd_s = (self.rho_s * self.n_s[0], self.rho_s * self.n_s[1] - g0)
        ydd_g = (self.rho_g * self.n_g[0], self.rho_g * self.n_g[1] - g0)
        w = [p * self.D[i] / self.T**2 + qs * ydd_s[i] + qg * ydd_g[i] for i in range(2)]
        return sp.expand(w[0]), sp.expand(w[1] + g0)


def _circle_point(rng):
    a, b = (int(v) for v in rng.integers(1, 7, size=2))
    r = a * a + b * b
    n = [sp.Rational(a * a - b * b, r), sp.Rational(2 * a * b, r)]
    if rng.random() < 0.5:
        n = n[::-1]
    return tuple(s * v for s, v in zip(rng.choice([-1, 1], size=2), n))


def _rational(rng, lo, hi, den=20):
    return sp.Rational(int(rng.integers(int(lo * den), int(hi * den) + 1)), den)


def exact_task(rng, family):
    """Draw one task of :data:`RESULTANT_FAMILIES` with rational data."""
    n_s, n_g = _circle_point(rng), _circle_point(rng)
    T = _rational(rng, 1, 5, 4)
    sign = int(rng.choice([-1, 1]))
    rho_s, rho_g = sign * _rational(rng, 1, 15), sign * _rational(rng, 1, 15)
    if family == "rho changes sign":
        rho_g = -rho_g
    if family in ("generic", "rho changes sign"):
        return ExactTask(n_s, n_g, rho_s, rho_g, (_rational(rng, -2, 2), _rational(rng, -2, 2)), T)
    if family == "root in (0, 1)":
        lam0 = _rational(rng, 0.05, 0.95, 40)
        lam0 = lam0 if lam0 != sp.Rational(1, 2) else sp.Rational(11, 40)
    else:
        lam0 = _rational(rng, -1, -0.05, 40) if rng.random() < 0.5 else _rational(rng, 1.05, 2, 40)
    t = ExactTask(n_s, n_g, rho_s, rho_g, (0, 0), T)
    p = basis_quintics()[0].subs(LAM, lam0)
    w = [e.subs(LAM, lam0) for e in t.accelerations()]
    return ExactTask(n_s, n_g, rho_s, rho_g, tuple(-T**2 * wi / p for wi in w), T)


@dataclass(frozen=True)
class ResultantRow:
    """One family of :func:`resultant_sample`: counts over ``n`` tasks.

    ``resultant_zero``: exact ``Res(w1, w2) = 0``; ``interior_root``: a common real root in
    [0, 1] (exact gcd, Sturm count); ``min_rho_zero``: the exact min |rho| of the float data
    is at most ``RHO_RTOL`` of its max; ``sign_change``: ``rho_s rho_g < 0``;
    ``agree``: ``interior_root == min_rho_zero``; ``example``: the first task.
    """

    family: str
    n: int
    resultant_zero: int
    interior_root: int
    min_rho_zero: int
    sign_change: int
    agree: int
    example: ExactTask


def _to_float(poly):
    c = sp.Poly(poly, LAM).all_coeffs()[::-1]
    return np.array([float(v) for v in c] + [0.0] * (6 - len(c)))


@disk_cached
def resultant_sample(n=10, seed=11):
    """The resultant test of section 5.2 on ``n`` exact tasks per family of :data:`RESULTANT_FAMILIES`.

    Returns
    -------
    list of ResultantRow
    """
    rng = np.random.default_rng(seed)
    rows = []
    for family in RESULTANT_FAMILIES:
        tasks = [exact_task(rng, family) for _ in range(n)]
        res0 = inner = small = change = agree = 0
        for t in tasks:
            w1, w2 = t.accelerations()
            r = sp.resultant(sp.Poly(w1, LAM), sp.Poly(w2, LAM))
            ex = exact_common_roots(w1, w2, LAM)
            vmin, _, vmax = min_abs_rho_batch(_to_float(w1), _to_float(w2))
            z = bool(vmin <= RHO_RTOL * vmax)
            res0 += r == 0
            inner += ex.singular
            small += z
            change += bool(t.rho_s * t.rho_g < 0)
            agree += ex.singular == z
        rows.append(ResultantRow(family, n, int(res0), int(inner), int(small), int(change), int(agree), tasks[0]))
    return rows


def xi_kinds():
    """Regular plans of section 5.2 with ``xi`` zero and of opposite signs, executed on the full arm.

    The inverted transfer of section 5.2.1 (T = 1 s) with ``xi = (0, 0)`` (the paper's) and
    with ``xi = (2, -2)`` m/s^2, both planned with the planner's check, then run in closed loop
    (``simulate_tracking``, poles at -2) on the arm of 5.2.1 from the plan's start; the goal error
    is the arm's final pose (forward kinematics of the simulated joints) against the goal state.

    Returns
    -------
    dict
        name -> ``(xi, rho at the ends, min |rho|, its time, closed-loop status, goal error)``.
    """
    from ..simulation import simulate_tracking

    c = paper.INVERTED_FAST
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in c.states)
    arm = paper.case_arm(c)
    out = {}
    for name, xi in (("zero", (0.0, 0.0)), ("opposite signs", (2.0, -2.0))):
        plan = plan_transfer(s, g, c.T, K=c.K, g0=c.g0, xi=xi)
        v, when = plan.min_abs_rho()
        rho = tuple(x + c.g0 * math.sin(st.theta) for x, st in zip(xi, (s, g)))
        q, dq, _ = arm.joint_trajectory(plan, [0.0])
        r = simulate_tracking(arm, plan, q[0], dq[0], xi0=xi[0], eta0=0.0, t_eval=np.linspace(0.0, c.T, 101))
        x, y, th = (float(np.ravel(a)[-1]) for a in arm.forward_kinematics(r.q[-1:]))
        err = max(abs(x - g.x), abs(y - g.y), abs(math.remainder(th - g.theta, 2 * math.pi)))
        out[name] = (xi, rho, float(v), float(when), r.status, float(err) if r.status == "completed" else math.inf)
    return out


@dataclass(frozen=True)
class PhaseOneEnergy:
    """Kinetic energy of the third link in phase I of the swing-up (J, s).

    ``t_min``: end of the initial clockwise oscillation (lowest theta);
    ``ke_t_min``: kinetic energy there; ``ke_peak_osc, t_peak_osc``: its maximum during the
    oscillation; ``ke_peak, t_peak``: its maximum on phase I; ``rotational_share``: the
    share of ``I theta'^2 / 2`` (about the centre of mass) in the oscillation's peak;
    ``potential_rise``: ``m g0 (y_c(t_min) - y_c(0))`` of the link's centre of mass.
    """

    t_min: float
    ke_t_min: float
    ke_peak_osc: float
    t_peak_osc: float
    ke_peak: float
    t_peak: float
    rotational_share: float
    potential_rise: float
    t: np.ndarray
    ke: np.ndarray


def phase_one_energy():
    """Measure the kinetic energy of the last link along phase I (the text of Fig. 13)."""
    plan, arm = gc.case("swing")
    tr = gc.trajectory("swing")
    tm = plan.times[1]
    m = tr.t <= tm
    s = tr.sample
    l3, m3 = arm.lengths[2], arm.masses[2]
    th, dth = s.theta[m], s.dtheta[m]
    vx = s.dx[m] - l3 / 2 * np.sin(th) * dth
    vy = s.dy[m] + l3 / 2 * np.cos(th) * dth
    rot = 0.5 * m3 * l3**2 / 12 * dth**2
    ke = 0.5 * m3 * (vx**2 + vy**2) + rot
    t = tr.t[m]
    i_min = int(np.argmin(th))
    j = int(np.argmax(ke[: i_min + 1]))
    k = int(np.argmax(ke))
    yc = s.y[m] + l3 / 2 * np.sin(th)
    return PhaseOneEnergy(float(t[i_min]), float(ke[i_min]), float(ke[j]), float(t[j]), float(ke[k]), float(t[k]),
                          float(rot[j] / ke[j]) if ke[j] > 0 else 0.0, float(m3 * plan.g0 * (yc[i_min] - yc[0])),
                          t, ke)


def resultant_counterexample():
    """The exact task of the Errata: resultant 0 under gravity, yet a regular plan.

    From rest at ``(0, 0, 0)`` with ``xi_s = 5`` to rest at ``(617/252, -6257/3150, 90 deg)`` with
    ``xi_g = 5 - g0`` (``rho = 5`` at both ends), ``T = 2`` s, ``K = 2/3``, ``g0 = 981/100``: the CP
    displacement makes ``ydd1 = ydd2 + g0 = 0`` at ``lambda = 2``.

    Returns
    -------
    dict
        ``task`` (:class:`ExactTask`), ``w`` (the two exact quintics), ``resultant`` (exact),
        ``gcd`` (exact), ``roots_in_interval``, ``plan`` (the float plan, checked) and its
        exact ``min_abs_rho`` with its time.
    """
    T, lam0, rho = sp.Integer(2), sp.Integer(2), sp.Integer(5)
    probe = ExactTask((1, 0), (0, 1), rho, rho, (0, 0), T)
    p = basis_quintics()[0].subs(LAM, lam0)
    D = tuple(-T**2 * w.subs(LAM, lam0) / p for w in probe.accelerations())
    task = ExactTask((1, 0), (0, 1), rho, rho, D, T)
    w1, w2 = task.accelerations()
    ex = exact_common_roots(w1, w2, LAM)
    K = sp.Rational(2, 3)
    goal = (K + D[0], D[1] - K)
    plan = plan_transfer(LinkState(0.0, 0.0, 0.0), LinkState(float(goal[0]), float(goal[1]), math.pi / 2), float(T),
                         K=float(K), g0=float(G0_EXACT), xi=(float(rho), float(rho - G0_EXACT)))
    v, when = plan.min_abs_rho()
    return {"task": task, "goal": goal, "w": (sp.factor(w1), sp.factor(w2)),
            "resultant": sp.resultant(sp.Poly(w1, LAM), sp.Poly(w2, LAM)), "gcd": ex.gcd.as_expr(),
            "roots_in_interval": ex.n_in_interval, "plan": plan, "min_abs_rho": float(v), "t_min": float(when)}
