"""Claims on parts of printed forms that no other claim judges: the first row of (15), and (27), (28), (29) apart.

``eq15`` checks that the printed (15) is invertible, that ``sigma2`` is the normal acceleration of
the base and the passive acceleration it gives; none of these sees the tangential row
``xi + K dtheta^2``, and ``eq16`` compares the *derived* (15) composed into the second derivative
with the printed (16).  ``eq15-16`` composes the printed (15) itself: under it the derived second
derivative (after (14)) must be the derived (16).

``eq27-29`` judges the compound statement "regular iff (27) != 0, provided (28) != 0 or (29) != 0"
and finds it false ([¬Re]); a wrong transcription of one part would not change that verdict.
Here each printed part is set against what it is in the derived zero-gravity family
(:func:`planning.zero_gravity.zero_gravity_family`, chapter 3): (27) times ``xi_s / T^2`` is the
line ``c1 - 10 c3`` of the coefficient vector ``c``, and (28), (29) are ``T^2 / 84`` times the
leading (``lambda^5``) coefficients of ``ydd_1``, ``ydd_2``.  A mutant of one part of
:func:`paper.printed_regularity` changes one of these verdicts
(:mod:`claims.printed_mutation`).
"""

from __future__ import annotations

from functools import lru_cache

from .. import paper
from ..derivation import linearization as S
from ..planning import zero_gravity as ZG
from .registry import REPRODUCED, Claim, plus_small_term, symbolic_identity

__all__ = ["CLAIMS"]


@lru_cache(maxsize=None)
def _family():
    return ZG.zero_gravity_family()


def _printed_parts():
    import sympy as sp

    fam = _family()
    s = fam.symbols
    y1s, y2s = s["xs"] + s["K"] * sp.cos(s["ths"]), s["ys"] + s["K"] * sp.sin(s["ths"])
    y1g, y2g = s["xg"] + s["K"] * sp.cos(s["thg"]), s["yg"] + s["K"] * sp.sin(s["thg"])
    return fam, paper.printed_regularity(y1s, y2s, y1g, y2g, s["ths"], s["thg"], s["xis"], s["xig"], s["T"])


def _eq27_line():
    """(27) xi_s / T^2 - (c1 - 10 c3), reduced."""
    import sympy as sp

    fam, (c27, _, _) = _printed_parts()
    s = fam.symbols
    return sp.expand(sp.expand_trig(c27 * s["xis"] / s["T"] ** 2 - (fam.c[0] - 10 * fam.c[2])))


def _leading(i):
    def measure():
        import sympy as sp

        fam, parts = _printed_parts()
        return sp.expand(sp.expand_trig(fam.leading[i] - 84 * parts[1 + i] / fam.symbols["T"] ** 2))
    return measure


def _eq15_into_16():
    """The derived second derivative with (a_x, a_y) from the printed (15), minus the derived (16)."""
    d = S.derivation()
    a = paper.printed()["15"]
    return S.trig_difference(d.d2_in_a.subs({S.ax: a[0], S.ay: a[1]}, simultaneous=True), d.d2)


def _part(id, claim, where, measure):
    return Claim(id, claim, where, measure, symbolic_identity, REPRODUCED, evidence="derivation",
                 mutate=plus_small_term)


CLAIMS = (
    _part("eq15-16", "The printed input transformation (15), both rows, turns the second output derivative "
          "(after (14)) into (16)", "eq. (15), sec. 4", _eq15_into_16),
    _part("eq27-line", "The printed (27), times xi_s / T^2, is the line c1 - 10 c3 in the coefficients c of the "
          "derived zero-gravity plan (not the resultant, of which it is no factor)", "sec. 5.1, eq. (27)",
          _eq27_line),
    _part("eq28-leading", "The printed (28) is T^2 / 84 times the leading (lambda^5) coefficient of ydd_1 of the "
          "derived zero-gravity plan", "sec. 5.1, eq. (28)", _leading(0)),
    _part("eq29-leading", "The printed (29) is T^2 / 84 times the leading (lambda^5) coefficient of ydd_2 of the "
          "derived zero-gravity plan", "sec. 5.1, eq. (29)", _leading(1)),
)
