"""A local Sphinx extension that keeps the built book readable offline.

Jupyter Book 1 pages load MathJax from a CDN by default, and a page with a
matplotlib ``to_jshtml()`` animation loads a FontAwesome stylesheet from
another CDN. Without a network the math then shows as raw TeX. This extension

1. serves MathJax from the book's own static files: it copies the npm package
   ``mathjax`` (pinned in ``package.json`` / ``package-lock.json``, installed by
   ``npm ci``) into ``_build/html/_static/mathjax/`` and points ``mathjax_path``
   at it. It uses the SVG output (``tex-mml-svg.js``): its glyphs are inside the
   script, so no web font has to load, which some browsers refuse for pages
   opened from disk (``file://``);
2. removes the FontAwesome CDN stylesheet from notebook outputs (the theme
   ships its own icons, which draw the animation's buttons) and gives the
   animations' random element ids (``uuid4``) stable values, so that two builds
   of the book give the same pages;
3. lists each script once per page (sphinx-thebe adds its configuration twice,
   a JavaScript error in every page);
4. after the build, scans every HTML page (and the CSS in ``_static``) for
   assets loaded from the web (``<script src>``, stylesheet ``<link href>``,
   ``<img src>``, ``@import`` / ``url()`` ...) and emits a Sphinx warning for
   each: the ``-W`` build then fails. Plain hyperlinks (``<a href>``) to the web
   are fine.

Enabled from ``_config.yml``::

    sphinx:
      local_extensions:
        offline_assets: book/_ext
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

from docutils import nodes
from sphinx.errors import ExtensionError
from sphinx.util import logging

__version__ = "1.0"

logger = logging.getLogger(__name__)

#: Where MathJax goes inside the build's ``_static`` folder.
STATIC_DIR = "mathjax"
#: The combined MathJax component the pages load (TeX and MathML in, SVG out).
COMPONENT = "tex-mml-svg.js"
#: What of ``mathjax/es5`` is copied: the component, and the folders it loads
#: from on demand (TeX extensions such as ``cancel``, the menu, accessibility).
COPIED = (COMPONENT, "input", "output", "ui", "a11y", "sre", "adaptors")

# matplotlib's jshtml template starts with this stylesheet (FontAwesome 4.4).
_FONTAWESOME_LINK = re.compile(
    r"<link\b[^>]*\bhref\s*=\s*[\"']?(?:https?:)?//[^\"'>\s]*font-?awesome[^\"'>\s]*[\"']?[^>]*>\s*",
    re.IGNORECASE,
)
# ... and names every element of one animation by the same uuid4().hex.
_ANIMATION_ID = re.compile(r"_anim_img([0-9a-f]{32})\b")


# ------------------------------------------------------------------ MathJax


def _mathjax_package(app) -> Path:
    return Path(app.confdir, app.config.offline_mathjax_package).resolve()


def _pinned_version(app) -> str | None:
    manifest = Path(app.confdir, "package.json")
    if not manifest.is_file():
        return None
    return json.loads(manifest.read_text(encoding="utf-8")).get("dependencies", {}).get("mathjax")


def _check_mathjax(app, config) -> None:
    """config-inited: MathJax is installed, at the pinned version; use it."""
    package = _mathjax_package(app)
    meta = package / "package.json"
    if not (meta.is_file() and (package / "es5" / COMPONENT).is_file()):
        raise ExtensionError(
            f"offline_assets: MathJax is not installed at {package} "
            "(run `npm ci` at the repository root, or `make book`, which does it)"
        )
    installed = json.loads(meta.read_text(encoding="utf-8"))["version"]
    pinned = _pinned_version(app)
    if pinned is not None and installed != pinned:
        raise ExtensionError(
            f"offline_assets: node_modules holds mathjax {installed}, package.json pins {pinned} "
            "(run `npm ci`)"
        )
    # A relative mathjax_path is taken relative to _static by Sphinx.
    config.mathjax_path = f"{STATIC_DIR}/{COMPONENT}"


def _copy_mathjax(app, exception) -> None:
    """build-finished: copy MathJax into the build's static files."""
    if exception is not None or app.builder.format != "html":
        return
    es5 = _mathjax_package(app) / "es5"
    target = Path(app.outdir, "_static", STATIC_DIR)
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    for name in COPIED:
        source = es5 / name
        if source.is_dir():
            shutil.copytree(source, target / name)
        else:
            shutil.copy2(source, target / name)
    for name in ("LICENSE", "package.json"):
        shutil.copy2(es5.parent / name, target / name)


# ------------------------------------------------------------------ notebook outputs


def _clean_raw_html(app, doctree, docname) -> None:
    """doctree-resolved: drop the FontAwesome CDN link, make animation ids stable."""
    count = 0
    for node in list(doctree.findall(nodes.raw)):
        if "html" not in node.get("format", "").split():
            continue
        text = original = node.astext()
        text = _FONTAWESOME_LINK.sub("", text)
        for random_id in dict.fromkeys(_ANIMATION_ID.findall(text)):
            stable = hashlib.sha256(f"{docname}:{count}".encode()).hexdigest()[:32]
            text = text.replace(random_id, stable)
            count += 1
        if text != original:
            node.children = []
            node += nodes.Text(text)


# ------------------------------------------------------------------ page scripts


def _dedupe_assets(app, pagename, templatename, context, doctree) -> None:
    """html-page-context: each script and stylesheet once.

    sphinx-thebe (loaded by jupyter-book) adds its inline configuration script,
    ``const THEBE_JS_URL = ...``, twice to every page; the second copy throws
    "SyntaxError: Identifier 'THEBE_JS_URL' has already been declared" in the
    browser. The lists are the builder's own, restored before the next page.
    """
    for key in ("script_files", "css_files"):
        assets = context.get(key)
        if not isinstance(assets, list):
            continue
        seen, unique = set(), []
        for asset in assets:
            # An inline script is added with filename None or "": the same script.
            filename = getattr(asset, "filename", asset) or ""
            attributes = tuple(sorted(getattr(asset, "attributes", {}).items()))
            key_ = (str(filename), getattr(asset, "priority", None), attributes)
            if key_ not in seen:
                seen.add(key_)
                unique.append(asset)
        assets[:] = unique


# ------------------------------------------------------------------ external assets

_EXTERNAL = re.compile(r"^\s*(?:[a-z][a-z0-9+.-]*:)?//", re.IGNORECASE)
_CSS_URL = re.compile(
    r"@import\s+(?:url\(\s*)?[\"']?([^\"')\s;]+)|url\(\s*[\"']?([^\"')\s]+)", re.IGNORECASE
)
# <link rel=...> values that make the browser fetch the href.
_LOADING_RELS = {
    "stylesheet", "preload", "modulepreload", "prefetch", "prerender", "icon",
    "apple-touch-icon", "mask-icon", "manifest", "import",
}
# Elements and the attributes whose URL the browser loads.
_LOADED = {
    "script": ("src",),
    "img": ("src", "srcset"),
    "source": ("src", "srcset"),
    "iframe": ("src",),
    "frame": ("src",),
    "embed": ("src",),
    "object": ("data",),
    "video": ("src", "poster"),
    "audio": ("src",),
    "track": ("src",),
    "input": ("src",),
}


def _is_external(url: str) -> bool:
    return bool(_EXTERNAL.match(url)) and not url.strip().lower().startswith("file:")


def _external_css_urls(css: str) -> list[str]:
    return [a or b for a, b in _CSS_URL.findall(css) if _is_external(a or b)]


class _AssetScanner(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.found: list[tuple[int, str]] = []  # (line, description)
        self._in_style = False

    def _add(self, what: str) -> None:
        self.found.append((self.getpos()[0], what))

    def handle_starttag(self, tag, attrs):
        attrs = {k.lower(): (v or "") for k, v in attrs}
        if tag == "link":
            rels = set(attrs.get("rel", "").lower().split())
            if rels & _LOADING_RELS and _is_external(attrs.get("href", "")):
                self._add(f'<link rel="{attrs["rel"]}" href="{attrs["href"]}">')
        for attr in _LOADED.get(tag, ()):
            value = attrs.get(attr, "")
            urls = [part.split()[0] for part in value.split(",") if part.strip()] if attr == "srcset" else [value]
            for url in urls:
                if _is_external(url):
                    self._add(f'<{tag} {attr}="{url}">')
        for url in _external_css_urls(attrs.get("style", "")):
            self._add(f'style="... url({url}) ..." on <{tag}>')
        if tag == "style":
            self._in_style = True

    def handle_endtag(self, tag):
        if tag == "style":
            self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            for url in _external_css_urls(data):
                self._add(f"<style> ... {url} ...")


def external_assets(html: str) -> list[tuple[int, str]]:
    """The assets that ``html`` loads from the web, as (line, description)."""
    scanner = _AssetScanner()
    scanner.feed(html)
    scanner.close()
    return scanner.found


def _warn_external_assets(app, exception) -> None:
    """build-finished: one warning per asset loaded from the web."""
    if exception is not None or app.builder.format != "html":
        return
    outdir = Path(app.outdir)
    # The pages of this build only: _build/html keeps the pages of earlier
    # builds too (a page since removed from _toc.yml stays there).
    pages = {Path(app.builder.get_outfilename(d)) for d in app.env.all_docs}
    pages |= {outdir / f"{name}.html" for name in ("index", "search", "genindex", "py-modindex")}
    n = 0
    for page in sorted(p for p in pages if p.is_file()):
        rel = page.relative_to(outdir)
        for line, what in external_assets(page.read_text(encoding="utf-8", errors="replace")):
            n += 1
            logger.warning(
                "page loads an asset from the web: %s (the book must read offline)",
                what, location=f"{rel}:{line}", type="offline_assets", subtype="external",
            )
    for css in sorted(Path(outdir, "_static").rglob("*.css")):
        if STATIC_DIR in css.relative_to(outdir).parts[1:2]:
            continue
        for url in _external_css_urls(css.read_text(encoding="utf-8", errors="replace")):
            n += 1
            logger.warning(
                "stylesheet loads an asset from the web: %s (the book must read offline)",
                url, location=str(css.relative_to(outdir)), type="offline_assets", subtype="external",
            )
    if not n:
        logger.info("offline_assets: no page loads anything from the web")


def setup(app):
    app.add_config_value("offline_mathjax_package", "node_modules/mathjax", "env")
    app.setup_extension("sphinx.ext.mathjax")
    # After jupyter-book's and myst's own config-inited handlers.
    app.connect("config-inited", _check_mathjax, priority=900)
    app.connect("doctree-resolved", _clean_raw_html)
    # After sphinx.ext.mathjax and the other extensions have added their scripts.
    app.connect("html-page-context", _dedupe_assets, priority=900)
    # Copy first, then scan (the scan skips _static/mathjax).
    app.connect("build-finished", _copy_mathjax, priority=400)
    app.connect("build-finished", _warn_external_assets, priority=600)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}
