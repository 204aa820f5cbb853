"""Many closed loops at once: the controller of :func:`simulate_tracking` on N true plants.

:func:`simulate_tracking_batch`; two engines integrate the same generated closed loop
(:func:`maps.generated.closed_loop_function`):

- ``"numba"`` (default): :mod:`.batch_kernel` compiled by :func:`maps.compiled.compiled_module`, one
  Dormand-Prince 5(4) run per plant with its own adaptive step, events and evaluation budget,
  the runs spread over the cores by ``numba.prange``.  Each run is integrated exactly as
  ``simulate_tracking(method="RK45")`` integrates it (same tableau, error norm, step control,
  initial step, events, knots), so ``rtol`` and ``atol`` mean the same; only the order of
  floating-point sums differs;
- ``"numpy"``: the reference, :mod:`.batch_numpy`, the same pair over numpy arrays of all runs
  with one step for the runs still active (the largest error of them controls it).

A run that stops (|rho| < ``rho_min``, the elbow singularity, divergence, a spent budget)
freezes: its later output rows hold its state at the stop, and it leaves the active set.
No NaN is ever returned.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..robots import Arm3R
from ..tracking.law import tracking_gains
from ..util.checks import check_tolerances, one_of
from .integrate import centre_of_percussion, check_rho_min, output_times
from .reference import plan_arrays

__all__ = ["BatchResult", "STATUSES", "simulate_tracking_batch", "batch_memory", "compiled_kernel"]

#: Status words by code (those of :attr:`SimulationResult.status`).
STATUSES = ("completed", "singular", "elbow singular", "diverged", "stalled")
#: Bytes per run and output time: the kernel's arrays (11 doubles; q, dq, xi, eta, rho, tau are views of
#: them), the CP error (2) and the temporaries of the forward kinematics (7): 160 B, so 10^4 runs x 201
#: output times take 0.32 GB.
BYTES_PER_SAMPLE = 8 * (11 + 2 + 7)
#: numba's default threading layer (workqueue) must not be entered by two threads at once (a Dask worker
#: with several threads, say): one batch at a time per process.
_KERNEL_LOCK = threading.Lock()


@dataclass(frozen=True)
class BatchResult:
    """N closed-loop runs on common output times ``t`` (nt,).

    Attributes
    ----------
    t : (nt,)
    status : (N,) str
        ``"completed"``, ``"singular"``, ``"elbow singular"``, ``"diverged"`` or ``"stalled"``.
    q, dq : (N, nt, 3)
    xi, eta, rho : (N, nt)
    tau : (N, nt, 2)
        Applied (clipped) torques.
    cp_error : (N, nt, 2)
        Desired minus actual centre of percussion (with the controller's kinematics, as
        :attr:`SimulationResult.cp_error`).
    min_abs_rho : (N,)
        Smallest |rho| over the output times and the stop.
    stop_time : (N,)
        When the run stopped (``T`` for a completed run); rows after it hold the values at the stop.
    nfev : (N,) int
        Right-hand-side evaluations (the numpy engine: those of the common steps).
    """

    t: np.ndarray
    status: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    rho: np.ndarray
    tau: np.ndarray
    cp_error: np.ndarray
    min_abs_rho: np.ndarray
    stop_time: np.ndarray
    nfev: np.ndarray

    @property
    def completed(self):
        """(N,) bool: the runs that reached the final time."""
        return self.status == "completed"

    def __len__(self):
        return self.status.shape[0]


def batch_memory(n_runs, n_times):
    """Bytes that :func:`simulate_tracking_batch` allocates for ``n_runs`` runs at ``n_times`` output times."""
    return int(n_runs) * int(n_times) * BYTES_PER_SAMPLE


def _available_memory():
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):      # pragma: no cover - not POSIX
        return 2**34


@lru_cache(maxsize=None)
def compiled_kernel():
    """The numba-compiled :mod:`.batch_kernel` (compiled once per source tree with the disk cache)."""
    from ..maps.compiled import compiled_module

    return compiled_module("batch", (Path(__file__).with_name("batch_kernel.py")).read_text(encoding="utf-8"))


def _per_run(name, value, n, width):
    """``value`` broadcast to (n, width) finite floats, or a one-line ValueError."""
    a = np.asarray(value, dtype=float)
    shapes = [(width,), (n, width)] if width > 1 else [(), (n,)]
    if a.shape not in shapes:
        raise ValueError(f"{name} must have shape {' or '.join(map(str, shapes))} (one per run), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return np.broadcast_to(a.reshape(-1, width) if width > 1 else a.reshape(-1, 1), (n, width)).astype(float)


def _check_plants(plants):
    if isinstance(plants, Arm3R) or not hasattr(plants, "__len__"):
        raise ValueError("plants must be a sequence of Arm3R (one true plant per run)")
    if len(plants) == 0:
        raise ValueError("plants is empty: give at least one Arm3R")
    bad = [type(p).__name__ for p in plants if not isinstance(p, Arm3R)]
    if bad:
        raise ValueError(f"plants must all be Arm3R, got {bad[0]}")
    return np.array([(*p.lengths, *p.masses, p.g0) for p in plants], dtype=float)


def _noise_arrays(noise, n):
    """Per-run spline coefficients (n, 4, intervals, 6) and ``(T, hold)`` (n, 2); zeros without noise."""
    if noise is None:
        return np.zeros((n, 4, 1, 6)), np.zeros((n, 2))
    from .noise import SensorNoise

    if not hasattr(noise, "__len__") or len(noise) != n:
        raise ValueError(f"measurement_noise must be a sequence of {n} SensorNoise (one per plant)")
    if not all(isinstance(x, SensorNoise) and x.hold == "spline" for x in noise):
        raise ValueError("measurement_noise must hold SensorNoise(..., hold='spline') only (a zero-order hold "
                         "needs a capped step: use simulate_tracking)")
    shapes = {x.spline_coefficients().shape for x in noise}
    if len(shapes) != 1:
        raise ValueError("measurement_noise: every SensorNoise needs the same rate and horizon")
    return (np.stack([x.spline_coefficients() for x in noise]),
            np.array([(x.T, 1.0 / x.rate) for x in noise], dtype=float))


def simulate_tracking_batch(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=(-2, -2, -2, -2), plants,
                            t_eval=None, rtol=1e-7, atol=1e-7, torque_limit=None, rho_min=1e-6, blowup=1e6,
                            max_nfev=50_000, measurement_noise=None, engine="numba"):
    """N closed loops of :func:`simulate_tracking` at once: the controller built on ``arm``, the plants ``plants``.

    Parameters
    ----------
    arm : Arm3R
        The controller's model; its ``K`` and ``g0`` must be the plan's (the model's ``K`` drives
        the plan).  A plant may have another ``l3`` (another ``K``): that is the model mismatch.
    plan : Plan
    q0, dq0 : array_like, shape (3,) or (N, 3)
        Initial joint states (one for all runs, or one per run); ``dq0`` defaults to rest.
    xi0, eta0 : float or array_like (N,)
    poles : 4 numbers
    plants : sequence of N Arm3R
        The true plants.
    t_eval : array_like, optional
        Output times (default: 201 points on [0, T]).
    rtol, atol : float
        As for ``simulate_tracking(method="RK45")`` (the same controller of the same pair).
    torque_limit : float, pair, or array_like (N, 2), optional
        Actuator limits (clipped torques), one for all runs or one pair per run.
    rho_min, blowup, max_nfev :
        As for :func:`simulate_tracking`.
    measurement_noise : sequence of N SensorNoise, optional
        Per run, spline-held noise on the measured ``(q, dq)`` (``hold="spline"``, one sample rate and
        horizon for all), as ``simulate_tracking(..., measurement_noise=...)``: the controller reads
        the noisy state, the plant moves on the true one; ``rho`` and the CP are of the true state.
    engine : ``"numba"`` or ``"numpy"``

    Returns
    -------
    BatchResult

    Raises
    ------
    ValueError
        On empty or non-Arm3R plants, a plan for another ``K`` or ``g0``, shapes that do not
        match the number of plants, a start with |rho| < ``rho_min``, or arrays that would not
        fit in the available memory.
    """
    if not isinstance(arm, Arm3R):
        raise ValueError(f"arm must be an Arm3R (the generated closed loop), got {type(arm).__name__}")
    one_of("engine", engine, ("numba", "numpy"))
    check_tolerances(rtol, atol)
    check_rho_min(rho_min)
    arm.check_plan(plan)
    plant_params = _check_plants(plants)
    n = plant_params.shape[0]
    t_out = output_times(plan, t_eval, 201)
    noise_c, noise_h = _noise_arrays(measurement_noise, n)
    need, have = batch_memory(n, t_out.size) + noise_c.nbytes, _available_memory()
    if need > have:
        raise ValueError(f"{n} runs x {t_out.size} output times need {need / 2**30:.2f} GiB, "
                         f"only {have / 2**30:.2f} GiB available: split the batch")
    q0 = _per_run("q0", q0, n, 3)
    dq0 = _per_run("dq0", (0.0, 0.0, 0.0) if dq0 is None else dq0, n, 3)
    xi0, eta0 = _per_run("xi0", xi0, n, 1)[:, 0], _per_run("eta0", eta0, n, 1)[:, 0]
    if torque_limit is None:
        limits = np.full((n, 2), np.inf)
    else:
        limits = _per_run("torque_limit", np.broadcast_to(torque_limit, (2,)) if np.ndim(torque_limit) == 0
                          else torque_limit, n, 2)
        if not np.all(limits > 0):
            raise ValueError(f"torque_limit must be positive, got {torque_limit!r}")
    z0 = np.concatenate([q0, dq0, xi0[:, None], eta0[:, None]], axis=1)
    rho0 = z0[:, 6] + plan.g0 * np.sin(z0[:, :3].sum(axis=1))
    if np.any(np.abs(rho0) < rho_min):
        k = int(np.argmax(np.abs(rho0) < rho_min))
        raise ValueError(f"run {k}: xi0 gives rho = xi0 + g0 sin(theta0) = {rho0[k]:.3g} at t = 0: the controller is "
                         "singular there; choose xi0 with |rho| > rho_min")
    ctrl = np.array([*tracking_gains(poles).tolist(), plan.K, *arm.lengths, *arm.masses, arm.g0], dtype=float)
    knots, D, starts, durations = plan_arrays(plan)
    args = (z0, t_out, knots, D, starts, durations, float(plan.T), ctrl, plant_params, limits, noise_c, noise_h,
            float(rtol), float(atol), float(rho_min), float(plan.g0), float(blowup), int(max_nfev), np.sign(rho0))
    zs = np.empty((n, t_out.size, 8))
    taus = np.empty((n, t_out.size, 2))
    rhos = np.empty((n, t_out.size))
    code = np.zeros(n, dtype=np.int64)
    stop = np.zeros(n)
    nfev = np.zeros(n, dtype=np.int64)
    if engine == "numba":
        kernel = compiled_kernel()
        with _KERNEL_LOCK:
            kernel.run_batch(*args, zs, taus, rhos, code, stop, nfev)
    else:
        from .batch_numpy import run_batch

        run_batch(*args, zs, taus, rhos, code, stop, nfev)
    q = zs[:, :, :3]
    cp_error = centre_of_percussion(arm, q)
    np.subtract(plan.flat(np.clip(t_out, 0, plan.T), 0)[:, 0][None], cp_error, out=cp_error)
    stopped = np.flatnonzero(code != 0)
    if stopped.size:               # frozen rows: the CP error at the stop (the desired CP of the stop time)
        at_stop = plan.flat(np.clip(stop[stopped], 0, plan.T), 0)[:, 0] - centre_of_percussion(arm, zs[stopped, -1, :3])
        for r, e, ts in zip(stopped, at_stop, stop[stopped]):
            cp_error[r, t_out > ts] = e
    result = BatchResult(t=t_out, status=np.array(STATUSES)[code], q=q, dq=zs[:, :, 3:6], xi=zs[:, :, 6],
                         eta=zs[:, :, 7], rho=rhos, tau=taus, cp_error=cp_error,
                         min_abs_rho=np.abs(rhos).min(axis=1), stop_time=stop, nfev=nfev)
    for name in ("q", "dq", "xi", "eta", "rho", "tau", "cp_error"):
        if not np.all(np.isfinite(getattr(result, name))):       # never NaN: a failure of ours, say so
            raise RuntimeError(f"simulate_tracking_batch produced a non-finite {name}")
    return result
