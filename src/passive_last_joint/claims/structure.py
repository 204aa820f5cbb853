"""Claims of sections 3 and 4 that the equations alone do not show: integrability, pure rotation, relative degrees.

Decided symbolically in :mod:`derivation.structure`.
"""

from __future__ import annotations

import sympy as sp

from ..derivation import linearization as S
from ..derivation import structure as st
from .. import paper
from .registry import NOT_REPRODUCED, REPRODUCED, Claim
from ..util.cache import lambdify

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


_EXTENDED_STATE = {S.x, S.y, S.theta, S.dx, S.dy, S.dtheta, S.xi, S.eta}


def _power_of_rho(expr):
    """``k`` when ``expr = c rho^k`` with rho the printed (20), ``c != 0`` free of the state, ``k`` in 1..4; else None."""
    rho = paper.printed()["20"]
    for k in range(1, 5):
        c = S.trig_difference(expr / rho**k, 0)
        if c != 0 and not (c.free_symbols & _EXTENDED_STATE):
            return k
    return None


def _judge_relative_degree(v):
    r, (n_link, n_comp) = v["degrees"], v["state_dimension"]
    k_dec, k_jac = _power_of_rho(v["decoupling_det"]), _power_of_rho(v["jacobian_det"])
    ok = r == (4, 4) and sum(r) == n_link + n_comp and k_dec is not None and k_jac is not None
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"derivatives 0-3 of y are free of (sigma1, sigma2), the 4th is not: relative degrees {r}, "
        f"{r[0]} + {r[1]} = {n_link} + {n_comp} state variables of link and compensator; det d y^[4] / d sigma = "
        f"{sp.factor(v['decoupling_det'])}, det of the Jacobian of derivatives 0-3 w.r.t. the state = "
        f"{sp.factor(v['jacobian_det'])}: "
        + ("a constant times a power of rho (20), so the linearizing coordinates are a local diffeomorphism "
           "wherever rho != 0 and no zero dynamics remain" if k_dec and k_jac else "not a power of rho"))


def _uniform_K():
    from ..robots import Arm3R

    K, l = st.uniform_link_K()
    printed = sp.Rational(2, 3) * l                     # "K = 2 l_n / 3" (sec. 3.1)
    f = lambdify(l, K)
    lib = max(abs(Arm3R(lengths=(1.5, 1.5, v)).K - float(f(v))) for v in (0.3, 1.0, 2.5))
    return sp.simplify(K - printed), float(lib)


def _judge_uniform_K(v):
    residual, lib = v
    ok = residual == 0 and lib < 1e-12
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"a rod of density m / l: d = l / 2 and I_n = m l^2 / 12 by integration along it, so (I_n + m d^2) / (m d) "
        f"- 2 l / 3 = {residual}; the library's Arm3R.K agrees for l3 = 0.3, 1, 2.5 m to {lib:.0e}")


def _judge_two_active(ranks):
    ok = all(r == 2 for r, _ in ranks.values())
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        "two active joints move the passive joint's axis with a 2 x 2 Jacobian of generic rank "
        + ", ".join(f"{r} ({k}, det {d})" for k, (r, d) in ranks.items())
        + ": F_x and F_y can be assigned independently away from these determinants' zeros; with one active joint "
          "(n = 2) the Jacobian is 2 x 1, of rank at most 1 (claim sec6.1-second-passive)")


CLAIMS = (
    Claim("sec3-nonintegrable", "The second-order constraint of the passive joint is not integrable "
          "(completely nonholonomic): the state space cannot be reduced", "sec. 3 (after (9)), sec. 5",
          st.accessibility_determinant, _judge_accessibility, REPRODUCED, evidence="derivation",
          mutate=_break_accessibility),
    Claim("sec4-pure-rotation", "Without gravity rho = xi: pure rotation about the CP is not allowed by the scheme",
          "sec. 4 (after (24))", _rotation, _judge_rotation, REPRODUCED, evidence="derivation",
          mutate=lambda v: {**v, "rho_zero_g": v["rho_zero_g"] + S.dtheta / 1000}),
    Claim("sec4-relative-degree", "The relative degrees of the two outputs are 4 + 4 = 8, the dimension 6 of the "
          "robot state plus 2 of the compensator: exact state linearization, trivial zero dynamics",
          "sec. 4, after (22)", st.relative_degrees, _judge_relative_degree, REPRODUCED, evidence="derivation",
          mutate=lambda v: {**v, "jacobian_det": v["jacobian_det"] + S.x / 1000}),
    Claim("sec3.1-K-uniform", "For a uniform last link the CP lies at K = 2 l / 3 from its base",
          "sec. 3.1, after (11)", _uniform_K, _judge_uniform_K, REPRODUCED, evidence="derivation",
          mutate=lambda v: (v[0] + sp.Symbol("l") / 1000, v[1])),
    Claim("sec3-two-active", "F_x and F_y can be assigned independently only with at least two active joints "
          "(n >= 3)", "sec. 3, after (7)", st.two_active_joints_rank, _judge_two_active, REPRODUCED,
          evidence="derivation", mutate=lambda v: {**v, "RR": (1, v["RR"][1])}),
)
