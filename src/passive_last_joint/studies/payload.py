"""Chapter 11, "Your own robot, from a file": the example arm with a payload, read from MJCF and URDF (issue 26).

The paper's 3R arm (1.5, 1.5, 1.0 m; 10, 5, 1 kg rods) with 1 kg at the tip of its passive last link
(:func:`robots.example_arm`), in the horizontal plane.  What is computed here:

- ``K`` three ways: the library's, from the parameters :func:`robots.from_mjcf` reads; the closed form
  ``(I + m d^2) / (m d)`` of the file's stated parts (a rod and a sphere, :data:`PARTS`); and MuJoCo's, measured on
  the file's own model alone (:func:`mujoco_cp`);
- the paper's zero-gravity transfer (section 5.1.1) planned for the payload arm and for the rod arm of the same
  lengths, their regularity (exact min |rho|), their torques, and the passive torque each arm would need along
  the other's plan; a rod arm with the payload's ``K`` (``l_3 = 3 K / 2``) along the payload's plan;
- the closed loop on MuJoCo from the file at 1 kHz from the off-path start of section 5.1.1, with the payload
  arm's own model and with the rod arm's model driving the payload arm (model mismatch: errors are the plant's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import paper
from ..planning import LinkState, plan_transfer
from ..robots import PlanarChain, example_arm, from_mjcf, from_urdf
from ..engines import simulate_tracking_mujoco

__all__ = ["PARTS", "CONTROL_RATE", "PayloadStudy", "closed_form_K", "mujoco_cp", "study"]

#: The last link as the file states it: (mass kg, centre along the link m, barycentral I_zz kg m^2) of each part.
PARTS = ((1.0, 0.5, 1.0 * 1.0**2 / 12), (1.0, 1.0, 0.001))
#: Control rate of the closed loop on MuJoCo (chapter 12: what the zero-gravity transfer needs), Hz.
CONTROL_RATE = 1000.0

_ZG = paper.ZERO_GRAVITY


def closed_form_K(parts=PARTS):
    """``K = (I + m d^2) / (m d)`` of a link made of ``parts`` on its axis: ``I_O / (m d)`` about the joint."""
    md = sum(p[0] * p[1] for p in parts)
    i_o = sum(p[2] + p[0] * p[1] ** 2 for p in parts)
    return i_o / md


def mujoco_cp(arm, seed=0, count=5):
    """``K`` measured by MuJoCo on the file's own model, without the library's reading of it.

    At rest and without gravity, the passive joint needs no torque when ``K ddtheta = s a_x - c a_y`` (11), with
    ``a`` the acceleration of the passive axis and ``theta`` the direction from it to the last link's centre of
    mass.  At random states and random active accelerations, the passive acceleration that zeroes the passive
    row of ``mj_inverse`` (linear in it) is found; ``a`` comes from ``mj_jac`` at the passive joint's anchor,
    ``theta`` from ``xanchor`` and ``xipos`` (in the file's plane, normal to the hinges).  Returns the ``K`` of
    each state.
    """
    import mujoco

    model = arm.source.compile()
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    dofs = list(arm.source.dofs)
    rng = np.random.default_rng(seed)
    last = int(model.dof_bodyid[dofs[-1]])
    out = []
    for _ in range(count):
        data.qpos[:] = model.qpos0 + rng.uniform(-math.pi, math.pi, model.nq) * 0.5
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        n = data.xaxis[model.dof_jntid[dofs[-1]]]
        acc = np.zeros(model.nv)
        acc[dofs[:-1]] = rng.normal(0, 1, len(dofs) - 1)

        def passive(u):
            data.qacc[:] = acc
            data.qacc[dofs[-1]] = u
            mujoco.mj_inverse(model, data)
            return float(data.qfrc_inverse[dofs[-1]])

        f0, f1 = passive(0.0), passive(1.0)
        acc[dofs[-1]] = -f0 / (f1 - f0)
        anchor = data.xanchor[model.dof_jntid[dofs[-1]]].copy()
        jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jp, jr, anchor, last)
        a, w = jp @ acc, float(n @ (jr @ acc))                  # at rest: accelerations are J qacc
        ex = data.xipos[last] - anchor
        ex = ex - (ex @ n) * n
        ex /= np.linalg.norm(ex)
        ey = np.cross(n, ex)
        # in the frame (ex, ey) theta = 0: K ddtheta = -a . ey
        out.append(float(-(a @ ey) / w))
    return np.array(out)


@dataclass(frozen=True)
class PayloadStudy:
    """What chapter 11 shows of the example arm (see the module docstring)."""

    arm: object                 # from the MJCF
    urdf_arm: object            # from the URDF
    rod: object                 # the rod arm of the same lengths (the paper's)
    equal_K_rod: object         # a rod arm whose last link has the payload arm's K
    K_closed: float
    K_mujoco: np.ndarray
    plan: object                # the paper's transfer for the payload arm
    rod_plan: object            # ... for the rod arm
    t: np.ndarray
    tau: np.ndarray             # payload arm along its plan, (10) + (8)
    rod_tau: np.ndarray
    passive: dict               # max |passive torque| along the payload plan's joint motion, per arm
    tracking: object            # closed loop on MuJoCo from the file
    mismatch: object            # the rod arm's model driving the payload arm (file) on MuJoCo

    @property
    def min_rho(self):
        """Exact min |rho| of the payload's and the rod's plan, m/s^2."""
        return float(self.plan.min_abs_rho()[0]), float(self.rod_plan.min_abs_rho()[0])


@lru_cache(maxsize=None)
def study():
    """The payload arm's study (cached per process; two closed loops on MuJoCo of 10 s at 1 kHz)."""
    arm = from_mjcf(example_arm("mjcf"))
    urdf_arm = from_urdf(example_arm("urdf"), passive="wrist")
    rod = PlanarChain("RRR", lengths=paper.LENGTHS, masses=_ZG.masses, g0=0.0)
    equal = PlanarChain("RRR", lengths=(*paper.LENGTHS[:2], 1.5 * arm.K), masses=(3.0, 2.0, 0.5), g0=0.0)
    (sx, sy, sth), (gx, gy, gth) = _ZG.states
    start, goal = LinkState(sx, sy, math.radians(sth)), LinkState(gx, gy, math.radians(gth))
    plan = plan_transfer(start, goal, _ZG.T, K=arm.K, g0=0.0, xi=_ZG.xi)
    rod_plan = plan_transfer(start, goal, _ZG.T, K=rod.K, g0=0.0, xi=_ZG.xi)
    t = np.linspace(0.0, plan.T, 501)
    tau = arm.nominal_torques(plan, t)
    rod_tau = rod.nominal_torques(rod_plan, t)

    # the passive torque each arm would need along the payload plan's joint motion (the three arms share the
    # first two links, so the motion is the same for all): inverse dynamics of each
    q, dq, ddq = arm.joint_trajectory(plan, t)
    passive = {name: float(np.abs(a.inverse_dynamics(q, dq, ddq)[:, -1]).max())
               for name, a in (("payload", arm), ("equal-K rod", equal), ("rod", rod))}
    x0, y0, th0 = paper.TRACKING_START
    q0 = arm.inverse_kinematics(x0, y0, math.radians(th0))
    loop = simulate_tracking_mujoco(arm, plan, q0, xi0=_ZG.xi[0], control_rate=CONTROL_RATE)
    mismatch = simulate_tracking_mujoco(rod, rod_plan, q0, xi0=_ZG.xi[0], plant=arm, control_rate=CONTROL_RATE)
    return PayloadStudy(arm, urdf_arm, rod, equal, closed_form_K(), mujoco_cp(arm), plan, rod_plan, t, tau, rod_tau,
                        passive, loop, mismatch)
