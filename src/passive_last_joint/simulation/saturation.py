"""Actuator limits: the saturation bookkeeping that every loop shares (the limits are checked by :mod:`.checks`)."""

from __future__ import annotations

import numpy as np

__all__ = ["saturate"]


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
