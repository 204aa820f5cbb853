"""Planning and control of planar robots with a passive last joint.

A reproducible implementation of De Luca & Oriolo, "Trajectory Planning and
Control for Planar Robots with Passive Last Joint", IJRR 21(5-6), 2002: the
centre of percussion of the last link is a linearizing output under a
dynamic feedback, so planning reduces to interpolating it.

Public API (see the book and DESIGN.md)::

    LinkState, plan_transfer, plan_via, Plan, PlanSample, SingularPlanError, Arm3R, tracking_gains
"""

from .arm import Arm3R
from .planning import LinkState, Plan, PlanSample, SingularPlanError, plan_transfer, plan_via
from .tracking import tracking_gains

__all__ = ["Arm3R", "LinkState", "Plan", "PlanSample", "SingularPlanError", "plan_transfer", "plan_via",
           "tracking_gains"]
__version__ = "0.1.0"
