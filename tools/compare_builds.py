"""Two builds of the book, compared page by page: do they say the same thing?

    python tools/compare_builds.py --build _build/repro     # what `make check-reproducible` runs
    python tools/compare_builds.py FIRST/html SECOND/html   # compare two existing builds

``--build DIR`` copies the sources as they are now (the files git tracks or
would track) into ``DIR/src``, so that an edit made meanwhile cannot creep
into one build only, and builds the book from that copy twice, side by side,
into ``DIR/1`` and ``DIR/2`` (logs in ``DIR/build-N.log``); then it compares.

Every HTML page, the list of pages and the search index must be the same in
both builds once the parts that may change between two builds are stripped:

* the content hashes in the names of images (``_images/<sha>.png``) and the
  ``?v=<hash>`` cache busters of static files;
* the ids of matplotlib animations (``uuid4``; book/_ext/offline_assets.py
  already makes them stable, this is a second guard);
* memory addresses in object reprs (``<Line2D at 0x7f...>``);
* wall-clock timings: an element of class ``wall-clock`` (write
  ``<span class="wall-clock">{glue:text}`t:.1f`</span> s`` in a chapter) and,
  for the chapters that do not mark them yet, a glued number after "ran in",
  "took", "derived in" or "points in", followed by "s".

What is left (glued numbers, claim verdicts, tables, printed output) must be
identical: a difference means the book depends on something that is not
fixed (an unseeded random generator, the clock, dict or set order). Image
files whose bytes differ are reported as a note. Exit status 1 when a page
differs, 2 when a build fails.
"""

from __future__ import annotations

import argparse
import difflib
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_NUMBER = r"(?:\s|<[^>]*>)*[-+]?[0-9][0-9.e+-]*(?:\s|<[^>]*>)*"
VOLATILE = [
    # _images/4fbc02...d6.png, also inside srcset and data attributes
    (re.compile(r"(_images/)[0-9a-f]{16,}(\.\w+)"), r"\1<hash>\2"),
    # ?v=b8b12719 cache busters on _static files
    (re.compile(r"\?v=[0-9a-f]{6,}"), "?v=<hash>"),
    # matplotlib jshtml animation element ids
    (re.compile(r"(_anim_\w*?|anim)[0-9a-f]{32}"), r"\1<id>"),
    # <matplotlib.lines.Line2D at 0x7fa4f69f3290>
    (re.compile(r"\b0x[0-9a-f]{6,16}\b"), "0x<addr>"),
    # <span class="wall-clock">...</span>: timings marked as such
    (re.compile(r'(<span class="wall-clock">).*?(</span>)(?:\s*</span>)?', re.S), r"\1<time>\2"),
    # "This chapter ran in 5.8 s", "(the table took 1.6 s)", "derived in 1.1 s"
    (re.compile(r"\b(ran in|took|derived in|points in)" + _NUMBER + r"s\b"), r"\1 <time> s"),
]


def normalise(text: str) -> str:
    for pattern, replacement in VOLATILE:
        text = pattern.sub(replacement, text)
    return text


def _search_index(path: Path) -> str:
    """The search index without its number terms (timings are indexed too)."""
    text = path.read_text(encoding="utf-8")
    data = json.loads(text[text.index("(") + 1: text.rindex(")")])
    data["terms"] = {k: v for k, v in data.get("terms", {}).items() if not re.fullmatch(r"[0-9.]+", k)}
    return json.dumps(data, sort_keys=True, indent=0)


def _pages(root: Path) -> dict[str, Path]:
    files = {p.relative_to(root).as_posix(): p for p in root.rglob("*.html")}
    return {k: v for k, v in files.items() if not k.startswith(("_static/", "_sources/"))}


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _diff(name: str, a: str, b: str, max_lines: int = 40) -> str:
    diff = list(difflib.unified_diff(a.splitlines(), b.splitlines(), f"1/{name}", f"2/{name}",
                                     n=2, lineterm=""))
    shown = "\n".join(line[:300] for line in diff[:max_lines])
    more = f"\n... {len(diff) - max_lines} more diff lines" if len(diff) > max_lines else ""
    return f"{name} differs:\n{shown}{more}"


def compare(a: Path, b: Path) -> list[str]:
    """The differences between the html folders ``a`` and ``b``, one message each."""
    problems = []
    pages_a, pages_b = _pages(a), _pages(b)
    for name in sorted(set(pages_a) ^ set(pages_b)):
        problems.append(f"{name}: only in the {'first' if name in pages_a else 'second'} build")
    for name in sorted(set(pages_a) & set(pages_b)):
        text_a = normalise(pages_a[name].read_text(encoding="utf-8", errors="replace"))
        text_b = normalise(pages_b[name].read_text(encoding="utf-8", errors="replace"))
        if text_a != text_b:
            problems.append(_diff(name, text_a, text_b))
    index_a, index_b = a / "searchindex.js", b / "searchindex.js"
    if index_a.is_file() and index_b.is_file():
        text_a, text_b = _search_index(index_a), _search_index(index_b)
        if text_a != text_b:
            problems.append(_diff("searchindex.js", text_a, text_b, max_lines=20))
    return problems


def image_notes(a: Path, b: Path) -> list[str]:
    def digests(root):
        folder = root / "_images"
        return {_digest(p) for p in folder.iterdir()} if folder.is_dir() else set()

    images_a, images_b = digests(a), digests(b)
    if images_a == images_b:
        return [f"the {len(images_a)} image files are byte-identical"]
    return [f"note: {len(images_a ^ images_b)} image file(s) differ in bytes between the builds "
            f"({len(images_a)} and {len(images_b)} images)"]


# ---------------------------------------------------------------- building


def _source_files(root: Path) -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=root,
                             capture_output=True, check=True).stdout
        names = [n for n in out.decode().split("\0") if n]
    except (OSError, subprocess.CalledProcessError):  # not a git work tree
        skip = {".git", ".venv", "_build", "node_modules", ".nbmake"}
        names = [p.relative_to(root).as_posix() for p in root.rglob("*")
                 if p.is_file() and not skip & set(p.relative_to(root).parts)]
    return [root / n for n in names if (root / n).is_file()]


def snapshot(root: Path, dest: Path) -> Path:
    """Copy the sources of the book at ``root`` into ``dest``; node_modules is linked."""
    for path in _source_files(root):
        target = dest / path.relative_to(root)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target)
    (dest / "node_modules").symlink_to(root / "node_modules", target_is_directory=True)
    return dest


def build_twice(workdir: Path) -> tuple[Path, Path]:
    """Two clean builds of a snapshot of the sources, side by side (two cores)."""
    if workdir.exists():
        shutil.rmtree(workdir)
    src = snapshot(ROOT, workdir / "src")
    jupyter_book = Path(sys.executable).parent / "jupyter-book"
    # The kernels import passive_last_joint from the snapshot, not from the
    # editable install of the work tree.
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(src / "src"), *filter(None, [os.environ.get("PYTHONPATH")])]))
    # each build computes everything itself: a shared results cache would hide nondeterminism
    env.pop("PASSIVE_LAST_JOINT_CACHE", None)
    runs = []
    for n in (1, 2):
        log = open(workdir / f"build-{n}.log", "wb")
        cmd = [str(jupyter_book), "build", "--all", "-W", "-n", "--keep-going",
               "--path-output", str(workdir / str(n)), str(src)]
        print(f"build {n} of 2 into {workdir / str(n)} (log: {log.name})", flush=True)
        runs.append((n, log, subprocess.Popen(cmd, cwd=src, env=env, stdout=log, stderr=subprocess.STDOUT)))
    failed = []
    for n, log, proc in runs:
        proc.wait()
        log.close()
        if proc.returncode:
            failed.append(n)
            tail = Path(log.name).read_text(errors="replace").splitlines()[-30:]
            print(f"build {n} failed (exit {proc.returncode}):\n" + "\n".join(tail), file=sys.stderr)
    if failed:
        raise SystemExit(2)
    return workdir / "1" / "_build" / "html", workdir / "2" / "_build" / "html"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("html", nargs="*", type=Path, help="two html folders to compare")
    parser.add_argument("--build", type=Path, metavar="DIR",
                        help="build the book twice under DIR first, then compare")
    args = parser.parse_args(argv)
    if args.build:
        first, second = build_twice(args.build.resolve())
    elif len(args.html) == 2:
        first, second = args.html
    else:
        parser.error("give two html folders, or --build DIR")
    for root in (first, second):
        if not (root / "index.html").is_file():
            print(f"error: no built book in {root}", file=sys.stderr)
            return 2
    problems = compare(first, second)
    for note in image_notes(first, second):
        print(note)
    n = len(_pages(first))
    if problems:
        print("\n\n".join(problems))
        print(f"\nthe two builds differ: {len(problems)} difference(s) over {n} pages")
        return 1
    print(f"the two builds agree on all {n} pages and the search index (after stripping image "
          "hashes, animation ids, memory addresses and wall-clock timings)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
