"""Layer 4, simulation of the full arm: open-loop replay and the closed loop of section 5.

- :func:`simulate_tracking` (:mod:`.tracking`): the one entry point of the closed loop, a
  controller (:mod:`.controller`), a plant (``engine="scipy"``, ``"numba"``, ``"mujoco"``) and a
  clock (continuous, :mod:`.continuous`; sample-and-hold at ``control_rate``, :mod:`.sampled`);
- :func:`simulate_tracking_batch` (:mod:`.batch`): N plants under one controller at once, compiled
  (:mod:`.batch_kernel`, numba) or over numpy arrays (:mod:`.batch_numpy`, the reference);
- :func:`simulate_open_loop` (:mod:`.open_loop`) replays a plan's nominal torques;
- :class:`SimulationResult` and :class:`Status` (:mod:`.result`): one result type for runs and
  batches; :mod:`.truth`: the plant's CP and pose against the plan's;
- :mod:`.defaults`: every tolerance, budget, output count and default pole; :mod:`.checks`: the
  input checks; :mod:`.phases`: ``solve_ivp`` phase by phase with terminal events;
  :mod:`.saturation`: actuator limits;
- :mod:`.reference`: fast scalar evaluation of a plan (flat coordinates, joint motion, torques);
- :class:`SensorNoise` (:mod:`.noise`): seeded, deterministic measurement noise;
- :mod:`.effects`: measurement delay, torque response and :class:`TorqueDisturbance` (issue 24).

A simulation stops with a status, never with NaN, and never spins.
"""

from .batch import BatchResult, simulate_tracking_batch
from .effects import TorqueDisturbance
from .noise import SensorNoise
from .open_loop import simulate_open_loop
from .reference import initial_state_on_plan
from .result import STATUSES, SimulationResult, Status
from .tracking import ENGINES, simulate_tracking, simulate_tracking_arm

__all__ = ["BatchResult", "ENGINES", "STATUSES", "SensorNoise", "SimulationResult", "Status", "initial_state_on_plan",
           "TorqueDisturbance", "simulate_open_loop", "simulate_tracking", "simulate_tracking_arm", "simulate_tracking_batch"]
