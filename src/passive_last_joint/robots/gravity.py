"""Gravity in the plane of motion: ``g0 = 9.81 cos(psi)`` for a plane tilted by ``psi`` from the vertical."""

from __future__ import annotations

import math

__all__ = ["G", "g0_tilted"]

#: Standard gravity used for the tilted plane, m/s^2 (as the paper: 9.81).
G = 9.81


def g0_tilted(psi, *, degrees=False):
    """Gravity along ``-y`` in a plane tilted by ``psi`` from the vertical: ``9.81 cos(psi)``.

    ``psi = 0`` is the vertical plane, ``psi = 90 deg`` the horizontal one.  Values of
    ``cos(psi)`` within 4e-16 of 0, +-1/2 or +-1 are snapped to them, so that
    ``psi = 90 deg`` gives exactly 0 (not 6e-16) and ``psi = 60 deg`` exactly 4.905.

    Parameters
    ----------
    psi : float
        Tilt angle, radians (degrees with ``degrees=True``), in [0, pi/2].
    degrees : bool

    Returns
    -------
    float

    Examples
    --------
    >>> g0_tilted(90, degrees=True), g0_tilted(60, degrees=True), g0_tilted(0.0)
    (0.0, 4.905, 9.81)
    """
    try:
        psi = float(psi)
    except (TypeError, ValueError):
        raise ValueError(f"psi must be a number, got {psi!r}") from None
    rad = math.radians(psi) if degrees else psi
    if not math.isfinite(rad) or not (-1e-15 <= rad <= math.pi / 2 + 1e-15):
        unit = "deg" if degrees else "rad"
        raise ValueError(f"psi must lie in [0, 90 deg] (the paper's psi in [0, 90 deg]), got {psi!r} {unit}")
    c = math.cos(rad)
    for exact in (0.0, 0.5, 1.0):
        if abs(c - exact) < 4e-16:
            c = exact
    return G * c
