"""Chapter 10 at scale: seeded Monte Carlo of many closed loops by :func:`simulation.simulate_tracking_batch`.

A study is a list of :class:`Chunk` s (a case, a kind, a level, the plant factors of its runs and
their torque limits); :func:`run_chunk` integrates one chunk as one batch and keeps a few numbers
per run; :func:`run_chunks` maps the chunks over any ``concurrent.futures.Executor`` (a
``ProcessPoolExecutor``, Dask's ``client.get_executor()``, ...) or serially.  The factors are drawn
in the parent from seeds of their own, so the outcome does not depend on where or in which order
the chunks run: the same seeded study gives the same bytes on one core or on a cluster.

Four studies per case (:func:`study`): the failure probability against the mismatch level
(:data:`CURVE_RUNS` runs per curve, Wilson 95 % intervals, :func:`wilson`); a map of min |rho|
and of failure over the factors on ``m3`` and ``l3`` (:data:`MAP_FACTORS`); the failure
probability against the torque limit, as a fraction of the free peak, on plants off by up to
+-:data:`LIMIT_MISMATCH`; seeded measurement noise (:data:`NOISE_RUNS` sequences).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..simulation import SensorNoise, simulate_tracking_batch
from ..simulation.batch import STATUSES
from .perturbation import (CASES, DQ_RATIO, NOISE_LEVELS, NOISE_RTOL, SENSOR_RATE, mismatch_factors, perturbed_arm,
                           setup)

__all__ = ["STATUSES", "RTOL", "MAX_NFEV", "SEED", "CHUNK", "CURVE_LEVELS", "CURVE_RUNS", "MAP_FACTORS",
           "LIMIT_FRACTIONS", "LIMIT_RUNS", "LIMIT_MISMATCH", "NOISE_RUNS", "Chunk", "Sample", "MonteCarlo", "wilson",
           "run_chunk", "run_chunks", "mismatch_chunks", "map_chunks", "limit_chunks", "noise_chunks", "study"]

#: Integration tolerance (rtol = atol) and evaluation budget of every run, as in :mod:`.robustness`.
RTOL, MAX_NFEV = 1e-7, 20_000
#: Base seed.
SEED = 20020502
#: Runs per batch (one task of an executor).
CHUNK = 1000
#: Mismatch half-widths of the failure curves, and runs per curve (split evenly over the levels).
CURVE_LEVELS = (0.01, 0.02, 0.05, 0.10, 0.20)
CURVE_RUNS = 10_000
#: Factors on ``m3`` and on ``l3`` of the map (the other parameters exact).
MAP_FACTORS = tuple(float(v) for v in np.round(np.linspace(0.8, 1.2, 41), 12))
#: Torque limits (fractions of the free peak), runs per curve, and the plants' mismatch half-width there.
LIMIT_FRACTIONS = tuple(float(v) for v in np.round(np.linspace(0.5, 1.0, 21), 12))
LIMIT_RUNS = 10_500
LIMIT_MISMATCH = 0.01
#: Noise sequences per case (split over :data:`perturbation.NOISE_LEVELS`): a noisy zero-gravity run costs about
#: 15 times the evaluations of a noise-free one, so 10^3, not 10^4, keep the chapter's compute near 2 minutes.
NOISE_RUNS = 1000
#: z of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson(k, n, z=Z95):
    """Wilson score interval ``(lo, hi)`` of a binomial proportion with ``k`` successes in ``n`` trials."""
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    p = k / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z / d * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # exact ends at k = 0 and k = n (the formula leaves round-off there)
    return (np.where(k == 0, 0.0, np.clip(centre - half, 0.0, 1.0)),
            np.where(k == n, 1.0, np.clip(centre + half, 0.0, 1.0)))


@dataclass(frozen=True)
class Chunk:
    """One batch: ``factors`` (n, 4) on ``(m1, m2, m3, l3)``, one common ``limits`` pair or ``None``, and
    ``noise = (sigma_q, seeds)`` (one :class:`simulation.SensorNoise` seed per run) or ``None``."""

    case: str
    kind: str
    level: float
    factors: np.ndarray
    limits: tuple | None = None
    noise: tuple | None = None


@dataclass(frozen=True)
class Sample:
    """Numbers per run of a group of chunks (arrays over the runs, in chunk order).

    ``level``, ``factors`` (n, 4), ``status`` (codes into :data:`simulation.batch.STATUSES`),
    ``stop_time``, ``min_abs_rho``, ``late_error`` (max |CP error| after the case's transient, m),
    ``final_error`` (|CP error| at the end, or at the stop), ``peak_tau`` (n, 2, applied).
    """

    level: np.ndarray
    factors: np.ndarray
    status: np.ndarray
    stop_time: np.ndarray
    min_abs_rho: np.ndarray
    late_error: np.ndarray
    final_error: np.ndarray
    peak_tau: np.ndarray

    @property
    def completed(self):
        return self.status == STATUSES.index("completed")

    @property
    def singular(self):
        return self.status == STATUSES.index("singular")

    def curve(self):
        """Per level: ``level``, ``n``, ``failed``, ``p_fail`` with its Wilson interval ``lo``, ``hi``,
        ``p_singular`` with ``singular_lo``, ``singular_hi``, and ``median_late``, ``max_late`` of the completed
        runs (m; 0 when none completed)."""
        rows = []
        for lv in np.unique(self.level):
            at = self.level == lv
            n, failed, sing = int(at.sum()), int((~self.completed[at]).sum()), int(self.singular[at].sum())
            lo, hi = wilson(failed, n)
            slo, shi = wilson(sing, n)
            late = self.late_error[at & self.completed]
            rows.append({"level": float(lv), "n": n, "failed": failed, "p_fail": failed / n, "lo": float(lo),
                         "hi": float(hi), "p_singular": sing / n, "singular_lo": float(slo),
                         "singular_hi": float(shi), "median_late": float(np.median(late)) if late.size else 0.0,
                         "max_late": float(late.max()) if late.size else 0.0})
        return rows


@dataclass(frozen=True)
class MonteCarlo:
    """The batched studies: per case, ``curves``, ``limits`` and ``noise`` (:class:`Sample`) and ``maps``
    (dict: ``m3``, ``l3`` factors, ``status`` and ``min_abs_rho`` of shape (len(m3), len(l3)))."""

    curves: dict
    maps: dict
    limits: dict
    free_peak: dict
    settings: dict = field(default_factory=dict)
    noise: dict = field(default_factory=dict)

    @property
    def n_runs(self):
        return (sum(s.status.size for s in (*self.curves.values(), *self.limits.values(), *self.noise.values()))
                + sum(m["status"].size for m in self.maps.values()))

    def summary(self):
        """Everything but the per-run factors, as plain Python and arrays (to compare two computations)."""
        return {"curves": {c: s.curve() for c, s in self.curves.items()},
                "limits": {c: s.curve() for c, s in self.limits.items()},
                "noise": {c: s.curve() for c, s in self.noise.items()},
                "maps": {c: {k: np.asarray(v) for k, v in m.items()} for c, m in self.maps.items()},
                "runs": {c: (s.status.tobytes(), s.min_abs_rho.tobytes(), s.late_error.tobytes())
                         for c, s in self.curves.items()}}


def run_chunk(chunk):
    """Integrate one chunk as one batch; the numbers of :class:`Sample` per run (a dict of arrays)."""
    s = setup(chunk.case)
    plants = [perturbed_arm(s.arm, f) for f in chunk.factors]
    noise, tol = None, RTOL
    if chunk.noise is not None:
        sigma, seeds = chunk.noise
        noise = [SensorNoise(sigma, DQ_RATIO * sigma, SENSOR_RATE, s.plan.T, list(seed)) for seed in seeds]
        tol = NOISE_RTOL
    r = simulate_tracking_batch(s.arm, s.plan, s.q0, s.dq0, xi0=s.xi0, eta0=s.eta0, plants=plants, t_eval=s.t_eval,
                                rtol=tol, atol=tol, torque_limit=chunk.limits, max_nfev=MAX_NFEV,
                                measurement_noise=noise)
    err = np.linalg.norm(r.cp_error, axis=2)
    late = s.t_eval >= s.late
    return {"status": np.array([STATUSES.index(x) for x in r.status], dtype=np.int8), "stop_time": r.stop_time,
            "min_abs_rho": r.min_abs_rho, "late_error": err[:, late].max(axis=1), "final_error": err[:, -1],
            "peak_tau": np.abs(r.tau).max(axis=1)}


def run_chunks(chunks, executor=None, progress=None):
    """:func:`run_chunk` of every chunk, in order, over ``executor.map`` (or serially); ``progress(n)`` after each."""
    mapper = map if executor is None else executor.map
    out = []
    for chunk, res in zip(chunks, mapper(run_chunk, chunks)):
        out.append(res)
        if progress is not None:
            progress(len(chunk.factors))
    return out


def _sample(chunks, results):
    return Sample(level=np.concatenate([np.full(len(c.factors), c.level) for c in chunks]),
                  factors=np.concatenate([c.factors for c in chunks]),
                  **{k: np.concatenate([r[k] for r in results]) for k in results[0]})


def _split(case, kind, level, factors, limits, chunk):
    return [Chunk(case, kind, float(level), factors[k:k + chunk], limits) for k in range(0, len(factors), chunk)]


def mismatch_chunks(case, levels=CURVE_LEVELS, runs=CURVE_RUNS, chunk=CHUNK, seed=SEED):
    """The failure curve's chunks: ``runs // len(levels)`` seeded plants per level (:func:`mismatch_factors`)."""
    ci = CASES.index(case)
    return [c for li, lv in enumerate(levels)
            for c in _split(case, "mismatch", lv, mismatch_factors(lv, runs // len(levels), [seed, ci, 1, li]), None,
                            chunk)]


def map_chunks(case, factors=MAP_FACTORS, chunk=CHUNK):
    """The map's chunks: every pair of factors on ``m3`` (rows) and ``l3`` (columns), the rest exact."""
    m3, l3 = np.meshgrid(factors, factors, indexing="ij")
    f = np.ones((m3.size, 4))
    f[:, 2], f[:, 3] = m3.ravel(), l3.ravel()
    return _split(case, "map", 0.0, f, None, chunk)


def limit_chunks(case, free_peak, fractions=LIMIT_FRACTIONS, runs=LIMIT_RUNS, chunk=CHUNK, seed=SEED):
    """The torque-limit curve's chunks: per fraction of ``free_peak``, seeded plants at +-:data:`LIMIT_MISMATCH`."""
    ci = CASES.index(case)
    return [c for fi, fr in enumerate(fractions)
            for c in _split(case, "limit", fr,
                            mismatch_factors(LIMIT_MISMATCH, runs // len(fractions), [seed, ci, 3, fi]),
                            tuple(float(fr * p) for p in free_peak), chunk)]


def noise_chunks(case, levels=NOISE_LEVELS, runs=NOISE_RUNS, chunk=CHUNK, seed=SEED):
    """The noise curve's chunks: per level, ``runs // len(levels)`` seeded sequences on the exact plant."""
    ci = CASES.index(case)
    per = runs // len(levels)
    out = []
    for li, sigma in enumerate(levels):
        seeds = [(seed, ci, 2, li, k) for k in range(per)]
        for k in range(0, per, chunk):
            part = seeds[k:k + chunk]
            out.append(Chunk(case, "noise", float(sigma), np.ones((len(part), 4)), None, (float(sigma), tuple(part))))
    return out


def study(free_peak, *, executor=None, cases=CASES, curve_levels=CURVE_LEVELS, curve_runs=CURVE_RUNS,
          map_factors=MAP_FACTORS, limit_fractions=LIMIT_FRACTIONS, limit_runs=LIMIT_RUNS, noise_levels=NOISE_LEVELS,
          noise_runs=NOISE_RUNS, chunk=CHUNK, progress=None):
    """The three batched studies of every case (seeded; the same numbers for any executor).

    Parameters
    ----------
    free_peak : dict
        Case -> peak |tau_1|, |tau_2| of the unperturbed run (the base of the torque limits).
    executor : concurrent.futures.Executor, optional
        Where the chunks run (``None``: here, one after the other).
    cases, curve_levels, curve_runs, map_factors, limit_fractions, limit_runs, noise_levels, noise_runs, chunk :
        The study's size (defaults: the chapter's).
    progress : callable, optional
        ``progress(n)`` after every chunk of ``n`` runs.

    Returns
    -------
    MonteCarlo
    """
    groups = []
    for case in cases:
        groups.append((case, "curve", mismatch_chunks(case, curve_levels, curve_runs, chunk)))
        groups.append((case, "map", map_chunks(case, map_factors, chunk)))
        groups.append((case, "limit", limit_chunks(case, free_peak[case], limit_fractions, limit_runs, chunk)))
        groups.append((case, "noise", noise_chunks(case, noise_levels, noise_runs, chunk)))
    flat = [c for _, _, cs in groups for c in cs]
    results = iter(run_chunks(flat, executor, progress))
    curves, maps, limits, noise = {}, {}, {}, {}
    for case, kind, cs in groups:
        sample = _sample(cs, [next(results) for _ in cs])
        if kind == "curve":
            curves[case] = sample
        elif kind == "limit":
            limits[case] = sample
        elif kind == "noise":
            noise[case] = sample
        else:
            shape = (len(map_factors), len(map_factors))
            maps[case] = {"m3": np.asarray(map_factors), "l3": np.asarray(map_factors),
                          "status": sample.status.reshape(shape), "min_abs_rho": sample.min_abs_rho.reshape(shape)}
    settings = {"rtol": RTOL, "max_nfev": MAX_NFEV, "seed": SEED, "chunk": chunk, "curve_runs": curve_runs,
                "limit_runs": limit_runs, "limit_mismatch": LIMIT_MISMATCH, "noise_runs": noise_runs,
                "noise_rtol": NOISE_RTOL}
    return MonteCarlo(curves, maps, limits, {c: tuple(free_peak[c]) for c in cases}, settings, noise)
