"""The layout of ARCHITECTURE.md, checked: no import cycle, no private name across subpackages, short modules.

The layers themselves are import-linter's contracts in ``pyproject.toml`` (``lint-imports`` in
``make test``); these tests check what a contract cannot.  Each reads the package's own files.
"""

from __future__ import annotations

import ast
import subprocess
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "passive_last_joint"
MAX_LINES = 700


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        yield name, path


def _subpackage(module):
    """``passive_last_joint.planning.rho`` -> ``planning``; top-level modules are their own room."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _resolve(module, path, node):
    """Absolute name of the module an ``ImportFrom`` reads from."""
    if node.level == 0:
        return node.module or ""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def test_no_import_cycle_at_any_depth():
    """grimp follows imports inside functions too: a cycle hidden in a function body is a cycle."""
    graph = grimp.build_graph("passive_last_joint")
    edges = {m: graph.find_modules_directly_imported_by(m) for m in graph.modules}
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(edges[m]):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_no_private_name_crosses_a_subpackage():
    bad = []
    for module, path in _modules():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                source = _resolve(module, path, node)
                if not source.startswith("passive_last_joint"):
                    continue
                for a in node.names:
                    target = f"{source}.{a.name}"
                    aliases[a.asname or a.name] = target
                    if a.name.startswith("_") and _subpackage(source) != _subpackage(module):
                        bad.append(f"{module} imports {a.name} from {source}")
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.attr.startswith("_")
                    and not node.attr.startswith("__") and node.value.id in aliases):
                target = aliases[node.value.id]
                if _subpackage(target) != _subpackage(module):
                    bad.append(f"{module} uses {node.value.id}.{node.attr} ({target})")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("module,path", list(_modules()), ids=[m for m, _ in _modules()])
def test_module_is_short_and_says_what_it_is_for(module, path):
    text = path.read_text(encoding="utf-8")
    n = text.count("\n")
    assert n <= MAX_LINES, f"{module} has {n} lines (at most {MAX_LINES})"
    assert ast.get_docstring(ast.parse(text)), f"{module} has no module docstring"


#: Documents that live outside the repository (the steering side's notes): nothing here may cite them.
#: Spelled in pieces, so that this file does not cite them either and is checked like any other.
OUTSIDE = tuple(name + ".md" for name in ("DESIGN", "TOOLCHAIN")) + ("../" + "shared",)


#: Folders of a checkout that hold no sources: environments, builds, caches.
NOT_SOURCES = {".git", ".venv", "node_modules", "_build", ".nbmake", ".hypothesis", ".pytest_cache", "__pycache__"}


def _repository_files():
    """The files git tracks; in a copy without ``.git`` (a tarball, the benchmark's scratch copy), every
    file outside :data:`NOT_SOURCES`."""
    listed = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if listed.returncode == 0:
        return listed.stdout.split()
    return [str(p.relative_to(ROOT)) for p in ROOT.rglob("*")
            if p.is_file() and not NOT_SOURCES & set(p.relative_to(ROOT).parts)]


def test_nothing_cites_a_document_outside_the_repository():
    files = _repository_files()
    stale = [(f, name) for f in files if (ROOT / f).is_file()
             for name in OUTSIDE if name in (ROOT / f).read_text(encoding="utf-8", errors="ignore")]
    assert not stale, f"files citing documents outside the repository (its map is ARCHITECTURE.md): {stale}"
    assert (ROOT / "ARCHITECTURE.md").is_file()
