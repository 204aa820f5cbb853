"""robots.from_mjcf reads the chain's geometry and inertia from MuJoCo's compiled model (issue 26).

Second computations: MuJoCo's own kinematics (``xanchor``, ``xipos``) and inverse dynamics (``mj_inverse``) on the
file's model, through the joint map the reader returns, at random states; the hand-computed parameters of the
template arm; the reader's own last check, broken (a chain with another mass is refused).
"""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from passive_last_joint import robots
from passive_last_joint.robots import files

RNG = np.random.default_rng(26)
ORIGIN = np.array([0.2, -0.1])          # joint 1's axis in the template, in the x-y plane


def _file_state(arm, model, q, dq=None):
    d = mujoco.MjData(model)
    src = arm.source
    adr = [model.jnt_qposadr[model.dof_jntid[k]] for k in src.dofs]
    d.qpos[:] = model.qpos0
    d.qpos[adr] = src.qpos(q)
    if dq is not None:
        d.qvel[list(src.dofs)] = src.rates(dq)
    return d


def test_template_parameters_by_hand(xml):
    arm = robots.from_mjcf(xml())
    assert arm.types == "RRR" and arm.g0 == 9.81 and arm.masses == (2.0, 1.5, 0.7)
    np.testing.assert_allclose(arm.lengths[:2], (1.0, 0.8), rtol=1e-14)
    np.testing.assert_allclose(arm.inertias, (0.21, 0.12, 0.03), rtol=1e-12)       # I_zz of each inertial
    np.testing.assert_allclose(np.array(arm.centres), [[0.5, 0.05], [0.4, 0.0], [math.hypot(0.3, 0.02), 0.0]],
                               atol=1e-14)
    d = math.hypot(0.3, 0.02)
    assert arm.K == pytest.approx((0.03 + 0.7 * d * d) / (0.7 * d), rel=1e-13)
    assert arm.source.joints == ("j1", "j2", "j3") and arm.source.notes == ()


@pytest.mark.parametrize("changes", [
    {},
    dict(a1="0 0 -1", a3="0 0 -1", p3="0.8 0.3 0.1", x2='ref="20"',
         actuators='<motor name="m1" joint="j1" gear="-2"/><motor name="m2" joint="j2" gear="3"/>'),
    dict(compiler='<compiler angle="radian"/>', x1='ref="0.7"', x3='ref="-1.1"', p2="0.6 0.6 0"),
])
def test_kinematics_and_dynamics_are_mujocos(xml, changes):
    """Axes reversed, joints bent at qpos0, references, gears: pose and inverse dynamics as MuJoCo's."""
    text = xml(**changes)
    arm = robots.from_mjcf(text)
    model = mujoco.MjModel.from_xml_string(text)
    src = arm.source
    for _ in range(10):
        q, dq, ddq = RNG.uniform(-math.pi, math.pi, 3), RNG.normal(0, 2, 3), RNG.normal(0, 5, 3)
        d = _file_state(arm, model, q, dq)
        mujoco.mj_kinematics(model, d)
        # the library's plane: y against gravity (-y in the template), z along joint 1's axis
        n = d.xaxis[0] / np.linalg.norm(d.xaxis[0])
        basis = np.array([np.cross([0.0, 1.0, 0.0], n), [0.0, 1.0, 0.0]])
        x, y, th = arm.forward_kinematics(q)
        np.testing.assert_allclose((x, y), basis @ (d.xanchor[2] - [*ORIGIN, 0.3]), atol=1e-12)
        line = basis @ (d.xipos[3] - d.xanchor[2])
        assert abs(math.remainder(float(th) - math.atan2(line[1], line[0]), 2 * math.pi)) < 1e-12
        d.qacc[list(src.dofs)] = src.rates(ddq)
        mujoco.mj_inverse(model, d)
        ref = arm.inverse_dynamics(q, dq, ddq)
        assert np.linalg.norm(src.rates(d.qfrc_inverse[list(src.dofs)]) - ref) <= 1e-9 * np.linalg.norm(ref)


def test_welded_bodies_are_summed_into_their_link(xml):
    """A payload body without a joint: its mass, centre and inertia join the last link (parallel axes)."""
    tail = '<body name="payload" pos="0.6 0 0"><inertial pos="0 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/></body>'
    arm = robots.from_mjcf(xml(tail=tail))
    m, c = 0.7 + 0.5, (0.7 * np.array([0.3, 0.02]) + 0.5 * np.array([0.6, 0.0])) / 1.2
    i_o = 0.03 + 0.7 * (0.3**2 + 0.02**2) + 0.001 + 0.5 * 0.6**2            # about the passive axis
    assert arm.masses[-1] == pytest.approx(m, rel=1e-14)
    assert arm.K == pytest.approx(i_o / (m * np.hypot(*c)), rel=1e-12)
    assert arm.lengths[-1] == pytest.approx(np.hypot(*c), rel=1e-12)    # no site or geom: to its centre


def test_the_last_check_refuses_a_chain_that_is_not_the_files(xml):
    """Break what the reader's last check checks: the same file with another chain is refused in one line."""
    text = xml()
    arm = robots.from_mjcf(text)
    model = mujoco.MjModel.from_xml_string(text)
    files._check_against_file(arm, model)                       # passes on the chain read from the file
    wrong = dataclasses.replace(arm, masses=(2.0, 1.5, 0.7 * (1 + 1e-6)))
    with pytest.raises(ValueError, match=r"^the file's dynamics differ from the planar chain"):
        files._check_against_file(wrong, model)


def test_a_path_and_the_text_give_the_same_arm(xml, tmp_path):
    p = tmp_path / "arm.xml"
    p.write_text(xml())
    assert robots.from_mjcf(p) == robots.from_mjcf(xml())
    with pytest.raises(ValueError, match=r"^path_or_xml: no file"):
        robots.from_mjcf(tmp_path / "missing.xml")
    with pytest.raises(ValueError, match=r"^MuJoCo cannot read the file: .*\S$"):
        robots.from_mjcf("<mujoco><worldbody><body></mujoco>")


@pytest.mark.parametrize("call, message", [
    (lambda: robots.from_mjcf(12), r"^path_or_xml must be a file's path \(str or os.PathLike\), got int$"),
    (lambda: robots.from_urdf(None, passive="j3"), r"^path must be a file's path"),
    (lambda: robots.from_urdf("missing.urdf"), r"^path: no file 'missing.urdf'$"),
])
def test_bad_arguments_are_refused_in_one_line(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_a_passive_name_that_is_not_text_is_refused(xml):
    with pytest.raises(ValueError, match=r"^passive: no joint 3 in the file"):
        robots.from_mjcf(xml(), passive=3)
