"""The engine claims' judges read what they claim (their mutations are checked with every claim's in test_mutation.py)."""

from passive_last_joint.claims import engine
from passive_last_joint.claims.registry import NOT_REPRODUCED, PARTLY, REPRODUCED


def test_tracking_judge_grades():
    judge = engine.CLAIMS[-1].judge
    assert judge({"a": ("completed", 5e-4), "b": ("completed", 1e-4)})[0] == REPRODUCED
    assert judge({"a": ("completed", 5e-2), "b": ("completed", 1e-4)})[0] == PARTLY
    assert judge({"a": ("singular", float("inf")), "b": ("completed", 1e-4)})[0] == NOT_REPRODUCED
