"""The paper's cases on MuJoCo (chapter 12): open and closed loop next to the project's simulations, the
engine's dynamics at random states, the orders of the differences, and the sample-rate study.

Cases are named ``"zero"`` (the zero-gravity transfer of section 5.1.1 from its start), ``"tracking"``
(the same plan from the off-path start (0.5, 0.9, 15 deg), Figs. 7-8), ``"fast"``, ``"slow"`` (the
inverted transfers, T = 1 s and 5 s) and ``"swing"`` (the two-phase swing-up); plans and arms come
from :mod:`paper`.  The expensive results are kept on disk (:func:`util.disk_cached`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import paper
from ..engines import (TIMESTEP, convergence_order, mujoco_model, simulate_open_loop_mujoco,
                       simulate_tracking_mujoco, step_convergence)
from ..robots import Arm3R
from ..simulation import simulate_open_loop, simulate_tracking
from ..util.cache import disk_cached
from ..util.checks import one_of
from .cases import tracking_case

__all__ = ["CASES", "RATES", "REFERENCE_RATE", "TIMESTEP", "case", "comparison", "rate_study", "lowest_rate",
           "dynamics_agreement", "open_loop_orders", "closed_loop_orders", "step_check", "hold_scales"]

CASES = {"zero": "zero-gravity transfer", "tracking": "tracking from (0.5, 0.9, 15°)",
         "fast": "inverted transfer, T = 1 s", "slow": "inverted transfer, T = 5 s", "swing": "two-phase swing-up"}
#: Control rates of the sample-rate study (Hz), from 1 kHz down to 50 Hz.
RATES = (1000.0, 700.0, 500.0, 350.0, 250.0, 175.0, 125.0, 100.0, 70.0, 50.0)
#: The control rate of the side-by-side comparison (Hz).
REFERENCE_RATE = 1000.0
#: Tolerances of the project's simulations in the comparisons (rtol = atol).
RTOL = 1e-11


#: This study's case names -> the shared cases of :mod:`.cases`.
_SHARED = {"zero": "zero-path", "tracking": "zero-off", "fast": "inverted-fast", "slow": "inverted-slow",
           "swing": "swing-up"}


def case(name):
    """The :class:`.cases.TrackingCase` of ``name`` (one of :data:`CASES`)."""
    return tracking_case(_SHARED[one_of("case", name, tuple(CASES))])


@dataclass(frozen=True)
class Comparison:
    """One case on both engines: ``open_mj``, ``open_ref`` (open loop), ``closed_mj`` (at
    :data:`REFERENCE_RATE`), ``closed_ref`` (continuous ``simulate_tracking``), each pair at the same times."""

    open_mj: object
    open_ref: object
    closed_mj: object
    closed_ref: object

    @staticmethod
    def _gap(a, b, field):
        n = min(len(a.t), len(b.t))
        return float(np.linalg.norm(getattr(a, field)[:n] - getattr(b, field)[:n], axis=1).max())

    @property
    def open_cp_gap(self):
        """Largest distance between the two open-loop CP paths (m)."""
        return self._gap(self.open_mj, self.open_ref, "cp")

    @property
    def closed_cp_gap(self):
        """Largest distance between the digital and the continuous closed-loop CP paths (m)."""
        return self._gap(self.closed_mj, self.closed_ref, "cp")

    @property
    def closed_tau_gap(self):
        """Largest difference of the closed-loop torques (N m)."""
        return self._gap(self.closed_mj, self.closed_ref, "tau")

    @property
    def final_cp_error(self):
        """``|cp_error|`` at T of the digital closed loop on MuJoCo (m)."""
        return float(np.linalg.norm(self.closed_mj.cp_error[-1]))


@disk_cached
def comparison(name):
    """:class:`Comparison` of case ``name``: MuJoCo against the project's simulations (cached on disk)."""
    c = case(name)
    open_mj = simulate_open_loop_mujoco(c.arm, c.plan, c.q0, c.dq0)
    open_ref = simulate_open_loop(c.arm, c.plan, c.q0, c.dq0, t_eval=open_mj.t, rtol=RTOL, atol=RTOL)
    closed_mj = simulate_tracking_mujoco(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0,
                                         control_rate=REFERENCE_RATE)
    closed_ref = simulate_tracking(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, t_eval=closed_mj.t,
                                   rtol=RTOL, atol=RTOL)
    return Comparison(open_mj, open_ref, closed_mj, closed_ref)


@dataclass(frozen=True)
class RateRun:
    """One closed-loop run of the sample-rate study (numbers only)."""

    case: str
    rate: float
    status: str
    t_stop: float
    final_cp_error: float
    max_cp_error: float
    min_abs_rho: float
    message: str


@disk_cached
def rate_study(rates=RATES):
    """Every case at every control rate on MuJoCo: a tuple of :class:`RateRun` (cached on disk).

    ``final_cp_error`` is at the end of the run (``inf`` when it stopped early); ``min_abs_rho``
    is the least ``|rho|`` at the samples of the actual motion.
    """
    out = []
    for name in CASES:
        c = case(name)
        for rate in rates:
            r = simulate_tracking_mujoco(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, control_rate=rate)
            err = np.linalg.norm(r.cp_error, axis=1)
            out.append(RateRun(name, float(rate), r.status, r.t_stop, float(err[-1]) if r.ok else float("inf"),
                               float(err.max()), float(np.abs(r.rho).min()), r.message))
    return tuple(out)


def lowest_rate(name, tolerance=None, rates=RATES):
    """The lowest rate of the study from which on (all higher rates too) case ``name`` completes,
    and, with ``tolerance`` (m), also ends with ``|cp_error| <= tolerance``; ``None`` if not even 1 kHz does."""
    runs = sorted((r for r in rate_study(rates) if r.case == name), key=lambda r: -r.rate)
    best = None
    for r in runs:
        if r.status != "completed" or (tolerance is not None and r.final_cp_error > tolerance):
            break
        best = r.rate
    return best


@disk_cached
def dynamics_agreement(n=50, seed=12):
    """Largest relative differences of MuJoCo's ``mj_inverse`` and ``mj_forward`` from
    :meth:`Arm3R.inverse_dynamics` and :meth:`Arm3R.forward_dynamics` at ``n`` random states.

    Returns ``{"inverse, g0 = 0": ..., "inverse, g0 = 9.81": ..., "forward, g0 = 0": ..., "forward, g0 = 9.81": ...}``.
    """
    import mujoco

    rng = np.random.default_rng(seed)
    out = {}
    for g0 in (0.0, paper.G):
        arm = Arm3R(lengths=paper.LENGTHS, masses=(10.0, 5.0, 1.0), g0=g0)
        m = mujoco_model(arm)
        d = mujoco.MjData(m)
        q, dq, ddq = rng.uniform(-np.pi, np.pi, (n, 3)), rng.normal(0, 2, (n, 3)), rng.normal(0, 5, (n, 3))
        tau = rng.normal(0, 50, (n, 2))
        inv, fwd = arm.inverse_dynamics(q, dq, ddq), arm.forward_dynamics(q, dq, tau)
        e_inv = e_fwd = 0.0
        for k in range(n):
            d.qpos[:], d.qvel[:], d.qacc[:] = q[k], dq[k], ddq[k]
            mujoco.mj_inverse(m, d)
            e_inv = max(e_inv, np.linalg.norm(d.qfrc_inverse - inv[k]) / np.linalg.norm(inv[k]))
            d.ctrl[:] = tau[k]
            mujoco.mj_forward(m, d)
            e_fwd = max(e_fwd, np.linalg.norm(d.qacc - fwd[k]) / np.linalg.norm(fwd[k]))
        out[f"inverse, g0 = {g0:g}"] = float(e_inv)
        out[f"forward, g0 = {g0:g}"] = float(e_fwd)
    return out


@disk_cached
def open_loop_orders(names=("zero", "fast", "swing"), steps=(4e-3, 2e-3, 1e-3)):
    """Open-loop CP-path difference MuJoCo - ``simulate_open_loop`` per engine step, and its fitted order.

    Returns ``{name: (steps, differences, order)}`` (the slow transfer is left out: its open loop is
    unstable, chapter 6, and amplifies any difference).
    """
    out = {}
    for name in names:
        c = case(name)
        diffs = []
        for h in steps:
            mj = simulate_open_loop_mujoco(c.arm, c.plan, c.q0, c.dq0, timestep=h)
            ref = simulate_open_loop(c.arm, c.plan, c.q0, c.dq0, t_eval=mj.t, rtol=1e-12, atol=1e-12)
            diffs.append(float(np.linalg.norm(mj.cp - ref.cp, axis=1).max()))
        out[name] = (tuple(steps), tuple(diffs), convergence_order(steps, diffs))
    return out


@disk_cached
def closed_loop_orders(names=("fast", "slow", "swing"), rates=(250.0, 500.0, 1000.0, 2000.0)):
    """Gap between the digital loop on MuJoCo and the continuous ``simulate_tracking`` per control rate.

    Returns ``{name: (rates, gaps, order)}``, the order in the period ``1 / rate`` (the zero-gravity
    transfer is left out: it is singular at 250 Hz and not yet in the asymptotic range at 500 Hz).
    """
    out = {}
    for name in names:
        c = case(name)
        gaps = []
        for rate in rates:
            mj = simulate_tracking_mujoco(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, control_rate=rate)
            ref = simulate_tracking(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, t_eval=mj.t, rtol=RTOL,
                                    atol=RTOL)
            gaps.append(float(np.linalg.norm(mj.cp - ref.cp, axis=1).max()) if mj.ok else float("inf"))
        order = convergence_order(1 / np.asarray(rates), gaps) if np.all(np.isfinite(gaps)) else float("nan")
        out[name] = (tuple(rates), tuple(gaps), order)
    return out


@disk_cached
def step_check(rate=50.0, timesteps=(2 * TIMESTEP, TIMESTEP)):
    """The engine step against a 10x finer one at the lowest rate of the study, per case that completes.

    Returns ``{name: ((dt, difference, status), ...)}`` (:func:`engines.step_convergence`).
    """
    out = {}
    for name in CASES:
        c = case(name)
        out[name] = step_convergence(c.arm, c.plan, c.q0, c.dq0, xi0=c.xi0, eta0=c.eta0, control_rate=rate,
                                     timesteps=timesteps)
    return out


@lru_cache(maxsize=None)
def hold_scales(name, n=4001):
    """What sets the rate a case needs, from its plan: ``min |rho|``, ``max |dtheta|`` and the largest
    rate of change of the nominal torques ``max |dtau/dt|`` (N m/s) on ``n`` times."""
    c = case(name)
    t = np.linspace(0.0, c.plan.T, n)
    s = c.plan.sample(t)
    tau = c.arm.nominal_torques(c.plan, t)
    rate = np.abs(np.diff(tau, axis=0) / np.diff(t)[:, None]).max()
    return {"min_abs_rho": float(c.plan.min_abs_rho()[0]), "max_dtheta": float(np.abs(s.dtheta).max()),
            "max_dtau": float(rate), "max_tau": float(np.abs(tau).max())}
