"""book/_ext/notebook_downloads.py: a chapter's downloadable notebook runs against the library's wheel.

The extension's own code writes what the build places beside the book (the wheel, the pins,
the chapters as ``.ipynb`` without outputs) into a scratch folder; one chapter then runs under
nbmake in a scratch virtual environment that has the wheel installed and not the
repository's ``src/`` (the pinned dependencies come from this venv's site-packages, without
its ``.pth`` files, so not its editable install). The browser test checks the pages' links.
"""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book" / "_ext"))

import notebook_downloads as nd  # noqa: E402

#: The quickest chapter to execute (about 4 s under nbmake).
CHAPTER = "book/08_flatness"


@pytest.fixture(scope="module")
def downloads(tmp_path_factory):
    out = tmp_path_factory.mktemp("notebooks")
    wheel, written = nd.write_downloads(ROOT, out, [CHAPTER, "book/report", "book/01_model"])
    return out, wheel, written


def test_chapters_only_and_no_outputs(downloads):
    import nbformat

    out, wheel, written = downloads
    assert sorted(written) == [CHAPTER.replace("08_flatness", "01_model"), CHAPTER]   # not the report
    assert (out / wheel).is_file() and (out / "requirements.txt").read_text() == (ROOT / "requirements.txt").read_text()
    nb = nbformat.read(out / written[CHAPTER], as_version=4)
    nbformat.validate(nb)
    assert nb.cells[0].cell_type == "markdown" and wheel in nb.cells[0].source
    assert f"install -r requirements.txt {wheel}" in nb.cells[1].source
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")


def test_a_downloaded_chapter_runs_against_the_wheel(downloads, tmp_path):
    out, wheel, written = downloads
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    (site / "pinned_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                        "--no-index", str(out / wheel)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("PASSIVE_LAST_JOINT_CACHE", "PYTHONPATH")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env['PATH']}"
    where = subprocess.run([str(python), "-c", "import passive_last_joint as p; print(p.__file__)"],
                           capture_output=True, text=True, env=env, cwd=tmp_path)
    assert where.returncode == 0 and where.stdout.startswith(str(site)), (where.stdout, where.stderr)
    run_dir = tmp_path / "reader"
    run_dir.mkdir()
    for name in (written[CHAPTER], wheel, "requirements.txt"):
        (run_dir / name).write_bytes((out / name).read_bytes())
    r = subprocess.run([str(python), "-m", "pytest", "--nbmake", "--nbmake-timeout=600", "-p", "no:cacheprovider",
                        "-q", "--rootdir", str(run_dir), written[CHAPTER]],
                       capture_output=True, text=True, env=env, cwd=run_dir, timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "1 passed" in r.stdout
