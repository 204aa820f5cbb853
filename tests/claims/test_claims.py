"""Every claim's verdict is the expected one; the report CLI prints them all."""

import json
import subprocess
import sys

import pytest

from passive_last_joint import claims


@pytest.fixture(scope="module")
def results():
    return {r.id: r for r in claims.evaluate()}


@pytest.mark.parametrize("claim", claims.all_claims(), ids=lambda c: c.id)
def test_verdict(results, claim):
    r = results[claim.id]
    assert r.verdict == claim.expected, f"{claim.id}: {r.measured}"
    assert r.verdict in (claims.REPRODUCED, claims.PARTLY, claims.NOT_REPRODUCED)
    if r.verdict == claims.NOT_REPRODUCED and claim.id.startswith("eq"):
        assert claim.errata, "a wrong printed equation needs its errata entry"


def test_ids_are_unique():
    ids = [c.id for c in claims.all_claims()]
    assert len(ids) == len(set(ids))


def test_unknown_id():
    with pytest.raises(ValueError, match="unknown claim"):
        claims.evaluate(("no-such-claim",))


def test_report_json_lists_every_claim():
    out = subprocess.run([sys.executable, "-m", "passive_last_joint", "report", "--json"],
                         capture_output=True, text=True, check=True).stdout
    rows = json.loads(out)
    assert [r["id"] for r in rows] == [c.id for c in claims.all_claims()]
    for r in rows:
        assert set(r) >= {"id", "claim", "where", "measured", "verdict"}
