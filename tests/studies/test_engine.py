"""The engine study: its cases, the sample-rate table and what is read from it."""

import numpy as np
import pytest

from passive_last_joint import paper
from passive_last_joint.studies import engine as E


def test_cases_start_where_the_paper_starts():
    c = E.case("tracking")
    x, y, th = c.arm.forward_kinematics(c.q0)
    assert np.allclose([x, y, np.degrees(th)], paper.TRACKING_START) and c.xi0 == -0.1 and c.eta0 == 0.0
    z = E.case("zero")
    assert np.allclose(z.arm.forward_kinematics(z.q0), (0.5, 1.0, 0.0), atol=1e-12)
    with pytest.raises(ValueError, match="case"):
        E.case("nope")


def test_rate_study_covers_every_case_and_rate():
    runs = E.rate_study()
    assert {(r.case, r.rate) for r in runs} == {(c, rate) for c in E.CASES for rate in E.RATES}
    for r in runs:
        assert np.isfinite(r.min_abs_rho) and np.isfinite(r.max_cp_error)
        assert (r.status == "completed") == np.isfinite(r.final_cp_error)


def test_lowest_rate_needs_every_higher_rate_to_pass():
    runs = {(r.case, r.rate): r for r in E.rate_study()}
    for name in E.CASES:
        low = E.lowest_rate(name)
        if low is None:
            assert runs[(name, E.RATES[0])].status != "completed"
            continue
        assert all(runs[(name, rate)].status == "completed" for rate in E.RATES if rate >= low)
        below = [rate for rate in E.RATES if rate < low]
        assert not below or runs[(name, max(below))].status != "completed"
    assert E.lowest_rate("slow", tolerance=0.0) is None


def test_comparison_pairs_share_their_times():
    c = E.comparison("fast")
    assert np.array_equal(c.open_mj.t, c.open_ref.t) and np.array_equal(c.closed_mj.t, c.closed_ref.t)
    assert 0 < c.open_cp_gap < 1e-2 and 0 < c.closed_cp_gap < 0.05


def test_hold_scales_read_the_plan():
    s = E.hold_scales("slow")
    assert s["min_abs_rho"] == pytest.approx(paper.G, rel=1e-3) and s["max_dtau"] > 0
