"""``claims.markdown_table``: the one claims table of every chapter."""

from __future__ import annotations

import pytest

from passive_last_joint import claims


def test_cell_escapes_pipes_and_line_breaks():
    assert claims.cell("min |rho|\nat t") == r"min \|rho\| at t"


def test_table_has_a_header_and_one_row_per_claim_in_registry_order():
    ids = ("gains", "eq14")                      # asked out of order
    lines = claims.markdown_table(ids).splitlines()
    assert lines[0] == "| Claim | Where | Measured | Verdict |"
    assert lines[1] == "|---|---|---|---|"
    results = claims.evaluate(ids)
    assert [r.id for r in results] == ["eq14", "gains"]
    assert len(lines) == 2 + len(results)
    for line, r in zip(lines[2:], results):
        assert line.startswith(f"| {claims.cell(r.claim)} |") and line.endswith(f"| {r.verdict} |")
        assert line.count(" | ") == 3            # four cells: escaped pipes do not split one


def test_unknown_claim_id_is_refused():
    with pytest.raises(ValueError, match="unknown claim id"):
        claims.markdown_table(("no-such-claim",))


def test_own_findings_are_claims_of_the_registry():
    ids = {c.id for c in claims.all_claims()}
    assert claims.OWN_FINDINGS <= ids, sorted(claims.OWN_FINDINGS - ids)


def test_headline_counts_add_up_and_keep_consistency_apart():
    results = claims.evaluate()
    h = claims.headline(results)
    assert h["paper"] + h["own"] == h["total"] == len(results)
    assert sum(h["by_evidence"].values()) == h["reproduced_independent"]
    assert (h["reproduced_independent"] + h["reproduced_consistency"] + h["partly"] + h["not_reproduced"]
            == h["paper"])
    assert sum(h["own_verdicts"].values()) == h["own"]
    assert claims.CONSISTENCY not in h["by_evidence"]
    text = claims.headline_text(results)
    assert f"{h['reproduced_independent']} are reproduced on independent evidence" in text
    assert f"{h['reproduced_consistency']} hold by consistency only" in text
