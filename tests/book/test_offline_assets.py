"""book/_ext/offline_assets.py: what counts as an asset loaded from the web.

The end-to-end check is the -W book build itself (a page with an external
script fails it) and tests/book/test_browser.py; these are the scanner's rules.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book" / "_ext"))

import offline_assets as oa  # noqa: E402


@pytest.mark.parametrize("html", [
    '<script src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js"></script>',
    '<script defer src="//cdn.example.org/x.js"></script>',
    '<link rel="stylesheet" href="https://maxcdn.bootstrapcdn.com/font-awesome/4.4.0/css/font-awesome.min.css">',
    '<link rel="preload" as="font" href="http://example.org/f.woff2">',
    '<img src="http://example.org/logo.png" alt="">',
    '<img srcset="a.png 1x, https://example.org/b.png 2x">',
    '<iframe src="https://www.youtube.com/embed/x"></iframe>',
    '<style>@import url("https://fonts.googleapis.com/css?family=Lato");</style>',
    '<style>@import "https://example.org/a.css";</style>',
    '<div style="background: url(https://example.org/bg.png)"></div>',
])
def test_external_assets_are_found(html):
    assert len(oa.external_assets(f"<html><body>{html}</body></html>")) == 1


@pytest.mark.parametrize("html", [
    '<a href="https://doi.org/10.1177/027836402320556368">doi</a>',
    '<link rel="canonical" href="https://example.org/book/">',
    '<script src="../_static/mathjax/tex-mml-svg.js"></script>',
    '<link rel="stylesheet" href="_static/styles/theme.css">',
    '<img src="../_images/fig.png"><img src="data:image/png;base64,iVBORw0KGgo=">',
    '<script>const THEBE_JS_URL = "https://unpkg.com/thebe@0.8.2/lib/index.js";</script>',
    '<p>see https://example.org and url(https://example.org) in prose</p>',
])
def test_local_assets_and_links_are_fine(html):
    assert oa.external_assets(f"<html><body>{html}</body></html>") == []


def test_the_fontawesome_link_of_matplotlib_animations_matches():
    from matplotlib._animation_data import JS_INCLUDE

    cleaned = oa._FONTAWESOME_LINK.sub("", JS_INCLUDE)
    assert "font-awesome" not in cleaned and oa.external_assets(cleaned) == []
    assert oa.external_assets(JS_INCLUDE), "the scanner must see the link itself"


def test_mathjax_is_pinned_and_the_component_is_in_the_package():
    pinned = json.loads((ROOT / "package.json").read_text())["dependencies"]["mathjax"]
    assert pinned == "3.2.2", "package.json must pin an exact MathJax version"
    lock = json.loads((ROOT / "package-lock.json").read_text())
    assert lock["packages"]["node_modules/mathjax"]["version"] == pinned
    package = ROOT / "node_modules" / "mathjax"
    if not package.is_dir():
        if os.environ.get("CI"):
            pytest.fail("node_modules/mathjax is not installed (npm ci)")
        pytest.skip("node_modules not installed (npm ci)")
    assert json.loads((package / "package.json").read_text())["version"] == pinned
    for name in oa.COPIED:
        assert (package / "es5" / name).exists(), name
