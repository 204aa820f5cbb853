"""tools/book_cache.py: the build reuses an nbmake execution only when it is of the same code and sources."""

import importlib.util
import json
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


def _fake_execution(book_cache, out):
    """Convert the chapters, then give every code cell of one chapter a made-up output."""
    book_cache.main(["convert", "--out", str(out)])
    twin = out / "book" / f"{CHAPTER}.ipynb"
    nb = json.loads(twin.read_text())
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            cell["outputs"] = [{"output_type": "stream", "name": "stdout", "text": ["from nbmake\n"]}]
    twin.write_text(json.dumps(nb))
    return twin


def _prime(book_cache, out, tmp_path):
    book_cache.main(["prime", "--executed", str(out), "--cache", str(tmp_path / "cache"),
                     "--config", str(tmp_path / "_config.test.yml")])
    from jupyter_cache import get_cache

    nb = book_cache._myst_notebook(ROOT / "book" / f"{CHAPTER}.md")
    return get_cache(str(tmp_path / "cache")).match_cache_notebook(nb) if (tmp_path / "cache").exists() else None


def _only_this_chapter(out):
    for p in (out / "book").glob("*.ipynb"):
        if p.stem != CHAPTER:
            p.unlink()


def test_same_code_and_sources_are_reused(book_cache, tmp_path):
    out = tmp_path / "nbmake"
    _fake_execution(book_cache, out)
    _only_this_chapter(out)
    record = _prime(book_cache, out, tmp_path)
    assert record is not None
    config = (tmp_path / "_config.test.yml").read_text()
    assert "execute_notebooks: cache" in config and str(tmp_path / "cache") in config
    assert str(ROOT / "book" / "_ext") in config             # local extension made absolute


def test_changed_code_is_executed_by_the_build(book_cache, tmp_path, capsys):
    out = tmp_path / "nbmake"
    twin = _fake_execution(book_cache, out)
    _only_this_chapter(out)
    nb = json.loads(twin.read_text())
    code = next(c for c in nb["cells"] if c["cell_type"] == "code")
    code["source"] = ["print('another chapter')\n"]
    twin.write_text(json.dumps(nb))
    assert _prime(book_cache, out, tmp_path) is None
    assert "code differs" in capsys.readouterr().out


def test_changed_sources_are_executed_by_the_build(book_cache, tmp_path, capsys):
    out = tmp_path / "nbmake"
    _fake_execution(book_cache, out)
    _only_this_chapter(out)
    (out / "SOURCES").write_text("0" * 64 + "\n")              # as if src/ changed after nbmake ran
    assert _prime(book_cache, out, tmp_path) is None
    assert "sources changed" in capsys.readouterr().out


def test_an_execution_with_an_error_is_not_reused(book_cache, tmp_path, capsys):
    out = tmp_path / "nbmake"
    twin = _fake_execution(book_cache, out)
    _only_this_chapter(out)
    nb = json.loads(twin.read_text())
    code = next(c for c in nb["cells"] if c["cell_type"] == "code")
    code["outputs"] = [{"output_type": "error", "ename": "ValueError", "evalue": "boom", "traceback": []}]
    twin.write_text(json.dumps(nb))
    assert _prime(book_cache, out, tmp_path) is None
    assert "error" in capsys.readouterr().out


def test_one_unreadable_execution_does_not_stop_the_others(book_cache, tmp_path, capsys):
    out = tmp_path / "nbmake"
    _fake_execution(book_cache, out)
    others = sorted(p for p in (out / "book").glob("*.ipynb") if p.stem != CHAPTER)
    bad, *rest = others
    for p in rest:
        p.unlink()
    bad.write_bytes(bad.read_bytes()[: bad.stat().st_size // 2])     # cut off, as by a killed nbmake
    assert _prime(book_cache, out, tmp_path) is not None            # the good chapter is still reused
    printed = capsys.readouterr().out
    assert f"{bad.stem}.md (its executed twin cannot be read" in printed and "1 chapter(s) from nbmake" in printed
