"""Checks of the project's own set-up: pins, book configuration, chapters, bibliography.

These catch the mistakes that the book build itself would let through silently,
e.g. a chapter missing from _toc.yml (``only_build_toc_files`` just skips it) or
environment.yml drifting away from requirements.txt.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
BOOK = ROOT / "book"


def _pins(lines):
    pins = {}
    for line in lines:
        line = line.split("#", 1)[0].strip()
        if not line or line.startswith("-"):
            continue
        name, sep, version = line.partition("==")
        assert sep, f"not an exact pin: {line!r}"
        pins[re.sub(r"[-_.]+", "-", name.strip().lower())] = version.strip()
    return pins


def _front_matter(path: Path) -> dict:
    text = path.read_text(encoding="utf-8")
    if not text.startswith("---\n"):
        return {}
    end = text.index("\n---", 4)
    return yaml.safe_load(text[4:end]) or {}


def _toc_files(node) -> list[str]:
    files = []
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ("root", "file"):
                files.append(value)
            else:
                files.extend(_toc_files(value))
    elif isinstance(node, list):
        for item in node:
            files.extend(_toc_files(item))
    return files


def test_environment_yml_pins_match_requirements():
    req = _pins((ROOT / "requirements.txt").read_text().splitlines())
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    deps = env["dependencies"]
    assert "python=3.11" in deps
    pip_section = next(d["pip"] for d in deps if isinstance(d, dict) and "pip" in d)
    assert _pins(pip_section) == req


def test_lab_requirements_are_exact_pins():
    lines = (ROOT / "requirements-lab.txt").read_text().splitlines()
    assert "-c requirements.txt" in [line.strip() for line in lines]
    assert "jupyterlab" in _pins(lines)


def test_config_makes_failing_cells_fail_the_build():
    config = yaml.safe_load((ROOT / "_config.yml").read_text())
    execute = config["execute"]
    assert execute["execute_notebooks"] == "force"
    assert execute["allow_errors"] is False
    assert execute["raise_on_error"] is True
    assert config["only_build_toc_files"] is True
    assert (ROOT / config["bibtex_bibfiles"][0]).is_file()


def test_toc_lists_existing_pages_and_every_chapter():
    toc = yaml.safe_load((ROOT / "_toc.yml").read_text())
    assert toc["format"] == "jb-book"
    listed = _toc_files(toc)
    assert len(listed) == len(set(listed)), "a page is listed twice in _toc.yml"
    for name in listed:
        candidates = [ROOT / f"{name}{ext}" for ext in ("", ".md", ".ipynb")]
        assert any(p.is_file() for p in candidates), f"_toc.yml lists a missing page: {name}"
    on_disk = {p.relative_to(ROOT).with_suffix("").as_posix() for p in BOOK.glob("*.md")}
    on_disk |= {p.relative_to(ROOT).with_suffix("").as_posix() for p in BOOK.glob("*.ipynb")}
    missing = sorted(on_disk - {n.removesuffix(".md").removesuffix(".ipynb") for n in listed})
    assert not missing, f"pages in book/ that _toc.yml does not list (they would not be built): {missing}"


CHAPTERS = sorted(BOOK.glob("[0-9][0-9]_*.md"))


@pytest.mark.parametrize("path", CHAPTERS, ids=[p.name for p in CHAPTERS])
def test_chapters_are_myst_notebooks(path):
    meta = _front_matter(path)
    assert meta.get("jupytext", {}).get("text_representation", {}).get("format_name") == "myst", (
        f"{path.name} has no jupytext MyST header: it would be neither executed nor tested"
    )
    assert meta.get("kernelspec", {}).get("name") == "python3"
    assert "```{code-cell}" in path.read_text(encoding="utf-8")


def test_every_cited_key_is_in_the_bibliography():
    from pybtex.database import parse_file

    keys = set(parse_file(str(BOOK / "references.bib")).entries)
    assert "deluca2002" in keys
    cited = set()
    for page in list(BOOK.glob("*.md")):
        for group in re.findall(r"\{cite(?::\w+)?\}`([^`]*)`", page.read_text(encoding="utf-8")):
            cited.update(k.strip() for k in group.split(","))
    assert not cited - keys, f"cited but not in references.bib: {sorted(cited - keys)}"


def test_public_api_of_the_design_card():
    """The names ARCHITECTURE.md and the package docstring promise exist at the package level (simulations load lazily)."""
    import passive_last_joint as plj

    for name in ("LinkState", "plan_transfer", "plan_via", "SingularPlanError", "Arm3R", "tracking_gains",
                 "simulate_tracking", "simulate_open_loop"):
        assert callable(getattr(plj, name)), name
    assert issubclass(plj.SingularPlanError, ValueError)


def test_verification_page_shows_the_mutation_runs_own_score():
    """The library's mutation score on book/verification.md is the file `make mutation` writes
    (benchmarks/mutation-score.md, included), and that file agrees with the dated report it names."""
    page = (ROOT / "book" / "verification.md").read_text(encoding="utf-8")
    assert "```{include} ../benchmarks/mutation-score.md" in page
    score = (ROOT / "benchmarks" / "mutation-score.md").read_text(encoding="utf-8")
    assert score.startswith("<!-- written by tools/mutation_report.py")
    report_name = re.search(r"`benchmarks/(mutation-\d{4}-\d\d-\d\d\.md)`", score).group(1)
    report = (ROOT / "benchmarks" / report_name).read_text(encoding="utf-8")
    headline = re.search(r"\*\*Score: .*", score).group(0)
    assert headline in report
    table = [ln for ln in score.splitlines() if ln.startswith("| ")]
    assert table and all(ln in report for ln in table)
