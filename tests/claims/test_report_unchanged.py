"""The report is byte-identical to the one of main before the package was split into subpackages.

``tests/data/report-165a309.json`` is ``python -m passive_last_joint report --json`` of commit 165a309,
generated once before any code moved.  The reorganisation may move code, not numbers: every
measured value and verdict must come out the same.  (A later change that moves a number on
purpose replaces this file, and says why in its commit.)
"""

from __future__ import annotations

import json
from pathlib import Path

from passive_last_joint import claims

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "report-165a309.json"


def test_report_json_is_byte_identical_to_the_reference():
    text = json.dumps([r.as_dict() for r in claims.evaluate()], indent=2, ensure_ascii=False) + "\n"
    expected = REFERENCE.read_text(encoding="utf-8")
    if text != expected:
        new, old = json.loads(text), json.loads(expected)
        changed = [f"{a['id']}: {b['measured']!r} -> {a['measured']!r}" for a, b in zip(new, old) if a != b]
        raise AssertionError(f"{len(changed)} claim(s) changed:\n" + "\n".join(changed[:10]))
