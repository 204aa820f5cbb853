"""What a claim is: :class:`Claim`, its :class:`ClaimResult`, the verdicts, the common judges and mutations.

A judge maps a measured value to ``(verdict, measured text)``.  A mutation maps a measured value
to the same value with its evidence broken on purpose (:func:`plus_small_term` for a symbolic
residual, :func:`scaled` and :func:`past` for a number judged against a threshold or a tolerance):
``tests/claims/test_mutation.py`` requires every claim's verdict to change under its mutation.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from typing import Callable

__all__ = ["Claim", "ClaimResult", "REPRODUCED", "PARTLY", "NOT_REPRODUCED", "EVIDENCE", "INDEPENDENT_EVIDENCE",
           "CONSISTENCY", "OWN_FINDINGS", "is_own_finding", "symbolic_identity", "within", "plus_small_term", "scaled",
           "past", "paper_section"]

REPRODUCED, PARTLY, NOT_REPRODUCED = "[Re]", "[~Re]", "[¬Re]"

#: Evidence that holds by construction: the project agrees with itself (a check of the method's own
#: bookkeeping, a scaling law, a condition the planner imposes).  Counted apart from reproductions (issue 20).
CONSISTENCY = "consistency"

#: Evidence that could come out otherwise: an exact derivation compared with the printed form, a
#: second computation by another route, a simulation of the full arm, or a number printed in the paper.
INDEPENDENT_EVIDENCE = ("derivation", "independent computation", "simulation", "paper's number")

#: What a claim's verdict rests on: one kind of independent evidence, or consistency.
EVIDENCE = (*INDEPENDENT_EVIDENCE, CONSISTENCY)

#: Claims on statements the paper does not make: the digital control rates and the engine's step of
#: chapter 12, the project's own robustness thresholds of chapter 10, the optimisations "beyond the
#: paper" of chapter 9 and the cost of the single-phase swing-ups of chapter 13.  The report counts them as the project's own findings, not as reproductions.
OWN_FINDINGS = frozenset({
    "engine-open-loop", "engine-closed-loop-limit", "engine-step", "engine-tracking-1khz", "engine-tracking-50hz",
    "robust-mismatch-zero-g", "robust-mismatch-inverted", "robust-noise", "robust-map-zero-g", "robust-map-inverted",
    "robust-saturation-scale", "opt-zero-gravity", "opt-inverted", "via-straight-line", "sec6-swing-cost",
    "mt-feasible", "mt-mujoco", "mt-richer", "mt-ocp-rho", "mt-ocp-time",
    "scorecard-overall", "scorecard-delay", "scorecard-mujoco",
})


def is_own_finding(claim_id):
    """True for a claim on a statement the paper does not make (:data:`OWN_FINDINGS`)."""
    return claim_id in OWN_FINDINGS


@dataclass(frozen=True)
class Claim:
    """A claim of the paper and how it is checked.

    Attributes
    ----------
    id : str
        Short stable identifier, e.g. ``"eq16"``.
    claim : str
        The claim in our words.
    where : str
        Where in the paper.
    measure : callable () -> value
    judge : callable (value) -> (verdict, measured text)
    expected : str
        The verdict we expect, asserted by the tests (a change in it is news).
    errata : str
        Errata entry label when the paper prints something wrong.
    evidence : str
        What the verdict rests on, one of :data:`EVIDENCE`.
    mutate : callable (value) -> value, optional
        The measured evidence broken on purpose (a printed form perturbed by a small term, a
        measured quantity scaled outside its tolerance): ``judge(mutate(value))`` must give
        another verdict than ``judge(value)``, or the claim could not fail
        (``tests/claims/test_mutation.py``).
    """

    id: str
    claim: str
    where: str
    measure: Callable
    judge: Callable
    expected: str
    errata: str = ""
    evidence: str = ""
    mutate: Callable | None = None


@dataclass(frozen=True)
class ClaimResult:
    id: str
    claim: str
    where: str
    measured: str
    verdict: str
    value: object
    errata: str = ""

    evidence: str = ""

    @property
    def source(self):
        """``"project's own finding"`` for a claim of :data:`OWN_FINDINGS`, else ``"paper"``."""
        return "project's own finding" if is_own_finding(self.id) else "paper"

    def as_dict(self):
        return {"id": self.id, "claim": self.claim, "where": self.where, "measured": self.measured,
                "verdict": self.verdict, "errata": self.errata, "evidence": self.evidence,
                "section": paper_section(self.where), "source": self.source}


def _entries(value):
    """The scalar entries of a residual: an expression, a Matrix, or a dict / sequence of them."""
    if isinstance(value, dict):
        return [e for v in value.values() for e in _entries(v)]
    if isinstance(value, (list, tuple)):
        return [e for v in value for e in _entries(v)]
    if hasattr(value, "is_Matrix") and value.is_Matrix:
        return list(value)
    return [value]


def symbolic_identity(value):
    """Judge for an exact symbolic comparison: reproduced when every entry of the residual is 0.

    ``value`` is the residual derived - printed (an expression, a Matrix, or a dict / sequence
    of them), already reduced (e.g. by :func:`derivation.linearization.trig_difference`), so
    that a small term added to the printed form (:func:`plus_small_term`) shows.  A bare bool
    (``True`` for derived = printed) is accepted too, but no mutation can reach it.
    """
    if isinstance(value, bool):
        ok = value
    else:
        import sympy as sp
        ok = all(sp.sympify(e) == 0 for e in _entries(value))
    return (REPRODUCED, "derived = printed (exact)") if ok else (NOT_REPRODUCED, "derived != printed")


def within(tol, unit="", fmt=".2e"):
    """Judge: reproduced when the measured number is at most ``tol``."""
    def judge(value):
        v = float(value)
        return (REPRODUCED if v <= tol else NOT_REPRODUCED), f"{v:{fmt}}{unit} (tolerance {tol:g}{unit})"
    return judge


# ----------------------------------------------------------------- mutations: the evidence broken on purpose

def _update(value, path, fn):
    """``value`` with the entry at ``path`` (keys, indices or attribute names) replaced by ``fn(entry)``."""
    if not path:
        return fn(value)
    key, rest = path[0], path[1:]
    if isinstance(value, dict):
        return {**value, key: _update(value[key], rest, fn)}
    if isinstance(value, tuple) and hasattr(value, "_fields"):             # a NamedTuple
        name = value._fields[key] if isinstance(key, int) else key
        return value._replace(**{name: _update(getattr(value, name), rest, fn)})
    if isinstance(value, (tuple, list)):
        items = list(value)
        items[key] = _update(items[key], rest, fn)
        return type(value)(items)
    if dataclasses.is_dataclass(value):
        return dataclasses.replace(value, **{key: _update(getattr(value, key), rest, fn)})
    raise TypeError(f"cannot reach {key!r} in a {type(value).__name__}")


def _each(v, fn):
    """``fn`` on a number, or on every number of a tuple / list (arrays broadcast)."""
    return type(v)(_each(e, fn) for e in v) if isinstance(v, (tuple, list)) else fn(v)


def plus_small_term(value):
    """Mutation of a symbolic claim: the printed form perturbed by a small term (``epsilon / 10^6``).

    Adds the term to the first entry of the residual derived - printed (an expression, a Matrix,
    or a dict / sequence of them, as :func:`symbolic_identity` reads it).
    """
    import sympy as sp

    term = sp.Symbol("epsilon") / 10**6

    def first(v):
        if isinstance(v, dict):
            k = next(iter(v))
            return {**v, k: first(v[k])}
        if isinstance(v, (list, tuple)):
            return type(v)([first(v[0]), *v[1:]])
        if hasattr(v, "is_Matrix") and v.is_Matrix:
            m = sp.Matrix(v)
            m[0] = m[0] + term
            return m
        return sp.sympify(v) + term
    return first(value)


def scaled(factor, *path):
    """Mutation of a numeric claim: the measured quantity at ``path`` (every number, if a sequence) times ``factor``.

    For a quantity judged against a threshold: choose ``factor`` to carry it across.
    """
    return lambda value: _update(value, path, lambda v: _each(v, lambda e: e * factor))


def past(tol, *path):
    """Mutation of a numeric claim: the measured difference at ``path`` grown to ten times its tolerance.

    For a difference (between two routes, or from a printed number) that is judged against ``tol``
    and may be exactly 0, where no factor could move it.
    """
    return lambda value: _update(value, path, lambda v: _each(v, lambda e: abs(e) + 10 * tol))


# ----------------------------------------------------------------- where in the paper

#: The paper's sections, for grouping the report.
PAPER_SECTIONS = {
    "abstract": "Abstract", "1": "1. Introduction", "2": "2. Background on feedback linearization",
    "2.1": "2.1. Dynamic feedback linearization vs. differential flatness",
    "3": "3. Dynamic model of (n-1)X_a-R_u planar robots", "3.1": "3.1. Partial feedback linearization",
    "4": "4. Design of a linearizing dynamic feedback", "5": "5. Trajectory planning and control",
    "5.1": "5.1. The zero gravity case", "5.1.1": "5.1.1. Numerical results (zero gravity)",
    "5.2": "5.2. The nonzero gravity case", "5.2.1": "5.2.1. Numerical results (gravity)",
    "6": "6. Conclusions", "6.1": "6.1. Extensions",
}

#: Numbered equations by section: (last equation number, section).
_EQUATION_SECTIONS = ((5, "2"), (9, "3"), (12, "3.1"), (24, "4"), (26, "5"), (29, "5.1"))


def paper_section(where):
    """The paper's section of a claim's ``where`` text, a key of :data:`PAPER_SECTIONS` (or ``""``).

    The first section named (``"sec. 5.1.1, Fig. 4"`` -> ``"5.1.1"``); else the section of the
    first numbered equation (``"eqs. (21)-(22)"`` -> ``"4"``); else ``"abstract"`` when the text
    names it; else ``""`` (``tests/claims`` requires a section for every claim).
    """
    m = re.search(r"secs?\.\s*(\d+(?:\.\d+)*)", where)
    if m and m.group(1) in PAPER_SECTIONS:
        return m.group(1)
    m = re.search(r"\((\d+)\)", where)
    if m:
        n = int(m.group(1))
        for last, section in _EQUATION_SECTIONS:
            if n <= last:
                return section
    return "abstract" if "abstract" in where.lower() else ""
