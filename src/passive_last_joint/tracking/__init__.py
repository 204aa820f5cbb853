"""Layer 3, the tracking law: gains of (26) by pole placement, and the linear error dynamics it imposes.

- :mod:`.law`: :func:`tracking_gains` (python-control ``acker``), the chain of integrators (22),
  the reduced closed loop, PD gains of redundant joints;
- :mod:`.error_dynamics`: the CP error as a python-control system, its prediction from the
  initial state alone, decay fits, other gain designs (Butterworth, LQR).
"""

from .law import chain_of_integrators, characteristic_polynomial, joint_gains, reduced_closed_loop_rhs, tracking_gains

__all__ = ["chain_of_integrators", "characteristic_polynomial", "joint_gains", "reduced_closed_loop_rhs",
           "tracking_gains"]
