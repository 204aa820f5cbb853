"""No MyST markup left on a page: roles and directives that did not render.

A typo such as ``{glue:text}`key:.2f}`` (a brace for a backtick) is not an error for MyST: the
role text goes to the page as it is.  After the build, this extension reads the visible text of
every page (not code, scripts or styles) and warns, so that a ``-W`` build fails, on any
``{glue...}``, ``{doc}``, ``{cite...}``, ``{math}``, ``{numref}``, ``{ref}``, ``{eq}`` or
``{download}`` role, any ```` ```{directive} ```` fence and any ``:::`` colon fence.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

from sphinx.util import logging

__version__ = "1.0"

logger = logging.getLogger(__name__)

#: Markup that never belongs in a page's visible text.
UNRENDERED = re.compile(
    r"\{(?:glue(?::[a-z]+)?|doc|cite(?::[a-z]+)?|math|numref|ref|eq|download|term)\}"
    r"|`{3}\{[a-z-]+\}"
    r"|(?<![:\w]):::(?![:\w])"
)

#: Elements whose content is not prose: code, scripts, styles, MathJax's own markup.
_SKIP = {"script", "style", "pre", "code", "kbd", "samp", "textarea", "math"}


class _VisibleText(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.depth = 0
        self.chunks = []  # (line, text)

    def handle_starttag(self, tag, attrs):
        if tag in _SKIP:
            self.depth += 1

    def handle_endtag(self, tag):
        if tag in _SKIP and self.depth:
            self.depth -= 1

    def handle_data(self, data):
        if not self.depth and data.strip():
            self.chunks.append((self.getpos()[0], data))


def unrendered_markup(html: str) -> list[tuple[int, str]]:
    """``(line, text)`` of every piece of unrendered MyST markup in a page's visible text."""
    parser = _VisibleText()
    parser.feed(html)
    parser.close()
    out = []
    for line, text in parser.chunks:
        for m in UNRENDERED.finditer(text):
            start = max(m.start() - 20, 0)
            out.append((line, text[start:m.end() + 30].strip()))
    return out


def _warn_unrendered(app, exception) -> None:
    """build-finished: one warning per piece of markup left on a page of this build."""
    if exception is not None or app.builder.format != "html":
        return
    outdir = Path(app.outdir)
    for docname in sorted(app.env.all_docs):
        page = Path(app.builder.get_outfilename(docname))
        if not page.is_file():
            continue
        for line, snippet in unrendered_markup(page.read_text(encoding="utf-8", errors="replace")):
            logger.warning("unrendered MyST markup on the page: %r", snippet,
                           location=f"{page.relative_to(outdir)}:{line}", type="rendered_text")


def setup(app):
    app.connect("build-finished", _warn_unrendered, priority=700)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}
