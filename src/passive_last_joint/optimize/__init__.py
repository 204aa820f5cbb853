"""Layer 4, the free parameters of a plan (section 6.1): minimum peak or squared torque.

:func:`optimize_plan` chooses ``xi``, ``eta`` (and optionally knot times and via states) of a
:class:`planning.Plan` for an :class:`robots.Arm3R` with SLSQP, under a margin on min |rho|;
:func:`plan_metrics` measures a plan (:mod:`.metrics`); :mod:`.solver` holds the optimiser.
"""

from .metrics import PlanMetrics, plan_metrics
from .solver import FREE_GROUPS, OBJECTIVES, OptimizationResult, minimize_torques, optimize_plan, optimize_time_scaled

__all__ = ["FREE_GROUPS", "OBJECTIVES", "OptimizationResult", "PlanMetrics", "minimize_torques", "optimize_plan",
           "optimize_time_scaled", "plan_metrics"]
