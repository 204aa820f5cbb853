"""MuJoCo as the plant of the sampled closed loop: ``simulate_tracking(..., engine="mujoco")``.

The loop is :mod:`simulation.sampled`'s (the controller read at ``t_k = k / control_rate``,
its torques held); this module gives it MuJoCo's plant, :class:`MujocoPlant`, and registers it
under ``engine="mujoco"`` when :mod:`engines` is imported.  Over each control period MuJoCo
steps the arm with the held torques, ``mj_step(model, data, nstep)`` in one call, each engine
step no longer than ``timestep``.  The plant is built by :func:`engines.mujoco_model` from the
arm it is given, so any arm that function builds runs here.
"""

from __future__ import annotations

import mujoco

from ..simulation import Status, simulate_tracking
from ..simulation.defaults import MIN_CONTROL_PERIODS, POLES
from ..simulation.tracking import register_engine
from .model import TIMESTEP, engine_warnings, mujoco_model, substeps, unstable

__all__ = ["MIN_PERIODS", "MujocoPlant", "simulate_tracking_mujoco"]

#: The fewest control periods a plan may last (a lower ``control_rate`` is refused).
MIN_PERIODS = MIN_CONTROL_PERIODS


class MujocoPlant:
    """The arm on MuJoCo, stepped over control periods with the torques held (see :mod:`simulation.sampled`)."""

    def __init__(self, plant, period, timestep=TIMESTEP):
        self.period, self.timestep = period, timestep
        self.nstep, self.dt = substeps(period, timestep)
        self.model = mujoco_model(plant, self.dt)
        self.data = mujoco.MjData(self.model)
        self.n = self.model.nq
        self.info = {"engine_timestep": self.dt, "substeps": self.nstep}

    def reset(self, q0, dq0):
        self.data.qpos[:] = q0
        self.data.qvel[:] = dq0

    def state(self):
        return [*self.data.qpos.tolist(), *self.data.qvel.tolist()]

    def advance(self, tau, h):
        self.data.ctrl[:] = tau
        with engine_warnings():   # no MUJOCO_LOG.TXT in the working folder
            if h == self.period:
                mujoco.mj_step(self.model, self.data, self.nstep)
            else:                                  # the last, shorter period up to T
                n_last, self.model.opt.timestep = substeps(h, self.timestep)
                mujoco.mj_step(self.model, self.data, n_last)
                self.model.opt.timestep = self.dt
        if unstable(self.data):
            return Status.DIVERGED, "MuJoCo found a NaN, Inf or huge state"
        return None


register_engine("mujoco", MujocoPlant, TIMESTEP)


def simulate_tracking_mujoco(arm, plan, q0, dq0=None, *, xi0, eta0=0.0, poles=POLES, control_rate, timestep=TIMESTEP,
                             **options):
    """``simulate_tracking(..., engine="mujoco", control_rate=...)``: the controller sampled on MuJoCo.

    A thin wrapper kept for its callers; every argument is :func:`simulation.simulate_tracking`'s.
    The result holds the sampling instants and ``T``; ``nfev`` counts the controller evaluations,
    ``extra`` holds ``gains``, ``control_rate``, ``engine_timestep`` and ``substeps``.
    """
    return simulate_tracking(arm, plan, q0, dq0, xi0=xi0, eta0=eta0, poles=poles, engine="mujoco",
                             control_rate=control_rate, timestep=timestep, **options)
