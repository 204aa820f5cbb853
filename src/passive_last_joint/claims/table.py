"""The claims of a chapter as a Markdown table, the same way on every page; the report grouped by section."""

from __future__ import annotations

from .evaluation import evaluate
from .registry import PAPER_SECTIONS, paper_section

__all__ = ["cell", "markdown_table", "by_section", "report_markdown"]

#: Column headers of the default table.
HEADER = ("Claim", "Where", "Measured", "Verdict")


def cell(text):
    """``text`` safe inside a Markdown table cell (pipes escaped, no line breaks)."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown_table(ids):
    """The claims ``ids`` (in registry order) as a Markdown table: claim, where, measured, verdict.

    Parameters
    ----------
    ids : sequence of str

    Returns
    -------
    str
    """
    rows = [f"| {cell(r.claim)} | {cell(r.where)} | {cell(r.measured)} | {r.verdict} |" for r in evaluate(tuple(ids))]
    return "\n".join(["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER), *rows])


def by_section(results):
    """Results grouped by the paper's section (:func:`registry.paper_section` of ``where``), in the paper's order.

    Parameters
    ----------
    results : sequence of ClaimResult

    Returns
    -------
    list of (section, title, list of ClaimResult)
        Sections in the order of :data:`registry.PAPER_SECTIONS` (claims with none last, titled
        "Elsewhere"), claims in registry order within each.
    """
    groups = {}
    for r in results:
        groups.setdefault(paper_section(r.where), []).append(r)
    order = [*PAPER_SECTIONS, ""]
    return [(key, PAPER_SECTIONS.get(key, "Elsewhere"), groups[key]) for key in order if key in groups]


def report_markdown(results):
    """The report: one table per section of the paper, each claim with what its verdict rests on.

    Parameters
    ----------
    results : sequence of ClaimResult

    Returns
    -------
    str
        Markdown: per section a bold title and a table of verdict, id, claim (with its Errata
        entry), where, evidence, measured.
    """
    parts = []
    for _, title, rows in by_section(results):
        lines = [f"**Section {title}**" if title[0].isdigit() else f"**{title}**", "",
                 "| verdict | id | claim | where | rests on | measured |", "|---|---|---|---|---|---|"]
        for r in rows:
            errata = f" (Errata: *{r.errata}*)" if r.errata else ""
            lines.append(f"| {r.verdict} | `{r.id}` | {cell(r.claim)}{errata} | {cell(r.where)} | "
                         f"{r.evidence or 'not stated'} | {cell(r.measured)} |")
        parts.append("\n".join(lines))
    return "\n\n".join(parts)
