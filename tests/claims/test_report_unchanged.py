"""The report moves only where a change says why.

``tests/data/report-165a309.json`` is ``python -m passive_last_joint report --json`` of commit 165a309,
generated once before the package was split into subpackages.  Every claim of that report that
is still in the registry must come out byte for byte the same, unless :data:`CHANGED` names it
with the reason its measurement or wording moved; a claim dropped from the registry must be
named in :data:`DROPPED` with the reason.  Claims added since are checked by their expected
verdicts (``test_claims.py``) and their mutations (``test_mutation.py``), not here.  Only the keys
of the reference records are compared: keys added to the record since (``evidence``) are not in it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from passive_last_joint import claims

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "report-165a309.json"

#: claim id -> why its record differs from the reference.
CHANGED: dict[str, str] = {
    "eq15": "compared the derivation's hand-typed (15) with the same formula in paper.py; now derives the passive "
            "acceleration under the printed (15) from the last link's Lagrangian, and checks that (15) is invertible "
            "and sigma2 the normal acceleration (issue 12)",
    "eq23": "the theta row compared two identical atan2 expressions; now the printed (23) is composed with the "
            "derived forward map and must give back every state variable, theta on both signs of rho (issue 12)",
    "eq24": "compared two copies of |ydd + g0 e2|^2; now (24) on the derived (16) against rho = -K det A from the "
            "derived decoupling matrix (issue 12)",
    "xi-same-sign": "read the planner's own endpoint guard; now measures 200 random plans with xi_s xi_g < 0: rho at "
                    "the ends from the planned CP, and where the sign change goes (a zero of rho, or the link "
                    "reversed at T) (issue 12); its judge no longer counts the end values of rho, which are the "
                    "inputs (issue 20)",
    "straight-line": "its generator flipped xi_g on reversed links, so half of its singular tasks were sign changes; "
                     "now 200 tasks with xi_s xi_g > 0, singular only by an interior zero, against 200 generic "
                     "tasks (issue 12); the contrast now requires at most 5 % of the generic tasks singular, not "
                     "merely fewer than all 200 (issue 20)",
    "robots-tilted-g0": "restated the definition of g0_tilted; now g0_tilted against the gravity derived from the "
                        "tilted plane's rotation, at 91 angles (issue 12)",
    "fig4-rho": "v < 0.1 was vacuous (|rho| = 0.1 at the ends); now judges the depth of the dip and that it sits at "
                "the peak of |dtheta| (issue 12)",
    "fig9-cp": "held by construction of the boundary conditions; now the CP height along the simulated closed loop "
               "(issue 12), compared with the paper's y = 1 + K (y_s + 2 l3 / 3 from the case data), not with its own "
               "start (issue 20)",
    "fig12-reduced": "its T = 1 s peak was the torque step at t = 0 against an interior peak at T = 5 s; now steps "
                     "with steps and interior peaks with interior peaks, beyond the static torques (issue 12); the "
                     "steps' ratio 625 = 5^4 follows from scaling and is shown but no longer judged (issue 20)",
    "fig13-swing": "measured theta between fixed end angles; now the clockwise and counterclockwise angles "
                   "travelled in phase II (issue 12); reclassified as consistency (RECLASSIFIED, issue 20)",
    "fig7-linear": "now also states the tube of width 2K, which follows from it (claim tube merged, issue 12)",
    "robust-mismatch-zero-g": "issue 14: the curve is measured on 2000 batched runs per level instead of 20 single "
                              "runs, with Wilson 95 % intervals; the judge asks for rare failures (upper bound < 1 in "
                              "20) instead of no failure among 20; issue 19: the CP was the controller's model's; now "
                              "the plant's (the median late CP errors)",
    "robust-mismatch-inverted": "issue 14: the curve is measured on 2000 batched runs per level instead of 20 single "
                                "runs, with Wilson 95 % intervals; the judge asks for rare failures (upper bound < 1 "
                                "in 20) instead of no failure among 20; issue 19: the CP was the controller's model's; "
                                "now the plant's (the median late CP errors)",
    "eq22": "substituted the derived control into the derived fourth derivative, an identity; now the printed (21), "
            "built from the printed A and b, is substituted (issue 20)",
    "fig15-knot": "continuity compared the two phases of plan_via, which share the knot conditions by construction, "
                  "and a jump > 1e-3 was vacuous against 3640; now both phases against the printed boundary vector "
                  "of the intermediate state, and a jump of at least 1 % of the plan's largest |y^[4]| (issue 20)",
    "flat-singular": "compared the plan with itself and passed whenever min |rho| < 0.1, |rho| at the ends; now a "
                     "singular (straight-line) task posed to both: point_to_point's reverse map turns the link over, "
                     "the linearization's planner refuses it (issue 20)",
    "robots-4r": "judged joint 1's deviation from its own trajectory, 0 by construction; now only the torque routes "
                 "and the passive torque are judged (issue 20)",
    "fig5-speeds": "'around t = 6 s' was the window 5-7 s, which a transfer time of 11 s instead of 10 (a case-data "
                   "mutant) still met with every peak at 6.7-6.9 s; now the printed 6 s to its last digit, 5.5-6.5 s, "
                   "and the record names that window (issue 20)",
}

#: claim id -> why its evidence is "consistency" (the project agrees with itself; issue 20).  Evidence is not a
#: key of the reference records, so a reclassification alone does not move a record: it is named here instead.
RECLASSIFIED: dict[str, str] = {
    "xi-same-sign": "with g0 = 0 rho = xi at rest ends (the boundary conditions); a continuous rho of opposite signs "
                    "at the ends vanishes inside or, followed with one sign, ends with the link reversed: the "
                    "intermediate value theorem on the project's own plans (issue 20)",
    "sec6.1-second-passive": "the rank of a 2 x 1 Jacobian is at most 1 by its size (issue 20)",
    "sec5.2.1-energy": "a link starting from rest gains kinetic energy in any motion; what is measured (the share "
                       "at the end of the oscillation) is the project's reading of its own plan (issue 20)",
    "fig13-swing": "the net rotation of phase II is fixed modulo 360 degrees by the knot angles; with no "
                   "counterclockwise travel (fig13-invert) 270 follows: not the paper's number (issue 20)",
}

#: claim id -> why it left the registry.
DROPPED: dict[str, str] = {
    "tube": "followed from fig7-linear by the triangle inequality (every point of the link is within K of its CP); "
            "merged into fig7-linear (issue 12)",
}


#: Residuals below this are round-off: their digits depend on the order of floating-point operations, not on
#: the code's meaning.  On a fresh cache, badb2b8 itself gave 8 records that differ from the reference only so
#: (seen on an AMD EPYC machine; the order of the sums in the generated sources, which SymPy's symbol numbering
#: in the generating process sets, and the BLAS kernel are the likely sources).
ROUND_OFF = 1e-9

#: claim id -> why its measured text depends on the order of floating-point operations, and how it is compared
#: instead of byte for byte: ``"round-off"`` (numbers below :data:`ROUND_OFF` in both records may differ,
#: every other character must not) or ``"optimizer path"`` (the text with its numbers masked and the verdict).
FLOATING_POINT: dict[str, tuple[str, str]] = {
    "swingup-1phase": ("round-off", "rho at its interior zero is a residual of 1e-12 m/s^2"),
    "flat-planning": ("round-off", "both gaps between point_to_point and plan_transfer are residuals of 1e-12"),
    "via-straight-line": ("round-off", "rho at the singular instant is a residual of 1e-17 m/s^2"),
    "robots-eq11": ("round-off", "the residuals of (11) are 1e-14"),
    "robots-gantry": ("round-off", "the residuals of (10) + (8) and the passive torque are 1e-15"),
    "robots-tilted": ("round-off", "the residuals of (10) + (8) and the passive torque are 1e-16"),
    "opt-zero-gravity": ("optimizer path", "SLSQP's iterates follow gradients whose last digits differ with that order"
                                           ", and end at another point of a flat optimum "
                                           "(peak 15.3 or 15.6 N m, 434 or 316 plans)"),
    "opt-inverted": ("optimizer path", "as opt-zero-gravity (peak 496.0 or 496.3 N m, 336 or 394 plans)"),
}

_NUMBER = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?(?![\w.])")


def _same_text(now, ref, rule):
    """``now`` agrees with ``ref`` under ``rule`` (see :data:`FLOATING_POINT`)."""
    if not (isinstance(now, str) and isinstance(ref, str)):
        return now == ref
    if _NUMBER.sub("#", now) != _NUMBER.sub("#", ref):
        return False
    if rule == "optimizer path":
        return True
    pairs = zip(_NUMBER.findall(now), _NUMBER.findall(ref))
    return all(a == b or max(abs(float(a)), abs(float(b))) < ROUND_OFF for a, b in pairs)


def _now():
    return {r.id: r.as_dict() for r in claims.evaluate()}


def _reference():
    return {r["id"]: r for r in json.loads(REFERENCE.read_text(encoding="utf-8"))}


def _same(now, ref):
    """The record ``now`` agrees with the reference record ``ref`` on every key of ``ref``.

    Byte for byte, except for the claims of :data:`FLOATING_POINT`: their verdict must be the same, their
    measured text the same under their rule.
    """
    rule = FLOATING_POINT.get(ref["id"], (None,))[0]
    if rule is None:
        return all(now.get(k) == v for k, v in ref.items())
    return all(now.get(k) == v if k != "measured" else _same_text(now.get(k), v, rule) for k, v in ref.items())


def test_reference_claims_are_unchanged_unless_a_reason_is_given():
    now, ref = _now(), _reference()
    moved = [f"{i}: {ref[i]['measured']!r} -> {now[i]['measured']!r}"
             for i in ref if i in now and not _same(now[i], ref[i]) and i not in CHANGED]
    assert not moved, f"{len(moved)} claim(s) changed with no reason in CHANGED:\n" + "\n".join(moved[:10])


def test_floating_point_comparison_still_sees_real_changes():
    """The looser rules of :data:`FLOATING_POINT` accept round-off and nothing else (broken on purpose)."""
    ref = "max difference 1.4e-14; passive torque max 2.0e-15 N m; peak |tau| = 106.0, 36.9 N"
    assert _same_text("max difference 2.1e-14; passive torque max 2.9e-15 N m; peak |tau| = 106.0, 36.9 N",
                      ref, "round-off")
    assert not _same_text(ref.replace("106.0", "106.1"), ref, "round-off")
    assert not _same_text(ref.replace("2.0e-15", "2.0e-8"), ref, "round-off")
    assert not _same_text(ref.replace("N m", "N"), ref, "round-off")
    assert not _same_text(ref.replace("passive", "active"), ref, "optimizer path")
    assert _same_text(ref.replace("106.0", "106.1"), ref, "optimizer path")
    assert set(FLOATING_POINT) <= set(_reference())
    assert all(rule in ("round-off", "optimizer path") and why.strip() for rule, why in FLOATING_POINT.values())


def test_dropped_claims_are_named_with_a_reason():
    now, ref = _now(), _reference()
    assert sorted(i for i in ref if i not in now) == sorted(DROPPED)


def test_every_listed_change_is_a_real_change():
    now, ref = _now(), _reference()
    stale = [i for i in CHANGED if i not in ref or i not in now or _same(now[i], ref[i])]
    assert not stale, f"CHANGED lists claims that did not change (or do not exist): {stale}"
    assert all(reason.strip() for reason in (*CHANGED.values(), *DROPPED.values()))


def test_every_consistency_claim_is_named_with_a_reason():
    consistency = sorted(c.id for c in claims.all_claims() if c.evidence == claims.CONSISTENCY)
    assert consistency == sorted(RECLASSIFIED)
    assert all(reason.strip() for reason in RECLASSIFIED.values())
