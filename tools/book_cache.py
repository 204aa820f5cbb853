#!/usr/bin/env python
"""Hand the chapters that nbmake has just executed to the book build, so that each runs once.

    python tools/book_cache.py convert --out .nbmake                  # chapters -> .ipynb + SOURCES
    python tools/book_cache.py prime --executed .nbmake --cache _build/.jupyter_cache \
        --config _build/_config.cached.yml                             # before the build

`make book` (and so `make test`) runs every chapter under nbmake, two at a time
(`pytest --nbmake --overwrite`, which writes the executed notebooks back into ``.nbmake/``),
then builds the book with ``-W``.  Executing every chapter a second time, serially, in the
build would double the slowest part of both.  This script instead

1. reads each chapter ``book/*.md`` exactly as myst-nb reads it during the build,
2. takes the outputs of its code cells from the notebook nbmake executed (the code must be
   identical, cell by cell, or the chapter is skipped and the build executes it),
3. stores the result in a jupyter-cache, keyed by myst-nb's own hash of the notebook, and
4. writes a copy of ``_config.yml`` that builds from that cache (``execute_notebooks: cache``).

A chapter with no executed twin, or whose code differs, or whose twin cannot be read (cut off,
not a notebook), is not cached: the build executes it as usual, so a missing or bad entry costs
time, never correctness, and one bad notebook does not stop the others.  Nothing is cached when the
sources the chapters run on (``src/``, ``book/``, the benchmark results the Performance page
reads, the pins) changed after nbmake ran: ``convert`` records them before the run.
``jupyter-book build`` with the repository's own ``_config.yml`` uses none of this: it
executes every chapter itself (``execute_notebooks: force``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


#: What the chapters' outputs depend on, besides the pinned packages.
SOURCES = ("src/**/*.py", "book/**/*.md", "book/**/*.py", "benchmarks/results.json", "requirements.txt")


def fingerprint(root=ROOT):
    """SHA-256 over the paths and contents of :data:`SOURCES`."""
    from passive_last_joint.util.cache import fingerprint_files

    return fingerprint_files({p for pattern in SOURCES for p in root.glob(pattern) if p.is_file()}, root)


def _myst_notebook(md_path):
    from myst_nb.core.read import read_myst_markdown_notebook
    from myst_parser.config.main import MdParserConfig

    return read_myst_markdown_notebook(md_path.read_text(encoding="utf-8"), MdParserConfig(), path=md_path)


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def prime(executed_dir, cache_dir, book_dir=ROOT / "book"):
    """Cache every chapter whose executed twin has the same code; return (cached, skipped) names."""
    import nbformat
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    cache = get_cache(str(cache_dir))
    cached, skipped = [], []
    for md in sorted(book_dir.glob("*.md")):
        twin = executed_dir / "book" / (md.stem + ".ipynb")
        if not twin.exists():
            continue
        try:
            nb = _myst_notebook(md)
            done = nbformat.read(str(twin), as_version=4)
            mine, theirs = _code_cells(nb), _code_cells(done)
        except Exception as exc:       # a cut-off or unreadable twin: the build executes the chapter itself
            skipped.append(f"{md.name} (its executed twin cannot be read: {type(exc).__name__})")
            continue
        if len(mine) != len(theirs) or any(a.source != b.source for a, b in zip(mine, theirs)):
            skipped.append(f"{md.name} (code differs from {twin})")
            continue
        if any(o.get("output_type") == "error" for c in theirs for o in c.get("outputs", [])):
            skipped.append(f"{md.name} (its executed twin holds an error)")
            continue
        for a, b in zip(mine, theirs):
            a.outputs = b.get("outputs", [])
            a.execution_count = b.get("execution_count")
        # the uri is the path myst-nb gives the chapter; the hash is of the code and metadata
        cache.cache_notebook_bundle(CacheBundleIn(nb, str(md.resolve()), data={"source": str(twin)}),
                                    check_validity=False, overwrite=True)
        if cache.match_cache_notebook(nb) is None:     # pragma: no cover - a jupyter-cache change
            raise RuntimeError(f"{md.name}: cached, but the cache does not match it back")
        cached.append(md.name)
    return cached, skipped


def write_config(source, target, cache_dir):
    """A copy of ``_config.yml`` whose execution reads the cache (everything else unchanged).

    Local extension folders are made absolute: jupyter-book resolves them from the config file.
    """
    import yaml

    config = yaml.safe_load(source.read_text(encoding="utf-8"))
    execute = config.setdefault("execute", {})
    if execute.get("execute_notebooks") != "force":
        raise SystemExit(f"error: {source} should say execute_notebooks: force (a plain jupyter-book build relies on it)")
    execute.update(execute_notebooks="cache", cache=str(cache_dir))
    local = config.get("sphinx", {}).get("local_extensions") or {}
    for name, folder in local.items():
        local[name] = str((source.parent / folder).resolve())
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text("# Generated by tools/book_cache.py from _config.yml: do not edit.\n"
                      + yaml.safe_dump(config, sort_keys=False), encoding="utf-8")


def convert(out_dir, book_dir=ROOT / "book"):
    """Write each chapter that is a jupytext notebook as ``out_dir/book/<name>.ipynb``; return the count.

    One process for all chapters (a ``jupytext`` command per chapter costs ~1 s each).
    """
    import jupytext

    n = 0
    for md in sorted(book_dir.glob("*.md")):
        head = md.read_text(encoding="utf-8").splitlines()[:20]
        if not any(line.startswith("jupytext:") for line in head):
            continue
        target = out_dir / md.relative_to(ROOT).with_suffix(".ipynb")
        target.parent.mkdir(parents=True, exist_ok=True)
        jupytext.write(jupytext.read(md), target, fmt="ipynb")
        n += 1
    return n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    cv = sub.add_parser("convert", help="the chapters as .ipynb for nbmake, and the fingerprint of the sources")
    cv.add_argument("--out", type=Path, required=True, help="folder for book/*.ipynb and SOURCES")
    pr = sub.add_parser("prime", help="cache the executed chapters and write the build's config")
    pr.add_argument("--executed", type=Path, required=True, help="folder nbmake ran in (holds book/*.ipynb)")
    pr.add_argument("--cache", type=Path, required=True, help="jupyter-cache folder for the build")
    pr.add_argument("--config", type=Path, required=True, help="where to write the build's _config.yml")
    args = ap.parse_args(argv)
    if args.command == "convert":
        n = convert(args.out)
        (args.out / "SOURCES").write_text(fingerprint() + "\n")
        print(f"converted {n} chapter(s) to {args.out}")
        return 0 if n else 1
    cache_dir = args.cache.resolve()
    if cache_dir.exists():
        import shutil
        shutil.rmtree(cache_dir)       # only this run's executions
    stamp = args.executed / "SOURCES"
    if not stamp.exists() or stamp.read_text().strip() != fingerprint():
        cached, skipped = [], ["every chapter (the sources changed since nbmake ran, or it did not run)"]
    else:
        cached, skipped = prime(args.executed, cache_dir)
    write_config(ROOT / "_config.yml", args.config, cache_dir)
    print(f"book cache: {len(cached)} chapter(s) from nbmake"
          + (f"; executed by the build: {', '.join(skipped)}" if skipped else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
