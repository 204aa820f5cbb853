"""The cases and the perturbed plants of chapter 10's robustness studies.

``"zero-gravity"``, the tracking test of section 5.1.1 from ``paper.TRACKING_START``, and
``"inverted-slow"``, the slow inverted transfer of section 5.2.1 started on the plan; the plant
is the controller's arm with ``m1, m2, m3, l3`` scaled (:func:`perturbed_arm`), the factors drawn
seeded (:func:`mismatch_factors`).  :mod:`.robustness` (single runs) and :mod:`.monte_carlo`
(batches) share them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..robots import Arm3R
from ..util.checks import one_of
from .cases import tracking_case

__all__ = ["CASES", "PARAMETERS", "NOISE_LEVELS", "DQ_RATIO", "SENSOR_RATE", "NOISE_RTOL", "Setup", "setup",
           "perturbed_arm", "mismatch_factors"]

#: The study's cases (names of :func:`setup`).
CASES = ("zero-gravity", "inverted-slow")
#: Perturbed plant parameters, in the order of a factor vector.
PARAMETERS = ("m1", "m2", "m3", "l3")
#: Noise standard deviations on the joint angles (rad); the rates get ``DQ_RATIO`` times as much (rad/s).
NOISE_LEVELS = (1e-4, 1e-3)
DQ_RATIO = 10.0
#: Sample rate of the noise sequence (Hz), and the tolerance of the noisy runs (rtol = atol).
SENSOR_RATE = 100.0
NOISE_RTOL = 1e-6
#: Output points per run.
_POINTS = {"zero-gravity": 201, "inverted-slow": 101}
#: The late part of a run, where the initial error has decayed (s from the start).
_LATE = {"zero-gravity": 5.0, "inverted-slow": 0.0}


@dataclass(frozen=True)
class Setup:
    """A case of the study: plan, controller model, start state and output times."""

    name: str
    plan: object
    arm: object
    q0: np.ndarray
    dq0: np.ndarray
    xi0: float
    eta0: float
    t_eval: np.ndarray
    late: float


@lru_cache(maxsize=None)
def setup(name):
    """The case ``"zero-gravity"`` (chapter 5's tracking test) or ``"inverted-slow"`` (cached)."""
    one_of("case", name, CASES)
    c = tracking_case({"zero-gravity": "zero-off", "inverted-slow": "inverted-slow"}[name])
    t = np.linspace(0.0, c.plan.T, _POINTS[name])
    return Setup(name, c.plan, c.arm, c.q0, c.dq0, c.xi0, c.eta0, t, _LATE[name])


def perturbed_arm(arm, factors):
    """The plant: ``arm`` with ``m1, m2, m3, l3`` multiplied by ``factors`` (order :data:`PARAMETERS`).

    ``l1``, ``l2``, ``g0`` and the elbow branch are kept.  With thin rods the
    factor on ``l3`` scales the last link's centre of mass, its CP distance
    ``K = 2 l3 / 3`` and the square root of its inertia about its centre.
    """

    f = np.asarray(factors, dtype=float)
    if f.shape != (4,) or not np.all(np.isfinite(f) & (f > 0)):
        raise ValueError(f"factors must be 4 positive numbers (m1, m2, m3, l3), got {factors!r}")
    l1, l2, l3 = arm.lengths
    m1, m2, m3 = arm.masses
    return Arm3R(lengths=(l1, l2, l3 * f[3]), masses=(m1 * f[0], m2 * f[1], m3 * f[2]), g0=arm.g0,
                 elbow=arm.elbow)


def mismatch_factors(level, n, seed):
    """``n`` factor vectors, each entry uniform on ``[1 - level, 1 + level]`` (seeded), shape (n, 4)."""
    rng = np.random.default_rng(seed)
    return 1.0 + level * rng.uniform(-1.0, 1.0, size=(n, 4))
