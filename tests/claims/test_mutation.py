"""Every claim can fail: its evidence broken on purpose (``Claim.mutate``) changes its verdict.

For a symbolic claim the mutation perturbs the printed form by a small term; for a numeric one
it carries the measured quantity outside its tolerance.  The test is generic: it covers every
claim of ``claims.all_claims()``, including claims added later.
"""

from __future__ import annotations

import dataclasses
import pickle

import pytest

from passive_last_joint import claims


def verdict_changes(claim, value):
    """True when ``claim.judge`` gives another verdict on ``claim.mutate(value)`` than on ``value``,
    and the mutation left ``value`` itself alone."""
    before = claim.judge(value)[0]
    snapshot = pickle.dumps(value)
    mutated = claim.judge(claim.mutate(value))[0]
    untouched = pickle.dumps(value) == snapshot and claim.judge(value)[0] == before
    return mutated != before and untouched


@pytest.fixture(scope="module")
def values():
    return {r.id: r.value for r in claims.evaluate()}


@pytest.mark.parametrize("claim", claims.all_claims(), ids=lambda c: c.id)
def test_claim_names_its_evidence_and_a_mutation(claim):
    assert claim.evidence in claims.EVIDENCE, f"{claim.id}: evidence {claim.evidence!r}"
    assert callable(claim.mutate), f"{claim.id}: no mutation"


@pytest.mark.parametrize("claim", claims.all_claims(), ids=lambda c: c.id)
def test_the_mutation_changes_the_verdict(values, claim):
    assert verdict_changes(claim, values[claim.id]), (
        f"{claim.id}: the verdict {claim.judge(values[claim.id])[0]} survives its mutation")


def test_the_check_fails_a_claim_that_cannot_fail(values):
    """An identity mutation, a judge that ignores its value, or a mutation that edits the value in place fail."""
    some = claims.all_claims()[0]
    identity = dataclasses.replace(some, mutate=lambda v: v)
    assert not verdict_changes(identity, values[some.id])
    constant = dataclasses.replace(some, judge=lambda v: (claims.REPRODUCED, "always"))
    assert not verdict_changes(constant, values[some.id])

    box = {"x": 0.0}
    def in_place(v):
        v["x"] = 1.0
        return v
    in_place_claim = dataclasses.replace(some, judge=lambda v: claims.within(0.5)(v["x"]), mutate=in_place)
    assert not verdict_changes(in_place_claim, box)


@pytest.mark.parametrize("helper, value, changed", [
    (claims.scaled(2.0, 1), (1.0, (3.0, 4.0)), (1.0, (6.0, 8.0))),
    (claims.scaled(0.5, "a", 0), {"a": (4.0, 1.0), "b": 2.0}, {"a": (2.0, 1.0), "b": 2.0}),
    (claims.past(1e-3, 0), (0.0, "completed"), (1e-2, "completed")),
])
def test_numeric_mutations_reach_one_entry(helper, value, changed):
    assert helper(value) == changed


def test_plus_small_term_breaks_an_exact_identity():
    import sympy as sp
    zero = {"a": sp.zeros(2, 1), "b": sp.Integer(0)}
    assert claims.symbolic_identity(zero)[0] == claims.REPRODUCED
    assert claims.symbolic_identity(claims.plus_small_term(zero))[0] == claims.NOT_REPRODUCED
    assert zero["a"] == sp.zeros(2, 1)
