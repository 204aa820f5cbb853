"""The claims of a chapter as a Markdown table, the same way on every page; the report grouped by section."""

from __future__ import annotations

from .evaluation import evaluate
from .registry import CONSISTENCY, INDEPENDENT_EVIDENCE, NOT_REPRODUCED, PAPER_SECTIONS, PARTLY, REPRODUCED, paper_section

__all__ = ["cell", "markdown_table", "by_section", "report_markdown", "headline", "headline_text"]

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
            own = " (the project's own finding)" if r.source != "paper" else ""
            lines.append(f"| {r.verdict} | `{r.id}` | {cell(r.claim)}{errata}{own} | {cell(r.where)} | "
                         f"{r.evidence or 'not stated'} | {cell(r.measured)} |")
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


def headline(results):
    """The report's counts: the paper's statements and the project's own findings apart, and among the
    paper's reproduced statements, those with independent evidence apart from consistency checks.

    Parameters
    ----------
    results : sequence of ClaimResult

    Returns
    -------
    dict
        ``total``; ``paper``, ``own``: how many claims test a statement of the paper, and how many a
        finding of the project's own (:data:`registry.OWN_FINDINGS`); ``reproduced_independent``: the
        paper's statements reproduced on independent evidence, ``by_evidence`` its split by kind of
        :data:`registry.INDEPENDENT_EVIDENCE`; ``reproduced_consistency``: reproduced by a consistency
        check only; ``partly``, ``not_reproduced``: the paper's statements so judged;
        ``own_verdicts``: the own findings per verdict.
    """
    paper = [r for r in results if r.source == "paper"]
    own = [r for r in results if r.source != "paper"]
    re = [r for r in paper if r.verdict == REPRODUCED]
    return {
        "total": len(results), "paper": len(paper), "own": len(own),
        "reproduced_independent": sum(r.evidence != CONSISTENCY for r in re),
        "by_evidence": {e: sum(r.evidence == e for r in re) for e in INDEPENDENT_EVIDENCE},
        "reproduced_consistency": sum(r.evidence == CONSISTENCY for r in re),
        "partly": sum(r.verdict == PARTLY for r in paper),
        "not_reproduced": sum(r.verdict == NOT_REPRODUCED for r in paper),
        "own_verdicts": {v: sum(r.verdict == v for r in own) for v in (REPRODUCED, PARTLY, NOT_REPRODUCED)},
    }


def headline_text(results):
    """:func:`headline` in one paragraph (the Report page and ``python -m passive_last_joint report``)."""
    h = headline(results)
    kinds = ", ".join(f"{n} {e}" for e, n in h["by_evidence"].items())
    ov = h["own_verdicts"]
    return (f"{h['total']} claims: {h['paper']} test statements of the paper, {h['own']} are the project's own "
            f"findings. Of the paper's statements, {h['reproduced_independent']} are reproduced on independent "
            f"evidence ({kinds}), {h['reproduced_consistency']} hold by consistency only (the project agrees with "
            f"itself: not counted as reproductions), {h['partly']} are partly reproduced and "
            f"{h['not_reproduced']} not reproduced. Of the own findings, {ov[REPRODUCED]} hold, {ov[PARTLY]} "
            f"hold partly and {ov[NOT_REPRODUCED]} {'does' if ov[NOT_REPRODUCED] == 1 else 'do'} not.")
