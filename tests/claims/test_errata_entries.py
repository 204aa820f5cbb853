"""Every claim that names an Errata entry finds it as a section title of book/errata.md (math markup aside)."""

from pathlib import Path

from passive_last_joint import claims

ERRATA = Path(__file__).resolve().parents[2] / "book" / "errata.md"


def test_errata_labels_are_section_titles():
    titles = [line[3:].replace("$", "").strip() for line in ERRATA.read_text().splitlines() if line.startswith("## ")]
    for c in claims.all_claims():
        if c.errata:
            assert any(t.startswith(c.errata) for t in titles), (c.id, c.errata)
