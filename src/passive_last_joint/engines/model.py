"""The MuJoCo model of an :class:`robots.Arm3R`, built from its parameters (no XML file per case).

Three bodies in a chain, one hinge about z each, in the plane z = 0; gravity ``(0, -g0, 0)``.
Each link is the thin uniform rod of the conventions, given explicitly (``<inertial>``, not
derived from geoms): mass ``m_i`` at ``l_i / 2`` on the link's x axis, ``I_zz = I_yy = m_i l_i^2 / 12``.
The rod's inertia about its own axis is zero; MuJoCo wants it > 0, so it gets
``AXIAL * m_i l_i^2 / 12`` (``AXIAL = 1e-9``); with every hinge about z it never enters the
motion.  No damping, armature or friction, contacts disabled, no geoms; one motor
(``gear = 1``, no control range) on each active joint and none on the passive joint.

Integrator and step.  The explicit fourth-order Runge-Kutta (``RK4``) is MuJoCo's most accurate
integrator for a smooth, contact-free system; the default step :data:`TIMESTEP` is the coarsest
whose closed-loop CP path agrees with a 10x finer step to :data:`STEP_TOLERANCE` on every case of
the chapter (:func:`engines.step_convergence`, asserted in ``tests/engines``).
"""

from __future__ import annotations

import contextlib
import math

import mujoco

from ..robots import Arm3R
from ..util.checks import finite

__all__ = ["AXIAL", "TIMESTEP", "STEP_TOLERANCE", "mjcf", "mujoco_model", "check_arm3r", "substeps", "unstable",
           "engine_warnings"]

#: Inertia of a rod about its own axis, as a fraction of ``m l^2 / 12`` (MuJoCo needs > 0).
AXIAL = 1e-9
#: Default engine step (s), with the RK4 integrator: chosen by :func:`engines.step_convergence`.
TIMESTEP = 1e-3
#: Agreement of the CP path with a 10x finer step that :data:`TIMESTEP` must reach (m).
STEP_TOLERANCE = 1e-6


def check_arm3r(arm, name="arm"):
    """``arm`` if it is an :class:`robots.Arm3R`, else a one-line ValueError."""
    if not isinstance(arm, Arm3R):
        raise ValueError(f"{name} must be an Arm3R for the MuJoCo engine (PlanarChain and other "
                         f"PassiveLastJointArm models are not supported yet), got {type(arm).__name__}")
    return arm


def mjcf(arm, timestep=TIMESTEP):
    """The MJCF text of ``arm`` (an :class:`robots.Arm3R`) with the RK4 integrator at ``timestep``."""
    check_arm3r(arm)
    timestep = float(finite("timestep", timestep))
    if timestep <= 0:
        raise ValueError(f"timestep must be > 0, got {timestep!r}")
    bodies, close = [], []
    offset = 0.0
    for i, (l, m) in enumerate(zip(arm.lengths, arm.masses), start=1):
        inertia = m * l * l / 12
        bodies.append(
            f'<body name="link{i}" pos="{offset!r} 0 0">'
            f'<joint name="q{i}" type="hinge" axis="0 0 1" damping="0" armature="0" frictionloss="0" '
            f'stiffness="0" limited="false"/>'
            f'<inertial pos="{l / 2!r} 0 0" mass="{m!r}" diaginertia="{AXIAL * inertia!r} {inertia!r} {inertia!r}"/>')
        close.append("</body>")
        offset = l
    return (
        '<mujoco model="arm3r_passive_last_joint">'
        '<compiler angle="radian" inertiafromgeom="false" autolimits="false"/>'
        f'<option timestep="{timestep!r}" integrator="RK4" gravity="0 {-arm.g0!r} 0">'
        '<flag contact="disable" constraint="disable"/></option>'
        '<worldbody>' + "".join(bodies) + "".join(close) + '</worldbody>'
        '<actuator><motor name="tau1" joint="q1" gear="1" ctrllimited="false"/>'
        '<motor name="tau2" joint="q2" gear="1" ctrllimited="false"/></actuator>'
        '</mujoco>')


def mujoco_model(arm, timestep=TIMESTEP):
    """``mujoco.MjModel`` of an :class:`robots.Arm3R` (see the module docstring).

    Parameters
    ----------
    arm : Arm3R
    timestep : float
        Engine step (s); the integrator is RK4.

    Returns
    -------
    mujoco.MjModel
        ``qpos = (q1, q2, q3)`` relative angles as in the library; ``ctrl = (tau1, tau2)``.
    """
    return mujoco.MjModel.from_xml_string(mjcf(arm, timestep))


def substeps(duration, timestep):
    """Engine steps for ``duration``: ``n = ceil(duration / timestep)`` (at least 1), each ``duration / n``."""
    n = max(1, math.ceil(duration / timestep * (1 - 1e-12)))
    return n, duration / n


#: MuJoCo's warnings that mean the state blew up (it then resets the state to the model's default).
UNSTABLE = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)


def unstable(data):
    """True when MuJoCo has flagged a NaN, Inf or huge value in ``data`` (a diverged motion)."""
    return any(data.warning[int(w)].number > 0 for w in UNSTABLE)


@contextlib.contextmanager
def engine_warnings():
    """Collect MuJoCo's warning texts in a list instead of its default ``MUJOCO_LOG.TXT`` in the working folder.

    The simulations read the warnings from ``data.warning`` (:func:`unstable`); the texts are kept only
    so that nothing is written to disk.
    """
    texts = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(texts.append)
    try:
        yield texts
    finally:
        mujoco.set_mju_user_warning(previous)
