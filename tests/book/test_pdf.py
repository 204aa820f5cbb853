"""The PDF of the book (``make pdf``): every page of the table of contents, every figure with the
number the HTML gives it, math typeset, no unresolved reference, every font embedded.

Read with poppler's ``pdftotext``, ``pdfimages`` and ``pdffonts`` (``tools/setup-system.sh tex``)
and held against the HTML build of the same sources (``_build/html``).  Marked ``pdf``: ``make
test`` deselects them in the unit stage and runs them after ``make pdf`` (``test-pdf``); without
the PDF they skip, except under CI (``CI=true``) or ``make test`` (``PDF_TESTS_REQUIRED=1``),
where they fail.
"""

from __future__ import annotations

import html
import os
import re
import shutil
import subprocess
from functools import lru_cache
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.pdf

ROOT = Path(__file__).resolve().parents[2]
HTML = ROOT / "_build" / "html"
PDF = HTML / "book.pdf"              # where `make pdf` puts it and the introduction links it

CAPTION = re.compile(r'<span class="caption-number">Fig\.\s*([\d.]+)\s*</span>\s*'
                     r'<span class="caption-text">(.*?)</span>', re.S)


def _required():
    return os.environ.get("CI") == "true" or os.environ.get("PDF_TESTS_REQUIRED") == "1"


@pytest.fixture(scope="module", autouse=True)
def _pdf_and_tools():
    missing = [t for t in ("pdftotext", "pdfimages", "pdffonts") if shutil.which(t) is None]
    reason = (f"{', '.join(missing)} not found (tools/setup-system.sh tex)" if missing
              else None if PDF.is_file() and (HTML / "index.html").is_file()
              else f"no PDF at {PDF} or no HTML build (run `make pdf`)")
    if reason:
        if _required():
            pytest.fail(reason + " (required under CI and `make test`)", pytrace=False)
        pytest.skip(reason)


def _run(*cmd):
    return subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=300).stdout


@lru_cache(maxsize=None)
def pdf_text():
    """The PDF's text, whitespace runs as single spaces (titles and captions break across lines)."""
    return re.sub(r"\s+", " ", _run("pdftotext", "-enc", "UTF-8", str(PDF), "-"))


def _pages():
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    return [toc["root"]] + [entry["file"] for entry in toc["chapters"]]


def _title(page):
    for line in (ROOT / f"{page}.md").read_text(encoding="utf-8").splitlines():
        if line.startswith("# "):
            return line[2:].strip()
    raise AssertionError(f"{page}.md has no title")


def html_figures():
    """``[(page, number, first words of the caption)]`` of every numbered figure of the HTML build.

    The words are the caption's first two outside math (the HTML keeps TeX, the PDF glyphs).
    """
    out = []
    for page in _pages():
        text = (HTML / f"{page}.html").read_text(encoding="utf-8")
        for number, caption in CAPTION.findall(text):
            plain = html.unescape(re.sub(r"<[^>]+>", " ", caption))
            plain = re.sub(r"\\\(.*?\\\)", " ", plain, flags=re.S)
            out.append((page, number.rstrip("."), " ".join(plain.split()[:2])))
    return out


def test_every_page_of_the_table_of_contents_is_in_the_pdf():
    text = pdf_text()
    # its title twice at least: in the table of contents and as the heading of its chapter
    missing = [_title(p) for p in _pages()[1:] if text.count(_title(p)) < 2]
    assert not missing, f"chapters not in the PDF: {missing}"
    for page in ("book/errata", "book/report"):
        assert page in _pages()


def test_every_figure_has_the_number_of_the_html():
    figures = html_figures()
    assert len(figures) > 20, figures              # the reader found the captions
    assert {"10", "4", "6.2"} <= {n for _, n, _ in figures}   # the paper's numbers and the book's own
    text = pdf_text()
    # a word broken at the end of a line: "trans- fer" (or "Rest-to- rest", hyphen kept)
    joined = (re.sub(r"(\w)- (\w)", r"\1\2", text), re.sub(r"(\w)- (\w)", r"\1-\2", text))
    # a caption is "Fig. N: words" (a reference in the prose has no colon)
    wrong = [(page, number, words) for page, number, words in figures
             if not any(re.search(rf"Fig\.\s*{re.escape(number)}:\s.{{0,60}}?{re.escape(words)}", t) for t in joined)]
    assert not wrong, f"figures whose caption in the PDF does not carry the HTML's number: {wrong[:10]}"


def test_no_unresolved_reference_and_the_math_is_typeset():
    text = pdf_text()
    assert "??" not in text, text[max(0, text.find("??") - 200):text.find("??") + 200]
    # the math is set in the math font of XeLaTeX (unicode-math: Latin Modern Math), and its
    # italic letters are the mathematical alphanumerics, not the TeX source
    fonts = _run("pdffonts", str(PDF))
    assert "LatinModernMath" in fonts, fonts
    assert "\U0001d70c" in text and "\U0001d703" in text        # math italic rho and theta


def test_at_least_one_image_per_figure_of_the_html():
    rows = _run("pdfimages", "-list", str(PDF)).splitlines()[2:]
    images = [r for r in rows if r.split()[2] == "image"]
    figures = sum(len(re.findall(r"<figure\b", (HTML / f"{p}.html").read_text(encoding="utf-8"))) for p in _pages())
    assert figures > 20
    assert len(images) >= figures, f"{len(images)} images in the PDF for {figures} figures in the HTML"


def test_every_font_is_embedded():
    rows = _run("pdffonts", str(PDF)).splitlines()[2:]
    # name, type, encoding (with spaces), then emb sub uni object generation
    parsed = [re.search(r"\s(yes|no)\s+(yes|no)\s+(yes|no)\s+\d+\s+\d+\s*$", row) for row in rows]
    assert len(rows) > 3 and all(parsed), rows
    not_embedded = [row for row, m in zip(rows, parsed) if m.group(1) != "yes"]
    assert not not_embedded, not_embedded
