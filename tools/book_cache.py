#!/usr/bin/env python
"""Execute a chapter only when what it depends on changed, and build the book from those executions.

    python tools/book_cache.py fresh                      # exit 0: the last good build is of these sources
    python tools/book_cache.py convert --out .nbmake      # the chapters to execute, as .ipynb for nbmake
    python tools/book_cache.py queue --executed .nbmake [--last]   # the notebooks of each nbmake run, in order
    python tools/book_cache.py prime --executed .nbmake   # cache nbmake's executions, write the build's
                                                          # config, print the build's extra arguments
    python tools/book_cache.py built --executed .nbmake   # record a good build (after jupyter-book)
    python tools/book_cache.py fresh --pdf _build/pdf     # the same for make pdf, with pdf-begin and
                                                          # pdf-built around its build

(``--root`` is the book's folder, default the current one; ``--build`` its ``_build``.)

The executions are kept in a jupyter-cache, the one that myst-nb reads with
``execute_notebooks: cache``: jupyter-cache keys each chapter by the hash of its code cells
(and kernel), so an edit of a chapter's prose leaves its execution valid and an edit of its
code does not.  What the code cells cannot show, the inputs that every chapter runs on
(:data:`EXECUTION_INPUTS`: the library, the pins, the book's configuration, the files the
chapters read), keys the cache's folder: ``_build/.jupyter_cache/<hash of those inputs>``.
Change any of them and every chapter is executed again, into a new folder.

``make book`` then

1. ``fresh``: stops at once when the last build that passed was of exactly these sources
   (:data:`BOOK_INPUTS`, every page included);
2. ``convert``: writes as ``.ipynb`` only the chapters that have no execution in the cache
   (with ``SOURCES``, the hashes of the inputs now);
3. runs them under nbmake, two at a time, the slowest first (``queue``: the notebook test), and
   then the report, which reads what they computed (:data:`SLOW_FIRST`, :data:`LAST`);
4. ``prime``: stores each passing execution in the cache (the code must be identical, cell by
   cell, to what myst-nb reads from the chapter; an execution with an error is not stored),
   writes a copy of ``_config.yml`` that builds from the cache, and prints ``--all`` unless
   the last build passed on the same configuration and inputs (then Sphinx re-reads the
   changed pages only: a page whose source changed, its outputs from the cache);
5. ``jupyter-book build -W -n``, which executes itself any chapter still missing (and fails
   on it if it fails);
6. ``built``: records the hashes of the inputs, if they are still those of step 2.

Nothing is skipped on a guess: a chapter missing from the cache costs its execution, never a
stale page; an executed twin that cannot be read (cut off, not a notebook) is not stored, and
one bad notebook does not stop the others.  ``jupyter-book build`` with the repository's own ``_config.yml`` uses none of
this: it executes every chapter itself (``execute_notebooks: force``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sys
from pathlib import Path

#: What every chapter's outputs may depend on besides its own code: the library, the pins, the
#: book's configuration, and the files the chapters read (environment.md: the pins and MathJax's
#: version; performance.md: the benchmark results; report.md, verification.md: the stored run of the case-data
#: mutants).  A change re-executes every chapter.
EXECUTION_INPUTS = ("src/**/*.py", "requirements.txt", "pyproject.toml", "_config.yml", "package.json",
                    "package-lock.json", "benchmarks/results.json", "benchmarks/printed-mutation-*.json")
#: What the build reads besides them and the pages: a change re-reads every page (``--all``).
BUILD_INPUTS = ("_toc.yml", "book/_ext/*.py", "book/*.bib", "tools/book_cache.py")
#: And the pages themselves: a change re-reads the pages that changed.
PAGES = ("book/*.md",)

#: The order of execution under nbmake (``queue``), which never changes what a page shows (each
#: chapter's studies come from the results cache or are computed, by the same functions): the
#: slowest chapters first (measured by benchmarks/run.py --book), so that the two workers end
#: together; each pytest-xdist worker holds the next chapter besides the one it runs, so the
#: quickest (:data:`QUICKEST`) comes second, to wait behind the slowest; and ...
SLOW_FIRST = ("09b_minimum_time", "10_robustness", "12_engine", "10b_scorecard", "13_conclusions")
QUICKEST = "environment"
#: ... after all the others, in a second run, the pages that read what they computed: the report
#: evaluates every claim, and reads from the results cache each one that a chapter evaluated.
LAST = ("report",)

CACHE = ".jupyter_cache"          # under --build; one folder per hash of EXECUTION_INPUTS
CONFIG = "_config.cached.yml"     # under --build
STAMP = ".book-built.json"        # under --build: the hashes of the last build that passed
PREVIOUS = ".book-built.previous.json"   # the same, moved aside while a build is under way


def _hash(root, patterns):
    """SHA-256 over the relative paths and contents of the files that match ``patterns``."""
    h = hashlib.sha256()
    for p in sorted({p for pattern in patterns for p in root.glob(pattern) if p.is_file()}):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def fingerprints(root):
    """The hashes of the inputs: ``execution`` keys the cache folder, ``build`` and ``book`` the build."""
    return {"execution": _hash(root, EXECUTION_INPUTS),
            "build": _hash(root, EXECUTION_INPUTS + BUILD_INPUTS),
            "book": _hash(root, EXECUTION_INPUTS + BUILD_INPUTS + PAGES)}


def cache_dir(root, build):
    return build / CACHE / fingerprints(root)["execution"][:16]


def _myst_notebook(md_path):
    """The notebook that myst-nb reads from a chapter during the build."""
    from myst_nb.core.read import read_myst_markdown_notebook
    from myst_parser.config.main import MdParserConfig

    return read_myst_markdown_notebook(md_path.read_text(encoding="utf-8"), MdParserConfig(), path=md_path)


def _code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def chapters(root):
    """The pages of ``book/`` that are notebooks (jupytext MyST), in name order."""
    out = []
    for md in sorted((root / "book").glob("*.md")):
        head = md.read_text(encoding="utf-8").splitlines()[:20]
        if any(line.startswith("jupytext:") for line in head):
            out.append(md)
    return out


def is_cached(cache, md):
    """Whether the cache holds an execution of this chapter's code (jupyter-cache's own match)."""
    try:
        return cache.match_cache_notebook(_myst_notebook(md)) is not None
    except KeyError:
        return False


def convert(root, out_dir, cache_path):
    """Write each chapter without an execution in ``cache_path`` as ``out_dir/book/<name>.ipynb``.

    Returns (converted, fresh): the names of the chapters written and of those left alone.
    One process for all chapters (a ``jupytext`` command per chapter costs ~1 s each).
    """
    import jupytext
    from jupyter_cache import get_cache

    cache = get_cache(str(cache_path)) if cache_path.exists() else None
    converted, fresh = [], []
    for md in chapters(root):
        if cache is not None and is_cached(cache, md):
            fresh.append(md.name)
            continue
        target = out_dir / md.relative_to(root).with_suffix(".ipynb")
        target.parent.mkdir(parents=True, exist_ok=True)
        jupytext.write(jupytext.read(md), target, fmt="ipynb")
        converted.append(md.name)
    return converted, fresh


def _passed(nb):
    """An execution that ran every code cell and raised nothing."""
    cells = _code_cells(nb)
    return (all(c.get("execution_count") is not None for c in cells if c.source.strip())
            and not any(o.get("output_type") == "error" for c in cells for o in c.get("outputs", [])))


def failed_tests(junit):
    """The notebook names (``stem.ipynb``) that nbmake's junit report ``junit`` marks failed or in error.

    A cell cut off by nbmake's timeout leaves a notebook whose cells all have an execution count
    and no error output; only the report says that it failed.  No report: nothing is known failed.
    """
    import xml.etree.ElementTree as ET

    if junit is None or not Path(junit).is_file():
        return set()
    try:
        cases = list(ET.parse(junit).getroot().iter("testcase"))
    except ET.ParseError:          # cut off (a killed run): nothing is known to have passed
        return ALL
    return {case.get("name") for case in cases
            if case.find("failure") is not None or case.find("error") is not None}


class _All:
    """Every notebook name (an unreadable junit report)."""

    def __contains__(self, name):
        return True


ALL = _All()


def queue(executed_dir, last=False):
    """The notebooks in ``executed_dir/book`` to execute in the first nbmake run (or, ``last``, the second), in order."""
    names = sorted(p.stem for p in (executed_dir / "book").glob("*.ipynb"))
    if last:
        chosen = [n for n in names if n in LAST]
    else:
        rest = [n for n in names if n not in LAST]
        chosen = [n for n in SLOW_FIRST if n in rest] + [n for n in rest if n not in SLOW_FIRST]
        if QUICKEST in chosen[2:]:
            chosen.remove(QUICKEST)
            chosen.insert(1, QUICKEST)
    return [executed_dir / "book" / f"{n}.ipynb" for n in chosen]


def prime(executed_dir, cache_path, book_dir, junit=None):
    """Cache every execution in ``executed_dir`` whose code is the chapter's and whose nbmake test did
    not fail (``junit``: nbmake's junit report of that run, or a list of the reports of its runs);
    return (cached, skipped)."""
    import nbformat
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    cache = get_cache(str(cache_path))
    cached, skipped = [], []
    reports = junit if isinstance(junit, (list, tuple)) else [junit]
    failed = set()
    for report in reports:
        found = failed_tests(report)
        if found is ALL:
            failed = ALL
            break
        failed |= found
    for twin in sorted((executed_dir / "book").glob("*.ipynb")):
        md = book_dir / (twin.stem + ".md")
        if not md.exists():
            continue
        if twin.name in failed:
            skipped.append(f"{md.name} (its nbmake test failed: an error or a timeout)")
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
        if not _passed(done):
            skipped.append(f"{md.name} (its execution holds an error or did not finish)")
            continue
        for a, b in zip(mine, theirs):
            a.outputs = b.get("outputs", [])
            a.execution_count = b.get("execution_count")
        # the uri is the path myst-nb gives the chapter; the hash is of the code and the kernel
        cache.cache_notebook_bundle(CacheBundleIn(nb, str(md.resolve()), data={"source": str(twin)}),
                                    check_validity=False, overwrite=True)
        if cache.match_cache_notebook(nb) is None:     # pragma: no cover - a jupyter-cache change
            raise RuntimeError(f"{md.name}: cached, but the cache does not match it back")
        cached.append(md.name)
    return cached, skipped


def write_config(source, target, cache_path):
    """A copy of ``_config.yml`` whose execution reads the cache (everything else unchanged).

    Local extension folders are made absolute: jupyter-book resolves them from the config file.
    """
    import yaml

    config = yaml.safe_load(source.read_text(encoding="utf-8"))
    execute = config.setdefault("execute", {})
    if execute.get("execute_notebooks") != "force":
        raise SystemExit(f"error: {source} should say execute_notebooks: force (a plain jupyter-book build relies on it)")
    execute.update(execute_notebooks="cache", cache=str(cache_path))
    local = config.get("sphinx", {}).get("local_extensions") or {}
    for name, folder in local.items():
        local[name] = str((source.parent / folder).resolve())
    target.parent.mkdir(parents=True, exist_ok=True)
    text = "# Generated by tools/book_cache.py from _config.yml: do not edit.\n" + yaml.safe_dump(config, sort_keys=False)
    if not target.exists() or target.read_text(encoding="utf-8") != text:     # same file, same mtime
        target.write_text(text, encoding="utf-8")


def _read_json(path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def say(message):
    print(f"book cache: {message}", file=sys.stderr)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=Path.cwd(), help="the book's folder (default: the current one)")
    ap.add_argument("--build", type=Path, help="its build folder (default: ROOT/_build)")
    sub = ap.add_subparsers(dest="command", required=True)
    fr = sub.add_parser("fresh", help="exit 0 if the last build that passed is of these very sources")
    fr.add_argument("--pdf", type=Path, help="the PDF's build folder: is the PDF of these sources (and there)?")
    pb = sub.add_parser("pdf-begin", help="record the sources a PDF build starts from")
    pb.add_argument("--pdf", type=Path, required=True, help="the PDF's build folder")
    pe = sub.add_parser("pdf-built", help="record that the PDF build passed, if its sources did not change")
    pe.add_argument("--pdf", type=Path, required=True, help="the PDF's build folder")
    cv = sub.add_parser("convert", help="the chapters without an execution for these inputs, as .ipynb")
    cv.add_argument("--out", type=Path, required=True, help="folder for book/*.ipynb and SOURCES (emptied)")
    pr = sub.add_parser("prime", help="cache nbmake's executions, write the build's config, print its arguments")
    pr.add_argument("--executed", type=Path, required=True, help="folder nbmake ran in (holds book/*.ipynb)")
    pr.add_argument("--junit", type=Path, action="append",
                    help="nbmake's junit report of that run (one per run): its failed chapters are not stored")
    qu = sub.add_parser("queue", help="print the notebooks of the first nbmake run (slowest first), or of the last")
    qu.add_argument("--executed", type=Path, required=True, help="the folder given to convert")
    qu.add_argument("--last", action="store_true", help="the pages executed after all the others (the report)")
    bt = sub.add_parser("built", help="record that the build of the inputs seen by convert passed")
    bt.add_argument("--executed", type=Path, required=True, help="the folder given to convert (its SOURCES)")
    args = ap.parse_args(argv)
    root = args.root.resolve()
    build = (args.build or root / "_build").resolve()
    stamp = build / STAMP

    if args.command == "fresh" and args.pdf:
        built = args.pdf.resolve() / STAMP
        if _read_json(built).get("book") == fingerprints(root)["book"] and (build / "html" / "book.pdf").is_file():
            say(f"the PDF is of these very sources: {build / 'html' / 'book.pdf'}")
            return 0
        return 1

    if args.command == "pdf-begin":
        args.pdf.mkdir(parents=True, exist_ok=True)
        (args.pdf / STAMP).unlink(missing_ok=True)
        (args.pdf / PREVIOUS).write_text(json.dumps(fingerprints(root)) + "\n")
        return 0

    if args.command == "pdf-built":
        seen, now = _read_json(args.pdf / PREVIOUS), fingerprints(root)
        if seen == now:
            (args.pdf / STAMP).write_text(json.dumps(now) + "\n")
        else:
            say("the sources changed during the PDF build: the next make pdf builds it again")
        return 0

    if args.command == "fresh":
        now, last = fingerprints(root), _read_json(stamp)
        if last.get("book") == now["book"] and (build / "html" / "index.html").is_file():
            say(f"nothing changed since the last build that passed: {build / 'html' / 'index.html'}")
            return 0
        return 1

    if args.command == "convert":
        # a build is under way: no longer known good.  The stamp of the build before is kept
        # aside for prime only if that build passed (after a failed one every page is read again).
        if stamp.exists():
            stamp.replace(build / PREVIOUS)
        else:
            (build / PREVIOUS).unlink(missing_ok=True)
        keep = cache_dir(root, build)
        for old in (build / CACHE).glob("*") if (build / CACHE).is_dir() else ():
            if old != keep and old.is_dir():     # executions for other inputs: never valid again here
                shutil.rmtree(old)
        shutil.rmtree(args.out, ignore_errors=True)
        args.out.mkdir(parents=True)
        converted, fresh = convert(root, args.out, keep)
        (args.out / "SOURCES").write_text(json.dumps(fingerprints(root)) + "\n")
        say(f"{len(converted)} chapter(s) to execute"
            + (f", {len(fresh)} executed before for these very inputs (kept)" if fresh else ""))
        return 0

    if args.command == "queue":
        print(" ".join(str(p) for p in queue(args.executed, last=args.last)))
        return 0

    if args.command == "prime":
        keep = cache_dir(root, build)
        seen = _read_json(args.executed / "SOURCES")
        now = fingerprints(root)
        if seen.get("execution") != now["execution"]:
            cached, skipped = [], ["every chapter nbmake ran (the inputs changed since, or it did not run)"]
        else:
            cached, skipped = prime(args.executed, keep, root / "book", junit=args.junit)
        write_config(root / "_config.yml", build / CONFIG, keep)
        say(f"{len(cached)} execution(s) from nbmake stored"
            + (f"; executed by the build: {', '.join(skipped)}" if skipped else ""))
        last = _read_json(build / PREVIOUS)
        if last.get("build") != now["build"] or not (build / "html" / "index.html").is_file():
            print("--all")                        # every page read again (Sphinx alone would not see src/)
        return 0

    # built
    seen, now = _read_json(args.executed / "SOURCES"), fingerprints(root)
    (build / PREVIOUS).unlink(missing_ok=True)
    if seen != now:
        say("the sources changed during the build: the next build reads every page again")
        return 0
    stamp.write_text(json.dumps(now) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
