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
                    "reversed at T) (issue 12)",
    "straight-line": "its generator flipped xi_g on reversed links, so half of its singular tasks were sign changes; "
                     "now 200 tasks with xi_s xi_g > 0, singular only by an interior zero, against 200 generic "
                     "tasks (issue 12)",
    "robots-tilted-g0": "restated the definition of g0_tilted; now g0_tilted against the gravity derived from the "
                        "tilted plane's rotation, at 91 angles (issue 12)",
    "fig4-rho": "v < 0.1 was vacuous (|rho| = 0.1 at the ends); now judges the depth of the dip and that it sits at "
                "the peak of |dtheta| (issue 12)",
    "fig9-cp": "held by construction of the boundary conditions; now the CP height along the simulated closed loop "
               "(issue 12)",
    "fig12-reduced": "its T = 1 s peak was the torque step at t = 0 against an interior peak at T = 5 s; now steps "
                     "with steps and interior peaks with interior peaks, beyond the static torques (issue 12)",
    "fig13-swing": "measured theta between fixed end angles; now the clockwise and counterclockwise angles "
                   "travelled in phase II (issue 12)",
    "fig7-linear": "now also states the tube of width 2K, which follows from it (claim tube merged, issue 12)",
    "robust-mismatch-zero-g": "issue 14: the curve is measured on 2000 batched runs per level instead of 20 single "
                              "runs, with Wilson 95 % intervals; the judge asks for rare failures (upper bound < 1 in "
                              "20) instead of no failure among 20; issue 19: the CP was the controller's model's; now "
                              "the plant's (the median late CP errors)",
    "robust-mismatch-inverted": "issue 14: the curve is measured on 2000 batched runs per level instead of 20 single "
                                "runs, with Wilson 95 % intervals; the judge asks for rare failures (upper bound < 1 "
                                "in 20) instead of no failure among 20; issue 19: the CP was the controller's model's; "
                                "now the plant's (the median late CP errors)",
}

#: claim id -> why it left the registry.
DROPPED: dict[str, str] = {
    "tube": "followed from fig7-linear by the triangle inequality (every point of the link is within K of its CP); "
            "merged into fig7-linear (issue 12)",
}


def _now():
    return {r.id: r.as_dict() for r in claims.evaluate()}


def _reference():
    return {r["id"]: r for r in json.loads(REFERENCE.read_text(encoding="utf-8"))}


def _same(now, ref):
    """The record ``now`` agrees with the reference record ``ref`` on every key of ``ref``."""
    return all(now.get(k) == v for k, v in ref.items())


def test_reference_claims_are_unchanged_unless_a_reason_is_given():
    now, ref = _now(), _reference()
    moved = [f"{i}: {ref[i]['measured']!r} -> {now[i]['measured']!r}"
             for i in ref if i in now and not _same(now[i], ref[i]) and i not in CHANGED]
    assert not moved, f"{len(moved)} claim(s) changed with no reason in CHANGED:\n" + "\n".join(moved[:10])


def test_dropped_claims_are_named_with_a_reason():
    now, ref = _now(), _reference()
    assert sorted(i for i in ref if i not in now) == sorted(DROPPED)


def test_every_listed_change_is_a_real_change():
    now, ref = _now(), _reference()
    stale = [i for i in CHANGED if i not in ref or i not in now or _same(now[i], ref[i])]
    assert not stale, f"CHANGED lists claims that did not change (or do not exist): {stale}"
    assert all(reason.strip() for reason in (*CHANGED.values(), *DROPPED.values()))
