"""Which claims read which name of :mod:`paper`: the reader sets of :mod:`claims.printed_mutation`, computed.

A claim can read a printed form or a case only through the package's modules that import :mod:`paper`
(:func:`_importers_of`).  The bytecode of each claim's measurement and judge is followed through the
functions, classes and module attributes of those modules, and every attribute of ``paper`` it names is
recorded (:func:`_paper_reads`); where ``paper`` itself is passed on as a value (``getattr(paper, name)``)
the names it can reach are the strings of the code and of its module's data that name an attribute of
``paper`` (every attribute when there are none), so a dynamic read is never missed.  :func:`readers` maps
claim ids to the :data:`FORMS` and :data:`CASE_DATA` names so reached.
"""

from __future__ import annotations

import ast
import dis
import sys
import types
from functools import lru_cache

from .. import paper

__all__ = ["FORMS", "CASE_DATA", "readers"]

#: The printed forms: functions of :mod:`paper` whose every expression is a transcription.
FORMS = ("printed", "printed_septic", "printed_regularity", "printed_boundary_conditions")
#: The case data of section 5: every number in these assignments is the paper's.
CASE_DATA = ("LENGTHS", "ZERO_GRAVITY", "TRACKING_START", "TRACKING_POLES", "TRACKING_GAINS", "INVERTED_FAST",
             "INVERTED_SLOW", "SWING_UP")

#: Names read by a claim that stand for case data: what a read of each one reaches.
_ALIASES = {"CASES": ("ZERO_GRAVITY", "INVERTED_FAST", "INVERTED_SLOW", "SWING_UP"), "K_PAPER": ("LENGTHS",)}
_CASES = ("ZERO_GRAVITY", "INVERTED_FAST", "INVERTED_SLOW", "SWING_UP")

def _dependent_modules():
    """The loaded modules of the package that import :mod:`paper`, directly or not (their caches may hold it)."""
    return [sys.modules[n] for n in sorted(_importers_of("passive_last_joint.paper")) if n in sys.modules]


@lru_cache(maxsize=None)
def _importers_of(target):
    """The package's modules whose source imports ``target``, directly or through others (any import statement,
    also inside functions), and ``target`` itself."""
    from pathlib import Path

    root = Path(paper.__file__).parent
    imports = {}
    for path in root.rglob("*.py"):
        parts = path.relative_to(root.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        package = name if parts[-1] == "__init__" else name.rpartition(".")[0]
        found = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = package.split(".")
                base = base[:len(base) - node.level + 1] if node.level else []
                module = ".".join(base + ([node.module] if node.module else []))
                found.add(module)
                found.update(f"{module}.{a.name}" for a in node.names)
        imports[name] = found
    out = {target}
    grew = True
    while grew:
        grew = False
        for name, found in imports.items():
            if name not in out and found & out:
                out.add(name)
                grew = True
    return frozenset(out)


def _functions_of(obj):
    """The plain functions behind ``obj`` (unwrapping caches, partials, methods, classes)."""
    seen = set()
    stack = [obj]
    while stack:
        o = stack.pop()
        if id(o) in seen:
            continue
        seen.add(id(o))
        if isinstance(o, types.MethodType):
            stack.append(o.__func__)
        elif isinstance(o, (staticmethod, classmethod)):
            stack.append(o.__func__)
        elif isinstance(o, property):
            stack.extend(f for f in (o.fget, o.fset) if f)
        elif hasattr(o, "__wrapped__"):
            stack.append(o.__wrapped__)
        elif hasattr(o, "func") and hasattr(o, "args") and hasattr(o, "keywords"):   # functools.partial
            stack.extend([o.func, *o.args, *o.keywords.values()])
        elif isinstance(o, types.FunctionType):
            yield o
        elif isinstance(o, type) and o.__module__.startswith("passive_last_joint."):
            stack.extend(vars(o).values())


def _codes(code):
    yield code
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            yield from _codes(const)


def _paper_reads(measure, modules):
    """The attributes of :mod:`paper` that ``measure`` can read, followed through the functions, classes and
    module attributes of ``modules`` (the package's modules that import :mod:`paper`)."""
    paper_values = {id(v): k for k, v in vars(paper).items() if not k.startswith("__")}
    reads, done = set(), set()
    todo = list(_functions_of(measure))

    def visit(value, attr=None):
        """A value that the code loads: the paper module (then ``attr`` is read), a package module, a function."""
        if value is paper:
            if attr is not None:
                reads.add(attr)
                todo.extend(_functions_of(getattr(paper, attr, None)))
            return
        if isinstance(value, types.ModuleType):
            if value in modules and attr is not None and hasattr(value, attr):
                visit(getattr(value, attr))
            return
        if id(value) in paper_values:
            reads.add(paper_values[id(value)])
        if isinstance(value, dict):
            for v in value.values():
                visit(v)
        elif isinstance(value, (tuple, list, frozenset, set)):
            for v in value:
                visit(v)
        else:
            for f in _functions_of(value):
                if sys.modules.get(f.__module__) in modules:
                    todo.append(f)

    while todo:
        f = todo.pop()
        if f in done:
            continue
        done.add(f)
        cells = dict(zip(f.__code__.co_freevars, (c.cell_contents for c in f.__closure__ or ()
                                                  if _has_contents(c))))
        for default in (*(f.__defaults__ or ()), *(f.__kwdefaults__ or {}).values()):
            visit(default)
        for code in _codes(f.__code__):
            instructions = list(dis.get_instructions(code))
            for k, ins in enumerate(instructions):
                if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME", "LOAD_DEREF", "LOAD_CLOSURE"):
                    if ins.opname in ("LOAD_DEREF", "LOAD_CLOSURE"):
                        if ins.argval not in cells:
                            continue
                        value = cells[ins.argval]
                    elif ins.argval in f.__globals__:
                        value = f.__globals__[ins.argval]
                    else:
                        continue
                    nxt = instructions[k + 1] if k + 1 < len(instructions) else None
                    attr = nxt.argval if nxt is not None and nxt.opname in ("LOAD_ATTR", "LOAD_METHOD") else None
                    if value is paper and attr is None:      # paper passed on as a value: getattr(paper, name)
                        for name in _names_passed(f, nxt):
                            visit(paper, name)
                    else:
                        visit(value, attr)
    return reads


def _names_passed(f, nxt):
    """The attributes of :mod:`paper` that ``f`` can reach where it passes ``paper`` on as a value (``nxt``: the
    instruction after the load): the constant name of ``getattr(paper, "NAME")``, else every string in the code of
    ``f`` and in the data of its module (dicts, tuples, lists, sets: keys and values) that names an attribute of
    ``paper``, else every attribute (a name computed otherwise)."""
    names = {k for k in vars(paper) if not k.startswith("__")}
    if nxt is not None and nxt.opname == "LOAD_CONST" and isinstance(nxt.argval, str):
        return {nxt.argval} & names
    found, stack = set(), [c for code in _codes(f.__code__) for c in code.co_consts]
    stack += [v for v in f.__globals__.values() if isinstance(v, (dict, tuple, list, set, frozenset))]
    while stack:
        v = stack.pop()
        if isinstance(v, str):
            found.add(v)
        elif isinstance(v, dict):
            stack.extend([*v.keys(), *v.values()])
        elif isinstance(v, (tuple, list, set, frozenset)):
            stack.extend(v)
    return (found & names) or names


def _has_contents(cell):
    try:
        cell.cell_contents
    except ValueError:
        return False
    return True


def _targets(names):
    """The mutation targets a set of names read from :mod:`paper` reaches."""
    out = set()
    for n in names:
        for t in _ALIASES.get(n, (n,)):
            out.add(t)
            if t in _CASES:
                out.add("LENGTHS")     # a case's lengths and K are LENGTHS'
    return out & set(FORMS + CASE_DATA)


@lru_cache(maxsize=None)
def readers():
    """Claim id -> the :data:`FORMS` and :data:`CASE_DATA` names its measurement or its judge can read (static).

    Found from the bytecode of the measurement and the judge (:func:`_paper_reads`); a read of ``paper.CASES``
    counts as a read of every case, one of ``K_PAPER`` or of a case as a read of ``LENGTHS``.
    """
    from .evaluation import all_claims

    modules = set(_dependent_modules())
    return {c.id: frozenset(_targets(_paper_reads(c.measure, modules) | _paper_reads(c.judge, modules)))
            for c in all_claims()}
