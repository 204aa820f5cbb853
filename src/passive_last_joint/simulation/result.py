"""The outcome of a simulation."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["SimulationResult"]


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of a simulation: arrays over the output times ``t`` (shape (N,)).

    Attributes
    ----------
    t, q (N, 3), dq (N, 3), tau (N, 2)
    xi, eta, rho : (N,)
        Compensator state and regularity index (open loop: the plan's ``xi``,
        ``eta`` at ``t``, and rho of the actual theta with them).
    cp : (N, 2)
        Actual centre of percussion.
    cp_error : (N, 2)
        Desired CP minus actual CP.
    status : str
        ``"completed"``, ``"singular"`` (|rho| < rho_min), ``"elbow singular"``,
        ``"diverged"`` or ``"stalled"`` (evaluation budget spent).
    message : str
        What happened, with the time and the value when the run stopped early.
    t_stop : float
        Time when the run ended.
    nfev : int
        Right-hand-side evaluations.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    rho: np.ndarray
    tau: np.ndarray
    cp: np.ndarray
    cp_error: np.ndarray
    status: str
    message: str
    t_stop: float
    nfev: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def ok(self):
        return self.status == "completed"
