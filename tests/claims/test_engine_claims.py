"""The engine claims can fail: each one's mutation changes its verdict, and the judges read what they claim."""

import pytest

from passive_last_joint.claims import engine
from passive_last_joint.claims.registry import EVIDENCE, NOT_REPRODUCED, PARTLY, REPRODUCED


@pytest.mark.parametrize("claim", engine.CLAIMS, ids=lambda c: c.id)
def test_mutation_changes_the_verdict(claim):
    assert claim.evidence in EVIDENCE and claim.mutate is not None
    value = claim.measure()
    assert claim.judge(value)[0] == claim.expected
    assert claim.judge(claim.mutate(value))[0] != claim.judge(value)[0]


def test_tracking_judge_grades():
    judge = engine.CLAIMS[-1].judge
    assert judge({"a": ("completed", 5e-4), "b": ("completed", 1e-4)})[0] == REPRODUCED
    assert judge({"a": ("completed", 5e-2), "b": ("completed", 1e-4)})[0] == PARTLY
    assert judge({"a": ("singular", float("inf")), "b": ("completed", 1e-4)})[0] == NOT_REPRODUCED
