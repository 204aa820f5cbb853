"""Claims of section 5.2 that no figure shows: the resultant under gravity, xi of any sign, phase I's energy.

Measured by :mod:`studies.gravity_planning`.
"""

from __future__ import annotations

from ..studies import gravity_planning as gp
from .registry import NOT_REPRODUCED, PARTLY, REPRODUCED, Claim

__all__ = ["CLAIMS"]


def _resultant():
    return {r.family: r for r in gp.resultant_sample()}


def _judge_resultant(rows):
    gen, inside, outside, change = (rows[k] for k in gp.RESULTANT_FAMILIES)
    necessary = all(r.interior_root <= r.resultant_zero for r in rows.values()) and inside.interior_root == inside.n
    exact = all(r.agree == r.n for r in rows.values())
    decides = outside.interior_root == outside.resultant_zero and change.resultant_zero == change.sign_change
    verdict = NOT_REPRODUCED if not (necessary and exact) else (REPRODUCED if decides else PARTLY)
    return verdict, (
        f"exact data, {gen.n} tasks per family: Res(ydd1, ydd2 + g0) = 0 on {inside.resultant_zero} of "
        f"{inside.n} tasks with a common root in (0, 1) (all singular: exact min |rho| = 0 on "
        f"{inside.min_rho_zero}) and on {gen.resultant_zero} of {gen.n} generic ones; but also = 0 on "
        f"{outside.resultant_zero} of {outside.n} tasks whose common root lies outside [0, 1], all regular "
        f"(interior roots {outside.interior_root}, min |rho| = 0 on {outside.min_rho_zero}); and != 0 on "
        f"{change.n - change.resultant_zero} of {change.n} tasks where rho changes sign between the ends "
        f"(the motion asked for must cross rho = 0). The exact gcd and the exact min |rho| agree on "
        f"{sum(r.agree for r in rows.values())} of {sum(r.n for r in rows.values())}")


def _break_resultant(rows):
    """Claim that the resultant missed a singular task: a task with a root in (0, 1) and Res != 0."""
    inside = rows["root in (0, 1)"]
    return {**rows, inside.family: inside.__class__(**{**inside.__dict__, "resultant_zero": inside.resultant_zero - 1})}


#: "Executed": the closed loop on the arm ends this close to the goal pose (m, rad).
XI_GOAL_TOL = 1e-6


def _judge_xi(value):
    ok = all(v > 1e-3 and status == "completed" and err <= XI_GOAL_TOL for _, _, v, _, status, err in value.values())
    return (REPRODUCED if ok else NOT_REPRODUCED), "; ".join(
        f"xi = ({x[0]:g}, {x[1]:g}): rho = ({r[0]:.2f}, {r[1]:.2f}) at the ends, min |rho| = {v:.2f} m/s^2 "
        f"at t = {t:.2f} s, closed loop on the arm {status}, goal pose error {err:.1e}" for x, r, v, t, status, err
        in value.values()) + f" (inverted transfer, T = 1 s, exact test; goal tolerance {XI_GOAL_TOL:g})"


def _judge_energy(e):
    ok = e.ke_t_min >= 0.1 * e.ke_peak and e.ke_peak_osc == e.ke_t_min
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"kinetic energy of link 3 grows from 0 to {e.ke_t_min:.2f} J over the clockwise oscillation "
        f"(0 to {e.t_min:.2f} s, its maximum there at the end) = {100 * e.ke_t_min / e.ke_peak:.0f} % of the "
        f"phase I peak {e.ke_peak:.2f} J (t = {e.t_peak:.2f} s); at the end theta' = 0, so the energy is in "
        f"the translation of the link (rotation {100 * e.rotational_share:.1g} %), and its centre of mass "
        f"gains {e.potential_rise:.2f} J of potential energy")


CLAIMS = (
    Claim("sec5.2-resultant", "Under gravity the singularity can be analysed by the resultant of ydd1 and "
          "ydd2 + g0 (as (27)-(29) in section 5.1)", "sec. 5.2", _resultant, _judge_resultant, PARTLY,
          errata="The resultant under gravity", evidence="derivation", mutate=_break_resultant),
    Claim("sec5.2-xi-signs", "Under gravity xi_s, xi_g may be zero or of opposite signs", "sec. 5.2",
          gp.xi_kinds, _judge_xi, REPRODUCED, evidence="simulation",
          mutate=lambda v: {k: (*e[:5], e[5] + 10 * XI_GOAL_TOL) for k, e in v.items()}),
    Claim("sec5.2.1-energy", "Swing-up phase I: in the initial small oscillation the third link builds up "
          "kinetic energy", "sec. 5.2.1, Fig. 13", gp.phase_one_energy, _judge_energy, REPRODUCED,
          evidence="consistency",
          mutate=lambda e: e.__class__(**{**e.__dict__, "ke_t_min": e.ke_t_min * 0.05,
                                          "ke_peak_osc": e.ke_t_min * 0.05})),
)
