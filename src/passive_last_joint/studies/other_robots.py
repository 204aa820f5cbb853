"""Chapter 11: the paper's method on other robots with a passive last joint (section 3).

A PPR gantry on the transfer of section 5.1.1, a 4R arm on the slow inverted transfer while
its first joint turns by 30 deg (footnote 2), and the 3R arm on a tilted plane; each planned,
its torques computed by two routes, and tracked from an off-path start against the (s+2)^4
prediction.  Cached per process.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import paper
from ..planning import LinkState, plan_transfer
from ..robots import Arm3R, PlanarChain, RestToRest, arm_4r, g0_tilted, gantry
from ..simulation import simulate_tracking_arm
from ..tracking.error_dynamics import free_response, predicted_cp_error
from ..util.checks import one_of

__all__ = ["TILT_DEG", "CASES", "Q1_GOAL_DEG", "Q1_START_ERROR_DEG", "case", "NominalRun", "nominal", "TrackingRun",
           "tracking"]

_ZG, _INV = paper.ZERO_GRAVITY, paper.INVERTED_SLOW

#: Tilt of the plane for the tilted 3R case, degrees.
TILT_DEG = 60.0


CASES = {
    # name: (description, start (x, y, theta_deg), goal, T, xi, g0, off-path start (x, y, theta_deg), q_r error)
    "gantry": ("PPR gantry, horizontal plane: the transfer of section 5.1.1",
               *_ZG.states, _ZG.T, _ZG.xi, _ZG.g0, paper.TRACKING_START),
    "4r": ("4R arm, vertical plane: the slow inverted transfer of section 5.2.1 while joint 1 turns by 30 deg",
           *_INV.states, _INV.T, _INV.xi, _INV.g0, (0.75, 0.95, 95.0)),
    "tilted": ("3R arm on a plane tilted by psi = 60 deg (g0 = 4.905): an inverted transfer in T = 4 s",
               *_INV.states, 4.0, _INV.xi, None, (0.75, 0.95, 95.0)),
}


#: Redundant joint of the 4R case: rest-to-rest from 0 to 30 deg over the plan; its start error in tracking.
Q1_GOAL_DEG = 30.0


Q1_START_ERROR_DEG = 5.0


_POINTS = {"gantry": 1001, "4r": 501, "tilted": 401}


def _case_name(name):
    return one_of("case", name, sorted(CASES))


@lru_cache(maxsize=None)
def case(name):
    """``(plan, arm)`` of a chapter case: ``"gantry"``, ``"4r"`` or ``"tilted"`` (arms are :class:`PlanarChain`)."""

    _, start, goal, T, xi, g0, _ = CASES[_case_name(name)]
    g0 = g0_tilted(TILT_DEG, degrees=True) if g0 is None else g0
    if name == "gantry":
        arm = gantry(g0=g0)
    elif name == "4r":
        arm = arm_4r(RestToRest((0.0,), (math.radians(Q1_GOAL_DEG),), T), g0=g0)
    else:
        # the paper's 3R arm, as its "RRR" chain (equal to Arm3R to round-off, see the tests): no
        # second derivation in the process
        arm = PlanarChain.from_arm3r(Arm3R(lengths=paper.LENGTHS, masses=_INV.masses, g0=g0))
    s, g = (LinkState(px, py, math.radians(th)) for px, py, th in (start, goal))
    return plan_transfer(s, g, T, K=arm.K, g0=g0, xi=xi), arm


@dataclass(frozen=True)
class NominalRun:
    """A case's plan along ``t``: joint motion, torques by two routes, passive torque."""

    t: np.ndarray
    sample: object
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray            # PFL (10) + (8)
    tau_joint_space: np.ndarray
    passive: np.ndarray        # tau_n by inverse dynamics

    @property
    def route_difference(self):
        """max |tau_PFL - tau_joint_space| over the run, N m (or N)."""
        return float(np.abs(self.tau - self.tau_joint_space).max())

    @property
    def max_passive(self):
        return float(np.abs(self.passive).max())


@lru_cache(maxsize=None)
def nominal(name):
    """The nominal motion of a case (cached): joint motion, torques by (10) + (8) and by inverse dynamics."""
    plan, arm = case(name)
    t = np.linspace(0.0, plan.T, _POINTS[_case_name(name)])
    q, dq, ddq = arm.joint_trajectory(plan, t)
    tau = arm.nominal_torques(plan, t)
    tau_js = arm.inverse_dynamics(q, dq, ddq)
    return NominalRun(t, plan.sample(t), q, dq, ddq, tau, tau_js[:, :-1], tau_js[:, -1])


@dataclass(frozen=True)
class TrackingRun:
    """A closed-loop run from an off-path start, with the error that (s+2)^4 predicts."""

    result: object
    q0: np.ndarray
    predicted: np.ndarray       # (N, 2)
    initial_error: float        # |CP error| at t = 0, m

    @property
    def prediction_gap(self):
        """max |simulated - predicted CP error| over the run, m."""
        return float(np.abs(self.result.cp_error - self.predicted).max())

    @property
    def final_error(self):
        return float(np.abs(self.result.cp_error[-1]).max())

    @property
    def joint_prediction_gap(self):
        """For n > 3: max |simulated - predicted redundant-joint error| (rad), else None.

        The prediction is ``expm([[0, 1], [-k_p, -k_d]] t)`` applied to the initial error
        (the arm starts at rest on a trajectory at rest, so the rate error starts at 0).
        """
        r = self.result
        if "joint_error" not in r.extra:
            return None
        kd, kp = r.extra["joint_gains"]
        e0 = r.extra["joint_error"][0]
        A = np.array([[0.0, 1.0], [-kp, -kd]])
        pred = free_response(A, np.stack([e0, np.zeros_like(e0)]), r.t)[:, 0, :]
        return float(np.abs(r.extra["joint_error"] - pred).max())


@lru_cache(maxsize=None)
def tracking(name):
    """Closed loop of a case (poles -2) from the off-path start of :data:`CASES` (cached).

    The start is the off-path pose of the last link at rest, with the 4R's first
    joint 5 deg off its trajectory; the compensator starts at the plan's
    ``(xi_s, 0)``.
    """
    plan, arm = case(name)
    _, _, _, _, xi, _, off = CASES[_case_name(name)]
    x0, y0, th0 = off
    r = arm.n_joints - 3
    redundant = np.full(r, math.radians(Q1_START_ERROR_DEG)) if r else None
    if r:
        q0 = arm.inverse_kinematics(x0, y0, math.radians(th0), redundant=redundant)
    else:
        q0 = arm.inverse_kinematics(x0, y0, math.radians(th0))
    q0 = np.asarray(q0, dtype=float)
    dq0 = np.zeros(arm.n_joints)
    t = np.linspace(0.0, plan.T, _POINTS[name])
    res = simulate_tracking_arm(arm, plan, q0, dq0, xi0=xi[0], eta0=0.0, t_eval=t)
    pred = predicted_cp_error(arm, plan, q0, dq0, xi[0], 0.0, res.t)
    return TrackingRun(res, q0, pred, float(np.hypot(*res.cp_error[0])))
