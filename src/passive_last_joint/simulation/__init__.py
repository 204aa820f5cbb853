"""Layer 4, simulation of the full arm: open-loop replay and the closed loop of section 5.

- :func:`simulate_open_loop` (:mod:`.open_loop`) replays a plan's nominal torques;
- :func:`simulate_tracking` (:mod:`.closed_loop`) runs the linearizing controller with the law
  (26), as one generated function for :class:`robots.Arm3R`, and :func:`simulate_tracking_arm`
  (:mod:`.generic`) the same loop for any :class:`robots.PassiveLastJointArm`;
- :mod:`.integrate`: phase-by-phase integration with terminal events (rho = 0, elbow,
  blow-up, evaluation budget), input checks and the saturation bookkeeping both loops share;
- :mod:`.reference`: fast scalar evaluation of a plan (flat coordinates, joint motion, torques);
- :func:`simulate_tracking_batch` (:mod:`.batch`) runs N plants under one controller at once, compiled
  (:mod:`.batch_kernel`, numba) or over numpy arrays (:mod:`.batch_numpy`, the reference);
- :class:`SensorNoise` (:mod:`.noise`): seeded, deterministic measurement noise.

A simulation stops with a status, never with NaN.
"""

from .batch import BatchResult, simulate_tracking_batch
from .closed_loop import simulate_tracking
from .generic import simulate_tracking_arm
from .integrate import initial_state_on_plan
from .noise import SensorNoise
from .open_loop import simulate_open_loop
from .result import SimulationResult

__all__ = ["BatchResult", "SensorNoise", "SimulationResult", "initial_state_on_plan", "simulate_open_loop",
           "simulate_tracking", "simulate_tracking_arm", "simulate_tracking_batch"]
