"""Seeded, deterministic measurement noise for ``simulate_tracking(..., measurement_noise=...)``."""

from __future__ import annotations

import math

import numpy as np

from ..util.checks import number, positive
from .defaults import MAX_NOISE_SAMPLES

__all__ = ["SensorNoise"]


class SensorNoise:
    """Deterministic, seeded noise on the joint readings: ``noise(t) -> (6,)`` array.

    Independent Gaussian samples ``w_k`` (``sigma_q`` on the angles,
    ``sigma_dq`` on the rates) at the instants ``t_k = k / rate``, held in one
    of two ways:

    - ``hold="zoh"``: piecewise constant, ``w_k`` on ``[t_k, t_{k+1})``, as a
      sampled sensor; the attribute ``period = 1 / rate`` makes
      :func:`simulation.simulate_tracking` cap the solver's step at it;
    - ``hold="spline"``: the uniform cubic B-spline with the ``w_k`` as
      control points, a C2, band-limited signal (its spectrum falls as
      ``sinc^4``; rms about 0.66 of ``sigma``) that an adaptive solver
      integrates without rejecting steps; ``period`` is ``None``.

    Parameters
    ----------
    sigma_q, sigma_dq : float
        Standard deviations of the samples (rad, rad/s).
    rate : float
        Sample rate (Hz).
    T : float
        Horizon (s); the sequence covers ``[0, T]`` (clamped outside).
    seed : int or sequence of int
        Seed of ``numpy.random.default_rng``: same seed, same sequence, in every process.
    hold : {"spline", "zoh"}
    """

    def __init__(self, sigma_q, sigma_dq, rate, T, seed, hold="spline"):
        if hold not in ("spline", "zoh"):
            raise ValueError(f"hold must be 'spline' or 'zoh', got {hold!r}")
        rate, T = positive("rate", rate, "Hz"), positive("T", T, "s")
        for name, v in (("sigma_q", sigma_q), ("sigma_dq", sigma_dq)):
            v = number(name, v)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        if T * rate > MAX_NOISE_SAMPLES:
            raise ValueError(f"rate = {rate:g} Hz over T = {T:g} s needs {T * rate:.3g} samples; at most "
                             f"{MAX_NOISE_SAMPLES:g} (rate <= {MAX_NOISE_SAMPLES / T:g} Hz)")
        self.sigma_q, self.sigma_dq, self.rate, self.T, self.seed, self.hold = (
            float(sigma_q), float(sigma_dq), rate, T, seed, hold)
        n = int(math.ceil(T * rate)) + 4
        rng = np.random.default_rng(seed)
        scale = np.array([sigma_q] * 3 + [sigma_dq] * 3, dtype=float)
        self.samples = rng.standard_normal((n, 6)) * scale
        self._h = 1.0 / self.rate
        if hold == "spline":
            # per-interval polynomial c0 + c1 u + c2 u^2 + c3 u^3 of the uniform cubic B-spline
            p0, p1, p2, p3 = self.samples[:-3], self.samples[1:-2], self.samples[2:-1], self.samples[3:]
            self._coef = np.stack([(p0 + 4 * p1 + p2) / 6, (p2 - p0) / 2, (p0 - 2 * p1 + p2) / 2,
                                   (-p0 + 3 * p1 - 3 * p2 + p3) / 6])
            self._last = self._coef.shape[1] - 1

    @property
    def period(self):
        """Hold time ``1 / rate`` for ``"zoh"`` (the solver's step cap), ``None`` for the smooth spline."""
        return self._h if self.hold == "zoh" else None

    def spline_coefficients(self):
        """The spline's per-interval coefficients ``c`` (4, intervals, 6): ``c0 + c1 u + c2 u^2 + c3 u^3`` on
        ``[k h, (k + 1) h)``, ``u = t / h - k``, ``h = 1 / rate`` (``"spline"`` only)."""
        if self.hold != "spline":
            raise ValueError("spline_coefficients: this noise is held as a zero-order hold, not a spline")
        return self._coef

    def __call__(self, t):
        s = min(max(float(t), 0.0), self.T) / self._h
        k = int(s)
        if self.hold == "zoh":
            return self.samples[k]
        k = min(k, self._last)
        u = s - k
        c = self._coef
        return c[0, k] + u * (c[1, k] + u * (c[2, k] + u * c[3, k]))

    def __repr__(self):
        return (f"SensorNoise(sigma_q={self.sigma_q:g}, sigma_dq={self.sigma_dq:g}, rate={self.rate:g}, "
                f"T={self.T:g}, seed={self.seed!r}, hold={self.hold!r})")
