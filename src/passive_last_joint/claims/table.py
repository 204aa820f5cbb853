"""The claims of a chapter as a Markdown table, the same way on every page."""

from __future__ import annotations

from .evaluation import evaluate

__all__ = ["cell", "markdown_table"]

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
