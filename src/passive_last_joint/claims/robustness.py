"""Claims on the robustness of the tracking law (chapter 10): model mismatch, noise, torque limits.

The paper makes no quantitative robustness claim.  Section 5 says that feedback
"must be used to alleviate the effects of an initial state error and of
different kinds of perturbations", that the tracking error converges
"provided that the regularity condition rho != 0 is satisfied ... along the
actual state trajectory of the closed-loop system", and section 2.1 that the
linearizing approach allows "the rejection of exogenous disturbances".  (The
paper has no section 5.1.2; the tracking results are in 5.1.1.)  The claims
below put numbers on those sentences; every measurement reads the cached
:func:`robustness.study` (seeded, the chapter's object): the mismatch curves (10^4 runs per
case, Wilson 95 % intervals), the (m3, l3) map and the torque-limit curve come from its batches
(``Study.batch``, :mod:`studies.monte_carlo`).
"""

from __future__ import annotations

import numpy as np

from ..studies import monte_carlo as mc
from ..studies import robustness as rb
from .registry import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, past, scaled  # noqa: F401

#: "Small" error after the transient: 1 cm.
SMALL = 0.01
#: "Rare" failure: the upper end of the Wilson 95 % interval of the failure probability below 1 in 20.
RARE = 0.05


def _mismatch(case):
    def measure():
        return tuple((r["level"], r["n"], r["failed"], r["p_singular"], r["median_late"])
                     for r in rb.study().batch.curves[case].curve())
    return measure


def _judge_mismatch(rows):
    """[Re]: up to +-5 % failures are rare (Wilson upper bound < 1 in 20) and the median late error < 1 cm;
    [~Re]: failures are rare at the smallest level; [¬Re]: not even that."""
    def rare(r):
        return mc.wilson(r[2], r[1])[1] < RARE

    upto5 = [r for r in rows if r[0] <= 0.05 + 1e-12]
    if all(rare(r) and r[4] < SMALL for r in upto5):
        verdict = REPRODUCED
    elif rare(rows[0]):
        verdict = PARTLY
    else:
        verdict = NOT_REPRODUCED
    parts = []
    for lv, n, failed, sing, med in rows:
        lo, hi = mc.wilson(failed, n)
        parts.append(f"±{100 * lv:g} %: {100 * failed / n:.2g} % of {n} failed [{100 * lo:.2g}, {100 * hi:.2g}] %, "
                     f"{100 * sing:.2g} % singular, median late CP error {med * 100:.2g} cm")
    return verdict, "; ".join(parts)


def _break_mismatch(rows):
    """Every run fails (or, for a failing verdict, every run completes with no error)."""
    if _judge_mismatch(rows)[0] == NOT_REPRODUCED:
        return tuple((lv, n, 0, 0.0, 0.0) for lv, n, *_ in rows)
    return tuple((lv, n, n, 1.0, med) for lv, n, _, _, med in rows)


def _map(case):
    def measure():
        m = rb.study().batch.maps[case]
        k = len(m["m3"]) // 2
        return (tuple(m["m3"]), tuple(int(v) for v in m["status"][:, k]), tuple(int(v) for v in m["status"][k, :]),
                float(m["min_abs_rho"][m["status"] == 0].min()), float((m["status"] == 0).mean()))
    return measure


def _completed_span(factors, status):
    """The interval of factors around 1 (the middle) where every run completed, ``(lo, hi)``; ``(1, 1)`` if none."""
    k = len(factors) // 2
    if status[k] != 0:
        return 1.0, 1.0
    a = b = k
    while a > 0 and status[a - 1] == 0:
        a -= 1
    while b < len(status) - 1 and status[b + 1] == 0:
        b += 1
    return factors[a], factors[b]


def _judge_map(value):
    """[Re]: along both axes through the nominal plant every run within +-5 % completes; [~Re]: within +-1 %."""
    factors, m3_status, l3_status, min_rho, share = value
    spans = [_completed_span(factors, s) for s in (m3_status, l3_status)]
    reach = min(min(1 - lo, hi - 1) for lo, hi in spans)
    verdict = REPRODUCED if reach >= 0.05 - 1e-9 else PARTLY if reach >= 0.01 - 1e-9 else NOT_REPRODUCED
    (m_lo, m_hi), (l_lo, l_hi) = spans
    return verdict, (f"with l3 exact every run completes for m3 factors in [{m_lo:.2f}, {m_hi:.2f}]; with m3 exact "
                     f"for l3 factors in [{l_lo:.2f}, {l_hi:.2f}]; {100 * share:.0f} % of the "
                     f"{len(factors)}x{len(factors)} map completes, the completed runs keep min |rho| >= {min_rho:.2g}")


def _break_map(value):
    """The plant next to the nominal one on the l3 axis fails (or, for a failing verdict, every plant completes)."""
    factors, m3_status, l3_status, min_rho, share = value
    if _judge_map(value)[0] == NOT_REPRODUCED:
        return factors, (0,) * len(factors), (0,) * len(factors), min_rho, 1.0
    k = len(factors) // 2
    return factors, m3_status, tuple(1 if j == k + 1 else v for j, v in enumerate(l3_status)), min_rho, share


def _saturation_scale():
    rows = rb.study().batch.limits["zero-gravity"].curve()
    return tuple((r["level"], r["n"], r["failed"], round(r["p_singular"] * r["n"])) for r in rows)


def _judge_saturation_scale(rows):
    """[Re] when, at 90 % of the free peak, most runs meet rho = 0 (Wilson lower bound of the share > 1/2)."""
    by = {round(lv, 6): (n, failed, sing) for lv, n, failed, sing in rows}
    n, failed, sing = by[0.9]
    lo, hi = mc.wilson(sing, n)
    n1, f1, _ = by[1.0]
    lo1, hi1 = mc.wilson(f1, n1)
    return (REPRODUCED if lo > 0.5 else NOT_REPRODUCED), (
        f"plants within ±{100 * mc.LIMIT_MISMATCH:g} %, torques clipped at 90 % of the nominal free peak: "
        f"{100 * sing / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] % of {n} runs meet rho = 0; at 100 % still "
        f"{100 * f1 / n1:.0f} % [{100 * lo1:.0f}, {100 * hi1:.0f}] % fail")


def _break_saturation_scale(rows):
    """No run meets rho = 0 (or, for a failing verdict, every run does)."""
    every = _judge_saturation_scale(rows)[0] == NOT_REPRODUCED
    return tuple((lv, n, failed, n if every else 0) for lv, n, failed, _ in rows)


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
          _judge_mismatch, PARTLY, evidence="simulation", mutate=_break_mismatch),
    Claim("robust-mismatch-inverted", "Feedback alleviates perturbations, with or without gravity: the slow "
          "inverted transfer tolerates plant mass and l3 (K) mismatch", "sec. 5 (tracking), 5.2.1",
          _mismatch("inverted-slow"), _judge_mismatch, PARTLY, evidence="simulation", mutate=_break_mismatch),
    Claim("robust-noise", "Measurement noise on the joint readings leaves a bounded tracking error, in "
          "proportion to the noise", "sec. 5 (tracking): 'different kinds of perturbations'", _noise,
          _judge_noise, REPRODUCED, evidence="simulation", mutate=scaled(10.0, 0, 1, 1, 2)),
    Claim("robust-saturation", "Convergence needs rho != 0 along the actual closed-loop motion, not only along "
          "the plan: torque saturation drives rho to 0", "sec. 5, before 5.1", _saturation, _judge_saturation,
          REPRODUCED, evidence="simulation", mutate=past(1e-5, 2)),
    Claim("robust-map-zero-g", "Feedback alleviates perturbations: around the nominal plant, the zero-gravity "
          "tracking completes for m3 and l3 (K) mismatch (the (m3, l3) map)", "sec. 5 (tracking)",
          _map("zero-gravity"), _judge_map, PARTLY, evidence="simulation", mutate=_break_map),
    Claim("robust-map-inverted", "Feedback alleviates perturbations: around the nominal plant, the slow inverted "
          "transfer completes for m3 and l3 (K) mismatch (the (m3, l3) map)", "sec. 5 (tracking), 5.2.1",
          _map("inverted-slow"), _judge_map, REPRODUCED, evidence="simulation", mutate=_break_map),
    Claim("robust-saturation-scale", "Convergence needs rho != 0 along the actual closed-loop motion: on slightly "
          "perturbed plants, torque saturation drives most zero-gravity runs to rho = 0", "sec. 5, before 5.1",
          _saturation_scale, _judge_saturation_scale, REPRODUCED, evidence="simulation",
          mutate=_break_saturation_scale),
)
