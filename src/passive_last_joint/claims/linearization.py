"""Claims of section 4 (eqs. (14)-(24)), of (25) and of the gains of section 5.1.1: derived = printed."""

from __future__ import annotations

import numpy as np

from .. import paper
from ..derivation import linearization as S
from ..derivation.septic import symbolic_coefficients
from ..tracking import law as tracking
from .registry import REPRODUCED, Claim, plus_small_term, scaled, symbolic_identity, within

__all__ = ["CLAIMS"]


def _eq(derived_name, printed_key):
    def measure():
        return S.trig_difference(getattr(S.derivation(), derived_name), paper.printed()[printed_key])
    return measure


def _eq15():
    """(15) is invertible, sigma2 is the normal acceleration of the base, and the passive acceleration it
    gives follows from the last link's own Lagrangian (which also gives the third row of (12))."""
    import sympy as sp
    p = paper.printed()
    a = p["15"]
    c, s = sp.cos(S.theta), sp.sin(S.theta)
    link = S.passive_link_acceleration()
    return {
        "ddtheta under (15)": S.trig_difference(link.subs({S.ax: a[0], S.ay: a[1]}), p["ddtheta"]),
        "det d(a_x, a_y)/d(xi, sigma2) - 1": S.trig_difference(a.jacobian([S.xi, S.sigma2]).det(), 1),
        "normal component - sigma2": S.trig_difference(-s * a[0] + c * a[1], S.sigma2),
        "(12), third row": S.trig_difference(link, S.reduced_model()[2]),
    }


def _eq22():
    """The printed inversion (21) (from the printed A and b) substituted into the derived fourth derivative:
    y^[4] - v.  The derived control would make this an identity; the printed one can fail."""
    import sympy as sp
    d = S.derivation()
    sigma = paper.printed()["21"]
    y4 = d.d4.subs({S.sigma1: sigma[0], S.sigma2: sigma[1]})
    return S.trig_difference(y4, sp.Matrix([S.v1, S.v2]))


def _eq23():
    """The printed inverse (23) composed with the derived forward map (13), (14), (16), (19): the round trip."""
    return S.inverse_round_trip(paper.printed()["23"])


def _eq24():
    """(24) on the derived (16), against rho taken from the derived decoupling matrix: rho = -K det A (20)."""
    d = S.derivation()
    return S.trig_difference(d.on_state(paper.printed()["24"]), (-S.K * d.A.det())**2)


def _septic_coefficients():
    import sympy as sp
    a, _, s = paper.printed_septic()
    derived = symbolic_coefficients([s[k] for k in ("ys", "dys", "ddys", "d3ys")],
                                    [s[k] for k in ("yg", "dyg", "ddyg", "d3yg")], s["T"])
    return [sp.expand(derived[j] - a[j]) for j in range(8)]


def _septic_v():
    import sympy as sp
    a, v, s = paper.printed_septic()
    lam, T = s["lam"], s["T"]
    return sp.expand(sp.diff(sum(c * lam**j for j, c in enumerate(a)), lam, 4) / T**4 - v)


def _gains():
    return tuple(float(k) for k in tracking.tracking_gains(paper.TRACKING_POLES))


#: Agreement required between the computed gains and the printed ones.
GAINS_TOL = 1e-9


def _judge_gains(gains):
    return within(GAINS_TOL)(np.abs(np.array(gains) - np.array(paper.TRACKING_GAINS)).max())


def _symbolic(id, claim, where, measure):
    """A claim derived = printed: residual judged exactly 0, broken by a small term added to the printed form."""
    return Claim(id, claim, where, measure, symbolic_identity, REPRODUCED, evidence="derivation",
                 mutate=plus_small_term)


CLAIMS = (
    _symbolic("eq14", "First derivative of the CP output", "eq. (14)", _eq("d1", "14")),
    _symbolic("eq14b", "Second derivative depends on (a_x, a_y) through a singular matrix", "eq. after (14)",
              _eq("d2_in_a", "d2_in_a")),
    _symbolic("eq15", "Input transformation (15): invertible, sigma2 the normal acceleration of the base, and "
              "the passive acceleration ddtheta = -(sigma2 + g0 cos(theta)) / K it gives, derived from the last "
              "link's Lagrangian", "eq. (15), sec. 4", _eq15),
    _symbolic("eq16", "Second output derivative under (15)", "eq. (16)", _eq("d2", "16")),
    _symbolic("eq19", "Third output derivative with the compensator (17)-(18)", "eq. (19)", _eq("d3", "19")),
    _symbolic("eqA", "Decoupling matrix A(theta, xi) of the fourth derivative", "eq. before (20)", _eq("A", "A")),
    _symbolic("eqb", "Drift b(theta, dtheta, xi, eta) of the fourth derivative", "eq. before (20)", _eq("b", "b")),
    _symbolic("eq20", "A is nonsingular iff rho = xi + g0 sin(theta) != 0", "eq. (20)", _eq("rho", "20")),
    _symbolic("eq22", "The printed inversion (21) gives two chains of four integrators: substituted into the "
              "derived fourth derivative, y^[4] = v", "eqs. (21)-(22)", _eq22),
    _symbolic("eq23", "Closed-form inverse of the linearizing coordinates: (23) composed with the derived forward "
              "map (13), (14), (16), (19) gives back every state variable, theta on both signs of rho",
              "eq. (23)", _eq23),
    _symbolic("eq24", "rho^2 = ydd1^2 + (ydd2 + g0)^2, with rho = -K det A from the decoupling matrix (20) and "
              "ydd from (16)", "eq. (24)", _eq24),
    _symbolic("eq25", "Coefficients a0..a7 of the 7th-degree interpolation", "eq. (25), sec. 5",
              _septic_coefficients),
    _symbolic("eq25v", "Nominal inputs v_i as the 4th derivative of (25)", "sec. 5, after (25)", _septic_v),
    Claim("gains", "Eigenvalues all at -2 give F1 = F2 = [8 24 32 16]", "sec. 5.1.1", _gains, _judge_gains,
          REPRODUCED, evidence="paper's number", mutate=scaled(1 + 1e-6)),
)
