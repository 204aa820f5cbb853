"""Chapter 10: robustness of the tracking law (26) to model mismatch, measurement noise and torque limits.

A seeded Monte Carlo study on the two cases of :mod:`.perturbation` (chapter 10 and
:mod:`claims.robustness` read it from here).  One perturbation at a time:

(a) model mismatch: the plant's ``m1, m2, m3`` and ``l3`` (which moves its centre of mass,
    inertia and ``K`` together: thin rods) each scaled by a factor uniform on
    ``[1 - level, 1 + level]``, the controller keeping the paper's model: batches of
    :func:`simulation.simulate_tracking_batch` (:mod:`.monte_carlo`), spread over any
    ``concurrent.futures.Executor``;
(b) measurement noise on ``(q, dq)``: :class:`simulation.SensorNoise`, as a cubic B-spline
    through seeded samples, since a zero-order hold makes an adaptive solver reject steps at
    every jump (:func:`zoh_cost` measures it);
(c) torque limits at a fraction of the unperturbed run's peak torques: single runs of
    :func:`simulation.simulate_tracking` (for the plots) and batches on slightly perturbed plants.

Everything is seeded and cached: :func:`study` runs once per process (and once per source
tree with the disk cache), and the chapter and the claims read the same object.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from ..planning import plan_window
from ..simulation import SensorNoise, simulate_tracking
from ..util.cache import disk_cached
from . import monte_carlo as mc
from .perturbation import (CASES, DQ_RATIO, NOISE_LEVELS, NOISE_RTOL, PARAMETERS, SENSOR_RATE, Setup, mismatch_factors,
                           perturbed_arm, setup)

__all__ = [
    "CASES", "NOISE_LEVELS", "NOISE_SEEDS", "LIMIT_LEVELS", "RTOL",
    "SENSOR_RATE", "PARAMETERS", "SensorNoise", "Setup", "RunSummary", "Study", "setup", "perturbed_arm",
    "mismatch_factors", "run", "summarize", "study", "tolerance_check", "zoh_cost", "Progress", "TRUTH_CASES",
    "cp_truth_gap",
]

#: Seeds per case and noise level.
NOISE_SEEDS = 4
#: Torque limits as fractions of the free peak, per joint.
LIMIT_LEVELS = (1.0, 0.95, 0.9, 0.8, 0.7, 0.6, 0.5)
#: Integration tolerance of the study (rtol = atol); :func:`tolerance_check` compares with 1e-9.
RTOL = 1e-7
#: Noise runs: solver (RK45 resolves the band-limited noise with fewer evaluations; tolerance NOISE_RTOL).
NOISE_METHOD = "RK45"
#: Base seed of the study.
SEED = 20020501
#: Evaluation budget of a study run (a run that has not finished by then is near a singularity).
MAX_NFEV = 20_000


# ----------------------------------------------------------------------------- one run

@dataclass(frozen=True)
class RunSummary:
    """The numbers of one run.

    Attributes
    ----------
    case, kind : str
        Case name; ``"nominal"``, ``"mismatch"``, ``"noise"`` or ``"limit"``.
    level : float
        Mismatch half-width, noise sigma on q (rad), or torque-limit fraction.
    sample : int
        Index of the sample in its group (seed index for noise).
    factors : tuple
        Plant factors on ``(m1, m2, m3, l3)`` (ones unless mismatch).
    status : str
        :attr:`simulate.SimulationResult.status`.
    t_stop : float
    final_error : float
        |CP error| at T (m), nan when the run stopped early.
    peak_error : float
        max |CP error| over the run (m).
    late_error : float
        max |CP error| after the initial transient (t >= ``Setup.late``), m.
    peak_torque : tuple
        max |tau_1|, max |tau_2| applied (N m).
    min_abs_rho : float
        Smallest |rho| along the actual motion (m/s^2).
    nfev : int
    """

    case: str
    kind: str
    level: float
    sample: int
    factors: tuple
    status: str
    t_stop: float
    final_error: float
    peak_error: float
    late_error: float
    peak_torque: tuple
    min_abs_rho: float
    nfev: int

    @property
    def completed(self):
        return self.status == "completed"

    @property
    def singular(self):
        """The run met the controller's singularity rho = 0."""
        return self.status == "singular"


def run(name, *, factors=None, noise=None, torque_limit=None, rtol=RTOL, method="DOP853", t_eval=None,
        plan=None, max_nfev=MAX_NFEV):
    """One closed-loop run of case ``name`` with the given perturbation.

    Parameters
    ----------
    name : str
        A case of :data:`CASES`.
    factors : array_like (4,), optional
        Plant factors on ``(m1, m2, m3, l3)`` (:func:`perturbed_arm`).
    noise : callable, optional
        ``measurement_noise`` (e.g. :class:`SensorNoise`).
    torque_limit : float or pair, optional
    rtol : float
        ``rtol = atol``.
    method : str
    t_eval : array_like, optional
        Output times (default: the case's).
    plan : Plan, optional
        Another plan to track (e.g. a window of the case's plan), same arm.

    Returns
    -------
    SimulationResult
    """

    s = setup(name)
    plant = None if factors is None else perturbed_arm(s.arm, factors)
    plan = s.plan if plan is None else plan
    t = s.t_eval if t_eval is None else t_eval
    return simulate_tracking(s.arm, plan, s.q0, s.dq0, xi0=s.xi0, eta0=s.eta0, t_eval=t, rtol=rtol, atol=rtol,
                             method=method, plant=plant, torque_limit=torque_limit, measurement_noise=noise,
                             max_nfev=max_nfev)


def summarize(name, result, *, kind, level=0.0, sample=0, factors=(1.0, 1.0, 1.0, 1.0)):
    """The :class:`RunSummary` of a result of :func:`run`."""
    s = setup(name)
    err = np.linalg.norm(result.cp_error, axis=1)
    late = result.t >= s.late
    return RunSummary(
        case=name, kind=kind, level=float(level), sample=int(sample), factors=tuple(float(f) for f in factors),
        status=result.status, t_stop=float(result.t_stop),
        final_error=float(err[-1]) if result.ok else float("nan"), peak_error=float(err.max()),
        late_error=float(err[late].max()) if late.any() else float("nan"),
        peak_torque=tuple(float(v) for v in np.abs(result.tau).max(axis=0)),
        min_abs_rho=float(np.abs(result.rho).min()), nfev=int(result.nfev))


# ----------------------------------------------------------------------------- progress

class Progress:
    """A one-line text progress indicator on stderr (no dependency).

    ``Progress(total, enabled)``; ``step()`` after each run; ``close()``
    prints one final line.  Disabled (the default in the book) it prints
    nothing.
    """

    def __init__(self, total, enabled=False, label="robustness study", stream=None):
        self.total, self.enabled, self.label = total, enabled, label
        self.stream = sys.stderr if stream is None else stream
        self.done, self.start = 0, time.perf_counter()

    def step(self, n=1):
        self.done += n
        if self.enabled and (self.done == self.total or self.done // 10 != (self.done - n) // 10):
            self.stream.write(f"\r{self.label}: {self.done}/{self.total} runs, "
                              f"{time.perf_counter() - self.start:.1f} s")
            self.stream.flush()

    def close(self):
        if self.enabled:
            self.stream.write(f"\r{self.label}: {self.done}/{self.total} runs in "
                              f"{time.perf_counter() - self.start:.1f} s\n")
            self.stream.flush()


# ----------------------------------------------------------------------------- the study

@dataclass(frozen=True)
class Study:
    """The cached Monte Carlo study (see :func:`study`).

    Attributes
    ----------
    nominal : dict
        Case name -> unperturbed :class:`simulation.SimulationResult`.
    free_peak : dict
        Case name -> peak |tau_1|, |tau_2| of the nominal run (N m): the base of the limits.
    noise, limits : tuple of RunSummary
    limit_results : dict
        ``(case, fraction)`` -> SimulationResult of the torque-limit runs (for plots of rho and xi).
    seconds : float
        Wall time of the study.
    batch : monte_carlo.MonteCarlo
        The batched studies (failure curves, the (m3, l3) map, torque-limit curves).
    """

    nominal: dict
    free_peak: dict
    noise: tuple
    limits: tuple
    limit_results: dict
    seconds: float
    settings: dict = field(default_factory=dict)
    batch: object = None

    @property
    def n_runs(self):
        return len(self.noise) + len(self.limits) + (self.batch.n_runs if self.batch is not None else 0)

    def select(self, kind, case, level=None):
        """Single runs of one kind (``"noise"``, ``"limit"``) and case, optionally at one level."""
        rows = getattr(self, {"noise": "noise", "limit": "limits"}[kind])
        return [r for r in rows if r.case == case and (level is None or r.level == level)]

    def rate(self, kind, case, level, what="completed"):
        """Fraction of the runs at ``level`` with ``what`` (``"completed"`` or ``"singular"``) true."""
        rows = self.select(kind, case, level)
        return float(np.mean([getattr(r, what) for r in rows])) if rows else float("nan")

    def table(self, kind, case):
        """Per level, a dict: ``level``, ``n``, ``completed`` and ``singular`` fractions, ``median_final``,
        ``max_final``, ``median_late``, ``max_late`` (CP errors of the completed runs, m), ``peak_tau``
        (largest peak torques of the completed runs), ``min_rho`` (over all runs), ``statuses``."""
        levels = sorted({r.level for r in self.select(kind, case)}, reverse=(kind == "limit"))
        out = []
        for lv in levels:
            rows = self.select(kind, case, lv)
            fin = np.array([r.final_error for r in rows if r.completed])
            ok = [r.late_error for r in rows if r.completed]
            out.append({
                "level": lv, "n": len(rows), "completed": float(np.mean([r.completed for r in rows])),
                "singular": float(np.mean([r.singular for r in rows])),
                "median_final": float(np.median(fin)) if fin.size else float("nan"),
                "max_final": float(fin.max()) if fin.size else float("nan"),
                "median_late": float(np.median(ok)) if ok else float("nan"),
                "max_late": float(max(ok, default=float("nan"))),
                "peak_tau": tuple(float(max((r.peak_torque[k] for r in rows if r.completed), default=float("nan")))
                                  for k in range(2)),
                "min_rho": float(min(r.min_abs_rho for r in rows)),
                "statuses": tuple(sorted({r.status for r in rows})),
            })
        return out


_STUDY = {}


def study(progress=False, executor=None):
    """The whole study, run once per process (seeded, deterministic) and cached.

    Per case: the nominal run; ``NOISE_SEEDS`` noise sequences per level of
    :data:`NOISE_LEVELS` (band-limited :class:`SensorNoise` at :data:`SENSOR_RATE`,
    ``NOISE_METHOD`` at ``NOISE_RTOL``); one run per torque limit of :data:`LIMIT_LEVELS` (a
    fraction of the nominal run's peak torques); and the batched studies of
    :func:`monte_carlo.study` (failure curves of 10^4 runs, the (m3, l3) map, the torque-limit
    curves), in ``Study.batch``.

    Parameters
    ----------
    progress : bool
        Print a one-line progress indicator on stderr while it runs (only the
        first call runs anything).
    executor : concurrent.futures.Executor, optional
        Where the batches run (a ``ProcessPoolExecutor``, Dask's ``client.get_executor()``);
        the result is the same, byte for byte, as without one.

    Returns
    -------
    Study
    """
    if "study" not in _STUDY:
        _STUDY["study"] = _run_study(progress=progress, executor=executor)
    return _STUDY["study"]


def _seed(*parts):
    return [SEED, *parts]


@disk_cached(ignore=("progress", "executor"))     # the chapter, the claims and the tests share one run
def _run_study(*, progress, executor=None):
    start = time.perf_counter()
    single = len(CASES) * (1 + len(NOISE_LEVELS) * NOISE_SEEDS + len(LIMIT_LEVELS))
    bar = Progress(single + len(CASES) * (mc.CURVE_RUNS + len(mc.MAP_FACTORS) ** 2 + mc.LIMIT_RUNS + mc.NOISE_RUNS),
                   progress)
    nominal, free_peak, noise, limits, limit_results = {}, {}, [], [], {}
    for ci, name in enumerate(CASES):
        s = setup(name)
        nom = run(name)
        bar.step()
        nominal[name] = nom
        free_peak[name] = tuple(float(v) for v in np.abs(nom.tau).max(axis=0))
        for li, sigma in enumerate(NOISE_LEVELS):
            for k in range(NOISE_SEEDS):
                n = SensorNoise(sigma, DQ_RATIO * sigma, SENSOR_RATE, s.plan.T, _seed(ci, 2, li, k))
                r = run(name, noise=n, rtol=NOISE_RTOL, method=NOISE_METHOD)
                noise.append(summarize(name, r, kind="noise", level=sigma, sample=k))
                bar.step()
        for frac in LIMIT_LEVELS:
            r = run(name, torque_limit=tuple(frac * p for p in free_peak[name]))
            limit_results[(name, frac)] = r
            limits.append(summarize(name, r, kind="limit", level=frac))
            bar.step()
    batch = mc.study(free_peak, executor=executor, progress=bar.step)
    bar.close()
    settings = {"rtol": RTOL, "noise_method": NOISE_METHOD, "noise_rtol": NOISE_RTOL, "sensor_rate": SENSOR_RATE,
                "dq_ratio": DQ_RATIO, "seed": SEED}
    return Study(nominal, free_peak, tuple(noise), tuple(limits), limit_results, time.perf_counter() - start,
                 settings, batch)


# ----------------------------------------------------------------------------- checks

@lru_cache(maxsize=None)
@disk_cached
def tolerance_check(n_mismatch=3, n_noise=1, rtol_ref=1e-9):
    """Rerun a few study runs with :func:`simulation.simulate_tracking` at ``rtol_ref`` and compare.

    The first ``n_mismatch`` batch plants at the smallest mismatch level of each case (where every
    run completes; near a singularity the status itself depends on the tolerance), DOP853 at
    ``rtol_ref`` against the batch (RK45 at :data:`RTOL`), and the first ``n_noise`` noise
    sequences at the largest noise level of the zero-gravity case (DOP853 at ``100 * rtol_ref``:
    the band-limited noise at 1e-9 would cost seconds).

    Returns
    -------
    dict
        ``final``, ``peak``, ``torque``, ``rho``: the largest relative
        differences of final error, late error, peak torque and min |rho|;
        ``status``: whether every status agreed; ``n``: runs compared.
    """
    st = study()
    pairs = []
    for name in CASES:
        b = st.batch.curves[name]
        level = float(b.level.min())
        for k in np.flatnonzero(b.level == level)[:n_mismatch]:
            ref = summarize(name, run(name, factors=b.factors[k], rtol=rtol_ref, max_nfev=10**6), kind="mismatch",
                            level=level, factors=b.factors[k])
            mine = RunSummary(case=name, kind="mismatch", level=level, sample=int(k), factors=tuple(b.factors[k]),
                              status=mc.STATUSES[b.status[k]], t_stop=float(b.stop_time[k]),
                              final_error=float(b.final_error[k]), peak_error=float("nan"),
                              late_error=float(b.late_error[k]), peak_torque=tuple(b.peak_tau[k]),
                              min_abs_rho=float(b.min_abs_rho[k]), nfev=0)
            pairs.append((mine, ref))
    sigma = NOISE_LEVELS[-1]
    ci = CASES.index("zero-gravity")
    for r in st.select("noise", "zero-gravity", sigma)[:n_noise]:
        n = SensorNoise(sigma, DQ_RATIO * sigma, SENSOR_RATE, setup("zero-gravity").plan.T,
                        _seed(ci, 2, len(NOISE_LEVELS) - 1, r.sample))
        ref = summarize("zero-gravity", run("zero-gravity", noise=n, rtol=100 * rtol_ref, max_nfev=10**6), kind="noise",
                        level=sigma, sample=r.sample)
        pairs.append((r, ref))

    def rel(a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        ok = np.isfinite(a) & np.isfinite(b)
        return float(np.max(np.abs(a[ok] - b[ok]) / np.abs(b[ok]))) if ok.any() else 0.0

    return {
        "n": len(pairs),
        "status": all(a.status == b.status for a, b in pairs),
        "final": max(rel(a.final_error, b.final_error) for a, b in pairs),
        "peak": max(rel(a.late_error, b.late_error) for a, b in pairs),
        "torque": max(rel(a.peak_torque, b.peak_torque) for a, b in pairs),
        "rho": max(rel(a.min_abs_rho, b.min_abs_rho) for a, b in pairs),
    }


@lru_cache(maxsize=None)
@disk_cached
def zoh_cost(window=0.5, sigma=NOISE_LEVELS[-1], seed=0, rtol_ref=1e-8):
    """Cost of the same seeded samples held as ZOH (step capped at the hold) vs as the smooth spline.

    Zero-gravity case on ``[0, window]`` (a :func:`planning.plan_window`),
    :data:`NOISE_METHOD`; each hold at ``NOISE_RTOL`` and at ``rtol_ref`` (the
    reference of its own kind).

    Returns
    -------
    dict
        ``nfev`` (hold -> evaluations at NOISE_RTOL), ``nfev_free`` (the same
        window without noise), ``deviation`` (hold -> final |CP deviation from
        the noise-free run| at ``rtol_ref``, m), ``error`` (hold -> relative
        error of that deviation at NOISE_RTOL).
    """

    s = setup("zero-gravity")
    plan = plan_window(s.plan, window)
    t = np.linspace(0.0, window, 11)
    out = {"nfev": {}, "error": {}, "deviation": {}}
    free = run("zero-gravity", plan=plan, t_eval=t, rtol=NOISE_RTOL, method=NOISE_METHOD)
    out["nfev_free"] = free.nfev
    for hold in ("spline", "zoh"):
        n = SensorNoise(sigma, DQ_RATIO * sigma, SENSOR_RATE, window, _seed(99, seed), hold=hold)
        a = run("zero-gravity", plan=plan, t_eval=t, noise=n, rtol=NOISE_RTOL, method=NOISE_METHOD,
                max_nfev=10**6)
        b = run("zero-gravity", plan=plan, t_eval=t, noise=n, rtol=rtol_ref, method=NOISE_METHOD, max_nfev=10**6)
        ea, eb = np.linalg.norm(a.cp_error[-1] - free.cp_error[-1]), np.linalg.norm(b.cp_error[-1] - free.cp_error[-1])
        out["nfev"][hold] = a.nfev
        out["error"][hold] = float(abs(ea - eb) / eb)
        out["deviation"][hold] = float(eb)
    return out


#: The runs of :func:`cp_truth_gap`: (case, factor on l3), the other parameters exact.
TRUTH_CASES = (("inverted-slow", 1.01), ("inverted-slow", 1.05), ("zero-gravity", 1.01), ("zero-gravity", 1.05))


@lru_cache(maxsize=None)
@disk_cached
def cp_truth_gap(cases=TRUTH_CASES):
    """What the report understated before issue 19: the late CP error of the model's CP against the plant's.

    Until issue 19 every loop computed the "actual" CP with the controller's model (its kinematics
    and its ``K``) on the simulated joints; under a mismatch of ``l3`` (hence of ``K``) that is not
    the robot's CP.  Per case and ``l3`` factor: one run of :func:`run`, its late error
    (max over ``t >= Setup.late``) from ``cp_model`` and from ``cp`` (the plant's), and of the last
    link's base position (``pose_error``, no ``K`` in it).

    Returns
    -------
    tuple of dict
        ``case``, ``l3``, ``status``, ``late_model``, ``late_plant``, ``late_base`` (m).
    """
    out = []
    for name, l3 in cases:
        s = setup(name)
        r = run(name, factors=(1.0, 1.0, 1.0, l3))
        late = r.t >= s.late
        planned = r.cp + r.cp_error

        def worst(e):
            return float(np.linalg.norm(e[late], axis=1).max()) if late.any() else float("nan")

        out.append({"case": name, "l3": float(l3), "status": r.status, "late_model": worst(planned - r.cp_model),
                    "late_plant": worst(r.cp_error), "late_base": worst(r.pose_error[:, :2])})
    return tuple(out)
