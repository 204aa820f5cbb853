"""Layer 6, the paper's claims as checked records: statement, location, measurement, verdict.

Each :class:`Claim` names a measurement (a function of the library or a study returning a
value) and a judge (a function of the value returning a verdict): ``[Re]`` reproduced,
``[~Re]`` partly reproduced, ``[¬Re]`` not reproduced (a wrong printed equation is ``[¬Re]``,
with its erratum).  One module per part of the paper holds its ``CLAIMS``;
:func:`evaluate` runs them (cached), the tests assert every verdict, the chapters glue the
numbers and show their tables (:func:`markdown_table`), the report tabulates them all, and
``python -m passive_last_joint report`` prints them.
"""

from .evaluation import SECTIONS, all_claims, evaluate, result
from .registry import (CONSISTENCY, EVIDENCE, INDEPENDENT_EVIDENCE, NOT_REPRODUCED, OWN_FINDINGS, PAPER_SECTIONS, PARTLY, REPRODUCED, Claim, ClaimResult, paper_section,
                       past, plus_small_term, scaled, symbolic_identity, within)
from .table import by_section, cell, headline, headline_text, markdown_table, report_markdown

__all__ = ["CONSISTENCY", "INDEPENDENT_EVIDENCE", "OWN_FINDINGS", "headline", "headline_text",
           "Claim", "ClaimResult", "EVIDENCE", "NOT_REPRODUCED", "PAPER_SECTIONS", "PARTLY", "REPRODUCED", "SECTIONS",
           "all_claims", "by_section", "cell", "evaluate", "markdown_table", "report_markdown", "paper_section", "past", "plus_small_term", "result",
           "scaled", "symbolic_identity", "within"]
