"""The MuJoCo model of a planar arm (:class:`robots.Arm3R` or any :class:`robots.PlanarChain`), built from its
own description (no XML file per case).

One body per joint, nested from the base, in the plane z = 0; gravity ``(0, -g0, 0)``.  A revolute joint
``R`` is a hinge about z at its body's origin, which lies ``l_{i-1}`` along the previous revolute link (at the
previous slider's end after a prismatic joint); a prismatic joint ``P`` is a slide along
``(cos alpha_i, sin alpha_i, 0)`` of the previous frame, which it does not rotate.  Each link is the thin
uniform rod of the conventions (ARCHITECTURE.md, :mod:`derivation.chain`), given explicitly (``<inertial>``,
not derived from geoms): a revolute link's mass ``m_i`` at ``l_i / 2`` on its x axis, a carriage's at the
slider's end, with its rod along ``alpha_i``; ``I = m_i l_i^2 / 12`` about the two axes across the rod.

Inertia and MuJoCo's floor.  MuJoCo refuses a moving body whose mass or any principal inertia is below
``mjMINVAL`` (1e-15).  With every hinge about z and every slide in the plane, only a body's ``I_zz`` enters the
motion, and only when a revolute joint at or before it turns it; the other components never do.  They get the
rod's values (about its own axis ``AXIAL * I``, ``AXIAL = 1e-9``, since a thin rod has none), each replaced by
``I`` where it is below ``mjMINVAL`` (by :data:`SPARE_INERTIA`, ``1e3 mjMINVAL``, on all three axes of a body
that no revolute joint turns and whose ``I`` is below it too, such as a gantry's carriage of length 0).  So
links of 1 cm and 10 g, whose axial ``8e-17 kg m^2`` MuJoCo would refuse, build, with exactly the rods'
dynamics (``tests/engines``), and every arm MuJoCo accepted before gets the same model text.  A mass, or an
``I_zz`` that enters, below ``mjMINVAL`` cannot be represented: :func:`mjcf` refuses it in one line naming the
link and the limit.  MuJoCo also treats an inertial frame within 1e-6 m of its body's, with the same axes, as the
body's own (``body_sameframe``): a rod shorter than 2 um would get its centre of mass on the joint axis.  Where
``l / 2`` is below :data:`SAMEFRAME_MARGIN` (1e-5 m) the inertial frame is turned by pi about the rod's axis
(``quat="0 1 0 0"``), which leaves the diagonal inertia as it is and MuJoCo's offset exact.  Torques, forces,
positions, rates and accelerations above ``mjMAXVAL`` (1e10) are beyond the engine: it zeroes such a control
and resets such a state (:func:`unstable`).

General links (a :class:`robots.PlanarChain` with ``centres`` or ``inertias``, issue 26): the centre of mass at
``(a_i, b_i)`` of the link's frame (a carriage's turned by ``alpha_i``), ``I_zz = I_i``, and ``I_i`` (or
:data:`SPARE_INERTIA` where it is below ``mjMINVAL``) on the two axes that do not enter; an inertial frame within
:data:`SAMEFRAME_MARGIN` of the body's is turned by pi about an axis in the plane, as the rods'.  A rod chain gets
the text it got before.

No damping, armature or friction, contacts disabled, no geoms; one motor (``gear = 1``, no control range) on
each active joint (a torque on a hinge, a force on a slide) and none on the passive joint.

Integrator and step.  The explicit fourth-order Runge-Kutta (``RK4``) is MuJoCo's most accurate
integrator for a smooth, contact-free system; the default step :data:`TIMESTEP` is the coarsest
whose closed-loop CP path agrees with a 10x finer step to :data:`STEP_TOLERANCE` on every case of
the chapter (:func:`engines.step_convergence`, asserted in ``tests/engines``).  A run checks its step count
against :data:`util.checks.MAX_STEPS` with :func:`util.checks.steps_for` before it builds the model.
"""

from __future__ import annotations

import math

import mujoco

from ..robots import Arm3R, PlanarChain
from ..util.checks import positive_number, steps_for
from ..util.mujoco_log import engine_warnings

__all__ = ["AXIAL", "SAMEFRAME_MARGIN", "SPARE_INERTIA", "TIMESTEP", "STEP_TOLERANCE", "mjcf", "mujoco_model",
           "check_arm3r", "check_mujoco_arm", "file_model", "links", "substeps", "unstable", "engine_warnings"]

#: Inertia of a rod about its own axis, as a fraction of ``m l^2 / 12`` (MuJoCo needs > 0).
AXIAL = 1e-9
#: The least value given to a principal inertia that does not enter the planar motion (kg m^2): ``1e3 mjMINVAL``.
SPARE_INERTIA = 1e3 * mujoco.mjMINVAL
#: MuJoCo takes a body's inertial frame for its own when the offset is below 1e-6 m and the axes agree
#: (``body_sameframe``): a centre of mass closer than this (m) gets its frame turned by pi about the rod.
SAMEFRAME_MARGIN = 1e-5
#: Default engine step (s), with the RK4 integrator: chosen by :func:`engines.step_convergence`.
TIMESTEP = 1e-3
#: Agreement of the CP path with a 10x finer step that :data:`TIMESTEP` must reach (m).
STEP_TOLERANCE = 1e-6


def check_arm3r(arm, name="arm"):
    """``arm`` if it is an :class:`robots.Arm3R`, else a one-line ValueError (the digital closed loop's check)."""
    if not isinstance(arm, Arm3R):
        raise ValueError(f"{name} must be an Arm3R for the MuJoCo closed loop (PlanarChain and other "
                         f"PassiveLastJointArm models are not supported yet), got {type(arm).__name__}")
    return arm


def check_mujoco_arm(arm, name="arm"):
    """``arm`` if MuJoCo can build it (an :class:`robots.Arm3R` or a :class:`robots.PlanarChain`), else one line."""
    if not isinstance(arm, (Arm3R, PlanarChain)):
        raise ValueError(f"{name} must be an Arm3R or a PlanarChain for the MuJoCo engine (its model is built "
                         f"from the links' description), got {type(arm).__name__}")
    return arm


def links(arm):
    """``(types, lengths, masses, directions)`` of an :class:`robots.Arm3R` (``"RRR"``) or a
    :class:`robots.PlanarChain`."""
    check_mujoco_arm(arm)
    if isinstance(arm, Arm3R):
        return "RRR", arm.lengths, arm.masses, (0.0, 0.0, 0.0)
    return arm.types, arm.lengths, arm.masses, arm.directions


def _inertias(i, l, m, turned, izz=None):
    """The ``diaginertia`` of link ``i`` (see the module docstring), or a one-line ValueError.

    ``izz``: a general link's barycentral inertia about z (``None``: the rod's ``m l^2 / 12``)."""
    inertia = m * l * l / 12 if izz is None else izz
    if m < mujoco.mjMINVAL:
        raise ValueError(f"masses: link {i} has {m!r} kg, below MuJoCo's smallest moving mass mjMINVAL = "
                         f"{mujoco.mjMINVAL:g} kg")
    what = "m l^2 / 12" if izz is None else "I (given)"
    if not math.isfinite(inertia):
        raise ValueError(f"link {i}: its inertia {what} overflows ({m!r} kg, {l!r} m)")
    if turned and inertia < mujoco.mjMINVAL:
        raise ValueError(f"link {i}: its inertia about the joint axis, {what} = {inertia:.3g} kg m^2 "
                         f"({m!r} kg, {l!r} m), is below MuJoCo's smallest mjMINVAL = {mujoco.mjMINVAL:g} kg m^2")
    # a component that does not enter the motion: the rod's, unless MuJoCo would refuse it; then I (or, when I
    # itself is too small and does not enter either, SPARE_INERTIA on all three): the triangle inequality holds
    stand_in = inertia if inertia >= mujoco.mjMINVAL else SPARE_INERTIA

    def spare(v):
        return v if v >= mujoco.mjMINVAL else stand_in

    if izz is not None:
        return spare(inertia), spare(inertia), inertia if turned else spare(inertia)
    return spare(AXIAL * inertia), spare(inertia), inertia if turned else spare(inertia)


def _general_inertial(kind, alpha, centre, m, diag):
    """The ``<inertial>`` of a general link: its centre in the body frame (a carriage's turned by ``alpha``)."""
    a, b = centre
    if kind == "P":
        a, b = a * math.cos(alpha) - b * math.sin(alpha), a * math.sin(alpha) + b * math.cos(alpha)
    else:
        alpha = 0.0
    # MuJoCo takes a frame within 1e-6 m of the body's, with the same axes, for the body's own: such a frame gets
    # turned by pi about an axis in the plane (z -> -z keeps I_zz); otherwise it keeps the link's axes
    if 0.0 < math.hypot(a, b) < SAMEFRAME_MARGIN:
        quat = f"0 {math.cos(alpha / 2)!r} {math.sin(alpha / 2)!r} 0"
    else:
        quat = f"{math.cos(alpha / 2)!r} 0 0 {math.sin(alpha / 2)!r}"
    return (f'<inertial pos="{a!r} {b!r} 0" quat="{quat}" mass="{m!r}" '
            f'diaginertia="{diag[0]!r} {diag[1]!r} {diag[2]!r}"/>')


def mjcf(arm, timestep=TIMESTEP):
    """The MJCF text of ``arm`` (an :class:`robots.Arm3R` or a :class:`robots.PlanarChain`), RK4 at ``timestep``.

    Raises
    ------
    ValueError
        One line: another kind of arm, a ``timestep`` that is not a finite number > 0, or a link MuJoCo
        cannot represent (see the module docstring).
    """
    types, lengths, masses, directions = links(arm)
    timestep = positive_number("timestep", timestep, "s")
    bodies, close = [], []
    offset, turned = 0.0, False
    general = isinstance(arm, PlanarChain) and arm.general
    for i, (kind, l, m, alpha) in enumerate(zip(types, lengths, masses, directions), start=1):
        turned = turned or kind == "R"
        ixx, iyy, izz = _inertias(i, l, m, turned, arm.inertias[i - 1] if general else None)
        common = 'damping="0" armature="0" frictionloss="0" stiffness="0" limited="false"'
        if general:
            joint = (f'<joint name="q{i}" type="hinge" axis="0 0 1" {common}/>' if kind == "R" else
                     f'<joint name="q{i}" type="slide" axis="{math.cos(alpha)!r} {math.sin(alpha)!r} 0" {common}/>')
            inertial = _general_inertial(kind, alpha, arm.centres[i - 1], m, (ixx, iyy, izz))
        elif kind == "R":
            joint = f'<joint name="q{i}" type="hinge" axis="0 0 1" {common}/>'
            turn = ' quat="0 1 0 0"' if l / 2 < SAMEFRAME_MARGIN else ""
            inertial = f'<inertial pos="{l / 2!r} 0 0"{turn} mass="{m!r}" diaginertia="{ixx!r} {iyy!r} {izz!r}"/>'
        else:
            joint = f'<joint name="q{i}" type="slide" axis="{math.cos(alpha)!r} {math.sin(alpha)!r} 0" {common}/>'
            inertial = (f'<inertial pos="0 0 0" axisangle="0 0 1 {alpha!r}" mass="{m!r}" '
                        f'diaginertia="{ixx!r} {iyy!r} {izz!r}"/>')
        bodies.append(f'<body name="link{i}" pos="{offset!r} 0 0">{joint}{inertial}')
        close.append("</body>")
        offset = l if kind == "R" else 0.0
    motors = "".join(f'<motor name="tau{i}" joint="q{i}" gear="1" ctrllimited="false"/>'
                     for i in range(1, len(types)))
    name = "arm3r" if isinstance(arm, Arm3R) else types.lower()
    return (
        f'<mujoco model="{name}_passive_last_joint">'
        '<compiler angle="radian" inertiafromgeom="false" autolimits="false"/>'
        f'<option timestep="{timestep!r}" integrator="RK4" gravity="0 {-arm.g0!r} 0">'
        '<flag contact="disable" constraint="disable"/></option>'
        '<worldbody>' + "".join(bodies) + "".join(close) + '</worldbody>'
        f'<actuator>{motors}</actuator>'
        '</mujoco>')


def mujoco_model(arm, timestep=TIMESTEP):
    """``mujoco.MjModel`` of an :class:`robots.Arm3R` or a :class:`robots.PlanarChain` (see the module docstring).

    Parameters
    ----------
    arm : Arm3R or PlanarChain
    timestep : float
        Engine step (s); the integrator is RK4.

    Returns
    -------
    mujoco.MjModel
        ``qpos = q`` (relative angles and slider positions as in the library); ``ctrl`` the ``n - 1``
        active torques or forces.

    Raises
    ------
    ValueError
        One line, as :func:`mjcf`; a compile error of MuJoCo (none is known for the arms :func:`mjcf`
        accepts) comes on one line too, and so does a warning of its compiler (met only by arms whose links
        differ by ~1e30 in size or mass, whose inertia matrix is singular to double precision: MuJoCo would
        replace its pivots).
    """
    text = mjcf(arm, timestep)
    with engine_warnings() as warnings:          # no MUJOCO_LOG.TXT in the working folder
        try:
            model = mujoco.MjModel.from_xml_string(text)
        except ValueError as err:
            raise ValueError(f"arm: MuJoCo cannot build its model: {' '.join(str(err).split())}") from None
    if warnings:     # e.g. its factorization of M at q = 0 met a pivot below mjMINVAL, which it then replaces
        raise ValueError(f"arm: MuJoCo's model is singular to double precision (links of sizes or masses many "
                         f"orders apart?): {' '.join(warnings[0].split())[:160]}")
    return model


def file_model(arm, timestep=TIMESTEP):
    """The ``mujoco.MjModel`` of the file a :class:`robots.PlanarChain` was read from (:func:`robots.from_mjcf`).

    The user's own model, compiled again, with the engine settings of :func:`mujoco_model`: RK4 at ``timestep``
    and contacts disabled (a planar chain's links pass over one another); joint coordinates map through
    ``arm.source`` (:class:`robots.files.ModelFile`).
    """
    timestep = positive_number("timestep", timestep, "s")
    model = arm.source.compile()
    model.opt.timestep = timestep
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    return model


def substeps(duration, timestep):
    """Engine steps for ``duration``: ``n = ceil(duration / timestep)`` (at least 1), each ``duration / n``.

    ``timestep`` is checked by :func:`util.checks.steps_for`: a number > 0 (not a bool or a string) with at most
    :data:`util.checks.MAX_STEPS` steps over ``duration``, else a one-line ValueError naming it.
    """
    _, n = steps_for("timestep", timestep, duration)
    return n, duration / n


#: MuJoCo's warnings that mean the state blew up (it then resets the state to the model's default).
UNSTABLE = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)


def unstable(data):
    """True when MuJoCo has flagged a NaN, Inf or huge value in ``data`` (a diverged motion)."""
    return any(data.warning[int(w)].number > 0 for w in UNSTABLE)
