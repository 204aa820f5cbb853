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
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..robots import Arm3R, PassiveLastJointArm
from ..tracking.law import tracking_gains
from ..util.checks import one_of
from . import defaults as D
from .checks import SPLINE_NOISE_ONLY, check_inputs, check_plant, check_settings, check_start_state, output_times
from .continuous import run_continuous
from .effects import check_effects
from .reference import plan_arrays
from .result import STATUSES, SimulationResult, stop_message
from .truth import outputs_per_run, planned_outputs

__all__ = ["BatchResult", "STATUSES", "simulate_tracking_batch", "run_kernel", "batch_memory", "compiled_kernel"]

#: Bytes per run and output time: the kernel's arrays (11 doubles; q, dq, xi, eta, rho, tau are views of
#: them), the plant's CP, its error, the model's CP and the pose error (9), and the temporaries of the
#: forward kinematics (7): 216 B, so 10^4 runs x 201 output times take 0.43 GB.
BYTES_PER_SAMPLE = 8 * (11 + 9 + 7)
#: numba's default threading layer (workqueue) must not be entered by two threads at once (a Dask worker
#: with several threads, say): one batch at a time per process.
_KERNEL_LOCK = threading.Lock()
#: A batch is a :class:`SimulationResult` with a leading run axis.
BatchResult = SimulationResult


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
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or an array of numbers (one per run)") from None
    shapes = [(width,), (n, width)] if width > 1 else [(), (n,)]
    if a.shape not in shapes:
        raise ValueError(f"{name} must have shape {' or '.join(map(str, shapes))} (one per run), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    # C order always: numba compiles the kernel once per layout of its arguments, and a broadcast copied
    # by astype comes out in Fortran order (torque limits given or not were two compilations)
    return np.ascontiguousarray(np.broadcast_to(a.reshape(-1, width) if width > 1 else a.reshape(-1, 1), (n, width)),
                                dtype=float)


def _check_plants(arm, plants):
    """Each plant of the model's kind (:func:`checks.check_plant`), or one line; the plants as a list."""
    kind = type(arm).__name__
    if isinstance(plants, PassiveLastJointArm) or not hasattr(plants, "__len__"):
        raise ValueError(f"plants must be a sequence of {kind} (one true plant per run)")
    if len(plants) == 0:
        raise ValueError(f"plants is empty: give at least one {kind}")
    for p in plants:
        if type(p) is not type(arm):
            raise ValueError(f"plants must all be {kind} (the model's kind), got {type(p).__name__}")
        check_plant(arm, p, "plants")
    return list(plants)


def _noise_arrays(noise, n, T):
    """Per-run spline coefficients (n, 4, intervals, 6) and ``(T, hold)`` (n, 2); zeros without noise."""
    if noise is None:
        return np.zeros((n, 4, 1, 6)), np.zeros((n, 2))
    from .noise import SensorNoise

    if not hasattr(noise, "__len__") or len(noise) != n:
        raise ValueError(f"measurement_noise must be a sequence of {n} SensorNoise (one per plant)")
    if not all(isinstance(x, SensorNoise) and x.hold == "spline" for x in noise):
        raise ValueError(SPLINE_NOISE_ONLY)
    short = [x.T for x in noise if not x.T >= T * (1 - 1e-12)]
    if short:
        raise ValueError(f"measurement_noise covers [0, {short[0]:g}] s only, shorter than the plan's T = {T:g} s")
    shapes = {x.spline_coefficients().shape for x in noise}
    if len(shapes) != 1:
        raise ValueError("measurement_noise: every SensorNoise needs the same rate and horizon")
    return (np.stack([x.spline_coefficients() for x in noise]),
            np.array([(x.T, 1.0 / x.rate) for x in noise], dtype=float))


def simulate_tracking_batch(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=D.POLES, plants,
                            t_eval=None, rtol=D.BATCH_RTOL, atol=D.BATCH_ATOL, torque_limit=None, rho_min=D.RHO_MIN,
                            blowup=D.BLOWUP, max_nfev=D.MAX_NFEV, measurement_noise=None, engine=None,
                            joint_poles=D.JOINT_POLES, delay=0.0, torque_response=1.0, torque_disturbance=None):
    """N closed loops of :func:`simulate_tracking` at once: the controller built on ``arm``, the plants ``plants``.

    Parameters
    ----------
    arm : PassiveLastJointArm
        The controller's model; its ``K`` and ``g0`` must be the plan's (the model's ``K`` drives
        the plan).  A plant may have another ``l3`` (another ``K``): that is the model mismatch.
    plan : Plan
    q0, dq0 : array_like, shape (n,) or (N, n)
        Initial joint states (one for all runs, or one per run); ``dq0`` defaults to rest.
    xi0, eta0 : float or array_like (N,)
    poles : 4 numbers
    plants : sequence of N arms of the model's kind
        The true plants.
    t_eval : array_like, optional
        Output times (default: :data:`defaults.BATCH_OUTPUT_POINTS` on [0, T]).
    rtol, atol : float
        As for ``simulate_tracking(method="RK45")`` (the same controller of the same pair);
        default :data:`defaults.BATCH_RTOL`.
    torque_limit : float, n - 1 floats, or array_like (N, n - 1), optional
        Actuator limits (clipped torques), one for all runs or one set per run.
    rho_min, blowup, max_nfev :
        As for :func:`simulate_tracking`.
    measurement_noise : sequence of N SensorNoise, optional
        Per run, spline-held noise on the measured ``(q, dq)`` (``hold="spline"``, one sample rate and
        horizon for all), as ``simulate_tracking(..., measurement_noise=...)``: the controller reads
        the noisy state, the plant moves on the true one; ``rho`` and the CP are of the true state.
    engine : ``"numba"``, ``"numpy"`` or ``"scipy"``, optional
        An :class:`robots.Arm3R` runs on the compiled kernel (``"numba"``, the default) or its
        numpy reference; any other arm runs the one scipy loop of ``simulate_tracking(method="RK45")``
        once per plant (``"scipy"``, its default and only engine).
    joint_poles : 2 numbers
        As for :func:`simulate_tracking` (arms with more than 3 joints).
    delay, torque_response : float or array_like (N,), optional
        Per run, as for :func:`simulate_tracking` (:mod:`simulation.effects`; the numba engine only).
    torque_disturbance : sequence of N TorqueDisturbance (or None entries), optional
        Per run, added to the applied torques (one hold rate and horizon for all).

    Returns
    -------
    SimulationResult
        With a leading run axis: ``status`` (N,), ``q`` (N, nt, n), ..., ``cp`` (the plants' CPs),
        ``cp_error``, ``pose_error``, ``cp_model``; a run that stopped holds its state at the stop
        in the later rows.  ``result.run(k)`` is run ``k`` as a single run.

    Raises
    ------
    ValueError
        On empty plants or plants of another kind than the model, an engine that cannot run the
        arm, a plan for another ``K`` or ``g0``, shapes that do not match the number of plants, a
        start with |rho| < ``rho_min`` or on the arm's singularity, or arrays that would not fit in
        the available memory.
    """
    check_plant(arm, None)
    compiled = isinstance(arm, Arm3R)
    engine = ("numba" if compiled else "scipy") if engine is None else engine
    one_of("engine", engine, ("numba", "numpy", "scipy"))
    if engine != "scipy" and not compiled:
        raise ValueError(f"engine={engine!r} runs the generated loop of an Arm3R, got {type(arm).__name__}: "
                         "use engine='scipy'")
    rtol, atol, rho_min, blowup, max_nfev = check_settings(rtol, atol, rho_min, blowup, max_nfev)
    arm.check_plan(plan)
    plants = _check_plants(arm, plants)
    n, nj = len(plants), arm.n_joints
    t_out = output_times(plan, t_eval, D.BATCH_OUTPUT_POINTS)
    if engine == "scipy":
        if measurement_noise is not None and (not hasattr(measurement_noise, "__len__")
                                              or len(measurement_noise) != n):
            raise ValueError(f"measurement_noise must be a sequence of {n} noises (one per plant)")
        noise_c, noise_h = np.zeros((n, 4, 1, 6)), np.zeros((n, 2))
    else:
        noise_c, noise_h = _noise_arrays(measurement_noise, n, plan.T)
    need, have = batch_memory(n, t_out.size) + noise_c.nbytes, _available_memory()
    if need > have:
        raise ValueError(f"{n} runs x {t_out.size} output times need {need / 2**30:.2f} GiB, "
                         f"only {have / 2**30:.2f} GiB available: split the batch")
    q0 = _per_run("q0", q0, n, nj)
    dq0 = _per_run("dq0", np.zeros(nj) if dq0 is None else dq0, n, nj)
    xi0, eta0 = _per_run("xi0", xi0, n, 1)[:, 0], _per_run("eta0", eta0, n, 1)[:, 0]
    if torque_limit is None:
        limits = np.full((n, nj - 1), np.inf)
    else:
        try:
            given = np.broadcast_to(torque_limit, (nj - 1,)) if np.ndim(torque_limit) == 0 else torque_limit
        except (TypeError, ValueError):
            given = np.nan
        limits = _per_run("torque_limit", given, n, nj - 1)
        if not np.all(limits > 0):
            raise ValueError(f"torque_limit must be positive, got {torque_limit!r}")
    signs = np.array([check_start_state(arm, plan, q0[k], dq0[k], xi0[k], rho_min, run=k if n > 1 else None)[2]
                      for k in range(n)])
    gains = tracking_gains(poles)
    effects = _effect_arrays(delay, torque_response, torque_disturbance, n, plan.T, nj - 1, engine)
    if engine == "scipy":
        runs = [run_continuous(arm, plan, check_inputs(
            arm, plan, q0[k], dq0[k], xi0=xi0[k], eta0=eta0[k], poles=poles, plant=plants[k], engine="scipy",
            control_rate=None, torque_limit=None if torque_limit is None else limits[k],
            measurement_noise=None if measurement_noise is None else measurement_noise[k], t_eval=t_out,
            rtol=rtol, atol=atol, method=D.KERNEL_METHOD, rho_min=rho_min, blowup=blowup, max_nfev=max_nfev,
            joint_poles=joint_poles, timestep=None)) for k in range(n)]
        return _stack_runs(t_out, runs, gains)
    z0 = np.ascontiguousarray(np.concatenate([q0, dq0, xi0[:, None], eta0[:, None]], axis=1))
    return _run_compiled(arm, plan, plants, z0, t_out, limits, noise_c, noise_h, gains, rtol, atol, rho_min, blowup,
                         max_nfev, signs, engine, effects)


def run_kernel(arm, plan, c):
    """One run of ``simulate_tracking(engine="numba")`` on the compiled kernel, from the checked inputs ``c``."""
    noise_c, noise_h = _noise_arrays(None if c.noise is None else [c.noise], 1, plan.T)
    limits = np.full((1, 2), np.inf) if c.limit is None else np.asarray(c.limit, dtype=float)[None, :]
    z0 = np.concatenate([c.q0, c.dq0, [c.xi0, c.eta0]])[None, :]
    fx = c.effects
    effects = _effect_arrays(fx.delay, fx.response, [fx.disturbance], 1, plan.T, 2, "numba")
    return _run_compiled(arm, plan, [c.plant], z0, c.t_out, limits, noise_c, noise_h, c.gains, c.rtol, c.atol,
                         c.rho_min, c.blowup, c.max_nfev, np.array([c.sign0]), "numba", effects).run(0)


def _effect_arrays(delay, torque_response, torque_disturbance, n, T, n_active, engine):
    """The kernel's per-run effects ``(effects (n, 6), held (n, m, n_active), pulses (n, P, 4))``, checked
    (:func:`effects.check_effects` per run); ``None`` when no run has any."""
    delays = _per_run("delay", delay, n, 1)[:, 0]
    ks = _per_run("torque_response", torque_response, n, 1)[:, 0]
    if torque_disturbance is None:
        torque_disturbance = [None] * n
    elif not hasattr(torque_disturbance, "__len__") or len(torque_disturbance) != n:
        raise ValueError(f"torque_disturbance must be a sequence of {n} TorqueDisturbance (one per plant)")
    checked = [check_effects(d, k, w, T, n_active) for d, k, w in zip(delays, ks, torque_disturbance)]
    if all(e.none for e in checked):
        return None
    if engine != "numba":
        raise ValueError(f"delay, torque_response, torque_disturbance: engine={engine!r} runs without effects; "
                         "use engine='numba'")
    given = [e.disturbance for e in checked if e.disturbance is not None]
    if len({(w.rate, w.held.shape) for w in given}) > 1:
        raise ValueError("torque_disturbance: every TorqueDisturbance needs the same rate and horizon")
    m = given[0].held.shape[0] if given else 1
    p = max([1] + [w.pulse_table.shape[0] for w in given])
    effects, held, pulses = np.zeros((n, 6)), np.zeros((n, m, n_active)), np.zeros((n, p, 4))
    for i, e in enumerate(checked):
        effects[i, :2] = e.response, e.delay
        if e.disturbance is not None:
            w = e.disturbance
            effects[i, 2:4] = 1.0 / w.rate, w.pulse_table.shape[0]
            held[i] = w.held
            pulses[i, :w.pulse_table.shape[0]] = w.pulse_table
    return effects, held, pulses


def _stack_runs(t_out, runs, gains):
    """Single runs at the output times ``t_out`` as one :class:`SimulationResult` with a leading run axis.

    A run that stopped holds its last row (the stop) at the later output times, as the kernel's do.
    """
    rows = [np.clip(np.searchsorted(r.t, t_out, side="right") - 1, 0, r.t.size - 1) for r in runs]
    arrays = {name: np.stack([getattr(r, name)[i] for r, i in zip(runs, rows)]) for name in
              ("q", "dq", "xi", "eta", "rho", "tau", "cp", "cp_error", "pose_error", "cp_model")}
    extra = {"gains": gains}
    if "joint_error" in runs[0].extra:
        extra["joint_gains"] = runs[0].extra["joint_gains"]
        extra["joint_error"] = np.stack([r.extra["joint_error"][i] for r, i in zip(runs, rows)])
    return SimulationResult(t=t_out, status=np.array([str(r.status) for r in runs]),
                            min_abs_rho=np.array([r.min_abs_rho for r in runs]),
                            stop_time=np.array([r.stop_time for r in runs]),
                            message=np.array([r.message for r in runs]), nfev=np.array([r.nfev for r in runs]),
                            extra=extra, **arrays)


def _run_compiled(arm, plan, plants, z0, t_out, limits, noise_c, noise_h, gains, rtol, atol, rho_min, blowup,
                  max_nfev, signs, engine, effects=None):
    """The generated loop of an :class:`robots.Arm3R` on N plants, compiled (``"numba"``) or over numpy arrays;
    ``effects``: :func:`_effect_arrays` (numba only)."""
    n = len(plants)
    if effects is None:
        effects = (np.ascontiguousarray(np.tile([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], (n, 1))), np.zeros((n, 1, 2)),
                   np.zeros((n, 1, 4)))
    plant_params = np.array([(*p.lengths, *p.masses, p.g0) for p in plants], dtype=float)
    ctrl = np.array([*gains.tolist(), plan.K, *arm.lengths, *arm.masses, arm.g0], dtype=float)
    knots, Dm, starts, durations = plan_arrays(plan)
    args = (z0, t_out, knots, Dm, starts, durations, float(plan.T), ctrl, plant_params, limits, noise_c, noise_h,
            float(rtol), float(atol), float(rho_min), float(plan.g0), float(blowup), int(max_nfev), signs)
    zs = np.empty((n, t_out.size, 8))
    taus = np.empty((n, t_out.size, 2))
    rhos = np.empty((n, t_out.size))
    code = np.zeros(n, dtype=np.int64)
    stop = np.zeros(n)
    nfev = np.zeros(n, dtype=np.int64)
    if engine == "numba":
        kernel = compiled_kernel()
        with _KERNEL_LOCK:
            kernel.run_batch(*args[:12], *effects, *args[12:], zs, taus, rhos, code, stop, nfev)
    else:
        from .batch_numpy import run_batch

        run_batch(*args, zs, taus, rhos, code, stop, nfev)
    undefined = ~np.isfinite(taus)
    if undefined.any():          # the stop of a run in a huge state, where the controller has no finite value
        if np.any(code[np.flatnonzero(undefined.any(axis=(1, 2)))] == 0):
            raise RuntimeError("simulate_tracking_batch produced a non-finite tau in a run that completed")
        taus[undefined] = 0.0
    q = zs[:, :, :3]
    # the planned outputs at the output times, and for the frozen rows of a stopped run at its stop
    cp_plan, pose_plan = planned_outputs(plan, t_out)
    cp_plan, pose_plan = np.repeat(cp_plan[None], n, axis=0), np.repeat(pose_plan[None], n, axis=0)
    stopped = np.flatnonzero(code != 0)
    if stopped.size:
        cp_stop, pose_stop = planned_outputs(plan, stop[stopped])
        for r, c, ps, ts in zip(stopped, cp_stop, pose_stop, stop[stopped]):
            cp_plan[r, t_out > ts], pose_plan[r, t_out > ts] = c, ps
    out = outputs_per_run(arm, plants, q, (cp_plan, pose_plan))
    status = np.array(STATUSES)[code]
    result = SimulationResult(t=t_out, status=status, q=q, dq=zs[:, :, 3:6], xi=zs[:, :, 6], eta=zs[:, :, 7],
                              rho=rhos, tau=taus, min_abs_rho=np.abs(rhos).min(axis=1), stop_time=stop,
                              message=np.array([stop_message(s_, ts) for s_, ts in zip(status, stop)]), nfev=nfev,
                              extra={"gains": gains}, **out)
    for name in ("q", "dq", "xi", "eta", "rho", "tau", "cp", "cp_error", "pose_error"):
        if not np.all(np.isfinite(getattr(result, name))):       # never NaN: a failure of ours, say so
            raise RuntimeError(f"simulate_tracking_batch produced a non-finite {name}")
    return result

