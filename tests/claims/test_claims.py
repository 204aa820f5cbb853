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


@pytest.mark.parametrize("claim", claims.all_claims(), ids=lambda c: c.id)
def test_every_claim_has_a_section_of_the_paper(claim):
    assert claims.paper_section(claim.where) in claims.PAPER_SECTIONS, claim.where


@pytest.mark.parametrize("where, section", [
    ("sec. 5.1.1, Fig. 4", "5.1.1"), ("eq. (15), sec. 4", "4"), ("eqs. (21)-(22)", "4"), ("eq. before (20)", "4"),
    ("eq. (25), sec. 5", "5"), ("abstract; sec. 2.1 and 5", "2.1"), ("secs. 5.1, 5.2", "5.1"),
    ("sec. 3.1, eqs. (10)-(11)", "3.1"), ("eq. (7)", "3"), ("nowhere", ""),
])
def test_paper_section_reads_where(where, section):
    assert claims.paper_section(where) == section


def test_report_groups_by_section_in_the_papers_order_and_names_the_evidence(results):
    ordered = list(results.values())
    groups = claims.by_section(ordered)
    keys = [k for k, _, _ in groups]
    assert keys == [k for k in claims.PAPER_SECTIONS if k in keys]
    assert sorted(r.id for _, _, rows in groups for r in rows) == sorted(results)
    text = claims.report_markdown(ordered)
    for _, title, rows in groups:
        assert title in text
        for r in rows:
            assert f"| `{r.id}` |" in text and r.evidence in claims.EVIDENCE


def test_report_text_is_grouped_by_section(capsys):
    from passive_last_joint.__main__ import main

    assert main(["report"]) == 0
    out = capsys.readouterr().out
    assert "== Section 4. Design of a linearizing dynamic feedback" in out
    assert out.count("[rests on: ") == len(claims.all_claims())
