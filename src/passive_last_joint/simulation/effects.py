"""The actuator and sensor effects of a closed loop (issue 24): delay, torque response, torque disturbance.

Three plain parameters of :func:`simulation.simulate_tracking` and
:func:`simulation.simulate_tracking_batch` (per run), checked by :func:`check_effects`:

- ``delay`` (s, >= 0): the controller reads the plant's state ``delay`` seconds late (before
  ``t = 0`` it reads the start state).  The sampled loop delays by a whole number of control
  periods (any other delay is refused: there is nothing to interpolate between samples); the
  compiled kernel reads its dense output ``delay`` seconds back (its steps are capped at ``delay``,
  the method of steps of a delay equation, so that state is always known);
- ``torque_response`` (k > 0): the actuators apply ``k`` times the commanded torque (after the
  torque limit clips the command);
- ``torque_disturbance``: a :class:`TorqueDisturbance`, added to the applied torques: a constant
  bias, seeded Gaussian noise held over each of its periods, seeded rectangular pulses.

Defaults ``0``, ``1`` and ``None`` leave every loop exactly as it was.  The record returned is
:class:`Effects`.  The sampled loop applies each period's exact mean of the disturbance (its
impulse over the period is the true one); the kernel applies the disturbance at each time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..util.checks import count, finite, number, positive

__all__ = ["Effects", "TorqueDisturbance", "check_effects", "NO_EFFECTS"]


@dataclass(frozen=True)
class Effects:
    """The checked effects of one run: ``delay`` (s), ``response`` (k), ``disturbance`` (or ``None``)."""

    delay: float = 0.0
    response: float = 1.0
    disturbance: object = None

    @property
    def none(self):
        """True when the loop runs as without effects (delay 0, k = 1, no disturbance)."""
        return self.delay == 0.0 and self.response == 1.0 and self.disturbance is None


NO_EFFECTS = Effects()


class TorqueDisturbance:
    """A seeded torque disturbance ``w(t) -> (n_active,)`` added to the applied torques.

    ``w(t) = bias + noise_k + pulses(t)``: ``noise_k`` independent Gaussian samples (``sigma``,
    N m) held over ``[k / rate, (k + 1) / rate)``; ``pulses`` rectangular pulses of height
    ``pulse_magnitude`` (N m) and width ``pulse_width`` (s), each on one active joint drawn at
    random with a random sign, starting at times uniform on ``[0, T - pulse_width]``.

    Parameters
    ----------
    T : float
        Horizon (s); the disturbance is held at its last value after it.
    sigma : float or n_active floats, optional
        Standard deviation of the held noise (N m), >= 0, per joint.
    rate : float, optional
        Hold rate of the noise (Hz).
    pulses : int, optional
        Number of pulses.
    pulse_magnitude : float or n_active floats, optional
        Height of a pulse on each joint (N m, >= 0).
    pulse_width : float, optional
        Width of each pulse (s, > 0 when there are pulses).
    bias : float or n_active floats, optional
        A constant torque (N m).
    seed : int, optional
        Seed of ``numpy.random.default_rng``: same seed, same disturbance.
    n_active : int, optional
        Number of actuated joints (2 for the 3R arm).
    """

    def __init__(self, T, *, sigma=0.0, rate=100.0, pulses=0, pulse_magnitude=0.0, pulse_width=0.0, bias=0.0,
                 seed=0, n_active=2):
        T, rate = positive("T", T, "s"), positive("rate", rate, "Hz")
        n_active = count("n_active", n_active)
        sigma, magnitude, b = (_per_joint(name, v, n_active) for name, v in
                               (("sigma", sigma), ("pulse_magnitude", pulse_magnitude), ("bias", bias)))
        for name, v in (("sigma", sigma), ("pulse_magnitude", magnitude)):
            if not np.all(v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v.tolist()}")
        pulse_width = number("pulse_width", pulse_width)
        pulses = count("pulses", pulses, minimum=0)
        if pulses and not 0 < pulse_width <= T:
            raise ValueError(f"pulse_width must be > 0 and at most T = {T:g} s when pulses > 0, got {pulse_width!r}")
        self.T, self.sigma, self.rate, self.pulses = T, sigma, rate, pulses
        self.pulse_magnitude, self.pulse_width, self.bias, self.seed = magnitude, float(pulse_width), b, seed
        self.n_active = n_active
        rng = np.random.default_rng(seed)
        n = int(math.ceil(T * rate)) + 1
        #: bias plus the held noise, one row per hold interval
        self.held = b + rng.standard_normal((n, n_active)) * sigma
        starts = rng.uniform(0.0, T - self.pulse_width, pulses) if pulses else np.zeros(0)
        joints = rng.integers(0, n_active, pulses)
        signs = rng.choice((-1.0, 1.0), pulses)
        #: each pulse as (start, end, joint, signed height)
        self.pulse_table = np.array([(s, s + self.pulse_width, j, g * magnitude[j])
                                     for s, j, g in zip(starts, joints, signs)], dtype=float).reshape(-1, 4)

    def __call__(self, t):
        k = min(int(max(float(t), 0.0) * self.rate), self.held.shape[0] - 1)
        w = self.held[k].copy()
        for s, e, j, a in self.pulse_table:
            if s <= t < e:
                w[int(j)] += a
        return w

    def mean(self, t0, t1):
        """The exact mean of ``w`` over ``[t0, t1]`` (the held value over a control period)."""
        if not t1 > t0:
            return self(t0)
        h = 1.0 / self.rate
        k0, k1 = int(t0 * self.rate), int(t1 * self.rate)
        last = self.held.shape[0] - 1
        total = np.zeros(self.n_active)
        for k in range(k0, k1 + 1):
            lo, hi = max(t0, k * h), min(t1, (k + 1) * h)
            if hi > lo:
                total += (hi - lo) * self.held[min(k, last)]
        for s, e, j, a in self.pulse_table:
            overlap = min(t1, e) - max(t0, s)
            if overlap > 0:
                total[int(j)] += overlap * a
        return total / (t1 - t0)

    def kernel_arrays(self):
        """``(held (m, n_active), 1 / rate, pulse_table (P, 4))`` for the compiled kernel."""
        return self.held, 1.0 / self.rate, self.pulse_table

    def __repr__(self):
        return (f"TorqueDisturbance(T={self.T:g}, sigma={self.sigma.tolist()}, rate={self.rate:g}, "
                f"pulses={self.pulses}, pulse_magnitude={self.pulse_magnitude.tolist()}, pulse_width={self.pulse_width:g}, "
                f"bias={self.bias.tolist()}, seed={self.seed!r})")


def _per_joint(name, value, n):
    """``value`` (a number or ``n`` numbers) as a finite array (n,), or a one-line ValueError."""
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise ValueError(f"{name} must be a number or {n} numbers, got {value!r}")
    try:
        v = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or {n} numbers, got {value!r}") from None
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def check_effects(delay, torque_response, torque_disturbance, T, n_active, rate=None):
    """The effects as :class:`Effects`, or a one-line ``ValueError`` naming the argument.

    ``rate``: the control rate of a sampled loop (Hz), whose delay must be a whole number of periods.
    """
    delay = float(finite("delay", number("delay", delay)))
    if delay < 0:
        raise ValueError(f"delay must be >= 0 s, got {delay:g}")
    if not delay < T:
        raise ValueError(f"delay must be shorter than the plan's T = {T:g} s, got {delay:g}")
    if rate is not None and delay > 0:
        periods = delay * rate
        if abs(periods - round(periods)) > 1e-9 * max(1.0, periods):
            raise ValueError(f"delay = {delay:g} s is {periods:.6g} control periods at {rate:g} Hz; a sampled loop "
                             "delays by a whole number of periods")
    k = positive("torque_response", torque_response)
    d = torque_disturbance
    if d is not None:
        if not isinstance(d, TorqueDisturbance):
            raise ValueError(f"torque_disturbance must be a TorqueDisturbance, got {type(d).__name__}")
        if d.n_active != n_active:
            raise ValueError(f"torque_disturbance must act on the arm's {n_active} active joints, got {d.n_active}")
        if not d.T >= T * (1 - 1e-12):
            raise ValueError(f"torque_disturbance covers [0, {d.T:g}] s only, shorter than the plan's T = {T:g} s")
    return Effects(delay=delay, response=k, disturbance=d)
