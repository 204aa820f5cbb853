"""Layer 4, the free parameters of a plan (section 6.1): minimum peak or squared torque.

:func:`optimize_plan` chooses ``xi``, ``eta`` (and optionally knot times and via states) of a
:class:`planning.Plan` for an :class:`robots.Arm3R` with SLSQP, under a margin on min |rho|;
:func:`plan_metrics` measures a plan (:mod:`.metrics`); :mod:`.solver` holds the optimiser.
:func:`minimum_time_transfer` finds the shortest transfer under torque limits and a margin on |rho|
(:mod:`.minimum_time`); :mod:`.ocp` poses the same problem for CasADi and IPOPT on the full
dynamics, the independent anchor (imported on use: it needs ``casadi``).
"""

from .metrics import PlanMetrics, plan_metrics
from .minimum_time import MinimumTimeResult, minimum_time_transfer, time_scaled_minimum
from .solver import FREE_GROUPS, OBJECTIVES, OptimizationResult, minimize_torques, optimize_plan, optimize_time_scaled

__all__ = ["FREE_GROUPS", "OBJECTIVES", "OptimizationResult", "PlanMetrics", "minimize_torques", "optimize_plan",
           "optimize_time_scaled", "plan_metrics", "MinimumTimeResult", "minimum_time_transfer", "time_scaled_minimum"]
