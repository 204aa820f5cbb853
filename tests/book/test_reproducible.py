"""Two runs give the same numbers: the reproduction report is deterministic.

``python -m passive_last_joint report --json`` runs every claim of the paper
and prints what was measured and the verdicts; the book glues the same
numbers. Two fresh processes must print exactly the same bytes. They run
with different ``PYTHONHASHSEED`` values, so that a result depending on the
iteration order of a set or of a dict built from one shows up here. The second
process ignores the results cache (``PASSIVE_LAST_JOINT_CACHE``) and computes
every study itself, so that a study whose result differs between processes
shows up too.

The second process recomputes the whole report (minutes on two cores), so this test is marked
``reproducible`` and runs in its own target, ``make test-reproducible``, which ``.ci/run`` runs after
``make test`` (issue 21: ``make test`` right after ``make book`` stays short).

(Whole builds of the book are compared page by page by
``make check-reproducible``, see tools/compare_builds.py.)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT = 900  # seconds for one report


def _start(hash_seed: str, use_cache: bool = True) -> subprocess.Popen:
    env = dict(os.environ, PYTHONHASHSEED=hash_seed, MPLBACKEND="Agg")
    if not use_cache:
        env.pop("PASSIVE_LAST_JOINT_CACHE", None)
    return subprocess.Popen(
        [sys.executable, "-m", "passive_last_joint", "report", "--json"],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )


@pytest.mark.reproducible
def test_report_json_is_identical_in_two_fresh_processes():
    runs = [_start("1"), _start("2", use_cache=False)]  # side by side: the machine has two cores
    outputs = []
    for proc in runs:
        out, err = proc.communicate(timeout=TIMEOUT)
        assert proc.returncode == 0, f"report --json failed ({proc.returncode}):\n{err.decode()[-3000:]}"
        outputs.append(out)
    first, second = outputs
    claims = json.loads(first)
    assert claims, "report --json printed no claim"
    if first != second:
        a, b = json.loads(first), json.loads(second)
        detail = "the JSON differs"
        if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
            diffs = [(x, y) for x, y in zip(a, b) if x != y]
            detail = f"{len(diffs)} claim(s) differ, first: {diffs[0][0]!r}\n  vs {diffs[0][1]!r}"
        raise AssertionError(f"two runs of `report --json` differ: {detail}")
