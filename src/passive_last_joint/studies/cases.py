"""The paper's closed-loop cases, each as one record: plan, model and start of the run.

Chapters 5-7 track the paper's plans from two kinds of start: on the plan (the plan's own state
at ``t = 0``) and, in zero gravity, from the off-path start ``paper.TRACKING_START`` of section
5.1.1 at rest with ``xi(0) = -0.1``, ``eta(0) = 0``.  The MuJoCo comparison
(:mod:`.engine`), the robustness study (:mod:`.perturbation`) and the scorecard
(:mod:`.scorecard`) all start from these records, so that a start is built in one place.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
import numpy as np

from .. import paper
from ..simulation import initial_state_on_plan
from ..util.checks import one_of
from .zero_gravity import tracking_start

__all__ = ["TRACKING_CASES", "TrackingCase", "tracking_case"]

#: name -> (the paper's case data, the start: "plan" or "off-path").
TRACKING_CASES = {
    "zero-path": ("ZERO_GRAVITY", "plan"),
    "zero-off": ("ZERO_GRAVITY", "off-path"),
    "inverted-fast": ("INVERTED_FAST", "plan"),
    "inverted-slow": ("INVERTED_SLOW", "plan"),
    "swing-up": ("SWING_UP", "plan"),
}


@dataclass(frozen=True)
class TrackingCase:
    """A closed-loop case: the plan, the arm (plant and model), the joint start and the compensator's."""

    name: str
    plan: object
    arm: object
    q0: np.ndarray
    dq0: np.ndarray
    xi0: float
    eta0: float


@lru_cache(maxsize=None)
def tracking_case(name):
    """The :class:`TrackingCase` ``name`` (one of :data:`TRACKING_CASES`), cached."""
    data, start = TRACKING_CASES[one_of("case", name, tuple(TRACKING_CASES))]
    data = getattr(paper, data)
    plan, arm = paper.case_plan(data), paper.case_arm(data)
    if start == "off-path":
        q0, dq0, xi0, eta0 = tracking_start(arm), np.zeros(3), -0.1, 0.0
    else:
        q0, dq0, xi0, eta0 = initial_state_on_plan(arm, plan)
    return TrackingCase(name, plan, arm, np.asarray(q0, float), np.asarray(dq0, float), float(xi0), float(eta0))
