"""The defaults of every closed loop and replay, in one place (the docs cite this module).

Every engine of :func:`simulation.simulate_tracking` (scipy, the compiled numba kernel, MuJoCo),
the batch :func:`simulation.simulate_tracking_batch` and the open-loop replay take their
defaults from here; nothing else types them.

The batch has its own tolerance and number of output points on purpose: it runs 10^4 plants at
once (chapter 10), where 1001 output times of 10^4 runs would take 1.6 GB and rtol = 1e-7 is what
the study checks against 1e-9 (:func:`studies.robustness.tolerance_check`).
"""

from __future__ import annotations

__all__ = ["POLES", "JOINT_POLES", "RTOL", "ATOL", "METHOD", "KERNEL_METHOD", "RHO_MIN", "BLOWUP", "MAX_NFEV",
           "OUTPUT_POINTS", "BATCH_RTOL", "BATCH_ATOL", "BATCH_OUTPUT_POINTS", "ELBOW", "KINEMATIC",
           "MAX_CONTROL_PERIODS", "MIN_CONTROL_PERIODS", "MAX_NOISE_SAMPLES"]

#: Eigenvalues of each CP error chain of the law (26): the paper's fourfold -2.
POLES = (-2.0, -2.0, -2.0, -2.0)
#: Eigenvalues of each redundant joint's PD error (arms with more than three joints).
JOINT_POLES = (-2.0, -2.0)
#: Integrator tolerances of a single run (relative, absolute).
RTOL, ATOL = 1e-9, 1e-9
#: ``solve_ivp`` method of a single scipy run; the compiled kernel integrates Dormand-Prince 5(4) (RK45).
METHOD, KERNEL_METHOD = "DOP853", "RK45"
#: A run stops with status ``"singular"`` when |rho| falls below this (m/s^2).
RHO_MIN = 1e-6
#: A run stops with status ``"diverged"`` when a state component exceeds this.
BLOWUP = 1e6
#: A run stops with status ``"stalled"`` after this many right-hand-side evaluations.
MAX_NFEV = 50_000
#: Output times of a single run (uniform on [0, T]).
OUTPUT_POINTS = 1001
#: Tolerances and output times of a batch (see the module docstring).
BATCH_RTOL, BATCH_ATOL, BATCH_OUTPUT_POINTS = 1e-7, 1e-7, 201
#: The elbow event of the 3R arm: |sin q2| below this is the singularity.
ELBOW = 1e-6
#: The kinematic event of any arm: |det Jt| below this is the singularity.
KINEMATIC = 1e-6
#: A sampled (sample-and-hold) controller may take at most this many control periods over a plan;
#: a ``control_rate`` that needs more is refused before anything is allocated.
MAX_CONTROL_PERIODS = 10**6
#: ... and at least this many (a coarser rate is not a digital controller of this plan).
MIN_CONTROL_PERIODS = 10
#: :class:`simulation.SensorNoise` holds at most this many samples (48 MB).
MAX_NOISE_SAMPLES = 10**6
