"""The gravity acceleration in a tilted plane of motion, derived from the geometry (section 3, after (7)).

The paper's plane of motion is "tilted by a generic angle psi in [0, 90 deg] with regard to the
vertical plane through the x-axis", and its gravity term is ``g0 = 9.81 cos(psi)``.  Here the
plane's frame is built by rotations (``sympy.physics.vector``): the world frame ``N`` has ``N.z``
up; the vertical plane through the x axis has its in-plane axes ``(N.x, N.z)``; the plane of
motion is that plane turned by ``psi`` about the x axis.  ``g0`` is minus the component of the
world's gravity ``-g N.z`` along the plane's in-plane y axis.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

__all__ = ["psi", "g", "in_plane_gravity"]

psi = sp.Symbol("psi", real=True)
g = sp.Symbol("g", positive=True)


@lru_cache(maxsize=None)
def in_plane_gravity():
    """``g0(psi)``: the gravity acceleration along ``-y`` of the plane of motion, in terms of ``g`` and ``psi``."""
    from sympy.physics.vector import ReferenceFrame

    world = ReferenceFrame("N")
    vertical = world.orientnew("V", "Axis", (sp.pi / 2, world.x))      # V.x = N.x, V.y = N.z
    plane = vertical.orientnew("P", "Axis", (psi, vertical.x))          # tilted about the x axis
    gravity = -g * world.z
    return sp.simplify(-gravity.dot(plane.y))
