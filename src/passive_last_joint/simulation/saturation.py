"""Actuator limits: the checked limits and the saturation bookkeeping that every loop shares."""

from __future__ import annotations

import numpy as np

__all__ = ["torque_limits", "saturate"]


def torque_limits(torque_limit, n_active):
    """``None``, or the per-joint actuator limits as an array of shape ``(n_active,)``, positive and finite."""
    if torque_limit is None:
        return None
    try:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n_active,)).copy()
    except (TypeError, ValueError):
        limit = np.full(n_active, np.nan)
    if not np.all(np.isfinite(limit) & (limit > 0)):
        raise ValueError(f"torque_limit must be positive and finite (one value or one per active joint), "
                         f"got {torque_limit!r}")
    return limit


def saturate(t, tau, limit, extra):
    """The commanded torques at the output times, clipped to ``limit``; records the saturation in ``extra``.

    ``extra`` gets ``tau_demanded`` (the unclipped commands), ``saturated`` (N, n_active) and
    ``saturated_times`` (output times where a joint saturated).  Without a limit, ``tau`` unchanged.
    """
    if limit is None:
        return tau
    saturated = np.abs(tau) > limit
    extra.update(tau_demanded=tau, saturated=saturated, saturated_times=t[saturated.any(axis=1)])
    return np.clip(tau, -limit, limit)
