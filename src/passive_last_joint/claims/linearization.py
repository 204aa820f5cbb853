"""Claims of section 4 (eqs. (14)-(24)), of (25) and of the gains of section 5.1.1: derived = printed."""

from __future__ import annotations

import numpy as np

from .. import paper
from ..derivation import linearization as S
from ..derivation.septic import symbolic_coefficients
from ..tracking import law as tracking
from .registry import REPRODUCED, Claim, symbolic_identity, within

__all__ = ["CLAIMS"]


def _eq(derived_name, printed_key):
    def measure():
        return S.trig_equal(getattr(S.derivation(), derived_name), paper.printed()[printed_key])
    return measure


def _eq22():
    import sympy as sp
    d = S.derivation()
    y4 = d.d4.subs({S.sigma1: d.control[0], S.sigma2: d.control[1]})
    return S.trig_equal(y4, sp.Matrix([S.v1, S.v2]))


def _eq23():
    import sympy as sp
    d, p = S.derivation(), paper.printed()["23"]
    ok = d.inverse[S.theta] == p[S.theta]
    ok &= all(sp.simplify(d.inverse[k] - p[k]) == 0 for k in (S.xi, S.eta, S.x, S.y, S.dx, S.dy))
    return bool(ok and sp.simplify(d.inverse[S.dtheta] - p[S.dtheta].subs(S.xi, p[S.xi])) == 0)


def _eq24():
    import sympy as sp
    return sp.expand(S.derivation().rho_squared_flat - paper.printed()["24"]) == 0


def _septic_coefficients():
    import sympy as sp
    a, _, s = paper.printed_septic()
    derived = symbolic_coefficients([s[k] for k in ("ys", "dys", "ddys", "d3ys")],
                                    [s[k] for k in ("yg", "dyg", "ddyg", "d3yg")], s["T"])
    return all(sp.expand(derived[j] - a[j]) == 0 for j in range(8))


def _septic_v():
    import sympy as sp
    a, v, s = paper.printed_septic()
    lam, T = s["lam"], s["T"]
    return sp.expand(sp.diff(sum(c * lam**j for j, c in enumerate(a)), lam, 4) / T**4 - v) == 0


def _gains():
    return float(np.abs(tracking.tracking_gains(paper.TRACKING_POLES) - np.array(paper.TRACKING_GAINS)).max())



CLAIMS = (
    Claim("eq14", "First derivative of the CP output", "eq. (14)", _eq("d1", "14"), symbolic_identity, REPRODUCED),
    Claim("eq14b", "Second derivative depends on (a_x, a_y) through a singular matrix", "eq. after (14)",
          _eq("d2_in_a", "d2_in_a"), symbolic_identity, REPRODUCED),
    Claim("eq15", "Input transformation (15) and the resulting passive acceleration", "eq. (15), sec. 4",
          _eq("feedback", "15"), symbolic_identity, REPRODUCED),
    Claim("eq16", "Second output derivative under (15)", "eq. (16)", _eq("d2", "16"), symbolic_identity, REPRODUCED),
    Claim("eq19", "Third output derivative with the compensator (17)-(18)", "eq. (19)", _eq("d3", "19"),
          symbolic_identity, REPRODUCED),
    Claim("eqA", "Decoupling matrix A(theta, xi) of the fourth derivative", "eq. before (20)", _eq("A", "A"),
          symbolic_identity, REPRODUCED),
    Claim("eqb", "Drift b(theta, dtheta, xi, eta) of the fourth derivative", "eq. before (20)", _eq("b", "b"),
          symbolic_identity, REPRODUCED),
    Claim("eq20", "A is nonsingular iff rho = xi + g0 sin(theta) != 0", "eq. (20)", _eq("rho", "20"),
          symbolic_identity, REPRODUCED),
    Claim("eq22", "The inversion (21) gives two chains of four integrators", "eqs. (21)-(22)", _eq22,
          symbolic_identity, REPRODUCED),
    Claim("eq23", "Closed-form inverse of the linearizing coordinates", "eq. (23)", _eq23, symbolic_identity,
          REPRODUCED),
    Claim("eq24", "rho^2 = ydd1^2 + (ydd2 + g0)^2", "eq. (24)", _eq24, symbolic_identity, REPRODUCED),
    Claim("eq25", "Coefficients a0..a7 of the 7th-degree interpolation", "eq. (25), sec. 5", _septic_coefficients,
          symbolic_identity, REPRODUCED),
    Claim("eq25v", "Nominal inputs v_i as the 4th derivative of (25)", "sec. 5, after (25)", _septic_v,
          symbolic_identity, REPRODUCED),
    Claim("gains", "Eigenvalues all at -2 give F1 = F2 = [8 24 32 16]", "sec. 5.1.1", _gains, within(1e-9),
          REPRODUCED),
)
