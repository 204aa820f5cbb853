"""What the paper prints: its equations (as SymPy) and its numerical cases (as data).

These are transcriptions, on purpose: they are what the derivations in
:mod:`derivation.linearization` and :mod:`maps.septic` are checked against.  Nothing in the numeric
library uses the printed formulas.

Cases (section 5): lengths ``l = (1.5, 1.5, 1.0)`` m, ``K = 2 l3 / 3``.
Where the paper is silent we follow ARCHITECTURE.md: the inverted transfers use the
"same complete 3R arm" as section 5.1 (masses 10, 5, 1 kg), joint 1 at the
origin, elbow "up" (q2 in (-pi, 0)).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import radians

import sympy as sp

from .derivation import linearization as S
from .planning import LinkState, plan_via
from .robots import Arm3R
from .robots.gravity import G
from .util.checks import one_of

LENGTHS = (1.5, 1.5, 1.0)
K_PAPER = 2.0 * LENGTHS[2] / 3.0


@dataclass(frozen=True)
class Case:
    """One numerical case of section 5, with the values printed in the paper.

    ``states`` are ``(x, y, theta_deg)`` rest states at ``times``; ``xi`` and
    ``eta`` are the compensator values at each knot.
    """

    name: str
    section: str
    states: tuple
    times: tuple
    xi: tuple
    eta: tuple
    g0: float
    masses: tuple
    figures: tuple = field(default=())
    K: float = K_PAPER
    lengths: tuple = LENGTHS

    @property
    def T(self):
        return self.times[-1]


ZERO_GRAVITY = Case(
    "zero-gravity rest-to-rest transfer", "5.1.1",
    states=((0.5, 1.0, 0.0), (1.5, 2.0, 45.0)), times=(0.0, 10.0),
    xi=(-0.1, -0.1), eta=(0.0, 0.0), g0=0.0, masses=(10.0, 5.0, 1.0), figures=(4, 5, 6),
)
#: Off-path start of the tracking test (section 5.1.1, Figs. 7-8).
TRACKING_START = (0.5, 0.9, 15.0)
TRACKING_POLES = (-2.0, -2.0, -2.0, -2.0)
TRACKING_GAINS = (8.0, 24.0, 32.0, 16.0)   # [f3 f2 f1 f0] as printed

INVERTED_FAST = Case(
    "transfer between inverted equilibria, T = 1 s", "5.2.1",
    states=((0.75, 1.0, 90.0), (1.75, 1.0, 90.0)), times=(0.0, 1.0),
    xi=(0.0, 0.0), eta=(0.0, 0.0), g0=G, masses=(10.0, 5.0, 1.0), figures=(9, 10),
)
INVERTED_SLOW = Case(
    "transfer between inverted equilibria, T = 5 s", "5.2.1",
    states=((0.75, 1.0, 90.0), (1.75, 1.0, 90.0)), times=(0.0, 5.0),
    xi=(0.0, 0.0), eta=(0.0, 0.0), g0=G, masses=(10.0, 5.0, 1.0), figures=(11, 12),
)
SWING_UP = Case(
    "two-phase swing-up", "5.2.1",
    states=((0.75, 1.0, -90.0), (0.75, 1.0, 0.0), (0.75, 1.0, 90.0)), times=(0.0, 1.0, 1.6),
    xi=(0.0, -10.0, -20.0), eta=(0.0, 0.0, 0.0), g0=G, masses=(1.0, 1.0, 0.5), figures=(13, 14, 15),
)
CASES = (ZERO_GRAVITY, INVERTED_FAST, INVERTED_SLOW, SWING_UP)


def case_plan(case, *, check=True):
    """Plan a paper case with :func:`planning.plan_via` (rest states at the knots)."""

    states = [LinkState(px, py, radians(th)) for px, py, th in case.states]
    return plan_via(states, case.times, K=case.K, g0=case.g0, xi=case.xi, eta=case.eta, check=check)


def case_arm(case, elbow="up"):
    """The 3R arm of a paper case (conventions: ARCHITECTURE.md)."""

    return Arm3R(lengths=case.lengths, masses=case.masses, g0=case.g0, elbow=elbow)


# --- printed equations ---------------------------------------------------------------------

def printed():
    """The paper's printed forms of (14)-(24), in the symbols of :mod:`derivation.linearization`.

    Returns
    -------
    dict
        ``"14"``, ``"16"``, ``"19"``: Matrices; ``"d2_in_a"``: the unnumbered
        second derivative before (15); ``"A"``, ``"b"``: the fourth derivative;
        ``"20"``: rho; ``"21"``: the inversion sigma = A^-1 (R^T v - b) of the printed A, b; ``"23"``: dict of the inverse map (same keys as
        :attr:`derivation.linearization.Derivation.inverse`); ``"24"``: rho^2.
    """
    c, s = sp.cos(S.theta), sp.sin(S.theta)
    K, g0, th, dth, xi, eta = S.K, S.g0, S.theta, S.dtheta, S.xi, S.eta
    R = S.rotation(th)
    Y = S.Y
    rho = xi + g0 * s
    out = {
        "14": sp.Matrix([S.dx, S.dy]) + K * dth * sp.Matrix([-s, c]),
        "d2_in_a": sp.Matrix([[c**2, s * c], [s * c, s**2]]) * sp.Matrix([S.ax, S.ay])
        - R * sp.Matrix([K * dth**2, g0 * c]),
        "15": R * sp.Matrix([xi + K * dth**2, S.sigma2]),
        "ddtheta": -(S.sigma2 + g0 * c) / K,
        "16": R * sp.Matrix([xi, -g0 * c]),
        "19": R * sp.Matrix([eta + g0 * c * dth, xi * dth + g0 * s * dth]),
        "A": sp.Matrix([[1, -g0 / K * c], [0, -(xi + g0 * s) / K]]),
        "b": sp.Matrix([
            -(2 * g0 * s + xi) * dth**2 - g0**2 / K * c**2,
            2 * (g0 * c * dth + eta) * dth - g0 / K * (xi + g0 * s) * c,
        ]),
        "20": rho,
        "24": Y[2][0] ** 2 + (Y[2][1] + g0) ** 2,
    }
    # (21): sigma = A^-1(theta, xi) (R^T(theta) v - b(theta, dtheta, xi, eta)), with the printed A and b,
    # solved by elimination (the same expression as A.inv() * (...), whose pivot search takes half a second)
    out["21"] = out["A"].LUsolve(R.T * sp.Matrix([S.v1, S.v2]) - out["b"])
    y1, y2 = Y[0]
    dy1, dy2 = Y[1]
    ddy1, ddy2 = Y[2]
    y31, y32 = Y[3]
    out["23"] = {
        S.theta: sp.atan2(S.sgn * (ddy2 + g0), S.sgn * ddy1),
        S.xi: ddy1 * c + ddy2 * s,
        S.dtheta: (y32 * c - y31 * s) / rho,
        S.eta: y31 * c + y32 * s - g0 * c * dth,
        S.x: y1 - K * c,
        S.y: y2 - K * s,
        S.dx: dy1 + K * dth * s,
        S.dy: dy2 - K * dth * c,
    }
    return out


def printed_septic():
    """The printed coefficients a0..a7 of (25) and the nominal input v.

    Returns
    -------
    (coefficients, v, symbols)
        ``coefficients``: list of 8 expressions in the boundary symbols;
        ``v``: the printed fourth derivative as a function of ``lam``;
        ``symbols``: dict with keys ``ys, dys, ddys, d3ys, yg, dyg, ddyg, d3yg, T, lam``.
    """
    ys, dys, ddys, d3ys, yg, dyg, ddyg, d3yg = sp.symbols(
        r"y_s \dot{y}_s \ddot{y}_s y_s^{[3]} y_g \dot{y}_g \ddot{y}_g y_g^{[3]}", real=True)
    T = sp.Symbol("T", positive=True)
    lam = sp.Symbol("lambda", real=True)
    R = sp.Rational
    d = yg - ys
    a = [
        ys,
        dys * T,
        R(1, 2) * ddys * T**2,
        R(1, 6) * d3ys * T**3,
        35 * d - (20 * dys + 15 * dyg) * T - (5 * ddys - R(5, 2) * ddyg) * T**2
        - (R(2, 3) * d3ys + R(1, 6) * d3yg) * T**3,
        -84 * d + (45 * dys + 39 * dyg) * T + (10 * ddys - 7 * ddyg) * T**2
        + (d3ys + R(1, 2) * d3yg) * T**3,
        70 * d - (36 * dys + 34 * dyg) * T - (R(15, 2) * ddys - R(13, 2) * ddyg) * T**2
        - (R(2, 3) * d3ys + R(1, 2) * d3yg) * T**3,
        -20 * d + 10 * (dys + dyg) * T + 2 * (ddys - ddyg) * T**2 + R(1, 6) * (d3ys + d3yg) * T**3,
    ]
    v = (840 * a[7] * lam**3 + 360 * a[6] * lam**2 + 120 * a[5] * lam + 24 * a[4]) / T**4
    syms = dict(ys=ys, dys=dys, ddys=ddys, d3ys=d3ys, yg=yg, dyg=dyg, ddyg=ddyg, d3yg=d3yg, T=T, lam=lam)
    return a, v, syms


def printed_regularity(y1s, y2s, y1g, y2g, theta_s, theta_g, xi_s, xi_g, T):
    """Left-hand sides of the printed regularity conditions (27), (28), (29).

    Section 5.1, zero gravity, rest-to-rest with ``eta_s = eta_g = 0``. Works on
    numbers (numpy) and on SymPy symbols.  The paper states: the plan is
    regular if (27) != 0, provided that (28) != 0 or (29) != 0.
    """
    import numpy as np

    mod = sp if any(isinstance(v, sp.Basic) for v in (theta_s, theta_g, xi_s, xi_g, T)) else np
    c27 = xi_g * mod.sin(theta_g - theta_s) * T**2 + 10 * (
        (y1s - y1g) * mod.sin(theta_s) - (y2s - y2g) * mod.cos(theta_s))
    c28 = -10 * (y1g - y1s) + (xi_s * mod.cos(theta_s) - xi_g * mod.cos(theta_g)) * T**2
    c29 = -10 * (y2g - y2s) + (xi_s * mod.sin(theta_s) - xi_g * mod.sin(theta_g)) * T**2
    return c27, c28, c29


def printed_boundary_conditions(kind):
    """The boundary vectors printed in sections 5.1 and 5.2 (transcribed), as (4, 2) Matrices.

    In the symbols of :mod:`derivation.linearization` (``x, y, theta, dx, dy, dtheta, xi, eta, K, g0``).

    Parameters
    ----------
    kind : {"rest_zero_gravity", "inverted", "hanging", "intermediate_theta0"}
        5.1: rest state, ``g0 = 0``, any ``theta``; 5.2: rest at ``theta =
        90 deg`` (inverted), rest at ``theta = -90 deg`` (the swing-up start),
        and the moving intermediate state at ``theta_m = 0``.

    Notes
    -----
    In the swing-up vector the paper labels the last row ``y_{2s}`` and
    ``y_{2g}`` instead of ``y^{[3]}_{2s}``, ``y^{[3]}_{2g}`` (a typo in the
    left-hand side; the right-hand side is what is transcribed).
    """
    x, y, th, dx, dy, dth, xi, eta, K, g0 = S.x, S.y, S.theta, S.dx, S.dy, S.dtheta, S.xi, S.eta, S.K, S.g0
    c, s = sp.cos(th), sp.sin(th)
    table = {
        "rest_zero_gravity": [[x + K * c, y + K * s], [0, 0], [xi * c, xi * s], [eta * c, eta * s]],
        "inverted": [[x, y + K], [0, 0], [0, xi], [0, eta]],
        "hanging": [[x, y - K], [0, 0], [0, -xi], [0, -eta]],
        "intermediate_theta0": [[x + K, y], [dx, dy + K * dth], [xi, -g0], [eta + g0 * dth, xi * dth]],
    }
    return sp.Matrix(table[one_of("kind", kind, sorted(table))])
