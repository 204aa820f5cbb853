"""The in-plane gravity of a tilted plane, from the plane's rotation."""

import sympy as sp

from passive_last_joint.derivation import tilted_plane as T


def test_in_plane_gravity_is_g_cos_psi():
    g0 = T.in_plane_gravity()
    assert sp.simplify(g0 - T.g * sp.cos(T.psi)) == 0
    assert g0.subs(T.psi, sp.pi / 2) == 0                 # horizontal plane: zero gravity
    assert g0.subs(T.psi, 0) == T.g                       # vertical plane: all of it
    assert sp.simplify(g0 - T.g * sp.sin(T.psi)) != 0
