"""Claims on the robustness of the tracking law (chapter 10): model mismatch, noise, torque limits.

The paper makes no quantitative robustness claim.  Section 5 says that feedback
"must be used to alleviate the effects of an initial state error and of
different kinds of perturbations", that the tracking error converges
"provided that the regularity condition rho != 0 is satisfied ... along the
actual state trajectory of the closed-loop system", and section 2.1 that the
linearizing approach allows "the rejection of exogenous disturbances".  (The
paper has no section 5.1.2; the tracking results are in 5.1.1.)  The claims
below put numbers on those sentences; every measurement reads the cached
:func:`robustness.study` (seeded, the chapter's object).
"""

from __future__ import annotations

import numpy as np

from ..studies import robustness as rb
from .registry import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, past, scaled  # noqa: F401

#: "Small" error after the transient: 1 cm.
SMALL = 0.01


def _mismatch(case):
    def measure():
        return tuple((r["level"], r["completed"], r["singular"], r["median_late"], r["max_late"])
                     for r in rb.study().table("mismatch", case))
    return measure


def _judge_mismatch(rows):
    """[Re]: every run up to +-5 % completes with late error < 1 cm; [~Re]: every run at the smallest level
    completes (bounded error) but not up to 5 %; [¬Re]: not even that."""
    upto5 = [r for r in rows if r[0] <= 0.05 + 1e-12]
    smallest = rows[0]
    if all(r[1] == 1.0 and r[4] < SMALL for r in upto5):
        verdict = REPRODUCED
    elif smallest[1] == 1.0:
        verdict = PARTLY
    else:
        verdict = NOT_REPRODUCED
    text = "; ".join(f"±{100 * lv:g} %: {100 * c:.0f} % completed, {100 * s:.0f} % singular, "
                     f"median late CP error {med * 100:.2g} cm" for lv, c, s, med, _ in rows)
    return verdict, text


def _noise():
    st = rb.study()
    out = []
    for case in rb.CASES:
        rows = st.table("noise", case)
        out.append((case, tuple((r["level"], r["completed"], r["median_late"]) for r in rows)))
    return tuple(out)


def _judge_noise(value):
    """[Re] when every noisy run completes and the late error grows in proportion to the noise
    (ratio of the median late errors within a factor 3 of the ratio of the sigmas)."""
    ok, parts = True, []
    for case, rows in value:
        (s0, c0, e0), (s1, c1, e1) = rows[0], rows[-1]
        ratio = e1 / e0
        ok &= c0 == 1.0 and c1 == 1.0 and (s1 / s0) / 3 <= ratio <= 3 * (s1 / s0)
        parts.append(f"{case}: sigma_q {s0:g} -> {s1:g} rad, all completed, median late CP error "
                     f"{e0 * 1e3:.2f} -> {e1 * 1e3:.2f} mm (x{ratio:.1f})")
    return (REPRODUCED if ok else NOT_REPRODUCED), "; ".join(parts)


def _saturation():
    st = rb.study()
    r = st.limit_results[("zero-gravity", 0.9)]
    completes = [lv for lv in rb.LIMIT_LEVELS if st.rate("limit", "zero-gravity", lv) == 1.0]
    xi0 = float(r.xi[0])
    nominal_rho = float(np.abs(st.nominal["zero-gravity"].rho).min())
    return r.status, float(r.t_stop), float(np.abs(r.rho[-1])), xi0, min(completes), nominal_rho


def _judge_saturation(value):
    status, t_stop, rho_end, xi0, lowest, nominal_rho = value
    ok = status == "singular" and rho_end < 1e-5
    return (REPRODUCED if ok else NOT_REPRODUCED), (
        f"torques clipped at 90 % of the free peak: rho = xi goes from {xi0:+.2f} to 0 at t = {t_stop:.2f} s "
        f"(status '{status}'), although the unclipped run keeps |rho| >= {nominal_rho:.3f}; "
        f"the lowest limit that completes is {100 * lowest:.0f} % of the free peak")


CLAIMS = (
    Claim("robust-mismatch-zero-g", "Feedback alleviates perturbations: the zero-gravity tracking of sec. 5.1.1 "
          "tolerates plant mass and l3 (K) mismatch", "sec. 5 (tracking); sec. 2.1", _mismatch("zero-gravity"),
          _judge_mismatch, PARTLY, evidence="simulation", mutate=scaled(0.5, 0, 1)),
    Claim("robust-mismatch-inverted", "Feedback alleviates perturbations, with or without gravity: the slow "
          "inverted transfer tolerates plant mass and l3 (K) mismatch", "sec. 5 (tracking), 5.2.1",
          _mismatch("inverted-slow"), _judge_mismatch, PARTLY, evidence="simulation", mutate=scaled(0.5, 0, 1)),
    Claim("robust-noise", "Measurement noise on the joint readings leaves a bounded tracking error, in "
          "proportion to the noise", "sec. 5 (tracking): 'different kinds of perturbations'", _noise,
          _judge_noise, REPRODUCED, evidence="simulation", mutate=scaled(10.0, 0, 1, 1, 2)),
    Claim("robust-saturation", "Convergence needs rho != 0 along the actual closed-loop motion, not only along "
          "the plan: torque saturation drives rho to 0", "sec. 5, before 5.1", _saturation, _judge_saturation,
          REPRODUCED, evidence="simulation", mutate=past(1e-5, 2)),
)
