"""The scorecard's claims (issue 24): their expected verdicts, their mutations, their label as own findings.

Only these three claims are evaluated (the full report's tests evaluate every claim).
"""

import pytest

from passive_last_joint.claims import registry
from passive_last_joint.claims import scorecard as cs

from test_mutation import verdict_changes


@pytest.mark.parametrize("claim", cs.CLAIMS, ids=lambda c: c.id)
def test_verdict_mutation_and_label(claim):
    value = claim.measure()
    assert claim.judge(value)[0] == claim.expected
    assert verdict_changes(claim, value)
    assert registry.is_own_finding(claim.id)
    assert claim.evidence in registry.EVIDENCE
