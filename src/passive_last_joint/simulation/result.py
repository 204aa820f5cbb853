"""The outcome of a simulation, one run or a batch, and the list of ways a run can end."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

__all__ = ["Status", "STATUSES", "SimulationResult", "BatchResult", "stop_message"]


class Status(StrEnum):
    """How a run ended.  Every stop of every engine maps to one of these (they compare equal to their text)."""

    COMPLETED = "completed"
    #: |rho| fell below ``rho_min``: the linearizing controller is singular.
    SINGULAR = "singular"
    #: The 3R arm's elbow singularity, sin q2 = 0.
    ELBOW_SINGULAR = "elbow singular"
    #: A state component exceeded ``blowup``, or a state, slope or step was not finite.
    DIVERGED = "diverged"
    #: The evaluation budget ``max_nfev`` is spent (steps shrink without end near a singularity).
    STALLED = "stalled"
    #: Any other arm's kinematic singularity (det of its task Jacobian vanishes).
    KINEMATIC_SINGULAR = "kinematic singular"


#: The statuses by code: a batch kernel returns the index into this tuple.
STATUSES = tuple(s.value for s in Status)


def stop_message(status, t):
    """A short message for a run that ended with ``status`` at time ``t`` (used where no engine gave one)."""
    return {
        Status.COMPLETED: "reached the final time",
        Status.SINGULAR: f"|rho| fell below rho_min at t = {t:.6g} s: the linearizing controller is singular there",
        Status.ELBOW_SINGULAR: f"the arm reached its elbow singularity (sin q2 = 0) at t = {t:.6g} s",
        Status.DIVERGED: f"the state diverged (too large or not finite) at t = {t:.6g} s",
        Status.STALLED: f"stopped at t = {t:.6g} s: the evaluation budget max_nfev is spent (steps shrink near a "
                        "singularity); raise max_nfev to go on",
        Status.KINEMATIC_SINGULAR: f"the arm reached a kinematic singularity at t = {t:.6g} s",
    }[Status(status)]


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of a simulation: one run, or N runs with a leading run axis (a batch).

    One run has arrays over its output times ``t`` (N,); a batch of R runs shares the output
    times ``t`` (nt,), and every other array has a leading run axis (R, nt, ...), ``status``,
    ``message``, ``min_abs_rho``, ``stop_time`` and ``nfev`` shape (R,).  A run that stops early
    ends at its stop (one run), or holds its state at the stop in the later rows (a batch).

    Attributes
    ----------
    t : output times
    status : str (or (R,) array of str)
        A :class:`Status`: ``"completed"``, ``"singular"``, ``"elbow singular"``, ``"diverged"``,
        ``"stalled"`` or ``"kinematic singular"``.
    q, dq : (..., n)
        Joint state of the plant (the arm actually driven).
    xi, eta : (...)
        The controller's compensator state (open loop: the plan's).
    rho : (...)
        ``xi + g0 sin(theta)`` with the plant's theta.
    tau : (..., n - 1)
        Applied torques (zero at the stop of a run in a huge state, where the controller has no finite value).
    cp : (..., 2)
        The plant's centre of percussion: the plant's kinematics and the plant's ``K`` on the
        simulated joint state.
    cp_error : (..., 2)
        The planned CP minus :attr:`cp` (the robot's error, mismatch included).
    min_abs_rho : float
        Smallest |rho| over the output times.
    stop_time : float
        When the run ended (``T`` when completed).
    message : str
        What happened, with the time and the value when the run stopped early.
    nfev : int
        Right-hand-side (or controller) evaluations.
    pose_error : (..., 3)
        The last link's pose ``(x, y, theta)`` of the plant minus the plan's (theta wrapped to
        (-pi, pi]); no ``K`` enters it, so a mismatch of ``K`` cannot hide in it.
    cp_model : (..., 2)
        What the controller believes the CP is: its model's kinematics and ``K`` on the measured
        joint state (equal to :attr:`cp` without mismatch).
    extra : dict
        Engine-specific data (gains, saturation, control rate, ...).
    """

    t: np.ndarray
    status: str
    q: np.ndarray
    dq: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    rho: np.ndarray
    tau: np.ndarray
    cp: np.ndarray
    cp_error: np.ndarray
    min_abs_rho: float
    stop_time: float
    message: str
    nfev: int
    pose_error: np.ndarray
    cp_model: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def completed(self):
        """The run reached the final time (a batch: an (R,) bool array)."""
        return self.status == Status.COMPLETED

    @property
    def ok(self):
        """Alias of :attr:`completed`."""
        return self.completed

    @property
    def t_stop(self):
        """Alias of :attr:`stop_time`."""
        return self.stop_time

    @property
    def batched(self):
        """Whether this holds several runs (a leading run axis)."""
        return np.ndim(self.status) == 1

    def __len__(self):
        if not self.batched:
            raise TypeError("a single run has no length (a batch has one entry per run)")
        return self.status.shape[0]

    def run(self, k):
        """Run ``k`` of a batch as a single-run result, cut at its stop (as a single engine returns it)."""
        if not self.batched:
            raise TypeError("run(k) is for a batch; this is a single run")
        k = int(k)
        stop = float(self.stop_time[k])
        keep = self.t <= stop if self.status[k] == Status.COMPLETED else self.t < stop
        rows = np.flatnonzero(keep)
        t = self.t[rows]
        if self.status[k] != Status.COMPLETED and self.t[-1] > stop:    # the stop, as the frozen rows hold it
            rows = np.append(rows, self.t.size - 1)
            t = np.append(t, stop)
        pick = {name: getattr(self, name)[k, rows] for name in
                ("q", "dq", "xi", "eta", "rho", "tau", "cp", "cp_error", "pose_error", "cp_model")}
        extra = {key: (v[k] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == len(self) else v)
                 for key, v in self.extra.items()}
        return SimulationResult(t=t, status=str(self.status[k]), min_abs_rho=float(np.abs(pick["rho"]).min()),
                                stop_time=stop, message=str(self.message[k]), nfev=int(self.nfev[k]), extra=extra,
                                **pick)


#: A batch is a :class:`SimulationResult` with a leading run axis (the name stays for the callers).
BatchResult = SimulationResult
