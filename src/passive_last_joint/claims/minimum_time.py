"""Claims beyond the paper (issue 22, the minimum-time chapter): how fast the paper's arm can make its transfers.

Measured through :mod:`studies.minimum_time`: the minimum-time plans under the paper plans' own peak
torques, re-checked on a denser grid by the plan's public route, run on MuJoCo with the motors clamped,
and set against the general optimal-control solver.
"""

from __future__ import annotations

import numpy as np

from ..studies import minimum_time as S
from .registry import NOT_REPRODUCED, REPRODUCED, Claim, scaled

#: Final CP error a MuJoCo run may end with (m).
CP_TOLERANCE = 5e-3
#: The richer output must be at least this much shorter than the paper's plan time-scaled (zero gravity).
SHORTER = 0.30
#: Our T* may exceed the OCP's by at most this fraction.
OCP_TOLERANCE = 0.05
#: Points of the dense re-check per plan.
DENSE = 20001


def _plans():
    return [(n, m) for n in S.CASES for m in ("septic", "spline")]


def _dense():
    """Per plan: ``max |tau_j| / ((1 - headroom) L_j)`` (the limits it was planned against) on a dense uniform grid by
    ``Arm3R.nominal_torques`` on ``plan.sample`` (the public route, with theta unwrapped), and ``min |rho| / margin``
    (exact)."""
    out = {"torque": [], "rho": []}
    for n, m in _plans():
        c = S.case(n)
        r = S.solve(n, m)[0]
        p = r.plan
        t = np.linspace(0.0, p.T, DENSE)
        tau = c.arm.nominal_torques(p, t)
        out["torque"].append(float(np.max(np.abs(tau).max(axis=0) / ((1 - r.headroom) * np.asarray(c.torque_limit)))))
        out["rho"].append(float(p.min_abs_rho()[0] / c.rho_margin))
    return out


def _judge_dense(v):
    ok = max(v["torque"]) <= 1.0 and min(v["rho"]) >= 1.0
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"{len(v['torque'])} minimum-time plans (3 cases, septic and spline), {DENSE} points each: max |tau_j| / "
        f"((1 - headroom) L_j) = "
        f"{max(v['torque']):.6f}, min |rho| / margin = {min(v['rho']):.4f} (exact)")


def _mujoco():
    runs = {f"{n}/{m}": S.mujoco_check(n, m) for n, m in _plans()}
    return {"errors": [e for _, e, _, _ in runs.values()],
            "completed": [r.status == "completed" for r, _, _, _ in runs.values()],
            "saturated": [s for _, _, s, _ in runs.values()], "feedback": [f for _, _, _, f in runs.values()],
            "names": list(runs)}


def _judge_mujoco(v):
    ok = all(v["completed"]) and max(v["errors"]) <= CP_TOLERANCE
    text = ", ".join(f"{k} {1e3 * e:.2f} mm" for k, e in zip(v["names"], v["errors"]))
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"final CP error on MuJoCo at {S.CONTROL_RATE:g} Hz, motors clamped at the limits: {text} (tolerance "
        f"{1e3 * CP_TOLERANCE:g} mm); completed {sum(v['completed'])} of {len(v['completed'])}; samples at the "
        f"clamp up to {100 * max(v['saturated']):.1f} %; plans made with {100 * S.HEADROOM:g} % of each limit left to the "
        f"feedback, which asked for up to {100 * max(v['feedback']):.1f} % of a limit on top of the plan's torque")


def _richer():
    return {"ratio": S.solve("zero", "spline")[0].T / S.solve("zero", "time-scaled")[0].T,
            "T": (S.solve("zero", "time-scaled")[0].T, S.solve("zero", "spline")[0].T)}


def _judge_richer(v):
    ok = v["ratio"] <= 1 - SHORTER
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"zero-gravity transfer under the paper plan's peaks: T* = {v['T'][1]:.3f} s (spline) against {v['T'][0]:.3f} s "
        f"(the paper's plan time-scaled), {100 * (1 - v['ratio']):.0f} % shorter (needed {100 * SHORTER:.0f} %)")


def _ocp_rho():
    out = {}
    for n in S.CASES:
        r = S.ocp_comparison(n)["rho_free"]
        out[n] = float(r.min() * r.max())          # < 0: rho takes both signs
    return out


def _judge_ocp_rho(v):
    ok = all(x < 0 for x in v.values())
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        "OCP without rho: min rho * max rho along the solution = " + ", ".join(f"{k} {x:.3g}" for k, x in v.items())
        + " (m^2/s^4; < 0: it crosses the singularity rho = 0)")


def _ocp_time():
    out = {}
    for n in S.CASES:
        o = S.ocp_comparison(n)
        out[n] = (min(o["ours"].values()), o["rho"].T, o["free"].T)
    return {"ratio": [a / b for a, b, _ in out.values()], "T": out}


def _judge_ocp_time(v):
    ok = max(v["ratio"]) <= 1 + OCP_TOLERANCE
    text = "; ".join(f"{k}: ours {a:.3f} s, OCP with rho at its nodes {b:.3f} s, OCP without rho {c:.3f} s"
                     for k, (a, b, c) in v["T"].items())
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"{text}; ours / OCP = {', '.join(f'{r:.2f}' for r in v['ratio'])} (target <= {1 + OCP_TOLERANCE:g})")


CLAIMS = (
    Claim("mt-feasible", "Every minimum-time plan keeps |tau_j| <= L_j and |rho| >= the margin along the whole "
          "motion (re-checked on a dense grid by the public route)", "sec. 6.1 (beyond the paper)", _dense,
          _judge_dense, REPRODUCED, evidence="independent computation", mutate=scaled(1.01, "torque")),
    Claim("mt-mujoco", "Every minimum-time plan runs on MuJoCo with the motors clamped at the limits and ends "
          "within 5 mm of the goal's CP", "sec. 6.1 (beyond the paper)", _mujoco, _judge_mujoco, REPRODUCED,
          evidence="simulation", mutate=scaled(1e4, "errors")),
    Claim("mt-richer", "On the zero-gravity transfer the richer flat output is at least 30 % faster than the "
          "paper's plan time-scaled to the same limits", "sec. 6.1 (beyond the paper)", _richer, _judge_richer,
          REPRODUCED, evidence="independent computation", mutate=lambda v: {**v, "ratio": 1.0}),
    Claim("mt-ocp-rho", "A general optimal-control solver, not told about the singularity, crosses rho = 0 on every "
          "case", "sec. 6.1 (beyond the paper)", _ocp_rho, _judge_ocp_rho, REPRODUCED,
          evidence="independent computation", mutate=lambda v: {k: abs(x) + 1.0 for k, x in v.items()}),
    Claim("mt-ocp-time", "Our T* is within 5 % of the OCP's (told about rho at its nodes) or shorter",
          "sec. 6.1 (beyond the paper)", _ocp_time, _judge_ocp_time, NOT_REPRODUCED,
          evidence="independent computation", mutate=scaled(0.5, "ratio")),
)
