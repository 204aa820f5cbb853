"""from_mjcf / from_urdf, check: joint limits are refused (the plan would not respect them)."""

import pytest

from passive_last_joint import robots


def test_a_limited_hinge_is_refused(xml):
    with pytest.raises(ValueError, match=r"^joint 'j2': its limits \[-1, 1\] are not part of the library's model"):
        robots.from_mjcf(xml(compiler='<compiler angle="radian"/>', x2='limited="true" range="-1 1"'))


URDF = """<robot name="r"><link name="base"/>
<joint name="a" type="{kind}"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>{limit}</joint>
<link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="b" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
<link name="l2"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="c" type="continuous"><parent link="l2"/><child link="l3"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
<link name="l3"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>"""


def test_a_urdf_revolute_joint_with_limits_is_refused(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text(URDF.format(kind="revolute", limit='<limit lower="-1" upper="1" effort="10" velocity="1"/>'))
    with pytest.raises(ValueError, match=r"^joint 'a': its limits \[-1, 1\] are not part of the library's model"):
        robots.from_urdf(p, passive="c")
    p.write_text(URDF.format(kind="continuous", limit=""))
    assert robots.from_urdf(p, passive="c").n_joints == 3
