"""planning.precision's refusals at their edges (issue 20, the library under mutation).

Expected values: the refusal messages as documented, the closed ranges K_RANGE and RHO_TINY, and
the duration range checked against its definition (every term C[k, m] beta_k D^(k - m) of the
module docstring within PLAN_LIMIT just inside the range, one beyond it just outside).
"""

import math

import numpy as np
import pytest

from passive_last_joint.planning import precision as PR


def _largest_term(beta, D):
    C = PR._term_bounds()
    return max(C[k, m] * beta[k] * D ** (k - m) for k in range(4) for m in range(5) if beta[k])


@pytest.mark.parametrize("beta", [[0, 0, 0, 1e50], [1e57, 0, 0, 0], [0, 3e40, 0, 2e45], [0, 0, 10 ** (60 - math.log10(420) - 0.5), 0]])
def test_duration_range_is_where_every_term_is_within_the_limit(beta):
    lo, hi = PR.duration_range(beta)
    assert 1e-70 <= lo < hi <= 1e70
    assert _largest_term(beta, lo * 1.001) <= PR.PLAN_LIMIT and _largest_term(beta, hi / 1.001) <= PR.PLAN_LIMIT
    if lo > 1e-70:
        assert _largest_term(beta, lo / 1.01) > PR.PLAN_LIMIT
    if hi < 1e70:
        assert _largest_term(beta, hi * 1.01) > PR.PLAN_LIMIT


def test_duration_range_is_empty_when_the_data_alone_are_too_large():
    assert PR.duration_range([1e61, 0, 0, 0]) == (math.inf, 0.0)


def test_K_range_is_closed_and_refused_in_one_line():
    assert PR.check_K_representable(1e-50) == 1e-50 and PR.check_K_representable(1e50) == 1e50
    with pytest.raises(ValueError, match=r"^K = 1e\+51 m: double precision cannot plan with K outside "
                                         r"\[1e-50, 1e\+50\] m \(the maps \(23\) divide by K and its powers\)$"):
        PR.check_K_representable(1e51)


def test_rho_tiny_at_both_knots_of_a_later_phase_is_refused():
    PR.check_rho_representable([0.0, 1.0], [1e-60, 1e-60])          # RHO_TINY itself passes
    with pytest.raises(ValueError, match=r"^\|rho\| = \|xi \+ g0 sin\(theta\)\| is 0 and 0 m/s\^2 at the knots of "
                                         r"phase 1 \[1, 2\] s, below 1e-60 m/s\^2: double precision cannot plan"):
        PR.check_rho_representable([0.0, 1.0, 2.0], [1.0, 0.0, 0.0])


def _knots(*big):
    """Three knots of small data, then entries (knot, row, column, value) set."""
    bc = [np.full((4, 2), 0.5) for _ in range(3)]
    for i, k, j, v in big:
        bc[i][k, j] = v
    return bc


def test_a_knot_beyond_the_limit_names_its_largest_derivative():
    with pytest.raises(ValueError, match=r"^the knot at t = 0 s gives the centre of percussion an acceleration of "
                                         r"1e\+61 \(SI\), beyond 1e\+60: numbers this large cannot be planned"):
        PR.check_plannable(_knots((0, 2, 1, 1e61))[:2], [0.0, 1.0])
    with pytest.raises(ValueError, match=r"^the knot at t = 1 s gives the centre of percussion a velocity of inf"):
        PR.check_plannable(_knots((1, 1, 0, math.inf), (1, 3, 0, math.nan))[:2], [0.0, 1.0])


def test_a_knot_at_the_limit_is_data_and_then_no_duration_fits():
    with pytest.raises(ValueError, match=r"^T = 1 s: with these states and compensator values no duration can be "
                                         r"planned in double precision \(planned quantities would exceed 1e\+60 "
                                         r"in SI units\)$"):
        PR.check_plannable(_knots((0, 0, 0, 1e60))[:2], [0.0, 1.0])


def test_the_phase_that_is_too_short_is_named():
    # knot 2 at 1e57 m: durations below 10^0.425 = 2.66 s are refused (by C[0, 4] = 5.04e4), phase 1 lasts 2 s
    with pytest.raises(ValueError, match=r"^phase 1 \[1, 3\] s lasts D = 2 s: with these states and compensator "
                                         r"values, durations outside \[2\.66, [^]]+\] s cannot be planned"):
        PR.check_plannable(_knots((2, 0, 0, 1e57)), [0.0, 1.0, 3.0])
