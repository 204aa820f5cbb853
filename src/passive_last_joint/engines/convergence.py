"""How the engine's step is chosen, and the order of a sequence of errors.

:func:`step_convergence` runs the sampled closed loop at one control rate with an engine step
``dt`` and with ``dt / refine``: the torques are held over the same periods in both, so the
difference of the CP paths is the engine's integration error alone.  :func:`convergence_order`
fits ``log err = p log h + c``.
"""

from __future__ import annotations

import numpy as np

from .digital import simulate_tracking_mujoco

__all__ = ["step_convergence", "convergence_order"]


def step_convergence(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, control_rate=1000.0, timesteps=(1e-2, 3e-3, 1e-3),
                     refine=10, **kwargs):
    """Largest CP-path difference (m) between engine steps ``dt`` and ``dt / refine``, per ``dt``.

    Parameters
    ----------
    arm, plan, q0, dq0, xi0, eta0, control_rate, **kwargs
        As for :func:`simulate_tracking_mujoco`.
    timesteps : sequence of float
        The steps ``dt`` tried (s); one longer than the control period acts as the period.
    refine : int
        Ratio of the finer step.

    Returns
    -------
    tuple of (dt, difference, status)
        ``difference`` is ``inf`` when either run did not complete.
    """
    out = []
    for dt in timesteps:
        runs = [simulate_tracking_mujoco(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, control_rate=control_rate,
                                         timestep=h, **kwargs) for h in (dt, dt / refine)]
        if all(r.ok for r in runs):
            diff = float(np.linalg.norm(runs[0].cp - runs[1].cp, axis=1).max())
        else:
            diff = float("inf")
        out.append((float(dt), diff, runs[0].status))
    return tuple(out)


def convergence_order(h, err):
    """Least-squares slope ``p`` of ``log err`` against ``log h`` (errors ~ ``C h^p``)."""
    h, err = np.asarray(h, dtype=float), np.asarray(err, dtype=float)
    if h.shape != err.shape or h.size < 2 or np.any(h <= 0) or np.any(err <= 0) or not np.all(np.isfinite(err)):
        raise ValueError("convergence_order needs at least two positive steps and positive finite errors")
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])
