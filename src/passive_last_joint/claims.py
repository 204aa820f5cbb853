"""The paper's claims as checked records: statement, location, measurement, verdict.

Each :class:`Claim` names a measurement (a function of the library returning a
value) and a check (a function of the value returning a verdict):

- ``[Re]``  reproduced,
- ``[~Re]`` partly reproduced,
- ``[¬Re]`` not reproduced (a wrong printed equation is ``[¬Re]``, with its
  erratum).

:func:`evaluate` runs them (cached per process); the tests assert every
verdict, the chapters glue the measured numbers, the book's "Reproduction
report" tabulates them, and ``python -m passive_last_joint report`` prints them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from ._cache import disk_cached

__all__ = ["Claim", "ClaimResult", "CORE_CLAIMS", "all_claims", "evaluate", "report_rows", "REPRODUCED", "PARTLY",
           "NOT_REPRODUCED", "symbolic_identity", "within"]

REPRODUCED, PARTLY, NOT_REPRODUCED = "[Re]", "[~Re]", "[¬Re]"


@dataclass(frozen=True)
class Claim:
    """A claim of the paper and how it is checked.

    Attributes
    ----------
    id : str
        Short stable identifier, e.g. ``"eq16"``.
    claim : str
        The claim in our words.
    where : str
        Where in the paper.
    measure : callable () -> value
    judge : callable (value) -> (verdict, measured text)
    expected : str
        The verdict we expect, asserted by the tests (a change in it is news).
    errata : str
        Errata entry label when the paper prints something wrong.
    """

    id: str
    claim: str
    where: str
    measure: Callable
    judge: Callable
    expected: str
    errata: str = ""


@dataclass(frozen=True)
class ClaimResult:
    id: str
    claim: str
    where: str
    measured: str
    verdict: str
    value: object
    errata: str = ""

    def as_dict(self):
        return {"id": self.id, "claim": self.claim, "where": self.where, "measured": self.measured,
                "verdict": self.verdict, "errata": self.errata}


# ----------------------------------------------------------------- judges

def symbolic_identity(value):
    """Judge for an exact symbolic comparison (``True`` when derived = printed)."""
    return (REPRODUCED, "derived = printed (exact)") if value else (NOT_REPRODUCED, "derived != printed")


def within(tol, unit="", fmt=".2e"):
    """Judge: reproduced when the measured number is at most ``tol``."""
    def judge(value):
        v = float(value)
        return (REPRODUCED if v <= tol else NOT_REPRODUCED), f"{v:{fmt}}{unit} (tolerance {tol:g}{unit})"
    return judge


# ----------------------------------------------------------------- measurements

def _eq(derived_name, printed_key):
    def measure():
        from . import paper, symbolic as S
        return S.trig_equal(getattr(S.derivation(), derived_name), paper.printed()[printed_key])
    return measure


def _eq22():
    import sympy as sp
    from . import symbolic as S
    d = S.derivation()
    y4 = d.d4.subs({S.sigma1: d.control[0], S.sigma2: d.control[1]})
    return S.trig_equal(y4, sp.Matrix([S.v1, S.v2]))


def _eq23():
    import sympy as sp
    from . import paper, symbolic as S
    d, p = S.derivation(), paper.printed()["23"]
    ok = d.inverse[S.theta] == p[S.theta]
    ok &= all(sp.simplify(d.inverse[k] - p[k]) == 0 for k in (S.xi, S.eta, S.x, S.y, S.dx, S.dy))
    return bool(ok and sp.simplify(d.inverse[S.dtheta] - p[S.dtheta].subs(S.xi, p[S.xi])) == 0)


def _eq24():
    import sympy as sp
    from . import paper, symbolic as S
    return sp.expand(S.derivation().rho_squared_flat - paper.printed()["24"]) == 0


def _septic_coefficients():
    import sympy as sp
    from . import paper
    from .septic import symbolic_coefficients
    a, _, s = paper.printed_septic()
    derived = symbolic_coefficients([s[k] for k in ("ys", "dys", "ddys", "d3ys")],
                                    [s[k] for k in ("yg", "dyg", "ddyg", "d3yg")], s["T"])
    return all(sp.expand(derived[j] - a[j]) == 0 for j in range(8))


def _septic_v():
    import sympy as sp
    from . import paper
    a, v, s = paper.printed_septic()
    lam, T = s["lam"], s["T"]
    return sp.expand(sp.diff(sum(c * lam**j for j, c in enumerate(a)), lam, 4) / T**4 - v) == 0


def _gains():
    from . import paper, tracking
    return float(np.abs(tracking.tracking_gains(paper.TRACKING_POLES) - np.array(paper.TRACKING_GAINS)).max())


@lru_cache(maxsize=None)
def _case_plan(name):
    from . import paper
    return paper.case_plan({c.name: c for c in paper.CASES}[name], check=False)


def _zero_gravity_rho_dip():
    from . import paper
    value, when = _case_plan(paper.ZERO_GRAVITY.name).min_abs_rho()
    return value, when


def _judge_rho_dip(value):
    v, when = value
    ok = 5.0 <= when <= 7.0 and v < 0.1
    return (REPRODUCED if ok else NOT_REPRODUCED), f"min |rho| = {v:.4f} m/s^2 at t = {when:.2f} s (|rho| = 0.1 at the ends)"


def _inverted_cp_height():
    from . import paper
    plan = _case_plan(paper.INVERTED_FAST.name)
    f = plan.flat(np.linspace(0, plan.T, 1001), 0)
    return float(np.abs(f[:, 0, 1] - f[0, 0, 1]).max())


def _inverted_slow_tilt():
    from . import paper
    out = []
    for case in (paper.INVERTED_FAST, paper.INVERTED_SLOW):
        plan = _case_plan(case.name)
        s = plan.sample(np.linspace(0, plan.T, 2001))
        out.append(float(np.degrees(np.abs(s.theta - np.pi / 2).max())))
    return tuple(out)


def _judge_tilt(value):
    fast, slow = value
    ok = slow < 5.0 and slow < fast / 5
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"max |theta - 90 deg| = {slow:.2f} deg at T = 5 s vs {fast:.1f} deg at T = 1 s")


def _swing_up_swing():
    from . import paper
    plan = _case_plan(paper.SWING_UP.name)
    s = plan.sample(np.linspace(0, plan.T, 4001))
    ph2 = s.phase == 1
    return float(np.degrees(s.theta[ph2][-1] - s.theta[ph2][0])), float(np.degrees(s.theta[-1]))


def _judge_swing(value):
    swing, final = value
    ok = abs(swing + 270.0) < 1e-6
    return (REPRODUCED if ok else NOT_REPRODUCED), f"phase II rotates theta by {swing:.4f} deg (ends at {final:.1f} deg)"


def _swing_up_single_phase():
    from . import paper
    from .planning import LinkState, plan_transfer
    c = paper.SWING_UP
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in (c.states[0], c.states[-1]))
    plan = plan_transfer(s, g, c.T, K=c.K, g0=c.g0, xi=(c.xi[0], c.xi[-1]), check=False)
    f = plan.flat(np.linspace(0, c.T, 2001), 4)
    return float(np.abs(f[:, 1:, 0]).max()), plan.min_abs_rho()


def _judge_single_phase(value):
    y1_motion, (rho_min, when) = value
    ok = y1_motion < 1e-12 and rho_min < 1e-9
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"max |y1 derivatives| = {y1_motion:.1e}; rho = {rho_min:.1e} at t = {when:.3f} s")


def _knot_continuity():
    from . import paper
    plan = _case_plan(paper.SWING_UP.name)
    tm = paper.SWING_UP.times[1]
    left = plan.phase_flat(0, [tm])[0]
    right = plan.phase_flat(1, [tm])[0]
    return float(np.abs(left[:4] - right[:4]).max()), float(np.abs(left[4] - right[4]).max())


def _judge_continuity(value):
    cont, jump = value
    ok = cont < 1e-9 and jump > 1e-3
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"derivatives 0-3 match to {cont:.1e}; the 4th jumps by {jump:.2f} m/s^4")


CORE_CLAIMS = (
    Claim("eq14", "First derivative of the CP output", "eq. (14)", _eq("d1", "14"), symbolic_identity, REPRODUCED),
    Claim("eq14b", "Second derivative depends on (a_x, a_y) through a singular matrix", "eq. after (14)",
          _eq("d2_in_a", "d2_in_a"), symbolic_identity, REPRODUCED),
    Claim("eq15", "Input transformation (15) and the resulting passive acceleration", "eq. (15), sec. 4",
          _eq("feedback", "15"), symbolic_identity, REPRODUCED),
    Claim("eq16", "Second output derivative under (15)", "eq. (16)", _eq("d2", "16"), symbolic_identity, REPRODUCED),
    Claim("eq19", "Third output derivative with the compensator (17)-(18)", "eq. (19)", _eq("d3", "19"),
          symbolic_identity, REPRODUCED),
    Claim("eqA", "Decoupling matrix A(theta, xi) of the fourth derivative", "eq. before (20)", _eq("A", "A"),
          symbolic_identity, REPRODUCED),
    Claim("eqb", "Drift b(theta, dtheta, xi, eta) of the fourth derivative", "eq. before (20)", _eq("b", "b"),
          symbolic_identity, REPRODUCED),
    Claim("eq20", "A is nonsingular iff rho = xi + g0 sin(theta) != 0", "eq. (20)", _eq("rho", "20"),
          symbolic_identity, REPRODUCED),
    Claim("eq22", "The inversion (21) gives two chains of four integrators", "eqs. (21)-(22)", _eq22,
          symbolic_identity, REPRODUCED),
    Claim("eq23", "Closed-form inverse of the linearizing coordinates", "eq. (23)", _eq23, symbolic_identity,
          REPRODUCED),
    Claim("eq24", "rho^2 = ydd1^2 + (ydd2 + g0)^2", "eq. (24)", _eq24, symbolic_identity, REPRODUCED),
    Claim("eq25", "Coefficients a0..a7 of the 7th-degree interpolation", "eq. (25), sec. 5", _septic_coefficients,
          symbolic_identity, REPRODUCED),
    Claim("eq25v", "Nominal inputs v_i as the 4th derivative of (25)", "sec. 5, after (25)", _septic_v,
          symbolic_identity, REPRODUCED),
    Claim("gains", "Eigenvalues all at -2 give F1 = F2 = [8 24 32 16]", "sec. 5.1.1", _gains, within(1e-9),
          REPRODUCED),
    Claim("fig4-rho", "Rapid rotation near the CP around t = 6 s, where rho decreases", "sec. 5.1.1, Figs. 4-6",
          _zero_gravity_rho_dip, _judge_rho_dip, REPRODUCED),
    Claim("fig9-cp", "Inverted transfer: the CP is always kept at the same height", "sec. 5.2.1, Fig. 9",
          _inverted_cp_height, within(1e-12, " m"), REPRODUCED),
    Claim("fig11-tilt", "Slow inverted transfer: the third link hardly leaves the vertical", "sec. 5.2.1, Fig. 11",
          _inverted_slow_tilt, _judge_tilt, REPRODUCED),
    Claim("swingup-1phase", "Swing-up with x_s = x_g: y1 stays constant and the plan meets rho = 0",
          "sec. 5.2", _swing_up_single_phase, _judge_single_phase, REPRODUCED),
    Claim("fig13-swing", "Phase II: a large clockwise swing of 270 degrees", "sec. 5.2.1, Fig. 13",
          _swing_up_swing, _judge_swing, REPRODUCED),
    Claim("fig15-knot", "The two-phase plan is continuous up to the 3rd derivative only (torque jump)",
          "sec. 5.2.1, Fig. 15", _knot_continuity, _judge_continuity, REPRODUCED),
)


#: Modules that contribute claims, each defining a tuple ``CLAIMS`` (imported on first use).
SECTIONS = ("claims_regularity", "claims_zero_gravity", "claims_gravity", "claims_flatness",
            "claims_free_parameters", "claims_robustness", "claims_robots")


@lru_cache(maxsize=None)
def all_claims():
    """Every claim: the core ones (chapters 2-3) and those of each section module."""
    from importlib import import_module

    out = list(CORE_CLAIMS)
    for name in SECTIONS:
        out.extend(import_module(f"{__package__}.{name}").CLAIMS)
    ids = [c.id for c in out]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise ValueError(f"duplicate claim ids: {sorted(dup)}")
    return tuple(out)


@lru_cache(maxsize=None)
def evaluate(ids=None):
    """Run the claims (all, or those with the given ids, in registry order).

    Cached per process, and across processes when ``PASSIVE_LAST_JOINT_CACHE`` is set
    (:mod:`_cache`: the tests, the chapters and the report of one ``make test`` share one
    evaluation of the same sources).

    Parameters
    ----------
    ids : tuple of str, optional

    Returns
    -------
    tuple of ClaimResult
    """
    return _evaluate(ids)


@disk_cached
def _evaluate(ids):
    registry = all_claims()
    if ids is not None:
        unknown = set(ids) - {c.id for c in registry}
        if unknown:
            raise ValueError(f"unknown claim id(s): {sorted(unknown)}")
        registry = [c for c in registry if c.id in set(ids)]
    out = []
    for c in registry:
        value = c.measure()
        verdict, measured = c.judge(value)
        out.append(ClaimResult(c.id, c.claim, c.where, measured, verdict, value, c.errata))
    return tuple(out)


def result(claim_id):
    """The result of one claim (for gluing in a chapter)."""
    return evaluate((claim_id,))[0]


def report_rows(results=None):
    """Rows (id, claim, where, measured, verdict) for a table."""
    results = evaluate() if results is None else results
    return [(r.id, r.claim, r.where, r.measured, r.verdict) for r in results]
