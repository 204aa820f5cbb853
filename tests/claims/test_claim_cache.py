"""Claims are kept in the results cache one by one: the report reads what the chapters evaluated.

``make book`` executes the report after the chapters (tools/book_cache.py ``LAST``); its
``claims.evaluate()`` must then read from the disk each claim that a chapter evaluated, alone
(``claims.result``) or in a group of ids, instead of measuring it again.
"""

import dataclasses

import pytest

from passive_last_joint import claims
from passive_last_joint.claims import evaluation
from passive_last_joint.util import cache


def _forget():
    """What a new process knows: nothing in memory, only the disk."""
    evaluation.evaluate.cache_clear()
    evaluation._result.cache_clear()


@pytest.fixture
def fresh_process(monkeypatch, tmp_path):
    monkeypatch.setenv(cache.ENV, str(tmp_path))
    _forget()
    yield
    _forget()


def _measured_no_more(monkeypatch, ids):
    """Every claim of ``ids`` raises if it is measured again."""
    def again():
        raise AssertionError("measured again")

    broken = tuple(dataclasses.replace(c, measure=again) if c.id in ids else c for c in evaluation.all_claims())
    monkeypatch.setattr(evaluation, "all_claims", lambda: broken)


def test_each_claim_a_process_evaluated_is_read_by_the_next(fresh_process, monkeypatch):
    alone = claims.result("eqb")                        # a chapter glues one claim
    group = claims.evaluate(("eq16", "eq19"))           # another evaluates a group
    _forget()                                           # the report, in its own process
    _measured_no_more(monkeypatch, {"eqb", "eq16", "eq19", "eq20"})
    again = claims.evaluate(("eqb", "eq16", "eq19"))
    assert {r.id: (r.verdict, r.measured) for r in again} == {r.id: (r.verdict, r.measured) for r in (alone, *group)}
    with pytest.raises(AssertionError, match="measured again"):   # one no process evaluated: measured
        claims.evaluate(("eqb", "eq20"))


def test_without_the_cache_every_process_measures(monkeypatch):
    monkeypatch.delenv(cache.ENV, raising=False)
    _forget()
    try:
        claims.result("eqb")
        _forget()
        _measured_no_more(monkeypatch, {"eqb"})
        with pytest.raises(AssertionError, match="measured again"):
            claims.result("eqb")
    finally:
        _forget()
