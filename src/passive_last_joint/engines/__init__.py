"""Layer 4b, an independent physics engine: the plans and the controller run on MuJoCo.

It sits directly above :mod:`simulation` (it returns its :class:`simulation.SimulationResult`
and shares its input checks and plan evaluation) and below :mod:`studies` and :mod:`plotting`.

- :func:`mujoco_model` (:mod:`.model`): the MJCF of an :class:`robots.Arm3R` or any
  :class:`robots.PlanarChain` (revolute and prismatic joints) from its description, RK4 at :data:`TIMESTEP`;
- :func:`simulate_open_loop_mujoco` (:mod:`.replay`): the nominal torques replayed on the engine (any arm
  of 3 joints);
- :class:`MujocoPlant` (:mod:`.digital`): MuJoCo as the plant of the sampled closed loop, registered
  as ``simulation.simulate_tracking(..., engine="mujoco", control_rate=...)`` on import;
  :func:`simulate_tracking_mujoco` is that call;
- :func:`step_convergence`, :func:`convergence_order` (:mod:`.convergence`): the engine step
  against a finer one, and the order of a sequence of errors.
"""

from .convergence import convergence_order, step_convergence
from .digital import MIN_PERIODS, MujocoPlant, simulate_tracking_mujoco
from .model import SPARE_INERTIA, STEP_TOLERANCE, TIMESTEP, mjcf, mujoco_model
from .replay import simulate_open_loop_mujoco

__all__ = ["MIN_PERIODS", "MujocoPlant", "SPARE_INERTIA", "STEP_TOLERANCE", "TIMESTEP", "convergence_order", "mjcf",
           "mujoco_model",
           "simulate_open_loop_mujoco", "simulate_tracking_mujoco", "step_convergence"]
