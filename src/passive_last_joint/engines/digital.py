"""MuJoCo as the plant of the sampled closed loop: ``simulate_tracking(..., engine="mujoco")``.

The loop is :mod:`simulation.sampled`'s (the controller read at ``t_k = k / control_rate``,
its torques held); this module gives it MuJoCo's plant, :class:`MujocoPlant`, and registers it
under ``engine="mujoco"`` when :mod:`engines` is imported.  Over each control period MuJoCo
steps the arm with the held torques, ``mj_step(model, data, nstep)`` in one call, each engine
step no longer than ``timestep``.  The plant is built by :func:`engines.mujoco_model` from the
arm it is given, so any arm that function builds runs here; an arm read from a file (its ``source``,
:func:`robots.from_mjcf`) runs on the file's own model (:func:`engines.model.file_model`), its joint coordinates
and torques mapped through ``source`` (the file's actuators when it has them, else ``qfrc_applied``).
"""

from __future__ import annotations

import mujoco

from ..simulation import Status, simulate_tracking
from ..simulation.defaults import MIN_CONTROL_PERIODS, POLES
from ..simulation.tracking import register_engine
from .model import TIMESTEP, engine_warnings, file_model, mujoco_model, substeps, unstable

__all__ = ["MIN_PERIODS", "MujocoPlant", "simulate_tracking_mujoco"]

#: The fewest control periods a plan may last (a lower ``control_rate`` is refused).
MIN_PERIODS = MIN_CONTROL_PERIODS


class MujocoPlant:
    """The arm on MuJoCo, stepped over control periods with the torques held (see :mod:`simulation.sampled`)."""

    def __init__(self, plant, period, timestep=TIMESTEP):
        self.period, self.timestep = period, timestep
        self.nstep, self.dt = substeps(period, timestep)
        self.source = getattr(plant, "source", None)
        self.model = mujoco_model(plant, self.dt) if self.source is None else file_model(plant, self.dt)
        self.data = mujoco.MjData(self.model)
        self.n = plant.n_joints
        self.info = {"engine_timestep": self.dt, "substeps": self.nstep}
        if self.source is not None:
            self.info["model"] = "file"
            dofs = list(self.source.dofs)
            self.dofs = dofs
            self.qadr = [int(self.model.jnt_qposadr[self.model.dof_jntid[d]]) for d in dofs]

    def reset(self, q0, dq0):
        if self.source is None:
            self.data.qpos[:] = q0
            self.data.qvel[:] = dq0
            return
        self.data.qpos[:] = self.model.qpos0
        self.data.qvel[:] = 0.0
        self.data.qpos[self.qadr] = self.source.qpos(q0)
        self.data.qvel[self.dofs] = self.source.rates(dq0)

    def state(self):
        if self.source is None:
            return [*self.data.qpos.tolist(), *self.data.qvel.tolist()]
        return [*self.source.q(self.data.qpos[self.qadr]).tolist(),
                *self.source.rates(self.data.qvel[self.dofs]).tolist()]

    def _apply(self, tau):
        if self.source is None:
            self.data.ctrl[:] = tau
            return
        force = self.source.rates([*tau, 0.0])[:-1]          # the file's generalized forces on the active dofs
        if self.source.actuators is None:
            self.data.qfrc_applied[self.dofs[:-1]] = force
        else:
            for (a, gear), f in zip(self.source.actuators, force):
                self.data.ctrl[a] = f / gear

    def advance(self, tau, h):
        self._apply(tau)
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
