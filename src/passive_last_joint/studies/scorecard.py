"""A robustness scorecard of the tracking controller by RealAIGym's "robustness v2" protocol (issue 24).

One effect at a time, over :data:`LEVELS` levels per axis (:data:`AXES`), on the paper's cases
(:data:`CASES`: zero gravity from the path and from the off-path start of section 5.1.1, the two
inverted transfers, the swing-up), every run on the numba batch
(:func:`simulation.simulate_tracking_batch`):

- ``"model"``: the plant's masses (and with them the thin rods' inertias) times 0.75 ... 1.25;
- ``"velocity noise"``: seeded spline noise on the measured joint rates, sigma 0 ... 0.5 rad/s;
- ``"torque noise"``: seeded Gaussian torque noise held over 10 ms, sigma 0 ... 20 % of the case's
  peak nominal torque (per joint);
- ``"torque response"``: the actuators apply k times the command, k = 0.1 ... 2.0;
- ``"delay"``: the controller reads the state 0 ... 40 ms late;
- ``"torque pulses"``: two seeded pulses of 50 ms, 0 ... 100 % of the peak nominal torque.

The noise axes run :data:`SEEDS` seeded runs per level (a Wilson 95 % interval,
:func:`monte_carlo.wilson`); the others one.  A run succeeds when it does not stop and the final
error of the plant's true CP (:mod:`simulation.truth`) is at most :data:`SUCCESS` (5 cm); the strict
criterion is :data:`STRICT` (1 cm).  An axis scores the mean success over its levels, a case the mean
over its axes.  :func:`mujoco_check` runs a subsample again on MuJoCo at 1 kHz, run by run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..simulation import SensorNoise, TorqueDisturbance, simulate_tracking_batch
from ..util.cache import disk_cached
from ..util.checks import one_of
from .cases import tracking_case
from .monte_carlo import wilson
from .perturbation import perturbed_arm

__all__ = ["CASES", "AXES", "LEVELS", "SEEDS", "SUCCESS", "STRICT", "RTOL", "MAX_NFEV", "MUJOCO_RATE", "peak_torques",
           "Scorecard", "case", "levels", "scorecard", "limits_table", "mujoco_check", "MujocoCheck", "disagreement_rates"]

#: The cases: name -> what it is.
CASES = {"zero-path": "zero gravity, from the path", "zero-off": "zero gravity, from the off-path start",
         "inverted-fast": "inverted transfer, T = 1 s", "inverted-slow": "inverted transfer, T = 5 s",
         "swing-up": "two-phase swing-up"}
#: The axes: name -> (first level, last level, unit, seeded).
AXES = {"model": (0.75, 1.25, "x", False), "velocity noise": (0.0, 0.5, "rad/s", True),
        "torque noise": (0.0, 0.2, "x peak", True), "torque response": (0.1, 2.0, "k", False),
        "delay": (0.0, 0.04, "s", False), "torque pulses": (0.0, 1.0, "x peak", True)}
#: Levels per axis, seeded runs per level of a noise axis.
LEVELS, SEEDS = 21, 10
#: Success: final true-CP error at most this (m) and no stop; the strict criterion.
SUCCESS, STRICT = 0.05, 0.01
#: Tolerance (rtol = atol) and evaluation budget of every run (those of chapter 10's batches).
RTOL, MAX_NFEV = 1e-7, 20_000
#: Noise rates (Hz): the velocity noise's samples, the torque noise's hold; pulses per run and their width (s).
SENSOR_RATE, TORQUE_RATE, PULSES, PULSE_WIDTH = 100.0, 100.0, 2, 0.05
#: Output points per run, base seed, MuJoCo's control rate (Hz).
POINTS, SEED, MUJOCO_RATE = 51, 20241224, 1000.0


def case(name):
    """The :class:`.cases.TrackingCase` ``name`` (one of :data:`CASES`)."""
    return tracking_case(one_of("case", name, tuple(CASES)))


@lru_cache(maxsize=None)
def peak_torques(name):
    """The peak of case ``name``'s nominal torques per active joint (N m): the scale of the torque
    noise and of the pulses."""
    c = case(name)
    t = np.linspace(0.0, c.plan.T, 2001)
    return np.abs(c.arm.nominal_torques(c.plan, t)).max(axis=0)


def levels(axis):
    """The :data:`LEVELS` levels of ``axis``."""
    lo, hi = AXES[one_of("axis", axis, tuple(AXES))][:2]
    return np.round(np.linspace(lo, hi, LEVELS), 12)


def _name_seed(text):
    """A seed part from a name that does not depend on Python's string hashing."""
    return int.from_bytes(text.encode(), "little") % 2**31


def run_plan(name, axis, lv, seeds):
    """The runs of case ``name`` on ``axis`` at the levels ``lv`` (one entry per run, ``seeds`` per level).

    Returns ``(plants, options)``: the batch's plants and its per-run keyword arguments.
    """
    c = case(name)
    T, n = c.plan.T, len(lv) * seeds
    level = np.repeat(lv, seeds)
    seed = np.tile(np.arange(seeds), len(lv))
    plants, opts = [c.arm] * n, {}
    base = [SEED, _name_seed(name), _name_seed(axis)]
    if axis == "model":
        plants = [perturbed_arm(c.arm, (f, f, f, 1.0)) for f in level]
    elif axis == "velocity noise":
        opts["measurement_noise"] = [SensorNoise(0.0, v, SENSOR_RATE, T, [*base, s])
                                     for v, s in zip(level, seed)]
    elif axis == "torque noise":
        opts["torque_disturbance"] = [TorqueDisturbance(T, sigma=v * peak_torques(name), rate=TORQUE_RATE, seed=[*base, s])
                                      for v, s in zip(level, seed)]
    elif axis == "torque response":
        opts["torque_response"] = level
    elif axis == "delay":
        opts["delay"] = level
    else:
        opts["torque_disturbance"] = [TorqueDisturbance(T, rate=1.0 / T, pulses=PULSES, pulse_width=PULSE_WIDTH,
                                                        pulse_magnitude=v * peak_torques(name), seed=[*base, s])
                                      for v, s in zip(level, seed)]
    return plants, opts


def _batch(name, plants, opts):
    c = case(name)
    t = np.linspace(0.0, c.plan.T, POINTS)
    r = simulate_tracking_batch(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, plants=plants, t_eval=t,
                                rtol=RTOL, atol=RTOL, max_nfev=MAX_NFEV, **opts)
    return r.status, np.linalg.norm(r.cp_error[:, -1], axis=-1)


@dataclass(frozen=True)
class Scorecard:
    """The scorecard: per case and axis, per run ``status`` and final true-CP ``error``, ``(LEVELS, seeds)``."""

    cases: tuple
    axes: tuple
    levels: dict                 # axis -> (LEVELS,)
    status: dict                 # "case|axis" -> (LEVELS, seeds) of str
    error: dict                  # "case|axis" -> (LEVELS, seeds) (m)
    seconds: float               # wall time of the batches (s)
    runs: int
    spent: dict                  # "case|axis" -> wall time of its batch (s)

    def success(self, name, axis, threshold=SUCCESS):
        """Per level: ``(successes, runs)``."""
        ok = (self.status[f"{name}|{axis}"] == "completed") & (self.error[f"{name}|{axis}"] <= threshold)
        return ok.sum(axis=1), np.full(ok.shape[0], ok.shape[1])

    def fraction(self, name, axis, threshold=SUCCESS):
        """Per level: the success fraction and its Wilson 95 % interval ``(fraction, lo, hi)``."""
        k, n = self.success(name, axis, threshold)
        lo, hi = wilson(k, n)
        return k / n, lo, hi

    def axis_score(self, name, axis, threshold=SUCCESS):
        """The mean success fraction over the levels of ``axis``."""
        return float(self.fraction(name, axis, threshold)[0].mean())

    def score(self, name, threshold=SUCCESS):
        """The case's overall score: the mean of its axis scores."""
        return float(np.mean([self.axis_score(name, a, threshold) for a in self.axes]))

    def stopped(self):
        """Runs that stopped, by status (over the whole scorecard)."""
        s = np.concatenate([v.ravel() for v in self.status.values()])
        kinds, counts = np.unique(s[s != "completed"], return_counts=True)
        return dict(zip(kinds.tolist(), counts.tolist()))


@disk_cached
def scorecard(cases=tuple(CASES), axes=tuple(AXES), seeds=SEEDS):
    """The :class:`Scorecard` of ``cases`` x ``axes`` (cached on disk): one batch per case and axis."""
    status, error, runs, seconds, spent = {}, {}, 0, 0.0, {}
    for name in cases:
        for axis in axes:
            s = seeds if AXES[axis][3] else 1
            plants, opts = run_plan(name, axis, levels(axis), s)
            t0 = time.perf_counter()
            st, err = _batch(name, plants, opts)
            spent[f"{name}|{axis}"] = time.perf_counter() - t0
            seconds += spent[f"{name}|{axis}"]
            status[f"{name}|{axis}"], error[f"{name}|{axis}"] = st.reshape(LEVELS, s), err.reshape(LEVELS, s)
            runs += st.size
    return Scorecard(tuple(cases), tuple(axes), {a: levels(a) for a in axes}, status, error, seconds, runs, spent)


def limits_table(card, threshold=SUCCESS, need=0.5):
    """Per case: the largest delay and the smallest and largest k whose level has at least ``need`` success
    (``nan`` where no level has)."""
    rows = {}
    for name in card.cases:
        row = {}
        for axis in ("delay", "torque response"):
            lv = card.levels[axis][card.fraction(name, axis, threshold)[0] >= need]
            row[axis] = (float(lv.min()), float(lv.max())) if lv.size else (np.nan, np.nan)
        rows[name] = {"largest delay": row["delay"][1], "smallest k": row["torque response"][0],
                      "largest k": row["torque response"][1]}
    return rows


@dataclass(frozen=True)
class MujocoCheck:
    """The subsample again on MuJoCo: per ``"case|axis"`` the batch's and MuJoCo's success per run."""

    keys: tuple
    batch: dict
    mujoco: dict
    mujoco_error: dict
    batch_error: dict
    runs: int

    def fractions(self, key):
        """``(batch fraction, MuJoCo fraction, Wilson interval of each)`` of ``key``."""
        b, m = self.batch[key], self.mujoco[key]
        n = b.size
        return b.mean(), m.mean(), wilson(b.sum(), n), wilson(m.sum(), n)

    def agrees(self, key, points=0.02):
        """Within ``points`` (a fraction) or each fraction inside the other's interval."""
        fb, fm, (blo, bhi), (mlo, mhi) = self.fractions(key)
        return bool(abs(fb - fm) <= points + 1e-12 or (mlo <= fb <= mhi and blo <= fm <= bhi))


#: The MuJoCo subsample: the short cases, every other level, seeds per level of a noise axis.
CHECK_CASES, CHECK_STRIDE, CHECK_SEEDS = ("inverted-fast", "swing-up"), 2, 3


@disk_cached
def mujoco_check(cases=CHECK_CASES, stride=CHECK_STRIDE, seeds=CHECK_SEEDS, rate=MUJOCO_RATE):
    """The runs of a subsample of the scorecard on the batch and on MuJoCo at ``rate`` (cached on disk)."""
    from ..engines import simulate_tracking_mujoco
    batch, mj, mj_err, b_err, runs = {}, {}, {}, {}, 0
    for name in cases:
        c = case(name)
        for axis in AXES:
            s = seeds if AXES[axis][3] else 1
            lv = levels(axis)[::stride]
            plants, opts = run_plan(name, axis, lv, s)
            st, err = _batch(name, plants, opts)
            ok_m, e_m = [], []
            for k, plant in enumerate(plants):
                one = {key: v[k] for key, v in opts.items()}
                r = simulate_tracking_mujoco(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, plant=plant,
                                             control_rate=rate, max_nfev=MAX_NFEV, **one)
                e = float(np.linalg.norm(r.cp_error[-1]))
                ok_m.append(r.status == "completed" and e <= SUCCESS)
                e_m.append(e if r.status == "completed" else np.inf)
            key = f"{name}|{axis}"
            batch[key] = (st == "completed") & (err <= SUCCESS)
            b_err[key] = np.where(st == "completed", err, np.inf)
            mj[key], mj_err[key] = np.array(ok_m), np.array(e_m)
            runs += len(plants)
    return MujocoCheck(tuple(batch), batch, mj, mj_err, b_err, runs)


@disk_cached
def disagreement_rates(rates=(MUJOCO_RATE, 4 * MUJOCO_RATE)):
    """Why runs of :func:`mujoco_check` are judged differently: each such run again on scipy's sampled loop.

    Returns ``{"case|axis": [(run, batch error, MuJoCo error, {rate: scipy sampled error})]}`` (m; ``inf`` for a
    run that stopped): the same digital controller on another plant integrator, at MuJoCo's rate and faster.
    """
    from ..simulation import simulate_tracking
    m = mujoco_check()
    out = {}
    for key in m.keys:
        runs = np.flatnonzero(m.batch[key] != m.mujoco[key])
        if not runs.size:
            continue
        name, axis = key.split("|")
        c = case(name)
        plants, opts = run_plan(name, axis, levels(axis)[::CHECK_STRIDE], CHECK_SEEDS if AXES[axis][3] else 1)
        rows = []
        for k in runs:
            one = {o: v[k] for o, v in opts.items()}
            errs = {}
            for rate in rates:
                r = simulate_tracking(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, plant=plants[k],
                                      control_rate=rate, rtol=1e-8, atol=1e-8, **one)
                errs[float(rate)] = float(np.linalg.norm(r.cp_error[-1])) if r.status == "completed" else np.inf
            rows.append((int(k), float(m.batch_error[key][k]), float(m.mujoco_error[key][k]), errs))
        out[key] = rows
    return out
