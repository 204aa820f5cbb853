"""Layer 3, robot models: planar arms whose last revolute joint is passive.

- :class:`PassiveLastJointArm` (:mod:`.base`): what planning and simulation need from an arm, with
  generic dynamics in the task coordinates of (7), the PFL (10) and the torque map (8);
- :class:`Arm3R` (:mod:`.arm3r`): the paper's 3R arm, lambdified from
  :func:`derivation.arm3r.derive_arm_model`, with the printed forms of (7) and (10);
- :class:`PlanarChain`, :func:`gantry`, :func:`arm_4r`, :class:`RestToRest` (:mod:`.chain`): any chain
  of R / P joints (section 3, footnote 2);
- :func:`from_mjcf`, :func:`from_urdf`, :func:`example_arm` (:mod:`.files`): a general :class:`PlanarChain` read from an MJCF or
  URDF file by MuJoCo's parser, with the file kept for the engine;
- :func:`g0_tilted` (:mod:`.gravity`): gravity ``9.81 cos(psi)`` of a tilted plane.

Robots know nothing of planning: a plan reaches them as an object with ``K``, ``g0`` and
``sample(t)``.
"""

from .arm3r import Arm3R
from .base import PassiveLastJointArm
from .chain import PlanarChain, RestToRest, arm_4r, gantry
from .files import example_arm, from_mjcf, from_urdf
from .gravity import G, g0_tilted

__all__ = ["Arm3R", "G", "PassiveLastJointArm", "PlanarChain", "RestToRest", "arm_4r", "example_arm", "from_mjcf", "from_urdf", "g0_tilted", "gantry"]
