"""book/_ext/figure_numbers.py: the paper's figures keep the paper's numbers, the book's own are C.k.

The end-to-end check is the -W build (a caption that cites the paper's figure without the class
fails it) and tests/book/test_browser.py, which reads the numbers on the built pages; these are
the extension's rules.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest
from docutils import nodes

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book" / "_ext"))

import figure_numbers as fn  # noqa: E402


def _figure(ids, classes=(), caption=""):
    fig = nodes.figure(ids=[ids], classes=list(classes))
    fig += nodes.caption(text=caption)
    return fig


def test_paper_number_comes_from_the_class():
    assert fn.paper_number(_figure("a", ["align-default", "paper-fig-10"])) == 10
    assert fn.paper_number(_figure("a", ["align-default"])) is None
    with pytest.raises(ValueError, match="several"):
        fn.paper_number(_figure("a", ["paper-fig-9", "paper-fig-10"]))


def test_caption_numbers_read_the_paper_citation_only():
    assert fn.caption_numbers(_figure("a", caption="Torques (the paper's Fig. 10): tau1 solid")) == [10]
    assert fn.caption_numbers(_figure("a", caption="right, after the paper's Fig. 8, left Fig. 4")) == [8]
    assert fn.caption_numbers(_figure("a", caption="their difference from the torques of Fig. 6")) == []
    # docutils' smart quotes turn the apostrophe of the source into U+2019 in the doctree.
    assert fn.caption_numbers(_figure("a", caption="Torques (the paper\u2019s Fig. 12)")) == [12]


@pytest.mark.parametrize("docname, chapter", [("book/06_inverted", 6), ("book/11_other_robots", 11),
                                              ("book/09b_minimum_time", "9b"),
                                              ("book/errata", None), ("book/intro", None)])
def test_chapter_number_from_the_file_name(docname, chapter):
    assert fn.chapter_number(docname) == chapter


def test_renumber_gives_paper_numbers_and_chapter_numbers():
    sphinx = {
        "book/06_inverted": {"figure": {"theta-rho": (18,), "fig9": (19,), "fig10": (20,), "open": (21,)},
                             "table": {"t": (3,)}},
        "book/07_swing_up": {"figure": {"single": (22,), "fig13": (23,)}},
        "book/intro": {"figure": {"x": (1,)}},
    }
    paper = {"book/06_inverted": {"fig9": 9, "fig10": 10}, "book/07_swing_up": {"fig13": 13}}
    out = fn.renumber(sphinx, paper, fn.chapter_number)
    assert out["book/06_inverted"]["figure"] == {"theta-rho": (6, 1), "fig9": (9,), "fig10": (10,), "open": (6, 2)}
    assert out["book/06_inverted"]["table"] == {"t": (3,)}
    assert out["book/07_swing_up"]["figure"] == {"single": (7, 1), "fig13": (13,)}
    assert out["book/intro"]["figure"] == {"x": (1,)}
    assert sphinx["book/06_inverted"]["figure"]["fig9"] == (19,), "the input is not modified"


def test_every_figure_that_cites_the_paper_in_the_sources_has_its_class():
    """In the chapters' sources: a caption citing "the paper's Fig. N" sits under ':figclass: paper-fig-N'."""
    found = {}
    for md in sorted((ROOT / "book").glob("*.md")):
        for block in re.findall(r"```\{(?:glue:)?figure\}[^\n]*\n(.*?)```", md.read_text(), flags=re.S):
            cls = re.search(r":figclass:.*?paper-fig-(\d+)", block)
            cited = fn.CAPTION_CITES.search(block)
            assert bool(cls) == bool(cited), f"{md.name}: {block[:120]!r}"
            if cls:
                assert cls.group(1) == cited.group(1), f"{md.name}: {block[:120]!r}"
                found[int(cls.group(1))] = md.name
    # The paper's Figs. 1-2 are sketches of the robot; Figs. 3-15 are all reproduced, once each.
    assert sorted(found) == list(range(3, 16))


def test_latex_figures_are_found_on_their_page_and_numbered_as_in_the_html():
    """The LaTeX builder's assembled doctree: pages in start_of_file nodes without parent links."""
    from sphinx import addnodes

    tree = nodes.document(None, None)
    tree += _figure("top")
    for docname, fid in (("book/04_zero_gravity", "fig4"), ("book/06_inverted", "own")):
        sof = addnodes.start_of_file(docname=docname)
        section = nodes.section()
        section += _figure(fid)
        sof.children = [section]          # as sphinx.util.nodes.inline_all_toctrees sets them
        tree += sof
    found = [(page, f["ids"][0]) for page, f in fn.figures_by_page(tree, "book/intro")]
    assert found == [("book/intro", "top"), ("book/04_zero_gravity", "fig4"), ("book/06_inverted", "own")]
    assert fn.latex_number((10,)) == "10" and fn.latex_number((6, 2)) == "6.2"
