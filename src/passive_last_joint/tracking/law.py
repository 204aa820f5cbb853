"""The linearizing dynamic controller of Fig. 3 and the tracking law (26).

The controller has state ``(xi, eta)`` and is made of (15), (17), (18) and
(21); it turns the reduced model (12) into two chains of four integrators
(22).  The tracking law (26) puts a linear feedback on those chains; its gains
come from pole placement with python-control.
"""

from __future__ import annotations

import numpy as np

from ..maps import flat as F

__all__ = ["tracking_gains", "reduced_closed_loop_rhs", "characteristic_polynomial", "chain_of_integrators",
           "joint_gains"]


def chain_of_integrators(n=4):
    """``(A, B)`` of the chain ``e^(n) = u`` in the state ``(e, e', ..., e^(n-1))``."""
    A = np.diag(np.ones(n - 1), 1)
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    return A, B


def tracking_gains(poles=(-2.0, -2.0, -2.0, -2.0)):
    """Gains ``[f3, f2, f1, f0]`` of (26) that place the error eigenvalues at ``poles``.

    Uses Ackermann's formula (``control.acker``) on the chain of four
    integrators ``e'''' = -f3 e''' - f2 e'' - f1 e' - f0 e``. (``control.place``
    refuses a pole repeated more than rank(B) times, such as the paper's
    fourfold -2.)

    Parameters
    ----------
    poles : sequence of 4 numbers (complex ones in conjugate pairs), real parts < 0.

    Returns
    -------
    ndarray, shape (4,)
        ``[f3, f2, f1, f0]``, the paper's order (highest derivative first).
    """
    import control as ct

    p = np.asarray(poles, dtype=complex)
    if p.shape != (4,):
        raise ValueError(f"poles must hold 4 values (one per integrator), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be finite, got {poles!r}")
    if np.any(p.real >= 0):
        raise ValueError(f"poles must have negative real parts for exponential tracking, got {poles!r}")
    # Real gains need a real characteristic polynomial: conjugate pairs, up to round-off
    # (poles computed by LAPACK, e.g. of an LQR design, are conjugate only to ~1e-15).
    coeffs = np.poly(p)
    if np.abs(coeffs.imag).max() > 1e-9 * max(1.0, np.abs(coeffs).max()):
        raise ValueError(f"complex poles must come in conjugate pairs, got {poles!r}")
    A, B = chain_of_integrators()
    # acker returns [k0, k1, k2, k3] acting on (e, e', e'', e'''); 1-D in control 0.10.2.
    with np.errstate(all="ignore"):
        k = np.atleast_2d(ct.acker(A, B, p)).ravel().real
    if not np.all(np.isfinite(k)):
        raise ValueError(f"poles {poles!r} give gains that are not finite in double precision (|pole|^4 overflows)")
    return k[::-1].copy()


def characteristic_polynomial(gains):
    """Monic characteristic polynomial of the error chain, highest power first.

    ``s^4 + f3 s^3 + f2 s^2 + f1 s + f0`` for ``gains = [f3, f2, f1, f0]``.
    """
    return np.concatenate([[1.0], np.asarray(gains, dtype=float)])


def reduced_closed_loop_rhs(v, *, K, g0):
    """Right-hand side of the reduced model (12) under the dynamic controller.

    State ``z = (x, y, theta, dx, dy, dtheta, xi, eta)``; ``v(t, z)`` returns
    the two fourth derivatives to impose (22).  The chain: (21) gives sigma,
    (15) the accelerations, (17)-(18) the compensator.

    Returns
    -------
    callable ``f(t, z)`` for ``scipy.integrate.solve_ivp``.
    """
    def rhs(t, z):
        x, y, th, dx, dy, dth, xi, eta = z
        sigma = F.linearizing_control(th, dth, xi, eta, np.asarray(v(t, z), dtype=float), K=K, g0=g0)
        ax, ay, ddth = F.base_accelerations(th, dth, xi, sigma[1], K=K, g0=g0)
        return np.array([dx, dy, dth, ax, ay, ddth, eta, sigma[0]])

    return rhs


def joint_gains(poles=(-2.0, -2.0)):
    """PD gains ``(k_d, k_p)`` placing the redundant joints' error poles: ``s^2 + k_d s + k_p``."""
    p = np.asarray(poles, dtype=complex)
    if p.shape != (2,) or not np.all(np.isfinite(p)) or np.any(p.real >= 0):
        raise ValueError(f"joint_poles must be 2 finite values with negative real parts, got {poles!r}")
    c = np.poly(p)
    if np.abs(c.imag).max() > 1e-9 * np.abs(c).max():
        raise ValueError(f"complex joint_poles must be a conjugate pair, got {poles!r}")
    return float(c[1].real), float(c[2].real)
