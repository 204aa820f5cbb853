"""Planning and control of planar robots with a passive last joint.

A reproducible implementation of De Luca & Oriolo, "Trajectory Planning and
Control for Planar Robots with Passive Last Joint", IJRR 21(5-6), 2002: the
centre of percussion of the last link is a linearizing output under a
dynamic feedback, so planning reduces to interpolating it.

Public API (see the book and ARCHITECTURE.md)::

    LinkState, plan_transfer, plan_via, Plan, PlanSample, SingularPlanError, Arm3R, tracking_gains,
    simulate_tracking, simulate_open_loop, SimulationResult, simulate_tracking_batch, BatchResult

and for other robots with a passive last joint (``robots``)::

    PassiveLastJointArm, PlanarChain, RestToRest, g0_tilted
"""

from .planning import LinkState, Plan, PlanSample, SingularPlanError, plan_transfer, plan_via
from .robots import Arm3R, PassiveLastJointArm, PlanarChain, RestToRest, g0_tilted
from .tracking import tracking_gains

_LAZY = {"SimulationResult", "simulate_open_loop", "simulate_tracking", "simulate_tracking_batch", "BatchResult"}


def __getattr__(name):
    # The simulations pull in scipy.integrate: load them on first use, keep `import` light.
    if name in _LAZY:
        from . import simulation
        if name == "simulate_tracking":
            try:                      # registers engine="mujoco" (engines sits above simulation)
                from . import engines  # noqa: F401
            except ImportError:       # pragma: no cover - MuJoCo not installed
                pass
        return getattr(simulation, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["Arm3R", "BatchResult", "LinkState", "PassiveLastJointArm", "Plan", "PlanSample", "PlanarChain", "RestToRest",
           "SimulationResult", "SingularPlanError", "g0_tilted", "plan_transfer", "plan_via", "simulate_open_loop",
           "simulate_tracking", "simulate_tracking_batch", "tracking_gains"]
__version__ = "0.1.0"
