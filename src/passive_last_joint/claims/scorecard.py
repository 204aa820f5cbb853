"""The robustness scorecard's headline numbers (issue 24): the project's own findings, not the paper's.

The paper promises "exponentially stable" tracking of the CP error (section 4, the law (26)) under
the proviso that rho stays away from 0 "along the actual state trajectory" (section 5).  It scores
no perturbation.  These claims read :func:`studies.scorecard.scorecard` (the RealAIGym
"robustness v2" protocol on the numba batch) and :func:`studies.scorecard.mujoco_check` (its
subsample on MuJoCo at 1 kHz); all are in :data:`registry.OWN_FINDINGS`.
"""

from __future__ import annotations

from ..studies import scorecard as sc
from .registry import NOT_REPRODUCED, PARTLY, REPRODUCED, Claim

#: The mean score over the cases below which the scorecard says the law is not robust by the protocol.
ROBUST = 0.5


def _scores():
    card = sc.scorecard()
    return tuple((name, card.score(name), card.score(name, sc.STRICT)) for name in card.cases)


def _judge_scores(rows):
    """[Re]: every case scores at least :data:`ROBUST`; [~Re]: some do; [¬Re]: none (5 cm; 1 cm shown)."""
    good = [s >= ROBUST for _, s, _ in rows]
    verdict = REPRODUCED if all(good) else PARTLY if any(good) else NOT_REPRODUCED
    text = "; ".join(f"{n}: {100 * s:.0f} % (1 cm: {100 * t:.0f} %)" for n, s, t in rows)
    return verdict, f"overall scores (mean over six axes, 5 cm) {text}; robust if >= {100 * ROBUST:.0f} %"


def _delay_limits():
    table = sc.limits_table(sc.scorecard())
    return tuple((name, row["largest delay"]) for name, row in table.items())


def _judge_delay(rows):
    """[Re] when a 5 ms delay (a common robot's latency) still gives >= 50 % success in every case."""
    ok = [d >= 0.005 - 1e-12 for _, d in rows]
    verdict = REPRODUCED if all(ok) else PARTLY if any(ok) else NOT_REPRODUCED
    text = "; ".join(f"{n}: {1000 * d:.0f} ms" for n, d in rows)
    return verdict, f"largest delay with >= 50 % success: {text} (need 5 ms)"


def _mujoco():
    m = sc.mujoco_check()
    worst = max(abs(m.fractions(k)[0] - m.fractions(k)[1]) for k in m.keys)
    disagree = sum(int((m.batch[k] != m.mujoco[k]).sum()) for k in m.keys)
    return m.runs, sum(not m.agrees(k) for k in m.keys), float(worst), disagree


def _judge_mujoco(value):
    """[Re]: every (case, axis) pair of the subsample agrees within 2 points or within both intervals (12 pairs);
    [~Re]: all but one; [¬Re]: more fail."""
    runs, failing, worst, disagree = value
    verdict = REPRODUCED if failing == 0 else PARTLY if failing == 1 else NOT_REPRODUCED
    return verdict, (f"{runs} runs on MuJoCo at 1 kHz: {failing} of the (case, axis) fractions outside 2 points and "
                     f"the intervals; largest gap {100 * worst:.1f} points; {disagree} runs judged differently")


CLAIMS = (
    Claim("scorecard-overall",
          "Exponentially stable tracking (the law (26)) scores at least 50 % on RealAIGym's robustness-v2 axes "
          "(model, velocity noise, torque noise, torque response, delay, torque pulses) in every case",
          "sec. 4, eq. (26); sec. 5", _scores, _judge_scores, NOT_REPRODUCED, evidence="simulation",
          mutate=lambda rows: tuple((n, 1.0, 1.0) for n, _, _ in rows)),
    Claim("scorecard-delay",
          "The tracking law tolerates a 5 ms measurement delay (>= 50 % success) in every case",
          "sec. 5", _delay_limits, _judge_delay, PARTLY, evidence="simulation",
          mutate=lambda rows: tuple((n, 1.0) for n, _ in rows)),
    Claim("scorecard-mujoco",
          "The scorecard's success fractions hold on MuJoCo at 1 kHz (within 2 points or the intervals)",
          "sec. 5", _mujoco, _judge_mujoco, PARTLY, evidence="simulation",
          mutate=lambda v: (v[0], v[1] + 2, 0.5, v[3])),
)
