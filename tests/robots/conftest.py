"""Small MJCF texts for the tests of robots.from_mjcf (one test file per check, tests/robots/test_file_*.py)."""

import pytest

TEMPLATE = """<mujoco model="t">{compiler}<option gravity="{gravity}"/>
<worldbody>
 <body name="b1" pos="0.2 -0.1 0.3">
  <joint name="j1" type="{t1}" axis="{a1}" {x1}/>
  <inertial pos="0.5 0.05 0" mass="2" diaginertia="0.02 0.2 0.21"/>
  <body name="b2" pos="{p2}">
   <joint name="j2" type="{t2}" axis="{a2}" {x2}/>
   <inertial pos="0.4 0 0.02" mass="1.5" diaginertia="0.03 0.1 0.12"/>
   <body name="b3" pos="{p3}">
    <joint name="j3" type="{t3}" axis="{a3}" {x3}/>
    <inertial pos="0.3 0.02 0" mass="0.7" diaginertia="0.012 0.02 0.03"/>
    {tail}
   </body>
  </body>
 </body>
 {world}
</worldbody>
{more}
<actuator>{actuators}</actuator>
</mujoco>"""

DEFAULTS = dict(compiler="", gravity="0 -9.81 0", t1="hinge", t2="hinge", t3="hinge", a1="0 0 1", a2="0 0 1",
                a3="0 0 1", x1="", x2="", x3="", p2="1 0 0", p3="0.8 0 0", tail="", world="", more="",
                actuators='<motor name="m1" joint="j1"/><motor name="m2" joint="j2"/>')


def arm_xml(**changes):
    """The template's 3R arm (in the x-y plane, gravity -y) with ``changes`` to its slots."""
    return TEMPLATE.format(**{**DEFAULTS, **changes})


@pytest.fixture
def xml():
    return arm_xml
