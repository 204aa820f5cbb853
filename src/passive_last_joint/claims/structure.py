"""Claims of sections 3 and 4 that the equations alone do not show: integrability and pure rotation.

Decided symbolically in :mod:`derivation.structure`.
"""

from __future__ import annotations

import sympy as sp

from ..derivation import linearization as S
from ..derivation import structure as st
from .registry import NOT_REPRODUCED, REPRODUCED, Claim

__all__ = ["CLAIMS"]


def _judge_accessibility(expr):
    try:
        low = st.minimum_over_states(expr)
    except ValueError as exc:
        return NOT_REPRODUCED, f"the certificate is not a function of theta alone: {exc}"
    low = float(sp.N(low, 30))
    ok = low > 0
    form = expr * S.K**8
    nice = S.trig_equal(sp.expand_trig(form), sp.expand_trig((1 + sp.cos(4 * S.theta) ** 2) / 2))
    form = "(1 + cos(4 theta)^2) / 2" if nice else str(sp.simplify(form))
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"accessibility rank 6 at every state: the sum of squares of two 6 x 6 minors of "
        f"(g1, g2, [f,g1], [f,g2], h, [f,h]) is {form} / K^8, at least "
        f"{low:.3g} / K^8 > 0" if ok else f"two minors vanish together: minimum {low:.3g} / K^8")


def _break_accessibility(expr):
    """The certificate minus its own minimum: it touches zero."""
    return expr - st.minimum_over_states(expr) / S.K**8


def _judge_rotation(value):
    ok = value["residual_zero_g"] == 0 and value["rho_zero_g"] == 0 and value["residual_g"] != 0
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"theta(t) about a fixed CP, g0 = 0: (12) holds for any theta(t) (residual "
        f"{value['residual_zero_g']}) and (15) needs xi = {value['rho_zero_g']}, so rho = 0 all along; "
        f"under gravity the residual is {value['residual_g']}: not a motion unless cos(theta) = 0")


def _rotation():
    r = st.pure_rotation_about_cp()
    return {"residual_zero_g": sp.simplify(r["residual"].subs(S.g0, 0)),
            "rho_zero_g": sp.simplify(r["rho"].subs(S.g0, 0)), "residual_g": r["residual"]}


CLAIMS = (
    Claim("sec3-nonintegrable", "The second-order constraint of the passive joint is not integrable "
          "(completely nonholonomic): the state space cannot be reduced", "sec. 3 (after (9)), sec. 5",
          st.accessibility_determinant, _judge_accessibility, REPRODUCED, evidence="derivation",
          mutate=_break_accessibility),
    Claim("sec4-pure-rotation", "Without gravity rho = xi: pure rotation about the CP is not allowed by the scheme",
          "sec. 4 (after (24))", _rotation, _judge_rotation, REPRODUCED, evidence="derivation",
          mutate=lambda v: {**v, "rho_zero_g": v["rho_zero_g"] + S.dtheta / 1000}),
)
