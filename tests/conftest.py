"""Shared pytest set-up, and fixtures of the paper's cases (passive_last_joint.paper.CASES)."""

import os
import sys

import pytest

from passive_last_joint import paper


def pytest_configure(config):
    # tests/book/test_browser.py: run after the book build (`make test`), deselected
    # in the unit stage with -m "not browser".
    config.addinivalue_line(
        "markers", "browser: opens the built book (_build/html) in headless Chromium"
    )
    # tests/book/test_pdf.py: run after `make pdf` (`make test`), deselected with -m "not pdf".
    config.addinivalue_line("markers", "pdf: reads the book's PDF (_build/html/book.pdf)")
    # tests/book/test_reproducible.py: the whole report recomputed without the cache; its own
    # target, `make test-reproducible` (run by .ci/run), deselected from make test with -m "not reproducible".
    config.addinivalue_line("markers", "reproducible: recomputes the whole report (make test-reproducible)")
    _forget_what_the_parent_computed()


def _forget_what_the_parent_computed():
    """Under mutmut (``make mutation``), empty the in-memory caches of the mutated layers first.

    mutmut 3 runs the suite once in its own process (the stats and the clean run), then forks one
    child per mutant and runs the tests there with ``MUTANT_UNDER_TEST`` naming the mutant.  The
    child inherits every ``lru_cache`` the parent filled: ``maps.flat.compiled_maps()`` holds the
    functions that the unmutated ``_lambdify`` built, so a mutant of ``_lambdify`` (or of any function
    that only a cached builder of ``planning/`` or ``maps/`` calls) would never run and would
    "survive" whatever the tests check.  Emptying the caches of those modules makes the child build
    them again, through the mutant.  Outside a mutant's run this does nothing.
    """
    if "__mutmut_" not in os.environ.get("MUTANT_UNDER_TEST", ""):
        return
    for name, module in list(sys.modules.items()):
        if module is None or not name.startswith(("passive_last_joint.planning", "passive_last_joint.maps")):
            continue
        for obj in list(vars(module).values()):
            if callable(getattr(obj, "cache_clear", None)) and getattr(obj, "__module__", None) == name:
                obj.cache_clear()


# ----------------------------------------------------------------- the paper's cases

@pytest.fixture(scope="session")
def zero_gravity_plan():
    """The plan of section 5.1.1 (paper.ZERO_GRAVITY)."""
    return paper.case_plan(paper.ZERO_GRAVITY)


@pytest.fixture(scope="session")
def zero_gravity_arm():
    """The 3R arm of section 5.1.1 (paper.ZERO_GRAVITY)."""
    return paper.case_arm(paper.ZERO_GRAVITY)


@pytest.fixture(scope="session")
def zero_gravity(zero_gravity_plan, zero_gravity_arm):
    """``(plan, arm)`` of section 5.1.1."""
    return zero_gravity_plan, zero_gravity_arm


@pytest.fixture(scope="session")
def swing_up_plan():
    """The two-phase swing-up plan of section 5.2.1 (paper.SWING_UP)."""
    return paper.case_plan(paper.SWING_UP)


@pytest.fixture(scope="session")
def swing_up_arm():
    return paper.case_arm(paper.SWING_UP)


@pytest.fixture(scope="session", params=paper.CASES, ids=lambda c: c.name)
def paper_case(request):
    """Each case of paper.CASES as ``(case, plan, arm)``."""
    case = request.param
    return case, paper.case_plan(case), paper.case_arm(case)
