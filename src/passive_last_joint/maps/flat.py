"""Numeric maps between robot + compensator state and the flat (linearizing) coordinates.

Every function here is lambdified from the expressions derived in
:mod:`derivation.linearization` (nothing is typed by hand) and vectorised: arguments
broadcast against each other like numpy ufuncs.  ``K`` and ``g0`` are
keyword-only everywhere.

Flat coordinates are stored as an array ``flat[..., k, i]``: the k-th time
derivative (k = 0..3, or 0..4 with the input ``v``) of the output ``y_{i+1}``,
the centre of percussion (13).
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from ..derivation import linearization as S
from ..derivation.closed_loop import motion_expressions
from ..util.arrays import evaluate_blocked
from ..util.cache import lambdified
from ..util.checks import broadcast_finite, check_K_g0, finite

__all__ = [
    "flat_from_state", "flat_from_state_scalar", "state_from_flat", "FlatState", "rho", "decoupling_matrix",
    "drift", "linearizing_control", "base_accelerations", "compiled_maps", "motion_from_flat", "theta_from_flat",
]


_STATE = (S.x, S.y, S.theta, S.dx, S.dy, S.dtheta, S.xi, S.eta)


_FLAT = tuple(S.Y[k][i] for k in range(4) for i in range(2))


def _lambdify(name, build):
    """Lambdify ``build() = (args, exprs)`` into one function returning a broadcast stack.

    Constant entries (e.g. the zero of A) come back from lambdify as Python
    scalars; broadcasting them against the array entries gives every output
    the common shape.  Common subexpressions are shared (``cse=True``).  The
    generated code may come from the opt-in disk cache (:func:`util.lambdified`).
    """
    f = lambdified(f"flat.{name}", build, modules="numpy")

    def call(*values):
        out = np.broadcast_arrays(*[np.asarray(v, dtype=float) for v in f(*values)])
        return np.stack(out, axis=-1)

    return call


@lru_cache(maxsize=None)
def compiled_maps():
    """The lambdified maps by name (derived on first need): ``flat``, ``flat_scalar``, ``rho``, ``A``, ``b``,
    ``control``, ``feedback``, ``theta``, ``xi_dtheta``, ``rest``; unchecked, for the fast paths of the
    simulations (their arguments are in the order of the public functions here)."""
    # The derivation runs on first need only: a process that finds every map in the disk
    # cache never derives.
    d = S.derivation

    def inv(key):
        return d().inverse[key]

    def flat_exprs():
        return [e for m in d().flat for e in m]

    return {
        "flat": _lambdify("flat", lambda: (_STATE + (S.K, S.g0), flat_exprs())),
        "flat_scalar": lambdified("flat.flat_scalar", lambda: (_STATE + (S.K, S.g0), flat_exprs()), modules="math"),
        "rho": _lambdify("rho", lambda: ((S.theta, S.xi, S.g0), [d().rho])),
        "A": _lambdify("A", lambda: ((S.theta, S.xi, S.K, S.g0), list(d().A))),
        "b": _lambdify("b", lambda: ((S.theta, S.dtheta, S.xi, S.eta, S.K, S.g0), list(d().b))),
        "control": _lambdify("control", lambda: ((S.theta, S.dtheta, S.xi, S.eta, S.v1, S.v2, S.K, S.g0),
                                                 list(d().control))),
        "feedback": _lambdify("feedback", lambda: ((S.theta, S.dtheta, S.xi, S.sigma2, S.K, S.g0),
                                                   list(d().feedback) + [d().ddtheta])),
        # (23) in stages: theta first (atan2 with the branch sign), then the rest given theta.
        "theta": _lambdify("theta", lambda: (_FLAT + (S.sgn, S.g0), [inv(S.theta)])),
        "xi_dtheta": _lambdify("xi_dtheta", lambda: ((S.theta,) + _FLAT + (S.g0,), [inv(S.xi), inv(S.dtheta)])),
        "rest": _lambdify("rest", lambda: ((S.theta, S.dtheta) + _FLAT + (S.K, S.g0),
                                           [inv(S.eta), inv(S.x), inv(S.y), inv(S.dx), inv(S.dy)])),
    }


@lru_cache(maxsize=None)
def _motion_function():
    # apart from compiled_maps: only sampling needs it, and a first simulation should not pay for it
    return lambdified("flat.motion", lambda: ((S.theta,) + _FLAT + (S.v1, S.v2, S.K, S.g0),
                                              motion_expressions(S.derivation())), modules="numpy")


def flat_from_state(x, y, theta, dx, dy, dtheta, xi, eta, *, K, g0):
    """Flat coordinates (13), (14), (16), (19) of a robot + compensator state.

    Returns
    -------
    ndarray, shape (..., 4, 2)
        ``flat[..., k, i]``: k-th derivative of output i.
    """
    K, g0 = check_K_g0(K, g0)
    args = broadcast_finite(x=x, y=y, theta=theta, dx=dx, dy=dy, dtheta=dtheta, xi=xi, eta=eta)
    out = compiled_maps()["flat"](*args, K, g0)
    return out.reshape(out.shape[:-1] + (4, 2))


def flat_from_state_scalar(x, y, theta, dx, dy, dtheta, xi, eta, K, g0):
    """:func:`flat_from_state` for one state of Python floats, unchecked: a fast path for planning."""
    return np.array(compiled_maps()["flat_scalar"](x, y, theta, dx, dy, dtheta, xi, eta, K, g0)).reshape(4, 2)


class FlatState(NamedTuple):
    """Robot + compensator state recovered from flat coordinates by (23)."""

    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    dtheta: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    rho: np.ndarray


def state_from_flat(flat, *, K, g0, sign):
    """Inverse map (23): robot + compensator state from flat coordinates.

    Parameters
    ----------
    flat : array_like, shape (..., 4, 2) (extra derivatives beyond 3 are ignored)
    K, g0 : float
    sign : +1 or -1 (or an array broadcasting with ``flat[..., 0, 0]``)
        The sign of rho, which selects the branch of ``theta`` (``theta`` and
        ``theta + pi`` have the same flat coordinates with opposite rho).

    Returns
    -------
    FlatState
        ``theta`` in (-pi, pi]; unwrap it along a trajectory.

    Notes
    -----
    Where rho = 0 the map is undefined: ``dtheta`` is then ``inf`` or ``nan``.
    Check ``rho`` (or use :class:`planning.Plan`, which does) before relying on it.
    """
    K, g0 = check_K_g0(K, g0)
    flat = np.asarray(flat, dtype=float)
    if flat.ndim < 2 or flat.shape[-1] != 2 or flat.shape[-2] < 4:
        raise ValueError(f"flat must have shape (..., 4, 2) or (..., 5, 2), got {flat.shape}")
    finite("flat", flat)
    sign = np.asarray(sign, dtype=float)
    if not np.all(np.abs(sign) == 1.0):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    f = [flat[..., k, i] for k in range(4) for i in range(2)]
    c = compiled_maps()
    with np.errstate(divide="ignore", invalid="ignore"):  # rho = 0: documented inf / nan
        th = c["theta"](*f, sign, g0)[..., 0]
        xi_dth = c["xi_dtheta"](th, *f, g0)
        xi, dth = xi_dth[..., 0], xi_dth[..., 1]
        eta, x, y, dx, dy = np.moveaxis(c["rest"](th, dth, *f, K, g0), -1, 0)
    return FlatState(x, y, th, dx, dy, dth, xi, eta, rho(th, xi, g0=g0))


def motion_from_flat(theta, flat, K, g0):
    """Everything :meth:`planning.Plan.sample` needs from ``flat`` (N, 5, 2) and theta (N,), unchecked.

    Returns the 13 arrays of :func:`derivation.closed_loop.motion_expressions`, in its order.
    """
    f = [flat[:, k, i] for k in range(5) for i in range(2)]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = evaluate_blocked(_motion_function(), (theta, *f), (K, g0))
    return list(out)


def theta_from_flat(flat, sign, g0):
    """Wrapped theta of (23) from ``flat`` (N, >=4, 2) and the sign of rho, unchecked."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return compiled_maps()["theta"](*[flat[:, k, i] for k in range(4) for i in range(2)], sign, g0)[..., 0]


def rho(theta, xi, *, g0):
    """Regularity index (20), ``rho = xi + g0 sin(theta)``."""
    g0 = float(finite("g0", g0))
    return compiled_maps()["rho"](*broadcast_finite(theta=theta, xi=xi), g0)[..., 0]


def decoupling_matrix(theta, xi, *, K, g0):
    """``A(theta, xi)`` of the fourth output derivative, shape (..., 2, 2)."""
    K, g0 = check_K_g0(K, g0)
    out = compiled_maps()["A"](*broadcast_finite(theta=theta, xi=xi), K, g0)
    return out.reshape(out.shape[:-1] + (2, 2))


def drift(theta, dtheta, xi, eta, *, K, g0):
    """``b(theta, dtheta, xi, eta)`` of the fourth output derivative, shape (..., 2)."""
    K, g0 = check_K_g0(K, g0)
    return compiled_maps()["b"](*broadcast_finite(theta=theta, dtheta=dtheta, xi=xi, eta=eta), K, g0)


def linearizing_control(theta, dtheta, xi, eta, v, *, K, g0):
    """The inversion (21): ``sigma = A^{-1} (R^T v - b)``, shape (..., 2).

    ``v`` has shape (..., 2): the desired fourth derivatives of the output.
    Singular where rho = 0.
    """
    K, g0 = check_K_g0(K, g0)
    v = finite("v", v)
    if v.ndim < 1 or v.shape[-1] != 2:
        raise ValueError(f"v must have shape (..., 2) (the two fourth derivatives), got {v.shape}")
    th, dth, xi, eta, v1, v2 = broadcast_finite(theta=theta, dtheta=dtheta, xi=xi, eta=eta, v1=v[..., 0], v2=v[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):  # rho = 0: singular, inf / nan
        return compiled_maps()["control"](th, dth, xi, eta, v1, v2, K, g0)


def base_accelerations(theta, dtheta, xi, sigma2, *, K, g0):
    """Feedback (15) and the resulting passive acceleration.

    Returns
    -------
    ndarray, shape (..., 3)
        ``(ax, ay, ddtheta)``: ``(ax, ay) = R(theta) (xi + K dtheta^2, sigma2)``
        and ``ddtheta = -(sigma2 + g0 cos theta) / K`` from (12).
    """
    K, g0 = check_K_g0(K, g0)
    return compiled_maps()["feedback"](*broadcast_finite(theta=theta, dtheta=dtheta, xi=xi, sigma2=sigma2), K, g0)
