"""The report moves only where a change says why.

``tests/data/report-165a309.json`` is ``python -m passive_last_joint report --json`` of commit 165a309,
generated once before the package was split into subpackages.  Every claim of that report that
is still in the registry must come out byte for byte the same, unless :data:`CHANGED` names it
with the reason its measurement or wording moved; a claim dropped from the registry must be
named in :data:`DROPPED` with the reason.  Claims added since are checked by their expected
verdicts (``test_claims.py``) and their mutations (``test_mutation.py``), not here.
"""

from __future__ import annotations

import json
from pathlib import Path

from passive_last_joint import claims

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "report-165a309.json"

#: claim id -> why its record differs from the reference.
CHANGED: dict[str, str] = {
    "robust-mismatch-zero-g": "issue 14: the curve is measured on 2000 batched runs per level instead of 20 single "
                              "runs, with Wilson 95 % intervals; the judge asks for rare failures (upper bound < 1 in "
                              "20) instead of no failure among 20",
    "robust-mismatch-inverted": "issue 14: the curve is measured on 2000 batched runs per level instead of 20 single "
                                "runs, with Wilson 95 % intervals; the judge asks for rare failures (upper bound < 1 "
                                "in 20) instead of no failure among 20",
}

#: claim id -> why it left the registry.
DROPPED: dict[str, str] = {}


def _now():
    return {r.id: r.as_dict() for r in claims.evaluate()}


def _reference():
    return {r["id"]: r for r in json.loads(REFERENCE.read_text(encoding="utf-8"))}


def test_reference_claims_are_unchanged_unless_a_reason_is_given():
    now, ref = _now(), _reference()
    moved = [f"{i}: {ref[i]['measured']!r} -> {now[i]['measured']!r}"
             for i in ref if i in now and now[i] != ref[i] and i not in CHANGED]
    assert not moved, f"{len(moved)} claim(s) changed with no reason in CHANGED:\n" + "\n".join(moved[:10])


def test_dropped_claims_are_named_with_a_reason():
    now, ref = _now(), _reference()
    assert sorted(i for i in ref if i not in now) == sorted(DROPPED)


def test_every_listed_change_is_a_real_change():
    now, ref = _now(), _reference()
    stale = [i for i in CHANGED if i not in ref or i not in now or now[i] == ref[i]]
    assert not stale, f"CHANGED lists claims that did not change (or do not exist): {stale}"
    assert all(reason.strip() for reason in (*CHANGED.values(), *DROPPED.values()))
