"""Layer 3, planning through the flat output (section 5): plans, their regularity, the resultants.

- :mod:`.plan`: :class:`LinkState`, :class:`Plan`, :func:`plan_transfer`, :func:`plan_via`,
  :func:`plan_window`, the boundary conditions (13)-(19) of a knot;
- :mod:`.rho`: the exact minimum of |rho| (24) over a phase, and the cheap regularity certificate;
- :mod:`.resultant`: the quintics ``ydd1``, ``ydd2 + g0`` of a phase, their resultant, their common
  real roots (the decision behind (27)-(29));
- :mod:`.zero_gravity`: the zero-gravity rest-to-rest family of section 5.1 in closed form;
- :mod:`.time_scaling`: a path with a timing law (section 6.1);
- :mod:`.precision`: the bounds of what double precision can plan, checked before planning.
"""

from .plan import (RHO_RTOL, LinkState, Plan, PlanSample, SingularPlanError, boundary_conditions, csv_rows,
                   plan_transfer, plan_via, plan_window)

__all__ = ["RHO_RTOL", "LinkState", "Plan", "PlanSample", "SingularPlanError", "boundary_conditions",
           "plan_transfer", "plan_via", "plan_window", "csv_rows"]
