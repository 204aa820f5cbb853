"""Figure numbers a reader can hold against the paper.

Sphinx's ``numfig`` counts figures across the whole book, so the reproduction of the
paper's Fig. 10 would read "Fig. 20".  This extension renumbers them:

- a figure that reproduces a figure of the paper carries the class ``paper-fig-N``
  (``:figclass: paper-fig-10``) and is numbered ``N``, as in the paper;
- every other figure is the book's own and is numbered ``C.k``: its chapter ``C`` (from the
  page's file name, ``book/06_inverted.md`` is chapter 6) and its place ``k`` among the
  chapter's own figures, so that "Fig. 6.2" cannot be taken for a figure of the paper.

Cross-references (``{numref}``) read the same numbers, in the HTML and in the PDF (LaTeX counts
figures itself: before each numbered figure the LaTeX build sets ``\thefigure`` to the number the
HTML shows, so that its caption and every ``\ref`` to it read the same).  The build warns (and with ``-W``
fails) on a caption that says it is the paper's figure but has no ``paper-fig-N`` class,
on a class whose number disagrees with the caption, and on a paper figure reproduced twice.
"""

from __future__ import annotations

import re

from docutils import nodes
from sphinx import addnodes
from sphinx.util import logging

__version__ = "1.0"

logger = logging.getLogger(__name__)

PAPER_CLASS = re.compile(r"^paper-fig-(\d+)$")
#: How a caption names the paper's figure: "the paper's Fig. 10", "after the paper's Fig. 4".
CAPTION_CITES = re.compile(r"paper['\u2019]s Fig\.\s*(\d+)")
CHAPTER = re.compile(r"(?:^|/)(\d+)([a-z]?)_[^/]*$")
#: The paper has Figs. 1-15.
PAPER_FIGURES = range(1, 16)


def paper_number(figure) -> int | None:
    """The paper's number of a figure node (its ``paper-fig-N`` class), or None."""
    found = [int(m.group(1)) for c in figure.get("classes", []) if (m := PAPER_CLASS.match(c))]
    if len(found) > 1:
        raise ValueError(f"figure {figure.get('ids')} has several paper-fig classes: {found}")
    return found[0] if found else None


def caption_numbers(figure) -> list[int]:
    """The paper's figure numbers that a figure's caption says it reproduces."""
    text = " ".join(c.astext() for c in figure.findall(nodes.caption))
    return [int(n) for n in CAPTION_CITES.findall(text)]


def chapter_number(docname: str) -> int | str | None:
    """The chapter of a page from its file name: ``book/06_inverted`` -> 6; a chapter inserted after another
    keeps its letter, ``book/09b_minimum_time`` -> ``"9b"`` (its figures are 9b.1, 9b.2, ...)."""
    m = CHAPTER.search(docname)
    if not m:
        return None
    return f"{int(m.group(1))}{m.group(2)}" if m.group(2) else int(m.group(1))


def _collect(app, doctree) -> None:
    """doctree-read: check and record the paper numbers of this page's figures."""
    env, docname = app.env, app.env.docname
    found = {}
    for figure in doctree.findall(nodes.figure):
        if not figure.get("ids"):
            continue
        fid = figure["ids"][0]
        number, cited = paper_number(figure), caption_numbers(figure)
        if number is None and cited:
            logger.warning("figure %s: its caption cites the paper's Fig. %s but it has no "
                           "':figclass: paper-fig-%s'", fid, cited[0], cited[0], location=figure,
                           type="figure_numbers")
        if number is not None:
            if number not in PAPER_FIGURES:
                logger.warning("figure %s: the paper has no Fig. %d", fid, number, location=figure,
                               type="figure_numbers")
            if cited and cited[0] != number:
                logger.warning("figure %s: class paper-fig-%d but its caption cites the paper's Fig. %d",
                               fid, number, cited[0], location=figure, type="figure_numbers")
            found[fid] = number
    if not hasattr(env, "paper_figure_numbers"):
        env.paper_figure_numbers = {}
    env.paper_figure_numbers[docname] = found


def _purge(app, env, docname) -> None:
    getattr(env, "paper_figure_numbers", {}).pop(docname, None)


def _merge(app, env, docnames, other) -> None:
    if not hasattr(env, "paper_figure_numbers"):
        env.paper_figure_numbers = {}
    for docname in docnames:
        env.paper_figure_numbers[docname] = getattr(other, "paper_figure_numbers", {}).get(docname, {})


def renumber(fignumbers: dict, paper: dict, chapter_of) -> dict:
    """New figure numbers: the paper's for its figures, ``(chapter, k)`` for the book's own.

    Parameters
    ----------
    fignumbers : dict
        ``{docname: {figtype: {figure_id: number tuple}}}`` as Sphinx assigned them.
    paper : dict
        ``{docname: {figure_id: paper number}}``.
    chapter_of : callable (docname) -> int or None

    Returns
    -------
    dict
        The same structure, figures only renumbered; other types (tables, code) untouched.
    """
    out = {}
    for docname, bytype in fignumbers.items():
        out[docname] = dict(bytype)
        figures = bytype.get("figure")
        if not figures:
            continue
        own = [fid for fid, _ in sorted(figures.items(), key=lambda kv: kv[1]) if fid not in paper.get(docname, {})]
        chapter = chapter_of(docname)
        new = {}
        for fid in figures:
            if fid in paper.get(docname, {}):
                new[fid] = (paper[docname][fid],)
            elif chapter is not None:
                new[fid] = (chapter, own.index(fid) + 1)
            else:
                new[fid] = figures[fid]
        out[docname]["figure"] = new
    return out


def _renumber(app, env) -> list:
    """env-get-updated, after Sphinx has numbered the figures: the numbers of the module docstring."""
    paper = getattr(env, "paper_figure_numbers", {})
    seen = {}
    for docname, figs in sorted(paper.items()):
        for fid, n in figs.items():
            if n in seen:
                logger.warning("the paper's Fig. %d is reproduced twice: %s and %s", n, seen[n], fid,
                               location=docname, type="figure_numbers")
            seen[n] = fid
    env.sphinx_fignumbers = env.toc_fignumbers          # Sphinx's own, for the next build's comparison
    env.toc_fignumbers = renumber(env.toc_fignumbers, paper, chapter_number)
    return []


def _sphinx_numbers_back(app, env) -> list:
    """env-get-updated, before Sphinx numbers the figures: hand it its own numbers of the last build.

    Sphinx rewrites every page whose numbers differ from the last build's; compared with the
    renumbered ones, that is every page with a figure, at each incremental build.
    """
    if hasattr(env, "sphinx_fignumbers"):
        env.toc_fignumbers = env.sphinx_fignumbers
    return []


def figures_by_page(tree, docname):
    """``[(page, figure)]`` of the LaTeX builder's assembled doctree, in order.

    Each page sits in a ``start_of_file`` node (its children are set without parent links,
    so the page is found from the top down, not by walking up from the figure).
    """
    out = []

    def walk(node, page):
        if isinstance(node, addnodes.start_of_file):
            page = node["docname"]
        if isinstance(node, nodes.figure):
            out.append((page, node))
        for child in node.children if isinstance(node, nodes.Element) else ():
            walk(child, page)

    walk(tree, docname)
    return out


def latex_number(number) -> str:
    """``(6, 2)`` -> ``"6.2"``: a figure number as the HTML prints it."""
    return ".".join(str(n) for n in number)


def _number_latex_figures(app, doctree, docname) -> None:
    """doctree-resolved, LaTeX builders: each numbered figure carries its number of the HTML."""
    if app.builder.format != "latex":
        return
    numbers = getattr(app.env, "toc_fignumbers", {})
    for page, figure in figures_by_page(doctree, docname):
        if not figure.get("ids") or figure.parent is None:
            continue
        number = numbers.get(page, {}).get("figure", {}).get(figure["ids"][0])
        if number:
            command = r"\renewcommand{\thefigure}{%s}" % latex_number(number)
            figure.parent.insert(figure.parent.index(figure), nodes.raw("", command, format="latex"))


def setup(app):
    app.connect("doctree-resolved", _number_latex_figures)
    app.connect("doctree-read", _collect)
    app.connect("env-purge-doc", _purge)
    app.connect("env-merge-info", _merge)
    # After sphinx.environment.collectors.toctree (priority 500) has assigned the numbers.
    app.connect("env-get-updated", _renumber, priority=900)
    app.connect("env-get-updated", _sphinx_numbers_back, priority=100)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True,
            "env_version": 1}
