"""Mutants of what the claims check: the paper's printed forms and case data, and the claims that kill them.

``tests/claims/test_mutation.py`` breaks a claim's *measured value*; that shows that no judge is
constant, not that the evidence could come out otherwise.  Here the *input* of the evidence is
broken instead: every printed form of :mod:`paper` (the SymPy transcriptions of (14)-(24), the
septic coefficients of (25), the regularity conditions (27)-(29), the boundary vectors of 5.1-5.2)
and every number of the cases of section 5 is mutated mechanically, one site at a time, in the
source of ``paper.py`` (:func:`mutants`):

- ``sign``: ``a + b`` <-> ``a - b``, ``-a`` -> ``a``;
- ``integer``: one integer ``n`` -> ``n + 1`` (coefficients, exponents, indices);
- ``sin/cos``: ``sin`` <-> ``cos`` (also the locals ``c``, ``s`` that hold them);
- ``x/y``: one ``x`` <-> ``y`` (``dx``/``dy``, ``ax``/``ay``, ``y1``/``y2``, ...);
- ``drop``: ``a + b`` -> ``a`` or ``b``, ``a - b`` -> ``a`` or ``-b``;
- ``number`` (case data): one number ``v`` -> ``1.1 v`` (``0`` -> ``0.1``).

A mutant is put into the running :mod:`paper` (:func:`applied`: a printed function replaced, a
case's fields changed in place) and the claims that read the mutated name run against it
(:func:`run`): it is *killed* when a verdict differs from the one on the paper as transcribed,
or a claim raises.
Which claims read which name is found mechanically (:func:`readers`): the bytecode of each
claim's measurement is followed through the functions, classes and modules of the package
that import :mod:`paper` (the only ones that can read it), and every attribute of ``paper`` it
names is recorded; for :func:`paper.printed` the keys a claim takes are recorded at run time.
A mutant whose printed value equals the original's (same SymPy expressions) is *equivalent*
and listed as such (:func:`run`), never counted as a survivor.

While a mutant is in place the disk cache is off, and the in-process caches that can read the
mutated name (by the same bytecode reading) are cleared, before and after: a cached value is
reused only where it cannot depend on the mutant (the layers below :mod:`paper`, which never
import it, and the caches whose code reads no mutated name).
"""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import inspect
import os
import time
from dataclasses import dataclass
from functools import lru_cache

from .. import paper
from ..util.cache import ENV, disk_cached
from .printed_readers import _CASES, _dependent_modules, _paper_reads, _targets, readers
from .printed_readers import CASE_DATA, FORMS
from .printed_values import differs, printed_value

__all__ = ["FORMS", "CASE_DATA", "Mutant", "MutantResult", "mutants", "applied", "readers", "printed_keys",
           "run", "all_results", "summary", "cpu_seconds"]

_XY = {"x": "y", "y": "x", "dx": "dy", "dy": "dx", "ax": "ay", "ay": "ax", "y1s": "y2s", "y2s": "y1s",
       "y1g": "y2g", "y2g": "y1g", "y1": "y2", "y2": "y1", "dy1": "dy2", "dy2": "dy1", "ddy1": "ddy2",
       "ddy2": "ddy1", "y31": "y32", "y32": "y31"}
_SINCOS = {"sin": "cos", "cos": "sin"}
_CS = {"c": "s", "s": "c"}


@dataclass(frozen=True)
class Mutant:
    """One mutation of one top-level definition of ``paper.py``.

    ``target`` is the name it defines (a :data:`FORMS` function or a :data:`CASE_DATA` value),
    ``operator`` one of the kinds of the module docstring, ``line`` the line in ``paper.py``,
    ``change`` the mutated expression ``before -> after``, ``statement`` the whole mutated
    definition (source).
    """

    target: str
    operator: str
    line: int
    change: str
    statement: str
    occurrence: int = 1

    @property
    def label(self):
        return f"{self.target}:{self.line} {self.operator}: {self.change}"

    @property
    def key(self):
        """A name that does not move with edits elsewhere in ``paper.py``: target, operator, change and,
        when the same change occurs several times in the target, which occurrence."""
        return f"{self.target} {self.operator}: {self.change}" + (f" #{self.occurrence}" if self.occurrence > 1 else "")


# ----------------------------------------------------------------------------- generating the mutants

def _replacements(node, data):
    """The mutated copies of ``node`` (an AST node) and the operator of each."""
    out = []
    if data:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            new = round(node.value * 1.1, 12) if node.value else 0.1
            out.append(("number", ast.Constant(new)))
        elif isinstance(node, ast.Name) and node.id == "G":
            out.append(("number", ast.BinOp(ast.Constant(1.1), ast.Mult(), ast.Name("G", ast.Load()))))
        return out
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
        flipped = ast.Sub() if isinstance(node.op, ast.Add) else ast.Add()
        out.append(("sign", ast.BinOp(node.left, flipped, node.right)))
        out.append(("drop", node.left))
        out.append(("drop", node.right if isinstance(node.op, ast.Add) else ast.UnaryOp(ast.USub(), node.right)))
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        out.append(("sign", node.operand))
    elif isinstance(node, ast.Constant) and isinstance(node.value, int) and not isinstance(node.value, bool):
        out.append(("integer", ast.Constant(node.value + 1)))
    elif isinstance(node, ast.Attribute) and node.attr in _SINCOS:
        out.append(("sin/cos", ast.Attribute(node.value, _SINCOS[node.attr], node.ctx)))
    elif isinstance(node, ast.Attribute) and node.attr in _XY:
        out.append(("x/y", ast.Attribute(node.value, _XY[node.attr], node.ctx)))
    elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load):
        if node.id in _CS:
            out.append(("sin/cos", ast.Name(_CS[node.id], ast.Load())))
        elif node.id in _XY:
            out.append(("x/y", ast.Name(_XY[node.id], ast.Load())))
    return out


def _mutable_nodes(top, data):
    """The nodes of a top-level definition that are part of the printed form, in ``ast.walk`` order.

    Docstrings, imports, the choice of ``numpy``/``sympy`` and the argument check are not; in case
    data only the values of the fields are.
    """
    skip = set()
    for node in ast.walk(top):
        if isinstance(node, (ast.Import, ast.ImportFrom)) or (
                isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)):
            skip.update(ast.walk(node))
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "mod" for t in node.targets):
            skip.update(ast.walk(node))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("one_of", "Case"):
            skip.update(ast.walk(node.args[0]) if node.args else ())   # the kind's name, the case's name
            if node.func.id == "one_of":
                skip.update(n for a in node.args for n in ast.walk(a))
        if isinstance(node, ast.keyword) and node.arg in ("figures",):
            skip.update(ast.walk(node))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "symbols":
            skip.update(ast.walk(node))
    return [n for n in ast.walk(top) if n not in skip]


def _parents(top):
    return {child: parent for parent in ast.walk(top) for child in ast.iter_child_nodes(parent)}


def _substitute(parent, old, new):
    for field, value in ast.iter_fields(parent):
        if value is old:
            setattr(parent, field, new)
            return
        if isinstance(value, list):
            for i, item in enumerate(value):
                if item is old:
                    value[i] = new
                    return
    raise LookupError("node not found in its parent")


def _top_level():
    """The top-level definitions of ``paper.py`` that are printed forms or case data: name -> AST node."""
    tree = ast.parse(inspect.getsource(paper))
    out = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name in FORMS:
            out[node.name] = node
        elif isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name) \
                and node.targets[0].id in CASE_DATA:
            out[node.targets[0].id] = node
    missing = set(FORMS + CASE_DATA) - set(out)
    if missing:
        raise RuntimeError(f"paper.py no longer defines {sorted(missing)}")
    return out


@lru_cache(maxsize=None)
def mutants():
    """Every mutant of every printed form and case number, one site and one operator each (deduplicated).

    Returns
    -------
    tuple of Mutant
        In the order of ``paper.py``; a mutation whose source is the original's, or another
        mutant's, is left out.
    """
    import copy

    out, seen, count = [], set(), {}
    for name, top in _top_level().items():
        data = name in CASE_DATA
        original = ast.unparse(top)
        nodes = _mutable_nodes(top, data)
        for i, node in enumerate(ast.walk(top)):
            if node not in nodes:
                continue
            for j, (operator, _) in enumerate(_replacements(node, data)):
                twin = copy.deepcopy(top)
                target = list(ast.walk(twin))[i]
                new = _replacements(target, data)[j][1]
                _substitute(_parents(twin)[target], target, new)
                ast.fix_missing_locations(twin)
                text = ast.unparse(twin)
                if text == original or text in seen:
                    continue
                seen.add(text)
                change = f"{ast.unparse(node)} -> {ast.unparse(new)}"
                count[name, operator, change] = count.get((name, operator, change), 0) + 1
                out.append(Mutant(name, operator, node.lineno, change, text, count[name, operator, change]))
    return tuple(out)


# ----------------------------------------------------------------------------- putting a mutant in place

#: The mutation machinery's own caches (the mutants, the readers, the printed keys each claim takes) are facts about
#: the code and the paper as transcribed, computed with no mutant in place: a mutant never clears them.  Cleared, they
#: were computed again for every mutant (the readers' bytecode reading, and every reader of ``printed`` run once more).
_OWN_MODULES = (__name__, f"{__package__}.printed_readers")


def _caches():
    """The in-process caches of the modules that import :mod:`paper` (but :data:`_OWN_MODULES`), each with the
    targets it can read."""
    modules = set(_dependent_modules())
    out = []
    for module in modules:
        if module.__name__ in _OWN_MODULES:
            continue
        for value in list(vars(module).values()):
            if callable(getattr(value, "cache_clear", None)) and getattr(value, "__module__", None) == module.__name__:
                out.append((value, _targets(_paper_reads(value, modules))))
    return out


def _clear_caches(target):
    """Clear every cache that can hold a value read from ``target`` (static reads, :func:`_paper_reads`)."""
    if _CACHE_READS.get("all") is None:
        _CACHE_READS["all"] = _caches()
    for cached, reads in _CACHE_READS["all"]:
        if target in reads:
            cached.cache_clear()


_CACHE_READS = {}


def _materialise(mutant):
    """The value the mutated definition gives, executed among the names of :mod:`paper`."""
    namespace = dict(vars(paper))
    statements = [ast.parse(mutant.statement).body[0]]
    if mutant.target == "LENGTHS":   # K_PAPER follows the lengths, as in paper.py
        statements.append(ast.parse("K_PAPER = 2.0 * LENGTHS[2] / 3.0").body[0])
    exec(compile(ast.Module(statements, []), f"<paper.py mutant: {mutant.label}>", "exec"), namespace)
    return namespace


@contextlib.contextmanager
def applied(mutant):
    """``mutant`` in place in the running :mod:`paper` for the duration of the block (restored after).

    A printed function is replaced by its mutated twin; a case's fields are changed in place (the
    studies hold references to the case objects); ``LENGTHS`` changes the lengths and ``K`` of
    every case that uses them, and ``K_PAPER``.  The disk cache is off and the in-process caches
    of the modules that import :mod:`paper` that can read ``mutant.target`` are cleared on entry and on exit.
    """
    namespace = _materialise(mutant)
    saved_attrs = {}
    saved_fields = []
    env = os.environ.pop(ENV, None)

    def set_attr(name, value):
        saved_attrs.setdefault(name, getattr(paper, name))
        setattr(paper, name, value)

    def set_field(case, field, value):
        saved_fields.append((case, field, getattr(case, field)))
        object.__setattr__(case, field, value)

    try:
        if mutant.target in _CASES:
            case, new = getattr(paper, mutant.target), namespace[mutant.target]
            for f in dataclasses.fields(case):
                if getattr(case, f.name) != getattr(new, f.name):
                    set_field(case, f.name, getattr(new, f.name))
        elif mutant.target == "LENGTHS":
            old_lengths, old_k = paper.LENGTHS, paper.K_PAPER
            set_attr("LENGTHS", namespace["LENGTHS"])
            set_attr("K_PAPER", namespace["K_PAPER"])
            for name in _CASES:
                case = getattr(paper, name)
                if case.lengths == old_lengths:
                    set_field(case, "lengths", namespace["LENGTHS"])
                if case.K == old_k:
                    set_field(case, "K", namespace["K_PAPER"])
        else:
            set_attr(mutant.target, namespace[mutant.target])
        _clear_caches(mutant.target)
        yield
    finally:
        for case, field, value in reversed(saved_fields):
            object.__setattr__(case, field, value)
        for name, value in saved_attrs.items():
            setattr(paper, name, value)
        if env is not None:
            os.environ[ENV] = env
        _clear_caches(mutant.target)


# ----------------------------------------------------------------------------- what a claim takes of paper.printed

class _Recorder(dict):
    """A dict that records the keys taken from it (``[]``; iterating records every key)."""

    def __init__(self, data, seen):
        super().__init__(data)
        self._seen = seen

    def __getitem__(self, key):
        self._seen.add(key)
        return super().__getitem__(key)

    def _all(self):
        self._seen.update(dict.keys(self))

    def __iter__(self):
        self._all()
        return super().__iter__()

    def items(self):
        self._all()
        return super().items()

    def values(self):
        self._all()
        return super().values()


@lru_cache(maxsize=None)
def printed_keys():
    """Claim id -> the keys of :func:`paper.printed` its measurement and judge take (recorded at run time).

    For the claims that :func:`readers` finds reading ``printed`` (symbolic, cheap): each is run once
    with ``paper.printed`` returning a recording dict.
    """
    from .evaluation import all_claims

    original = paper.printed
    out = {}
    for claim in all_claims():
        if "printed" not in readers()[claim.id]:
            continue
        seen = set()
        paper.printed = lambda: _Recorder(original(), seen)
        try:
            _clear_caches("printed")
            claim.judge(claim.measure())
        finally:
            paper.printed = original
            _clear_caches("printed")
        out[claim.id] = frozenset(seen)
    return out


# ----------------------------------------------------------------------------- running the mutants

@dataclass(frozen=True)
class MutantResult:
    """What the claims made of one mutant.

    ``status``: ``"killed"`` (``by`` a claim whose verdict changed or that raised, ``how``),
    ``"survived"`` (every claim in ``ran`` kept its verdict; ``left``: the readers not run within
    the budget of a case-data mutant), or ``"equivalent"`` (the mutated
    printed value is the original's, ``how`` says so; no claim is run).  ``costs``: ``(claim id, CPU seconds)``
    of each claim this run evaluated against the mutant (the profile of the run).
    """

    mutant: Mutant
    status: str
    by: str = ""
    how: str = ""
    ran: tuple = ()
    seconds: float = 0.0
    left: tuple = ()
    costs: tuple = ()


def _changed_keys(mutant, originals=None):
    """The keys of the printed value that the mutant changes (empty: an equivalent mutant); ``None`` if it raises.

    ``originals``: a dict that keeps the value of each unmutated form between calls.
    """
    originals = {} if originals is None else originals
    if mutant.target not in originals:
        originals[mutant.target] = printed_value(mutant.target, getattr(paper, mutant.target))
    original = originals[mutant.target]
    try:
        new = printed_value(mutant.target, _materialise(mutant)[mutant.target])
    except Exception:
        return None
    return {k for k in original if k not in new or differs(new[k], original[k])} | (set(new) - set(original))


def _claims_for(mutant, changed):
    from .evaluation import all_claims

    out = [c for c in all_claims() if mutant.target in readers()[c.id]]
    if mutant.target == "printed" and changed is not None:
        out = [c for c in out if printed_keys()[c.id] & changed]
    return out


#: CPU seconds of claim evaluation after which a case-data mutant stops (the claims not run are listed as such):
#: its readers include the Monte Carlo studies and the MuJoCo runs, minutes each without the disk cache.  CPU
#: time, not wall time: at a load of 8-15 on 2 cores, 20 s of wall time gave a mutant 2-8 s of CPU.
CASE_BUDGET = 20.0


def cpu_seconds():
    """CPU seconds (user + system, all threads) of this process and its finished children: what a budget counts;
    unlike ``time.perf_counter`` it does not grow while the process waits for a core."""
    try:
        import resource
    except ImportError:          # pragma: no cover - not POSIX: this process only
        return time.process_time()
    use = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return sum(u.ru_utime + u.ru_stime for u in use)


def run(selection=None, *, budget=CASE_BUDGET, done=None, costs=None, first=None):
    """Run the claims that read each mutant against it.

    Parameters
    ----------
    selection : iterable of Mutant, optional
        Default: every mutant (:func:`mutants`).
    budget : float or None
        CPU seconds (:func:`cpu_seconds`) of claim evaluation per case-data mutant after which no
        further claim starts, nor one whose CPU time on an earlier mutant exceeds what is left of it
        (:data:`CASE_BUDGET`; ``None``: no limit).  The result lists the claims that ran and the
        readers left (``MutantResult.left``).  The printed forms are always run to the end.
    done : dict, optional
        ``Mutant.key`` -> ids of claims that already ran against it and kept their verdict (the ``ran``
        of a stored run): not run again, and listed first in ``ran`` (to resume undecided mutants).
    costs : dict, optional
        Claim id -> CPU seconds on an earlier mutant (cheapest first), updated in place: shared by calls.
    first : dict, optional
        Target -> {claim id: mutants of that target it killed} (of an earlier run): a mutant's readers run in
        the order of their CPU time per kill on its target, ``cost / (1 + kills)`` (the likeliest cheap kill first).

    Returns
    -------
    tuple of MutantResult
        Claims run cheapest first (CPU time on earlier mutants), up to the first that kills; ``seconds``: CPU.
    """
    from .evaluation import result as transcribed

    # The verdict on the paper as transcribed is the claim's expected one (tests/claims/test_claims.py holds every
    # claim to it): no evaluation of the whole report before the first mutant.  A kill is confirmed after the
    # mutant is taken out against the evaluated verdict (disk-cached), and a claim that disagrees stops the run.
    baseline = {}
    cost = {} if costs is None else costs
    originals = {}      # the value of each printed form as transcribed
    out = []
    for mutant in (mutants() if selection is None else selection):
        changed = _changed_keys(mutant, originals) if mutant.target in FORMS else {"value"}
        if changed is not None and not changed:
            out.append(MutantResult(mutant, "equivalent", how="the mutated printed value equals the original "
                                                               "(SymPy, modulo the Pythagorean identity)"))
            continue
        before = tuple((done or {}).get(mutant.key, ()))
        kills = (first or {}).get(mutant.target, {})
        todo = sorted((c for c in _claims_for(mutant, changed) if c.id not in before),
                      key=lambda c: cost.get(c.id, 0.0) / (1 + kills.get(c.id, 0)))
        for claim in todo:
            baseline.setdefault(claim.id, claim.expected)
        ran, result, spent = list(before), None, []
        with applied(mutant):
            t0 = cpu_seconds()                   # claim evaluation only, not putting the mutant in place
            for claim in todo:
                if budget is not None and mutant.target in CASE_DATA:
                    left = budget - (cpu_seconds() - t0)
                    if left <= 0 or cost.get(claim.id, 0.0) > left:
                        continue                                           # too dear: a cheaper one may follow
                t = cpu_seconds()
                ran.append(claim.id)
                try:
                    verdict = claim.judge(claim.measure())[0]
                except Exception as exc:         # the mutant broke the evidence outright
                    result = ("killed", claim.id, f"raises {type(exc).__name__}: {str(exc).splitlines()[0][:80]}"
                              if str(exc) else f"raises {type(exc).__name__}")
                else:
                    if verdict != baseline[claim.id]:
                        result = ("killed", claim.id, f"{baseline[claim.id]} -> {verdict}")
                finally:
                    cost[claim.id] = cpu_seconds() - t
                    spent.append((claim.id, round(cost[claim.id], 3)))
                if result:
                    break
        if result and result[1] in baseline and transcribed(result[1]).verdict != baseline[result[1]]:
            raise RuntimeError(f"{result[1]}: the verdict on the paper as transcribed is not the expected "
                               f"{baseline[result[1]]} (make test first)")
        status, by, how = result or ("survived", "", "")
        left = tuple(c.id for c in todo if c.id not in ran) if status == "survived" else ()
        out.append(MutantResult(mutant, status, by, how, tuple(ran), cpu_seconds() - t0, left, tuple(spent)))
    return tuple(out)


@disk_cached
def all_results(part="forms"):
    """:func:`run` over the mutants of ``part`` (cached on disk: the tests and the report share one run).

    ``"forms"``: the printed forms (:data:`FORMS`), in ``make test``; ``"cases"``: the case data
    (:data:`CASE_DATA`), whose readers are the simulations, Monte Carlo studies and MuJoCo runs of the
    whole report, each recomputed without the disk cache: in ``make mutation-cases``, which stores the
    run (:mod:`claims.printed_mutation_store`).
    """
    names = {"forms": FORMS, "cases": CASE_DATA}[part]
    return run([m for m in mutants() if m.target in names])


def summary(results=None):
    """The kill rate and its counts, overall and for the printed forms and the case data apart.

    Returns
    -------
    dict
        ``"all"``, ``"forms"``, ``"cases"``: dicts of ``mutants``, ``killed``, ``equivalent``,
        ``survived``, ``undecided`` (of the survivors, those with readers left by the budget: they may
        still be killed) and ``kill_rate`` (killed / non-equivalent, an undecided mutant counted as a
        survivor); ``"by_claim"``: claim id -> mutants it killed; ``"survivors"``: the surviving
        :class:`MutantResult` s.
    """
    results = all_results("forms") if results is None else results

    def counts(rs):
        n = {k: sum(r.status == k for r in rs) for k in ("killed", "equivalent", "survived")}
        live = n["killed"] + n["survived"]
        return {"mutants": len(rs), **n, "undecided": sum(r.status == "survived" and bool(r.left) for r in rs),
                "kill_rate": n["killed"] / live if live else 1.0}

    by_claim = {}
    for r in results:
        if r.status == "killed":
            by_claim[r.by] = by_claim.get(r.by, 0) + 1
    return {"all": counts(results), "forms": counts([r for r in results if r.mutant.target in FORMS]),
            "cases": counts([r for r in results if r.mutant.target in CASE_DATA]), "by_claim": by_claim,
            "survivors": tuple(r for r in results if r.status == "survived")}
