"""Chapter 10's judges on hand-made values (every claim's mutation is checked in test_mutation.py)."""

from passive_last_joint.claims import registry
from passive_last_joint.claims import robustness as cr


def test_mismatch_judge_on_counts():
    ok = ((0.01, 2000, 0, 0.0, 0.002), (0.05, 2000, 10, 0.0, 0.004))      # 0.5 %: upper bound 0.9 % < 5 %
    assert cr._judge_mismatch(ok)[0] == registry.REPRODUCED
    assert cr._judge_mismatch(((0.01, 20, 0, 0.0, 0.002),))[0] == registry.NOT_REPRODUCED  # 0/20: bound 16 %
    assert cr._judge_mismatch(((0.01, 2000, 0, 0.0, 0.002), (0.05, 2000, 400, 0.1, 0.004)))[0] == registry.PARTLY


def test_map_judge_on_a_hand_made_map():
    factors = tuple(0.9 + 0.01 * k for k in range(21))               # 0.90 .. 1.10, nominal in the middle
    every = (0,) * 21
    l3 = tuple(1 if k >= 13 else 0 for k in range(21))               # fails from l3 = 1.03 on
    assert cr._judge_map((factors, every, every, 0.1, 1.0))[0] == registry.REPRODUCED
    assert cr._judge_map((factors, every, l3, 0.1, 0.5))[0] == registry.PARTLY
    assert cr._completed_span(factors, l3) == (factors[0], factors[12])
