"""What a claim is: :class:`Claim`, its :class:`ClaimResult`, the verdicts and the common judges."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

__all__ = ["Claim", "ClaimResult", "REPRODUCED", "PARTLY", "NOT_REPRODUCED", "EVIDENCE", "symbolic_identity",
           "within"]

REPRODUCED, PARTLY, NOT_REPRODUCED = "[Re]", "[~Re]", "[¬Re]"

#: What a claim's verdict rests on: an exact derivation, a second computation by another route,
#: a simulation of the full arm, or a number printed in the paper.
EVIDENCE = ("derivation", "independent computation", "simulation", "paper's number")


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

    def as_dict(self):
        return {"id": self.id, "claim": self.claim, "where": self.where, "measured": self.measured,
                "verdict": self.verdict, "errata": self.errata}


def symbolic_identity(value):
    """Judge for an exact symbolic comparison (``True`` when derived = printed)."""
    return (REPRODUCED, "derived = printed (exact)") if value else (NOT_REPRODUCED, "derived != printed")


def within(tol, unit="", fmt=".2e"):
    """Judge: reproduced when the measured number is at most ``tol``."""
    def judge(value):
        v = float(value)
        return (REPRODUCED if v <= tol else NOT_REPRODUCED), f"{v:{fmt}}{unit} (tolerance {tol:g}{unit})"
    return judge
