"""The built book, read in a real browser with no network.

Headless Chromium (Debian's ``chromium``) opens every page of ``_build/html``
from disk (``file://``) with name resolution switched off, so that any request
to the web fails, and each page is checked as a reader would see it:

* it requests nothing but local files (every request is recorded);
* its math is typeset by MathJax, without TeX errors, and no raw TeX
  (``$$``, ``\\begin{``, ``\\(`` ...) is left in the visible text;
* every image loads (``naturalWidth`` > 0) from an existing, non-empty file;
* no traceback, error output or JavaScript error;
* the sidebar links to every page of ``_toc.yml``, and every internal link
  (with its ``#anchor``) resolves to an existing file;
* no MyST role or directive is left unrendered in the visible text;
* a figure that reproduces the paper's Fig. N (class ``paper-fig-N``) is captioned
  "Fig. N", every other figure of chapter C "Fig. C.k";
* the search page finds a word of the book.

A screenshot of each page goes to ``_build/screenshots/`` for review.

The tests need the built book (``make book``) and are marked ``browser``:
``make test`` deselects them in the unit stage (``-m "not browser"``) and runs
them after the book build (``-m browser``). Where Chromium or the build is
missing they are skipped, except under CI (``CI=true``) or ``make test``
(``BROWSER_TESTS_REQUIRED=1``), where they fail: a skipped browser test must
never hide a missing install.

Chromium is driven through the DevTools protocol over a pipe
(``--remote-debugging-pipe``: JSON messages ending in NUL on fds 3 and 4), so
no package beyond the standard library is needed.
"""

from __future__ import annotations

import base64
import json
import os
import re
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
import yaml

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book" / "_ext"))
from rendered_text import UNRENDERED  # noqa: E402  (the pattern of the build's own check)
HTML = Path(os.environ.get("BOOK_HTML", ROOT / "_build" / "html")).resolve()
SCREENSHOTS = Path(os.environ.get("BOOK_SCREENSHOTS", ROOT / "_build" / "screenshots")).resolve()
SEARCH_WORD = "percussion"  # "centre of percussion": in the introduction and the chapters
WINDOW = (1280, 2000)
PAGE_TIMEOUT = 60.0  # seconds for one page to load and settle

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",  # as root in CI
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-dev-shm-usage",
    "--mute-audio",
    # No name resolves: a page that needs the network fails, and Chromium's
    # own calls home stay on this machine.
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--remote-debugging-pipe",
]

# pydata-sphinx-theme logs this console.error on every first visit (no mode
# stored in localStorage yet); it is harmless.
BENIGN_CONSOLE_ERRORS = (re.compile(r"^Got invalid theme mode: .*Resetting to auto\.$"),)


def _required() -> bool:
    return (
        os.environ.get("CI", "").lower() in ("1", "true", "yes")
        or os.environ.get("BROWSER_TESTS_REQUIRED") == "1"
    )


def _unavailable(reason: str):
    if _required():
        pytest.fail(reason + " (required under CI and `make test`)", pytrace=False)
    pytest.skip(reason)


def _chromium() -> str | None:
    explicit = os.environ.get("CHROMIUM")
    if explicit:
        return explicit if os.access(explicit, os.X_OK) else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


def _toc_docnames() -> list[str]:
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text(encoding="utf-8"))
    names: list[str] = []

    def walk(node):
        if isinstance(node, dict):
            for key, value in node.items():
                if key in ("root", "file"):
                    names.append(re.sub(r"\.(md|ipynb)$", "", value))
                else:
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(toc)
    return names


DOCNAMES = _toc_docnames()


# ---------------------------------------------------------------- DevTools protocol over a pipe


class Chromium:
    """A headless Chromium driven through ``--remote-debugging-pipe``."""

    def __init__(self, executable: str):
        self._profile = tempfile.TemporaryDirectory(prefix="chromium-profile-")
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()

        def child_fds():  # Chromium reads commands on fd 3 and writes on fd 4
            a, b = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self._stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [executable, *CHROMIUM_FLAGS, f"--user-data-dir={self._profile.name}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._stderr,
            preexec_fn=child_fds,
            close_fds=False,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self._w, self._r = to_child_w, from_child_r
        self._buffer = b""
        self._id = 0
        self.events: list[dict] = []

    def stderr_tail(self) -> str:
        self._stderr.seek(0)
        return self._stderr.read().decode(errors="replace")[-2000:]

    def _receive(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no answer from Chromium")
            ready, _, _ = select.select([self._r], [], [], left)
            if ready:
                chunk = os.read(self._r, 1 << 20)
                if not chunk:
                    raise RuntimeError("Chromium closed its pipe:\n" + self.stderr_tail())
                self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 30.0) -> dict:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._w, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            answer = self._receive(deadline)
            if answer.get("id") == self._id:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer.get("result", {})
            self.events.append(answer)

    def wait_event(self, method: str, session: str, timeout: float, where=lambda params: True) -> dict:
        deadline = time.monotonic() + timeout
        seen = 0
        while True:
            for event in self.events[seen:]:
                if (event.get("method") == method and event.get("sessionId") == session
                        and where(event.get("params", {}))):
                    return event
            seen = len(self.events)
            self.events.append(self._receive(deadline))

    def close(self):
        try:
            self.send("Browser.close", timeout=5)
            self.proc.wait(timeout=10)
        except Exception:
            self.proc.kill()
            self.proc.wait(timeout=10)
        finally:
            os.close(self._w)
            os.close(self._r)
            self._stderr.close()
            self._profile.cleanup()


# What a page looks like once loaded: run in the page after the load event.
PROBE = r"""
(async () => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  // Scripts that draw after load (animations set their first frame in a
  // timeout, FontAwesome swaps <i> for <svg>): give them a moment, then wait
  // for the images.
  await sleep(300);
  for (let i = 0; i < 50 && ![...document.images].every(im => im.complete); i++) await sleep(100);

  const skip = "pre, code, script, style, textarea, mjx-container, .highlight, .cell_input";
  const texts = [];
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT, {
    acceptNode: n => (n.parentElement && n.parentElement.closest(skip))
      ? NodeFilter.FILTER_REJECT : NodeFilter.FILTER_ACCEPT });
  while (walker.nextNode()) texts.push(walker.currentNode.nodeValue);

  const texErrors = [];
  for (const c of document.querySelectorAll("mjx-container")) {
    const mml = c.querySelector("mjx-assistive-mml");
    const bad = c.querySelector("mjx-merror, [data-mml-node='merror'], [data-mjx-error]");
    if (bad) texErrors.push(bad.getAttribute("data-mjx-error") || bad.textContent);
    if (mml) {
      for (const e of mml.querySelectorAll("merror")) texErrors.push(e.getAttribute("data-mjx-error") || e.textContent);
      // MathJax's noundefined package shows an unknown macro as red text.
      for (const e of mml.querySelectorAll("mtext[mathcolor='red']"))
        if (e.textContent.startsWith("\\")) texErrors.push("undefined control sequence " + e.textContent);
    }
  }
  const math = [...document.querySelectorAll(".math")];
  return {
    url: location.href,
    title: document.title,
    mathjaxLoaded: !!(window.MathJax && MathJax.startup),
    mathElements: math.length,
    untypeset: math.filter(m => !m.querySelector("mjx-container")).map(m => m.textContent.slice(0, 120)),
    mjxContainers: document.querySelectorAll("mjx-container").length,
    texErrors: [...new Set(texErrors)],
    visibleText: texts.join(" "),
    bodyText: document.body.innerText,
    images: [...document.images].map(im => ({src: im.currentSrc || im.src, complete: im.complete,
      width: im.naturalWidth, height: im.naturalHeight, alt: im.alt})),
    stderr: [...document.querySelectorAll(".stderr, .output_stderr")].map(e => e.textContent),
    errorOutputs: [...document.querySelectorAll(".output.traceback, .output.error, .output_error")]
      .map(e => e.textContent.slice(0, 300)),
    leftoverFaIcons: document.querySelectorAll(".anim-buttons i.fa, .anim-buttons i.fas").length,
    sidebarLinks: [...document.querySelectorAll("#pst-primary-sidebar a[href]")].map(a => a.href),
    links: [...document.querySelectorAll("a[href]")].map(a => a.href),
    figures: [...document.querySelectorAll("figure[id]")].map(f => ({id: f.id, classes: [...f.classList],
      number: ((f.querySelector("figcaption .caption-number") || {}).textContent || "").trim()})),
  };
})()
"""


def _evaluate(browser: Chromium, session: str, expression: str, timeout: float = PAGE_TIMEOUT):
    result = browser.send(
        "Runtime.evaluate",
        {"expression": expression, "awaitPromise": True, "returnByValue": True},
        session=session, timeout=timeout,
    )
    if "exceptionDetails" in result:
        raise AssertionError(f"probe script failed: {result['exceptionDetails']}")
    return result["result"].get("value")


def visit(browser: Chromium, url: str, *, probe: str = PROBE, screenshot: Path | None = None) -> dict:
    """Open ``url`` in a new tab, wait for it to settle, return what ``probe`` reports
    plus every request, failed load, console error and exception of the page."""
    target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    first_event = len(browser.events)
    try:
        for domain in ("Page", "Runtime", "Network", "Log"):
            browser.send(f"{domain}.enable", session=session)
        browser.send("Emulation.setDeviceMetricsOverride",
                     {"width": WINDOW[0], "height": WINDOW[1], "deviceScaleFactor": 1, "mobile": False},
                     session=session)
        browser.send("Page.navigate", {"url": url}, session=session)
        browser.wait_event("Page.loadEventFired", session, PAGE_TIMEOUT)
        report = _evaluate(browser, session, probe)
        if screenshot is not None:
            shot = browser.send("Page.captureScreenshot", {"format": "png"}, session=session)
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            screenshot.write_bytes(base64.b64decode(shot["data"]))
    finally:
        browser.send("Target.closeTarget", {"targetId": target})
    requests, failed, console, exceptions = {}, [], [], []
    for event in browser.events[first_event:]:
        if event.get("sessionId") != session:
            continue
        method, params = event.get("method"), event.get("params", {})
        if method == "Network.requestWillBeSent":
            requests[params["requestId"]] = params["request"]["url"]
        elif method == "Network.loadingFailed":
            url = requests.get(params.get("requestId"), "?")
            failed.append(f"{url}: {params.get('errorText')} ({params.get('type')})")
        elif method == "Runtime.exceptionThrown":
            details = params["exceptionDetails"]
            exc = details.get("exception", {}).get("description") or details.get("text")
            exceptions.append(f"{exc} at {details.get('url')}:{details.get('lineNumber')}")
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in params.get("args", []))
            if not any(p.match(text) for p in BENIGN_CONSOLE_ERRORS):
                console.append(text)
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            console.append(f"{params['entry'].get('text')} {params['entry'].get('url', '')}".strip())
    report.update(requests=list(requests.values()), failed=failed, console=console, exceptions=exceptions)
    return report


# ---------------------------------------------------------------- fixtures


@pytest.fixture(scope="session")
def book() -> Path:
    if not (HTML / "index.html").is_file():
        _unavailable(f"no built book at {HTML} (run `make book` first)")
    missing = [d for d in DOCNAMES if not (HTML / f"{d}.html").is_file()]
    assert not missing, f"pages of _toc.yml missing from the build {HTML}: {missing}"
    return HTML


@pytest.fixture(scope="session")
def browser():
    exe = _chromium()
    if exe is None:
        _unavailable("Chromium not found (`apt-get install chromium`; or set CHROMIUM)")
    chromium = Chromium(exe)
    try:
        chromium.send("Browser.getVersion", timeout=60)
    except Exception as err:
        chromium.close()
        pytest.fail(f"Chromium ({exe}) did not start: {err}", pytrace=False)
    yield chromium
    chromium.close()


@pytest.fixture(scope="session")
def pages(book, browser):
    """Each page of _toc.yml, visited once (lazily) and cached for all the checks."""
    cache: dict[str, dict] = {}
    for old in SCREENSHOTS.glob("*.png"):  # of pages since removed
        old.unlink()

    def get(docname: str) -> dict:
        if docname not in cache:
            path = book / f"{docname}.html"
            shot = SCREENSHOTS / (docname.replace("/", "_") + ".png")
            cache[docname] = visit(browser, path.as_uri(), screenshot=shot)
        return cache[docname]

    return get


def _local_path(url: str) -> Path | None:
    parts = urlsplit(url)
    if parts.scheme != "file":
        return None
    return Path(unquote(parts.path))


_IDS: dict[Path, set[str]] = {}


def _ids(path: Path) -> set[str]:
    if path not in _IDS:
        text = path.read_text(encoding="utf-8", errors="replace")
        _IDS[path] = set(re.findall(r"""\b(?:id|name)\s*=\s*["']([^"']+)["']""", text))
    return _IDS[path]


# ---------------------------------------------------------------- the checks, page by page

page_params = pytest.mark.parametrize("docname", DOCNAMES)


@page_params
def test_page_loads_nothing_from_the_web(pages, docname):
    page = pages(docname)
    outside = [u for u in page["requests"] if not u.startswith(("file:", "data:", "blob:", "about:"))]
    assert not outside, f"{docname}: requests to the web: {outside}"
    assert not page["failed"], f"{docname}: resources that failed to load: {page['failed']}"


@page_params
def test_math_is_typeset(pages, docname):
    page = pages(docname)
    problems = []
    if page["mathElements"]:
        if not page["mathjaxLoaded"]:
            problems.append("MathJax did not load")
        if page["untypeset"]:
            problems.append(f"math left untypeset: {page['untypeset'][:5]}")
    if page["texErrors"]:
        problems.append(f"TeX errors in the typeset math: {page['texErrors']}")
    raw = sorted({m.group(0) for m in re.finditer(
        r"\$\$|\\begin\{|\\end\{|\\\(|\\\)|\\\[|\\\]|\\[A-Za-z]{2,}|\$[^$\n]*[\\^_][^$\n]*\$",
        page["visibleText"])})
    if raw:
        problems.append(f"raw TeX in the visible text (not typeset): {raw[:10]}")
    assert not problems, f"{docname}: " + "; ".join(problems)


_MAGIC = (b"\x89PNG\r\n\x1a\n", b"\xff\xd8\xff", b"GIF8", b"<svg", b"<?xml")


@page_params
def test_images_load(pages, docname):
    page = pages(docname)
    for image in page["images"]:
        src = image["src"]
        label = f"{docname}: image {src[:100]!r}"
        assert src, f"{docname}: an <img> without src (alt={image['alt']!r})"
        assert not src.startswith(("http:", "https:")), f"{label} is on the web"
        path = _local_path(src)
        if path is not None:
            assert path.is_file(), f"{label}: no such file {path}"
            assert path.stat().st_size > 0, f"{label}: empty file"
            head = path.read_bytes()[:512].lstrip()
            assert head.startswith(_MAGIC), f"{label}: not a PNG, JPEG, GIF or SVG file"
        assert image["complete"] and image["width"] > 0, f"{label} did not load (naturalWidth 0)"
    assert page["leftoverFaIcons"] == 0, f"{docname}: animation buttons without icons"


@page_params
def test_no_error_output(pages, docname):
    page = pages(docname)
    text = page["bodyText"]
    for word in ("Traceback (most recent call last)", "Traceback", "NameError"):
        assert word not in text, f"{docname}: {word!r} on the page"
    bad = [s[:300] for s in page["stderr"] if "Error" in s or "Traceback" in s]
    assert not bad, f"{docname}: error output in a cell: {bad}"
    assert not page["errorOutputs"], f"{docname}: error outputs: {page['errorOutputs']}"
    assert not page["exceptions"], f"{docname}: JavaScript errors: {page['exceptions']}"
    assert not page["console"], f"{docname}: console errors: {page['console']}"


@page_params
def test_no_unrendered_markup(pages, docname):
    page = pages(docname)
    left = sorted({m.group(0) for m in UNRENDERED.finditer(page["visibleText"])})
    assert not left, f"{docname}: MyST markup shown as text: {left}"


@page_params
def test_figure_numbers(pages, docname):
    page = pages(docname)
    chapter = re.match(r"book/(\d+)_", docname)
    own = 0
    for fig in page["figures"]:
        paper = [int(c[len("paper-fig-"):]) for c in fig["classes"] if c.startswith("paper-fig-")]
        if paper:
            expected = f"Fig. {paper[0]}"
        else:
            own += 1
            expected = f"Fig. {int(chapter.group(1))}.{own}" if chapter else fig["number"]
        assert fig["number"] == expected, f"{docname}: figure {fig['id']} is captioned {fig['number']!r}"


@page_params
def test_navigation(book, pages, docname):
    page = pages(docname)
    linked = {p.resolve() for p in map(_local_path, page["sidebarLinks"]) if p is not None}
    expected = {(book / f"{d}.html").resolve() for d in DOCNAMES}
    missing = sorted(str(p.relative_to(book)) for p in expected - linked)
    assert not missing, f"{docname}: the sidebar does not link to {missing}"
    broken = []
    for url in page["links"]:
        path = _local_path(url)
        if path is None:
            continue  # a link to the web: fine (DOIs, project pages)
        if not path.exists():
            broken.append(url)
            continue
        fragment = unquote(urlsplit(url).fragment)
        if fragment and path.suffix == ".html" and fragment not in _ids(path):
            broken.append(url)
    assert not broken, f"{docname}: links to missing files or anchors: {sorted(set(broken))[:10]}"


# ---------------------------------------------------------------- whole-book checks


def test_index_redirects_to_the_first_page(book, browser):
    root = DOCNAMES[0]
    target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    try:
        browser.send("Page.enable", session=session)
        browser.send("Page.navigate", {"url": (book / "index.html").as_uri()}, session=session)
        try:  # index.html is a <meta http-equiv="refresh"> to the root page
            browser.wait_event("Page.frameNavigated", session, 20,
                               where=lambda p: p["frame"]["url"].endswith(f"/{root}.html"))
        except TimeoutError:
            pytest.fail(f"index.html did not lead to {root}.html", pytrace=False)
    finally:
        browser.send("Target.closeTarget", {"targetId": target})


SEARCH_PROBE = r"""
(async () => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  let summary = null;
  for (let i = 0; i < 200; i++) {
    summary = document.querySelector("#search-results .search-summary, #search-results p");
    if (summary && /found|did not match/i.test(summary.textContent)) break;
    await sleep(100);
  }
  return {
    url: location.href,
    summary: summary ? summary.textContent : null,
    results: [...document.querySelectorAll("#search-results ul.search li a")].map(a => a.href),
    indexLoaded: typeof Search !== "undefined" && !!Search._index,
  };
})()
"""


def test_search_finds_a_word_of_the_book(book, browser):
    assert (book / "searchindex.js").stat().st_size > 0, "searchindex.js is missing or empty"
    page = visit(browser, (book / "search.html").as_uri() + f"?q={SEARCH_WORD}", probe=SEARCH_PROBE)
    assert not page["exceptions"], f"search.html: JavaScript errors: {page['exceptions']}"
    assert page["indexLoaded"], "search.html did not load searchindex.js"
    assert page["summary"] and "found" in page["summary"].lower(), f"no search result: {page['summary']!r}"
    assert page["results"], f"search for {SEARCH_WORD!r} found no page: {page['summary']!r}"
    for url in page["results"]:
        path = _local_path(url)
        assert path is not None and path.is_file(), f"a search result links to a missing page: {url}"


# ---------------------------------------------------------------- notebooks to download

CHAPTERS = [d for d in DOCNAMES if re.fullmatch(r"book/\d\d_\w+", d)]
NOTEBOOK_LINK_PROBE = """
(() => [...document.querySelectorAll("a.notebook-download-link")].map(a => a.href))()
"""


def _follow_notebook_link(browser: Chromium, url: str, folder: Path, timeout: float = PAGE_TIMEOUT) -> Path:
    """Open ``url``, click its notebook link as a reader would, return the notebook it gives.

    Served over http the link downloads (its ``download`` attribute): Chromium saves the file
    into ``folder``. Opened from disk (``file://``) Chromium ignores the attribute and shows the
    file in the tab: its text is what a reader saves, written to ``folder`` here.
    """
    browser.send("Browser.setDownloadBehavior",
                 {"behavior": "allow", "downloadPath": str(folder), "eventsEnabled": True})
    target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    try:
        browser.send("Page.enable", session=session)
        browser.send("Page.navigate", {"url": url}, session=session)
        browser.wait_event("Page.loadEventFired", session, timeout)
        first = len(browser.events)
        href = _evaluate(browser, session, """(() => { const a = document.querySelector("a.notebook-download-link");
            a.click(); return a.href; })()""")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            events = browser.events[first:]
            done = [e["params"] for e in events if e.get("method") == "Browser.downloadProgress"
                    and e["params"].get("state") in ("completed", "canceled")]
            if done:
                assert done[0]["state"] == "completed", done[0]
                begun = [e["params"] for e in events if e.get("method") == "Browser.downloadWillBegin"]
                return folder / begun[0]["suggestedFilename"]
            mine = [e.get("method") for e in events if e.get("sessionId") == session and (
                e.get("method") == "Page.loadEventFired" or e.get("method") == "Page.frameNavigated"
                and e["params"]["frame"]["url"] == href)]
            if "Page.frameNavigated" in mine and "Page.loadEventFired" in mine[mine.index("Page.frameNavigated"):]:
                saved = folder / unquote(urlsplit(href).path).rsplit("/", 1)[-1]
                saved.write_text(_evaluate(browser, session, "document.body.innerText"), encoding="utf-8")
                return saved
            try:   # browser-level events carry no session: read them here
                browser.events.append(browser._receive(min(deadline, time.monotonic() + 1.0)))
            except TimeoutError:
                pass
        raise AssertionError(f"clicking the notebook link of {url} gave nothing")
    finally:
        browser.send("Target.closeTarget", {"targetId": target})


def _check_notebook(path: Path):
    import nbformat

    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(not c.outputs and c.execution_count is None for c in code), f"{path.name} has outputs"
    assert "pip" in code[0].source and ".whl" in code[0].source, "the first code cell does not install the library"
    wheel = re.search(r"(passive_last_joint-\S+\.whl)", code[0].source).group(1)
    return nb, wheel


@pytest.mark.parametrize("docname", CHAPTERS)
def test_chapter_offers_its_notebook(pages, book, docname):
    links = pages(docname)["links"]
    notebooks = [u for u in links if u.endswith(".ipynb")]
    assert notebooks, f"{docname}: no link to a notebook"
    path = _local_path(notebooks[0])
    assert path is not None and path.is_file(), f"{docname}: the notebook link {notebooks[0]} is broken"
    assert path.stem == docname.split("/")[-1]
    _, wheel = _check_notebook(path)
    assert (path.parent / wheel).is_file() and (path.parent / "requirements.txt").is_file()


def test_clicking_the_notebook_link_gives_a_valid_notebook(book, browser, tmp_path):
    docname = CHAPTERS[0]
    saved = _follow_notebook_link(browser, (book / f"{docname}.html").as_uri(), tmp_path)
    assert saved.is_file() and saved.name == docname.split("/")[-1] + ".ipynb", saved
    _check_notebook(saved)
