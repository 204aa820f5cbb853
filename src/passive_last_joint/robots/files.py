"""Arms read from MJCF and URDF files (issue 26): :func:`from_mjcf`, :func:`from_urdf`.

MuJoCo's own parser compiles the file (``mujoco.MjModel.from_xml_string`` / ``from_xml_path``, which reads
URDF too); the chain's kinematics and inertial parameters are read from the compiled model at its reference
configuration ``qpos0`` and returned as a general :class:`robots.PlanarChain` (``centres``, ``inertias``) whose
:attr:`PlanarChain.source` is a :class:`ModelFile`: the file's text, and the map between the file's joint
coordinates and the library's.

What is read, and how (all in the world frame at ``qpos0``):

- the plane: its normal ``n`` is the first hinge's axis; every hinge must be parallel to it and every slide
  perpendicular to it;
- gravity: its component in the plane gives ``g0`` and the library's ``-y``; a component along ``n`` does no
  work on a planar motion and is dropped (reported in :attr:`ModelFile.notes`); without gravity in the plane,
  the library's ``x`` points from joint 1 to joint 2;
- the links: a link is the body of a joint and every body welded to it (no joint of its own); its mass,
  centre of mass and barycentral inertia about ``n`` are summed over those bodies (parallel-axis theorem);
- the frames: a revolute link ``i < n`` points from its joint to the next one (length ``l_i``); the last link
  points at its centre of mass (so ``theta`` is the paper's, and ``beta = 0``); its length, for drawing only,
  reaches its farthest site (else the farthest geom's centre, else its centre of mass);
- the joints: ``q = s (qpos - qpos0) + q_ref``, with ``s = +-1`` the hinge's sense about ``n`` (``+1`` for a
  slide, whose direction is its axis) and ``q_ref`` the library's value at ``qpos0``.  A prismatic joint must
  carry the next joint on its axis (the library's convention): an offset along the axis goes into ``q_ref``.

Refused, each in one line that names the joint or body: a joint that is neither a hinge nor a slide, a body
with more than one joint, a tree that is not one serial chain, axes that are not parallel, a passive joint
that is not exactly one, the last, revolute, fewer than two active joints before it, an actuator that is not a
plain motor on one joint (gain only, no bias, no dynamics, no control range), and whatever the library's model
does not hold: damping, armature, friction loss, springs, joint limits, equality constraints (closed chains),
tendons.  Last, the chain's mass matrix and bias forces are compared with MuJoCo's on the file's model at a few
states (1e-8 relative): a file whose dynamics the chain does not reproduce is refused, never run silently.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..util.mujoco_log import engine_warnings
from .chain import PlanarChain

__all__ = ["ModelFile", "example_arm", "from_mjcf", "from_urdf"]

#: The example arm's files (package data, so that an installed wheel has them): ``arms/payload_arm.xml``, ``.urdf``.
ARMS = os.path.join(os.path.dirname(__file__), "arms")

#: Axes within this angle (rad) of parallel (or perpendicular) count as such.
AXIS_TOL = 1e-9
#: Relative agreement of the chain's M(q) and c + g with MuJoCo's on the file's model.
CHECK_TOL = 1e-8


@dataclass(frozen=True)
class ModelFile:
    """The file an arm was read from, and the map between its joint coordinates and the library's.

    Attributes
    ----------
    xml : str
        The file's text (MJCF or URDF); ``path`` its folder's file when it was read from disk (assets).
    path : str or None
    joints : tuple of str
        The chain's joints from the base, as named in the file.
    dofs : tuple of int
        Their ``qpos`` (= ``qvel``) addresses in the compiled model.
    signs, qpos0, q_ref : tuple of float
        ``q = sign (qpos - qpos0) + q_ref``.
    actuators : tuple of (int, float) or None
        Per active joint the actuator index and its gear; ``None``: the file has no actuators (the
        generalized forces are applied directly, ``qfrc_applied``).
    notes : tuple of str
        What was read that the model does not use (e.g. gravity along the joint axes).
    """

    xml: str
    path: object
    joints: tuple
    dofs: tuple
    signs: tuple
    qpos0: tuple
    q_ref: tuple
    actuators: object
    notes: tuple = ()

    def compile(self):
        """The file's ``mujoco.MjModel``, compiled again."""
        return _compile(self.xml, self.path)

    def qpos(self, q):
        """The file's ``qpos`` entries of the chain's joints at library joints ``q``."""
        s, q0, r = (np.asarray(v) for v in (self.signs, self.qpos0, self.q_ref))
        return q0 + s * (np.asarray(q, dtype=float) - r)

    def q(self, qpos):
        """Library joints from the file's ``qpos`` entries of the chain's joints."""
        s, q0, r = (np.asarray(v) for v in (self.signs, self.qpos0, self.q_ref))
        return r + s * (np.asarray(qpos, dtype=float) - q0)

    def rates(self, v):
        """Joint rates (or generalized forces) from one side to the other: ``s v`` (``s = +-1``)."""
        return np.asarray(self.signs) * np.asarray(v, dtype=float)


def example_arm(kind="mjcf"):
    """The path of the example arm's file: the paper's 3R arm with a 1 kg payload at the tip of its last link.

    ``kind``: ``"mjcf"`` (``payload_arm.xml``) or ``"urdf"`` (``payload_arm.urdf``, the same arm).
    """
    names = {"mjcf": "payload_arm.xml", "urdf": "payload_arm.urdf"}
    if kind not in names:
        raise ValueError(f'kind must be "mjcf" or "urdf", got {kind!r}')
    return os.path.join(ARMS, names[kind])


def _path(name, value):
    """``os.fspath(value)`` as a str, or a one-line ValueError naming the argument."""
    try:
        path = os.fspath(value)
    except TypeError:
        raise ValueError(f"{name} must be a file's path (str or os.PathLike), got {type(value).__name__}") from None
    if not isinstance(path, str):
        raise ValueError(f"{name} must be a file's path as text, got bytes")
    return path


def _compile(xml, path):
    import mujoco

    with engine_warnings():
        try:
            if path is not None:
                return mujoco.MjModel.from_xml_path(os.fspath(path))
            return mujoco.MjModel.from_xml_string(xml)
        except ValueError as err:
            raise ValueError(f"MuJoCo cannot read the file: {' '.join(str(err).split())}") from None


def from_mjcf(path_or_xml, passive=None, *, elbow="up"):
    """The arm an MJCF file describes: a general :class:`PlanarChain` whose ``source`` is the file.

    Parameters
    ----------
    path_or_xml : str or os.PathLike
        A file's path, or its text (a string that starts with ``<``).
    passive : str, optional
        The passive joint's name; needed when the file has no actuators, checked otherwise.
    elbow : {"up", "down"}
        The branch of the inverse kinematics (:class:`PlanarChain`).

    Raises
    ------
    ValueError
        One line naming the joint or body (see the module docstring).
    """
    if isinstance(path_or_xml, str) and path_or_xml.lstrip().startswith("<"):
        xml, path = path_or_xml, None
    else:
        path = _path("path_or_xml", path_or_xml)
        if not os.path.isfile(path):
            raise ValueError(f"path_or_xml: no file {path!r} (give a path or the MJCF text)")
        with open(path, encoding="utf-8") as f:
            xml = f.read()
    return _read(xml, path, passive, elbow)


def from_urdf(path, passive=None, *, elbow="up"):
    """The arm a URDF file describes (read by MuJoCo's parser); ``passive`` names the passive joint.

    A URDF holds no actuators: without ``passive`` the file cannot tell which joint is passive.
    """
    path = _path("path", path)
    if not os.path.isfile(path):
        raise ValueError(f"path: no file {path!r}")
    if passive is None:
        raise ValueError("passive: a URDF has no actuators to tell which joint is passive; name it (passive='...')")
    with open(path, encoding="utf-8") as f:
        xml = f.read()
    return _read(xml, path, passive, elbow)


def _name(model, kind, i):
    import mujoco
    return mujoco.mj_id2name(model, kind, i) or f"#{i}"


def _read(xml, path, passive, elbow):
    import mujoco

    model = _compile(xml, path)
    J, B = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_BODY
    jname = [_name(model, J, j) for j in range(model.njnt)]
    bname = [_name(model, B, b) for b in range(model.nbody)]
    # what the library's model does not hold: refused, never dropped
    if model.neq:
        raise ValueError(f"equality constraint {_name(model, mujoco.mjtObj.mjOBJ_EQUALITY, 0)!r}: a closed chain "
                         "(or a coupling) is not a planar serial chain with a passive last joint")
    if model.ntendon:
        raise ValueError(f"tendon {_name(model, mujoco.mjtObj.mjOBJ_TENDON, 0)!r}: tendons are not part of the "
                         "library's model")
    if model.njnt == 0:
        raise ValueError("the file has no joints")
    for j in range(model.njnt):
        if model.jnt_type[j] not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise ValueError(f"joint {jname[j]!r}: only hinge and slide joints make a planar chain")
        dof = model.jnt_dofadr[j]
        for what, value in (("damping", model.dof_damping[dof]), ("armature", model.dof_armature[dof]),
                            ("frictionloss", model.dof_frictionloss[dof]), ("stiffness", model.jnt_stiffness[j])):
            if value != 0:
                raise ValueError(f"joint {jname[j]!r}: {what} = {value:g} is not part of the library's model "
                                 "(remove it, or the plan and the controller would ignore it)")
        if model.jnt_limited[j]:
            lo, hi = model.jnt_range[j]
            raise ValueError(f"joint {jname[j]!r}: its limits [{lo:g}, {hi:g}] are not part of the library's model "
                             "(the plan would not respect them)")
    # one serial chain: each body has at most one joint, and the jointed bodies follow one another
    chain = []
    for b in range(1, model.nbody):
        if model.body_jntnum[b] > 1:
            raise ValueError(f"body {bname[b]!r}: {model.body_jntnum[b]} joints on one body; give each joint a body")
        if model.body_jntnum[b] == 1:
            chain.append(b)

    def jointed_ancestor(b):
        b = model.body_parentid[b]
        while b > 0 and model.body_jntnum[b] == 0:
            b = model.body_parentid[b]
        return b

    for k, b in enumerate(chain):
        parent = jointed_ancestor(b)
        if parent != (chain[k - 1] if k else 0):
            raise ValueError(f"body {bname[b]!r}: the jointed bodies do not form one serial chain (it hangs from "
                             f"{bname[parent]!r}, not from the previous joint's body)")
    joints = [int(model.body_jntadr[b]) for b in chain]
    n = len(joints)
    types = "".join("R" if model.jnt_type[j] == int(mujoco.mjtJoint.mjJNT_HINGE) else "P" for j in joints)
    # the passive joint: the one without an actuator (or the one named), the last, revolute
    actuated = {}
    for a in range(model.nu):
        aname = _name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        if model.actuator_trntype[a] != int(mujoco.mjtTrn.mjTRN_JOINT):
            raise ValueError(f"actuator {aname!r}: only actuators on a joint are read")
        plain = (model.actuator_dyntype[a] == int(mujoco.mjtDyn.mjDYN_NONE)
                 and model.actuator_gaintype[a] == int(mujoco.mjtGain.mjGAIN_FIXED) and model.actuator_gainprm[a][0] == 1
                 and model.actuator_biastype[a] == int(mujoco.mjtBias.mjBIAS_NONE) and not model.actuator_ctrllimited[a]
                 and not model.actuator_forcelimited[a] and model.actuator_gear[a][0] != 0)
        if not plain:
            raise ValueError(f"actuator {aname!r}: only plain motors are read (gain 1, no bias, no dynamics, no "
                             "control or force range)")
        j = int(model.actuator_trnid[a][0])
        if j in actuated:
            raise ValueError(f"joint {jname[j]!r}: more than one actuator")
        actuated[j] = (a, float(model.actuator_gear[a][0]))
    if passive is not None:
        if not isinstance(passive, str) or passive not in jname:
            raise ValueError(f"passive: no joint {passive!r} in the file (joints: {', '.join(jname)})")
        p = jname.index(passive)
        if p in actuated:
            raise ValueError(f"passive: joint {passive!r} has an actuator, {_name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuated[p][0])!r}")
        free = [p] + [j for j in joints if j != p and actuated and j not in actuated]
    else:
        if not actuated:
            raise ValueError("passive: the file has no actuators to tell which joint is passive; name it "
                             "(passive='...')")
        free = [j for j in joints if j not in actuated]
    if not free:
        raise ValueError("every joint has an actuator: the arm has no passive joint")
    if len(free) > 1:
        raise ValueError(f"joints {', '.join(repr(jname[j]) for j in free)} have no actuator: more than one "
                         "passive joint (the library models exactly one, the last)")
    p = free[0]
    if p != joints[-1]:
        raise ValueError(f"joint {jname[p]!r}: the passive joint must be the last of the chain "
                         f"(the last is {jname[joints[-1]]!r})")
    if types[-1] != "R":
        raise ValueError(f"joint {jname[p]!r}: the passive joint must be revolute (a hinge), it is a slide")
    if n < 3:
        raise ValueError(f"joint {jname[p]!r}: at least two active joints must come before the passive one, "
                         f"the file has {n - 1}")
    return _chain_from_model(model, xml, path, chain, joints, types, actuated, elbow, jname, bname)


def _chain_from_model(model, xml, path, chain, joints, types, actuated, elbow, jname, bname):
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)          # at qpos0
    hinges = [j for j, k in zip(joints, types) if k == "R"]
    normal = data.xaxis[hinges[0]] / np.linalg.norm(data.xaxis[hinges[0]])
    signs = []
    for j, k in zip(joints, types):
        axis = data.xaxis[j] / np.linalg.norm(data.xaxis[j])
        c = float(axis @ normal)
        if k == "R" and abs(abs(c) - 1) > AXIS_TOL:
            raise ValueError(f"joint {jname[j]!r}: its axis is not parallel to {jname[hinges[0]]!r}'s: the motion "
                             "is not planar")
        if k == "P" and abs(c) > AXIS_TOL:
            raise ValueError(f"joint {jname[j]!r}: the slide is not in the plane normal to {jname[hinges[0]]!r}'s "
                             "axis: the motion is not planar")
        signs.append(math.copysign(1.0, c) if k == "R" else 1.0)
    gravity = np.array(model.opt.gravity, dtype=float)
    g_plane = gravity - (gravity @ normal) * normal
    g0, notes = float(np.linalg.norm(g_plane)), []
    if abs(gravity @ normal) > 1e-12 * max(np.linalg.norm(gravity), 1.0):
        notes.append(f"gravity {gravity @ normal:+.6g} m/s^2 along the joint axes does no work on the planar "
                     "motion: not used")
    anchors = data.xanchor[joints]
    if g0 > 1e-12 * max(np.linalg.norm(gravity), 1.0):
        ey = -g_plane / g0
        ex = np.cross(ey, normal)
    else:
        g0 = 0.0
        d = anchors[1] - anchors[0]
        d = d - (d @ normal) * normal
        if np.linalg.norm(d) < 1e-12:
            d = np.cross(normal, [1.0, 0, 0]) if abs(normal[0]) < 0.9 else np.cross(normal, [0, 1.0, 0])
        ex = d / np.linalg.norm(d)
        ey = np.cross(normal, ex)

    def plane(v):
        v = np.asarray(v, dtype=float) - anchors[0]
        return np.array([v @ ex, v @ ey])

    # the links: the jointed body and every body welded to it
    owner = {}
    for b in range(1, model.nbody):
        a = b
        while a > 0 and model.body_jntnum[a] == 0:
            a = model.body_parentid[a]
        if a > 0:
            owner.setdefault(int(a), []).append(b)
    masses, coms, inertias = [], [], []
    for b in chain:
        group = owner[b]
        m = float(sum(model.body_mass[g] for g in group))
        if not m > 0:
            raise ValueError(f"body {bname[b]!r}: its link has no mass")
        c = sum(model.body_mass[g] * plane(data.xipos[g]) for g in group) / m
        izz = 0.0
        for g in group:
            R = data.ximat[g].reshape(3, 3)
            I_world = R @ np.diag(model.body_inertia[g]) @ R.T
            izz += float(normal @ I_world @ normal) + model.body_mass[g] * float(np.sum((plane(data.xipos[g]) - c) ** 2))
        masses.append(m)
        coms.append(c)
        inertias.append(izz)
    pts = [plane(p) for p in anchors]
    n = len(joints)
    lengths, centres, directions, q_ref = [], [], [], []
    phi = 0.0                                      # absolute angle of the previous revolute link's frame
    for i, (j, k) in enumerate(zip(joints, types)):
        if k == "R":
            if i < n - 1:
                d = pts[i + 1] - pts[i]
                where = f"joint {jname[joints[i + 1]]!r}"
            else:
                d = coms[i] - pts[i]
                where = "its centre of mass"
            length = float(np.hypot(*d))
            if length < 1e-12:
                raise ValueError(f"joint {jname[j]!r}: {where} lies on its axis (in the plane): the link has no "
                                 "length" + (" and no centre of percussion" if i == n - 1 else ""))
            ang = math.atan2(d[1], d[0])
            q_ref.append(ang - phi)
            rel = coms[i] - pts[i]
            ca, sa = math.cos(ang), math.sin(ang)
            centres.append((rel[0] * ca + rel[1] * sa, -rel[0] * sa + rel[1] * ca))
            if i == n - 1:                         # for drawing only: to the farthest site, or geom
                body = set(owner[chain[i]])
                marks = [data.site_xpos[k] for k in range(model.nsite) if model.site_bodyid[k] in body]
                if not marks:
                    marks = [data.geom_xpos[k] for k in range(model.ngeom) if model.geom_bodyid[k] in body]
                reach = [float((plane(x) - pts[i]) @ (ca, sa)) for x in marks]
                length = max([length, *reach])
            lengths.append(length)
            directions.append(0.0)
            phi = ang
        else:
            axis = data.xaxis[j] / np.linalg.norm(data.xaxis[j])
            u = np.array([axis @ ex, axis @ ey])
            u = u / np.linalg.norm(u)
            w = pts[i + 1] - pts[i]
            off = float(u[0] * w[1] - u[1] * w[0])
            if abs(off) > 1e-9 * max(1.0, float(np.hypot(*w))):
                raise ValueError(f"joint {jname[joints[i + 1]]!r}: it lies {off:.3g} m off the axis of the slide "
                                 f"{jname[j]!r}; the library's prismatic joint carries the next joint on its axis")
            ang = math.atan2(u[1], u[0])
            directions.append(ang - phi)
            q_ref.append(float(w @ u))
            rel = coms[i] - pts[i + 1]
            ca, sa = math.cos(ang), math.sin(ang)
            centres.append((rel[0] * ca + rel[1] * sa, -rel[0] * sa + rel[1] * ca))
            lengths.append(0.0)
    dofs = tuple(int(model.jnt_dofadr[j]) for j in joints)
    source = ModelFile(xml=xml, path=path, joints=tuple(jname[j] for j in joints), dofs=dofs,
                       signs=tuple(signs), qpos0=tuple(float(model.qpos0[model.jnt_qposadr[j]]) for j in joints),
                       q_ref=tuple(q_ref), actuators=tuple(actuated[j] for j in joints[:-1]) if actuated else None,
                       notes=tuple(notes))
    arm = PlanarChain(types, lengths=tuple(lengths), masses=tuple(masses), g0=g0, elbow=elbow,
                      directions=tuple(directions), centres=tuple(centres), inertias=tuple(inertias), source=source)
    _check_against_file(arm, model)
    return arm


def _check_against_file(arm, model):
    """Refuse a file whose mass matrix or bias forces the chain does not reproduce (see the module docstring)."""
    import mujoco

    src = arm.source
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    dofs = list(src.dofs)
    for _ in range(3):
        q = rng.uniform(-math.pi, math.pi, arm.n_joints)
        dq = rng.normal(0, 1, arm.n_joints)
        data.qpos[:] = model.qpos0
        data.qpos[[model.jnt_qposadr[model.dof_jntid[d]] for d in dofs]] = src.qpos(q)
        data.qvel[:] = 0
        data.qvel[dofs] = src.rates(dq)
        mujoco.mj_forward(model, data)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M)
        s = np.asarray(src.signs)
        M_file = s[:, None] * M[np.ix_(dofs, dofs)] * s[None, :]
        bias_file = s * data.qfrc_bias[dofs]
        M_lib = arm.mass_matrix(q)
        bias_lib = arm.coriolis(q, dq) + arm.gravity(q)
        gap = max(np.linalg.norm(M_file - M_lib) / np.linalg.norm(M_lib),
                  np.linalg.norm(bias_file - bias_lib) / max(np.linalg.norm(bias_lib), np.linalg.norm(M_lib)))
        if not gap <= CHECK_TOL:
            raise ValueError(f"the file's dynamics differ from the planar chain read from it by {gap:.3g} (relative): "
                             "it holds something this reader does not represent")
