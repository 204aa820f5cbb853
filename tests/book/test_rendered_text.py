"""book/_ext/rendered_text.py: MyST markup left on a page is found, prose and code are not flagged.

The end-to-end check is the -W build (a page with such text fails it) and the browser test,
which applies the same pattern to the text Chromium shows.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book" / "_ext"))

import rendered_text as rt  # noqa: E402


@pytest.mark.parametrize("html", [
    "<p>a point {glue:text}`ch4-icr-ratio:.2f} K from its CP</p>",
    "<p>see {doc}`errata` for the list</p>",
    "<p>as {cite:t}`deluca2002` shows</p>",
    "<p>{math}`x^2` inline</p>",
    "<p>{numref}`fig-ch4-link`</p>",
    "<p>```{figure} x.png</p>",
    "<p>::: note</p>",
    "<li>{glue}`key`</li>",
])
def test_unrendered_markup_is_found(html):
    assert len(rt.unrendered_markup(f"<html><body>{html}</body></html>")) == 1


@pytest.mark.parametrize("html", [
    "<p>the paper's Fig. 10, eq. (24), a set {x, y} and a ratio 3:2</p>",
    "<pre>{glue:text}`key` ::: in a code block</pre>",
    "<p>inline <code>{doc}`x`</code> code</p>",
    "<script>var s = '{cite}';</script><style>a::after{content:':::'}</style>",
    r"<p>\(\frac{a}{b} + \mathrm{d}\)</p>",
    "<p>a time like 12:30:00 and a C++ name std::vector</p>",
])
def test_prose_code_and_math_are_not_flagged(html):
    assert rt.unrendered_markup(f"<html><body>{html}</body></html>") == []


def test_the_line_is_reported():
    hits = rt.unrendered_markup("<html>\n<body>\n<p>ok</p>\n<p>bad {doc}`x`</p>\n</body></html>")
    assert [line for line, _ in hits] == [4]
