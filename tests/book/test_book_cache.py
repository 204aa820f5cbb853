"""tools/book_cache.py: a chapter is executed again only when what it depends on changed, and a page is never stale.

The first tests check the tool's pieces on the real chapters with made-up executions (nothing
executed).  The last one runs the project's own ``make book`` (the Makefile and the tool of this
repository, linked, not copied) on a scratch book of two chapters over a tiny package, and
edits the package, one chapter's code, one chapter's prose, and a chapter into a failing one.
"""

import importlib.util
import json
import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHAPTER = "environment"      # a small chapter; nothing here executes it


@pytest.fixture(scope="module")
def book_cache():
    spec = importlib.util.spec_from_file_location("book_cache", ROOT / "tools" / "book_cache.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _fake_execution(book_cache, out, cache):
    """Convert the chapters (none is cached), then give every code cell of one chapter a made-up output."""
    converted, fresh = book_cache.convert(ROOT, out, cache)
    assert f"{CHAPTER}.md" in converted and not fresh
    for p in (out / "book").glob("*.ipynb"):
        if p.stem != CHAPTER:
            p.unlink()
    twin = out / "book" / f"{CHAPTER}.ipynb"
    nb = json.loads(twin.read_text())
    for k, cell in enumerate(nb["cells"]):
        if cell["cell_type"] == "code":
            cell["outputs"] = [{"output_type": "stream", "name": "stdout", "text": ["from nbmake\n"]}]
            cell["execution_count"] = k
    twin.write_text(json.dumps(nb))
    return twin


def _matched(book_cache, cache):
    from jupyter_cache import get_cache

    return book_cache.is_cached(get_cache(str(cache)), ROOT / "book" / f"{CHAPTER}.md")


def test_an_execution_of_the_same_code_is_stored_and_then_not_converted_again(book_cache, tmp_path):
    cache = tmp_path / "cache"
    _fake_execution(book_cache, tmp_path / "nbmake", cache)
    cached, skipped = book_cache.prime(tmp_path / "nbmake", cache, ROOT / "book")
    assert cached == [f"{CHAPTER}.md"] and not skipped
    assert _matched(book_cache, cache)
    converted, fresh = book_cache.convert(ROOT, tmp_path / "again", cache)
    assert f"{CHAPTER}.md" in fresh and f"{CHAPTER}.md" not in converted


def test_the_config_reads_the_cache(book_cache, tmp_path):
    book_cache.write_config(ROOT / "_config.yml", tmp_path / "_config.test.yml", tmp_path / "cache")
    config = (tmp_path / "_config.test.yml").read_text()
    assert "execute_notebooks: cache" in config and str(tmp_path / "cache") in config
    assert str(ROOT / "book" / "_ext") in config             # local extension made absolute


def test_the_cache_folder_is_keyed_by_the_library(book_cache, tmp_path):
    (tmp_path / "src" / "lib").mkdir(parents=True)
    (tmp_path / "book").mkdir()
    (tmp_path / "src" / "lib" / "__init__.py").write_text("X = 1\n")
    before = book_cache.fingerprints(tmp_path)
    (tmp_path / "book" / "a.md").write_text("# A page\n")
    pages = book_cache.fingerprints(tmp_path)
    assert pages["execution"] == before["execution"] and pages["book"] != before["book"]
    (tmp_path / "src" / "lib" / "__init__.py").write_text("X = 2\n")
    assert book_cache.fingerprints(tmp_path)["execution"] != before["execution"]


def test_changed_code_is_not_stored(book_cache, tmp_path, capsys):
    cache = tmp_path / "cache"
    twin = _fake_execution(book_cache, tmp_path / "nbmake", cache)
    nb = json.loads(twin.read_text())
    code = next(c for c in nb["cells"] if c["cell_type"] == "code")
    code["source"] = ["print('another chapter')\n"]
    twin.write_text(json.dumps(nb))
    cached, skipped = book_cache.prime(tmp_path / "nbmake", cache, ROOT / "book")
    assert not cached and "code differs" in skipped[0]
    assert not _matched(book_cache, cache)


@pytest.mark.parametrize("how", ["error", "unfinished"])
def test_a_failed_execution_is_not_stored(book_cache, tmp_path, how):
    cache = tmp_path / "cache"
    twin = _fake_execution(book_cache, tmp_path / "nbmake", cache)
    nb = json.loads(twin.read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"][-1]
    if how == "error":
        code["outputs"] = [{"output_type": "error", "ename": "ValueError", "evalue": "boom", "traceback": []}]
    else:                                            # a timeout: the last cell never ran
        code["outputs"], code["execution_count"] = [], None
    twin.write_text(json.dumps(nb))
    cached, skipped = book_cache.prime(tmp_path / "nbmake", cache, ROOT / "book")
    assert not cached and "error or did not finish" in skipped[0]
    assert not _matched(book_cache, cache)


def test_an_execution_that_nbmake_failed_is_not_stored(book_cache, tmp_path):
    """A cell cut off by nbmake's timeout leaves every cell numbered and no error output: the
    execution looks whole, and only nbmake's junit report says that it failed."""
    cache = tmp_path / "cache"
    _fake_execution(book_cache, tmp_path / "nbmake", cache)
    junit = tmp_path / "notebooks.xml"
    junit.write_text(
        '<?xml version="1.0" encoding="utf-8"?><testsuites><testsuite name="pytest">'
        f'<testcase classname=".nbmake.book.{CHAPTER}.ipynb" name="{CHAPTER}.ipynb" time="900.1">'
        '<failure message="nbmake.pytest_items.NotebookFailedException">Cell execution timed out</failure>'
        '</testcase><testcase classname=".nbmake.book.01_model.ipynb" name="01_model.ipynb" time="9.0" />'
        '</testsuite></testsuites>')
    assert book_cache.failed_tests(junit) == {f"{CHAPTER}.ipynb"}
    cached, skipped = book_cache.prime(tmp_path / "nbmake", cache, ROOT / "book", junit=junit)
    assert not cached and "nbmake test failed" in skipped[0]
    assert not _matched(book_cache, cache)
    passed = tmp_path / "passed.xml"                 # the same run, passed: stored
    passed.write_text(junit.read_text().replace(
        '<failure message="nbmake.pytest_items.NotebookFailedException">Cell execution timed out</failure>', ""))
    assert book_cache.failed_tests(passed) == set() and book_cache.failed_tests(tmp_path / "none.xml") == set()
    cut = tmp_path / "cut.xml"                       # a report cut off by a killed run: nothing stored
    cut.write_text(junit.read_text()[:120])
    cached, skipped = book_cache.prime(tmp_path / "nbmake", tmp_path / "cache2", ROOT / "book", junit=cut)
    assert not cached and "nbmake test failed" in skipped[0]
    cached, skipped = book_cache.prime(tmp_path / "nbmake", cache, ROOT / "book", junit=passed)
    assert cached == [f"{CHAPTER}.md"] and _matched(book_cache, cache)


def test_one_unreadable_execution_does_not_stop_the_others(book_cache, tmp_path):
    cache = tmp_path / "cache"
    twin = _fake_execution(book_cache, tmp_path / "nbmake", cache)
    other = next(p for p in sorted((ROOT / "book").glob("*.md")) if p.stem != CHAPTER and p.stem[:2].isdigit())
    bad = twin.with_name(f"{other.stem}.ipynb")
    bad.write_bytes(twin.read_bytes()[: twin.stat().st_size // 2])      # cut off, as by a killed nbmake
    cached, skipped = book_cache.prime(tmp_path / "nbmake", cache, ROOT / "book")
    assert cached and _matched(book_cache, cache)                       # the good chapter is still stored
    assert any(f"{other.name} (its executed twin cannot be read" in s for s in skipped)


# ---------------------------------------------------------------- the real make book on a scratch book

CONFIG = """\
title: "A scratch book"
author: "tests/book/test_book_cache.py"
only_build_toc_files: true
exclude_patterns: [".*", "**/.*", "_build", ".venv", "node_modules", "src", "tools", "README.md"]
execute:
  execute_notebooks: force
  allow_errors: false
  raise_on_error: true
  timeout: 120
"""
TOC = "format: jb-book\nroot: book/intro\nchapters:\n  - file: book/one\n  - file: book/two\n"
HEAD = ("---\njupytext:\n  text_representation:\n    extension: .md\n    format_name: myst\n"
        "kernelspec:\n  display_name: Python 3\n  language: python\n  name: python3\n---\n\n")


def _chapter(name, prose, code):
    """A chapter that appends its name to $TINY_LOG each time it is executed, then runs ``code``."""
    return (HEAD + f"# Chapter {name}\n\n{prose}\n\n```{{code-cell}} ipython3\nimport os\n\nimport tinylib\n\n"
            f"with open(os.environ['TINY_LOG'], 'a') as f:\n    f.write('{name}\\n')\n{code}\n```\n")


@pytest.fixture
def scratch(tmp_path):
    """A two-chapter book over a package ``tinylib`` in src/, with this repository's Makefile, tools and set-up."""
    book = tmp_path / "book-root"
    (book / "book").mkdir(parents=True)
    (book / "src" / "tinylib").mkdir(parents=True)
    for name in ("Makefile", "tools", ".venv", "node_modules", "requirements.txt", "pyproject.toml",
                 "package.json", "package-lock.json"):
        if (ROOT / name).exists():
            (book / name).symlink_to(ROOT / name)
    # The set-up is this repository's: stamps newer than the pins, so that the scratch book's make
    # never runs `pip install -e .` (which would point the editable install at the scratch book).
    for stamp in SETUP_STAMPS.values():
        (book / stamp).touch()
    (book / "_config.yml").write_text(CONFIG)
    (book / "_toc.yml").write_text(TOC)
    (book / "src" / "tinylib" / "__init__.py").write_text('"""A tiny library."""\n\n\ndef value():\n    return 42\n')
    (book / "book" / "intro.md").write_text("# A scratch book\n\nTwo chapters.\n")
    (book / "book" / "one.md").write_text(_chapter("one", "The first chapter.", "print(f'one says {tinylib.value()}')"))
    (book / "book" / "two.md").write_text(_chapter("two", "The second chapter.", "print(f'two says {tinylib.value()}')"))
    return book


SETUP_STAMPS = {"STAMP": ".scratch-venv-stamp", "NPM_STAMP": ".scratch-npm-stamp"}


def _make_book(book, log):
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE") and k != "MFLAGS"}
    env.update(PYTHONPATH=str(book / "src"), TINY_LOG=str(log),
               PASSIVE_LAST_JOINT_CACHE=str(book / "_build" / "results-cache"))
    before = log.read_text().split() if log.exists() else []
    overrides = [f"{var}={stamp}" for var, stamp in SETUP_STAMPS.items()]
    r = subprocess.run(["make", "book", *overrides], cwd=book, env=env, capture_output=True, text=True, timeout=900)
    executed = (log.read_text().split() if log.exists() else [])[len(before):]
    return r, sorted(executed)


def _page(book, name):
    return re.sub(r"<[^>]+>", " ", (book / "_build" / "html" / "book" / f"{name}.html").read_text())


def test_make_book_executes_what_changed_and_no_page_is_stale(scratch, tmp_path):
    log = tmp_path / "executions.log"

    r, executed = _make_book(scratch, log)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    # each chapter once: under nbmake, and the build took its outputs from the cache
    assert executed == ["one", "two"], r.stdout[-3000:]
    assert "one says 42" in _page(scratch, "one") and "two says 42" in _page(scratch, "two")

    r, executed = _make_book(scratch, log)                     # nothing changed
    assert r.returncode == 0 and executed == [], r.stdout[-3000:] + r.stderr[-3000:]
    assert "nothing changed" in r.stderr

    lib = scratch / "src" / "tinylib" / "__init__.py"          # the library: every chapter again
    lib.write_text(lib.read_text().replace("return 42", "return 43"))
    r, executed = _make_book(scratch, log)
    assert r.returncode == 0 and executed == ["one", "two"], r.stdout[-3000:] + r.stderr[-3000:]
    assert "one says 43" in _page(scratch, "one") and "two says 43" in _page(scratch, "two")

    # one chapter's code: that chapter only; the other chapter's prose: no execution, the page new
    two, one = scratch / "book" / "two.md", scratch / "book" / "one.md"
    two.write_text(two.read_text().replace("two says", "two now says"))
    one.write_text(one.read_text().replace("The first chapter.", "The first chapter, edited."))
    r, executed = _make_book(scratch, log)
    assert r.returncode == 0 and executed == ["two"], r.stdout[-3000:] + r.stderr[-3000:]
    assert "two now says 43" in _page(scratch, "two") and "one says 43" in _page(scratch, "one")
    assert "The first chapter, edited." in _page(scratch, "one")

    two.write_text(two.read_text().replace("print(f'two now says", "raise ValueError('boom')\nprint(f'two"))
    r, _ = _make_book(scratch, log)                            # a failing chapter fails the build ...
    assert r.returncode != 0
    r, _ = _make_book(scratch, log)                            # ... and again: a failure is never fresh
    assert r.returncode != 0 and "nothing changed" not in r.stderr


def test_the_slowest_chapters_run_first_and_the_report_last(book_cache, tmp_path):
    (tmp_path / "book").mkdir()
    names = ["01_model", "09b_minimum_time", "10_robustness", "report", "environment"]
    for name in names:
        (tmp_path / "book" / f"{name}.ipynb").write_text("{}")
    first = [p.stem for p in book_cache.queue(tmp_path)]
    last = [p.stem for p in book_cache.queue(tmp_path, last=True)]
    # the quickest second: pytest-xdist's load scheduling keeps it queued behind the slowest, on one worker
    assert first == ["09b_minimum_time", "environment", "10_robustness", "01_model"]
    assert last == ["report"]                          # after every chapter, in a second run
    (tmp_path / "book" / "report.ipynb").unlink()      # fresh in the cache: not run at all
    assert book_cache.queue(tmp_path, last=True) == [] and len(book_cache.queue(tmp_path)) == 4
    # the names are chapters of the book (a renamed one would lose its place silently)
    real = {md.stem for md in book_cache.chapters(ROOT)}
    assert set(book_cache.SLOW_FIRST) | set(book_cache.LAST) | {book_cache.QUICKEST} <= real
