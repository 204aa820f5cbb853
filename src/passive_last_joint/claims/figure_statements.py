"""Claims on what the paper says about Figs. 3, 10 and 14 and the tracking start of section 5.1.1.

Measured by :mod:`studies.figure_checks`.
"""

from __future__ import annotations

import math

import numpy as np

from ..studies import figure_checks as fc
from .registry import NOT_REPRODUCED, REPRODUCED, Claim

__all__ = ["CLAIMS", "expected_tracking_start"]

_TOL_LOOP = 1e-9


def _judge_loop(errors):
    worst = max(e for per_g0 in errors.values() for e in per_g0)
    ok = worst <= _TOL_LOOP
    runs = "; ".join(f"g0 = {g0:g}: {', '.join(f'{e:.1e}' for e in per_g0)}" for g0, per_g0 in errors.items())
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"the printed (15) and (21) (with the printed A, b) and (17)-(18) closed around the derived (12), v constant, "
        f"T = 1 s, from (xi0, eta0) = (2, 0) and (-1.5, 0.4): flat coordinates at T minus the chain of "
        f"integrators {runs} (tolerance {_TOL_LOOP:g})")


def _judge_fig10(value):
    diff, peak, passive = value
    ok = diff <= 1e-9 * peak and passive <= 1e-9 * peak
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"inverted transfer T = 1 s: torques by inverse dynamics (6) and by (10)-(8) differ by {diff:.1e} N m "
        f"(peak {peak:.0f} N m); the passive joint's torque by (6) is {passive:.1e} N m")


def _judge_fig14(m):
    ok = m["min_sin_q2"] > 0.05 and m["reach"] < 1.0 and m["passive"] < 1e-9     # the round trip holds by construction
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"swing-up by kinematic inversion: |sin q2| >= {m['min_sin_q2']:.2f} (no elbow singularity); the base "
        f"stays within {100 * m['reach']:.0f} % of l1 + l2; the passive joint's torque by inverse dynamics (6) "
        f"along the inverted motion {m['passive']:.1e} N m (forward kinematics returns the link's motion to "
        f"{m['round_trip']:.1e}, by construction, not judged)")


def _judge_arms(ms):
    ok = all(m["min_sin_q2"] > 0.05 and m["reach"] < 1.0 and m["passive"] < 1e-9 * m["peak"] for m in ms.values())
    return (REPRODUCED if ok else NOT_REPRODUCED), "; ".join(
        f"Fig. {fig}: |sin q2| >= {m['min_sin_q2']:.2f}, base within {100 * m['reach']:.0f} % of l1 + l2, passive "
        f"torque by (6) {m['passive']:.1e} N m (peak active {m['peak']:.0f} N m)" for fig, m in ms.items()) + (
        " (no elbow singularity, within reach, and the inverted joint motion satisfies the passive joint's "
        "equation of (6) to 1e-9 of the peak torque)")


def _judge_stick(v):
    slow, fast = v["slow"], v["fast"]
    forward = slow["direction"] * slow["lean_first"] < 0 < slow["direction"] * slow["lean_last"]
    ok = forward and slow["quasi_static_gap"] < slow["tilt"] and fast["quasi_static_gap"] >= fast["tilt"]
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"slow transfer (T = 5 s) towards +x: the link leans forward by {-slow['lean_first']:.2f} deg on average "
        f"over the first quarter and backward by {slow['lean_last']:.2f} deg over the last, as a stick balanced "
        f"on an accelerating hand; a stick at rest on the moving base (ddtheta = 0 in (11)) predicts its theta to "
        f"{slow['quasi_static_gap']:.2f} deg, less than its largest tilt {slow['tilt']:.2f} deg; at T = 1 s that "
        f"model misses by {fast['quasi_static_gap']:.0f} deg, more than the tilt {fast['tilt']:.0f} deg: the "
        f"balancing is quasi-static only in the slow translation")


def expected_tracking_start():
    """``y_d(0) - y(0)`` and ``ydd_d(0) - ydd(0)`` from (13) and (16) by hand, g0 = 0.

    Desired start ``(0.5, 1, 0)``, actual ``(0.5, 0.9, 15 deg)``, both at rest, ``xi = -0.1``:
    ``e = (K (1 - cos 15), 0.1 - K sin 15)``, ``e'' = xi (1 - cos 15, -sin 15)``.  Every number is the one
    printed in 5.1.1 (``K = 2/3``, ``xi(0) = -0.1 m/s^2``, ``theta(0) = 15 deg``), not read from
    :mod:`paper`'s case data: a mistyped case number is then told from the paper's (issue 20).
    """
    K, xi, a = 2.0 / 3.0, -0.1, math.radians(15.0)
    e = np.array([K * (1 - math.cos(a)), 0.1 - K * math.sin(a)])
    return e, np.array([xi * (1 - math.cos(a)), -xi * math.sin(a)])


def _judge_start(value):
    simulated, e0 = value
    e, edd = expected_tracking_start()
    err = max(float(np.abs(simulated - e).max()), float(np.abs(e0[0] - e).max()), float(np.abs(e0[2] - edd).max()),
              float(np.abs(e0[[1, 3]]).max()))
    ok = err < 1e-12
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"e(0) = ({simulated[0]:.5f}, {simulated[1]:.5f}) m in the closed-loop run; by hand "
        f"(K (1 - cos 15 deg), 0.1 - K sin 15 deg) = ({e[0]:.5f}, {e[1]:.5f}) m; e''(0) = "
        f"({e0[2, 0]:.5f}, {e0[2, 1]:.5f}) m/s^2, e'(0) = e'''(0) = 0 (largest difference {err:.1e})")


CLAIMS = (
    Claim("fig3-controller", "Fig. 3: the controller (15), (17), (18), (21) linearizes (12), from any compensator "
          "initialisation, with and without gravity", "sec. 4, Fig. 3", fc.printed_controller_loops, _judge_loop,
          REPRODUCED, evidence="simulation",
          mutate=lambda e: {g0: tuple(v + 1e-6 for v in per_g0) for g0, per_g0 in e.items()}),
    Claim("fig10-torques", "Fig. 10: the nominal torques of the inverted transfer follow from inverse dynamics (6)",
          "sec. 5.2.1, Fig. 10, footnote 3", fc.inverse_dynamics_agreement, _judge_fig10, REPRODUCED,
          evidence="independent computation", mutate=lambda v: (v[1] * 1e-3, v[1], v[2])),
    Claim("fig14-arm", "Fig. 14: the 3R arm performs the swing-up by kinematic inversion", "sec. 5.2.1, Fig. 14",
          fc.arm_motion, _judge_fig14, REPRODUCED, evidence="independent computation",
          mutate=lambda m: {**m, "min_sin_q2": 0.0}),
    Claim("figs5-9-11-arm", "Figs. 5, 9 and 11: the 3R arm performs the zero-gravity and both inverted transfers by "
          "kinematic inversion", "sec. 5.1.1, Fig. 5; sec. 5.2.1, Figs. 9 and 11", fc.arm_motions, _judge_arms,
          REPRODUCED, evidence="independent computation",
          mutate=lambda ms: {f: {**m, "passive": m["peak"]} for f, m in ms.items()}),
    Claim("fig11-stick", "Slow inverted transfer: the third link stays close to the vertical, mimicking the natural "
          "balancing of a stick during a slow translation (it leans into the acceleration)", "sec. 5.2.1, Fig. 11",
          fc.stick_balances, _judge_stick, REPRODUCED, evidence="independent computation",
          mutate=lambda v: {**v, "slow": {**v["slow"], "lean_first": -v["slow"]["lean_first"]}}),
    Claim("tracking-start", "Tracking test of 5.1.1: the start (0.5, 0.9, 15 deg) at rest gives the CP error "
          "(K (1 - cos 15), 0.1 - K sin 15)", "sec. 5.1.1, Fig. 7", fc.tracking_start_error, _judge_start,
          REPRODUCED, evidence="derivation", mutate=lambda v: (v[0] * 1.01, v[1])),
)
