"""A local Sphinx extension: each chapter page offers its notebook as a download.

For every chapter (``book/NN_name.md``, a MyST Markdown notebook), the build writes ``_notebooks/<name>.ipynb`` beside the book: the chapter
read with jupytext, without outputs, with a first Markdown cell saying how to get the
library and a first code cell that installs it when it is missing (the wheel of the
library and ``requirements.txt``, the pins, are written to the same folder). The page gets a
link to the notebook above its content. Everything is local: the book still reads offline.

Enabled from ``_config.yml``::

    sphinx:
      local_extensions:
        notebook_downloads: book/_ext
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from html import escape
from pathlib import Path

from sphinx.errors import ExtensionError
from sphinx.util import logging

__version__ = "1.0"

logger = logging.getLogger(__name__)

#: The folder of the built book that holds the notebooks, the wheel and the pins.
FOLDER = "_notebooks"
#: The chapters (``book/NN_name.md``); the Report, Performance and Environment pages read files
#: of the repository and are not offered.
CHAPTER = re.compile(r"\d\d_\w+")
#: Zip timestamps of the wheel (1980-01-01): two builds write the same bytes.
SOURCE_DATE_EPOCH = "315532800"


def _is_notebook(path: Path) -> bool:
    head = path.read_text(encoding="utf-8")[:2000]
    return head.startswith("---") and ("jupytext:" in head or "kernelspec:" in head)


def build_wheel(root: Path, out: Path) -> str:
    """Build the library's wheel from a clean copy of its sources into ``out``; its file name."""
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.whl"):
        old.unlink()
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("pyproject.toml", "README.md"):
            shutil.copy2(root / name, Path(tmp) / name)
        shutil.copytree(root / "src", Path(tmp) / "src",
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "*.pyc"))
        env = dict(os.environ, SOURCE_DATE_EPOCH=SOURCE_DATE_EPOCH, PIP_NO_INPUT="1")
        r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                            "--no-index", "-w", str(out), tmp], capture_output=True, text=True, env=env)
    wheels = sorted(out.glob("*.whl"))
    if r.returncode != 0 or len(wheels) != 1:
        raise ExtensionError(f"notebook_downloads: could not build the library's wheel: {r.stderr.strip()[-500:]}")
    shutil.copy2(root / "requirements.txt", out / "requirements.txt")
    return wheels[0].name


def _first_cells(wheel: str, name: str):
    import nbformat

    note = nbformat.v4.new_markdown_cell(
        f"**Running this notebook.** It needs the library `passive_last_joint` and the pinned packages. "
        f"Outside the repository, download `{wheel}` and `requirements.txt` from the folder of this "
        f"notebook in the built book (`{FOLDER}/`, next to `{name}.ipynb`) into the folder you run it from, "
        f"then run the next cell once (it installs them only when the library is missing). In the "
        f"repository, `make lab` has everything (or `pip install -r requirements.txt -e .`).")
    code = nbformat.v4.new_code_cell(
        "# Install the library (the wheel beside this notebook) and its pinned dependencies if missing.\n"
        "import importlib.util\n"
        "if importlib.util.find_spec(\"passive_last_joint\") is None:\n"
        f"    get_ipython().run_line_magic(\"pip\", \"install -r requirements.txt {wheel}\")")
    for cell in (note, code):
        cell.pop("id", None)
    return [note, code]


def write_downloads(root: Path, out: Path, docnames) -> tuple[str, dict]:
    """The wheel, the pins and every chapter of ``docnames`` as ``out/<name>.ipynb``, without outputs.

    Returns the wheel's file name and ``{docname: notebook file name}``.
    """
    import jupytext
    import nbformat

    wheel = build_wheel(root, out)
    written = {}
    for docname in sorted(docnames):
        source = root / f"{docname}.md"
        if not source.is_file() or not _is_notebook(source) or not CHAPTER.fullmatch(Path(docname).name):
            continue
        nb = jupytext.read(source, fmt="md:myst")
        for cell in nb.cells:
            if cell.cell_type == "code":
                cell.outputs, cell.execution_count = [], None
        nb.cells = _first_cells(wheel, Path(docname).name) + nb.cells
        nb.metadata.pop("jupytext", None)
        nb.nbformat, nb.nbformat_minor = 4, 5
        for i, cell in enumerate(nb.cells):
            cell["id"] = f"cell-{i}"             # stable ids: two builds write the same file
        nbformat.validate(nb)
        target = out / f"{Path(docname).name}.ipynb"
        nbformat.write(nb, target)
        written[docname] = target.name
    return wheel, written


def _env_updated(app, env):
    if app.builder.format == "html":
        env.notebook_wheel, env.notebook_downloads = write_downloads(
            Path(app.confdir).resolve(), Path(app.outdir) / FOLDER, env.found_docs)


def _add_link(app, pagename, templatename, context, doctree):
    written = getattr(app.env, "notebook_downloads", {})
    if pagename not in written or "body" not in context:
        return
    up = "../" * pagename.count("/")
    wheel = app.env.notebook_wheel
    href = f"{up}{FOLDER}/{written[pagename]}"
    link = (f'<div class="admonition note notebook-download"><p>Run this chapter yourself: '
            f'<a class="reference download notebook-download-link" href="{escape(href)}" '
            f'download="{escape(written[pagename])}">download {escape(written[pagename])}</a> '
            f'(a Jupyter notebook without outputs). Its first cell installs the library from '
            f'<a class="reference download" href="{escape(up + FOLDER)}/{escape(wheel)}">{escape(wheel)}</a> and '
            f'the pins from <a class="reference download" href="{escape(up + FOLDER)}/requirements.txt">'
            f'requirements.txt</a>: save both next to the notebook.</p></div>\n')
    context["body"] = link + context["body"]


def setup(app):
    # After the environment is read (found_docs), before any page is written.
    app.connect("env-updated", _env_updated)
    app.connect("html-page-context", _add_link)
    return {"version": __version__, "parallel_read_safe": True, "parallel_write_safe": True}
