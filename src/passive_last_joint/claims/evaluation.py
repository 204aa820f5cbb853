"""Every claim of every section, run once per process (and across processes with the disk cache)."""

from __future__ import annotations

from functools import lru_cache

from ..util.cache import disk_cached
from . import engine, figures, flatness, free_parameters, gravity, linearization, regularity, robots, robustness, zero_gravity
from . import conclusions, figure_statements, gravity_planning, minimum_time, printed_parts, structure, transfers
from . import scorecard
from .registry import ClaimResult

__all__ = ["SECTIONS", "all_claims", "evaluate", "result"]

#: The section modules, in the order of the report: each defines a tuple ``CLAIMS``.
SECTIONS = (linearization, figures, regularity, printed_parts, zero_gravity, gravity, flatness, free_parameters,
            robustness, robots, engine, structure, figure_statements, gravity_planning, conclusions, minimum_time,
            transfers, scorecard)


@lru_cache(maxsize=None)
def all_claims():
    """Every claim, section by section in the order of :data:`SECTIONS`."""
    out = []
    for section in SECTIONS:
        out.extend(section.CLAIMS)
    ids = [c.id for c in out]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise ValueError(f"duplicate claim ids: {sorted(dup)}")
    return tuple(out)


@lru_cache(maxsize=None)
def evaluate(ids=None):
    """Run the claims (all, or those with the given ids, in registry order).

    Cached per process, and across processes claim by claim when ``PASSIVE_LAST_JOINT_CACHE``
    is set (:mod:`util.cache`): the report's evaluation of every claim reads each claim that a
    chapter or a test of the same sources already evaluated, alone or in any group of ids.

    Parameters
    ----------
    ids : tuple of str, optional

    Returns
    -------
    tuple of ClaimResult
    """
    registry = all_claims()
    if ids is not None:
        unknown = set(ids) - {c.id for c in registry}
        if unknown:
            raise ValueError(f"unknown claim id(s): {sorted(unknown)}")
        registry = [c for c in registry if c.id in set(ids)]
    return tuple(_result(c.id) for c in registry)


@lru_cache(maxsize=None)
def _result(claim_id):
    """One claim's record, once per process (and across processes with the disk cache)."""
    return _measure_and_judge(claim_id)


@disk_cached
def _measure_and_judge(claim_id):
    c = next(c for c in all_claims() if c.id == claim_id)
    value = c.measure()
    verdict, measured = c.judge(value)
    return ClaimResult(c.id, c.claim, c.where, measured, verdict, value, c.errata, c.evidence)


def result(claim_id):
    """The result of one claim (for gluing in a chapter)."""
    return evaluate((claim_id,))[0]
