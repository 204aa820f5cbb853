"""The reference engine of :func:`simulation.simulate_tracking_batch`: the Dormand-Prince 5(4) pair over numpy arrays.

All active runs take one common step; the largest of their error norms (each the RMS norm of
``simulate_tracking(method="RK45")``) controls it, so every run meets its tolerance at least as
well as alone.  Initial step: the smallest of the runs'.  Events per run, located on the dense
output by bisection; a run with a terminal event freezes and leaves the active set.  The
evaluation budget counts the common steps' evaluations, rejected steps included.  A run whose slope is
not finite at a phase's start freezes there as ``diverged``; a step that is not finite fails the
runs still active (as the kernel's "step size too small").  Same arguments and output arrays as
:func:`simulation.batch_kernel.run_batch` (the compiled engine, which the tests compare with this).
"""

from __future__ import annotations

import numpy as np

from ..maps.generated import closed_loop_arrays, forward_dynamics_arrays
from .batch_kernel import ELBOW, MAX_FACTOR, MIN_FACTOR, RK_A, RK_B, RK_C, RK_E, RK_P, SAFETY
from .reference import flat_at

__all__ = ["run_batch"]

EPS = np.finfo(float).eps


class _Loop:
    """The closed loop of a set of runs: state derivative, applied torques, rho."""

    def __init__(self, D, starts, durations, T, ctrl, plants, limits, noise_c, noise_h):
        self.D, self.starts, self.durations, self.T = D, starts, durations, T
        self.ctrl, self.plants, self.limits = tuple(ctrl.tolist()), plants, limits
        self.noise_c, self.noise_h, self.g0 = noise_c, noise_h, float(ctrl[-1])
        self.loop, self.forward = closed_loop_arrays(), forward_dynamics_arrays()

    def __call__(self, t, Z, idx):
        """``(f, tau, rho)`` for the runs ``idx`` at states ``Z`` (len(idx), 8)."""
        yd = flat_at(t, self.D, self.starts, self.durations, self.T)
        P = self.plants[idx]
        noisy = self.noise_h[idx, 1] > 0
        M = Z
        if noisy.any():          # the controller reads the state plus the spline noise (SensorNoise)
            h = np.where(noisy, self.noise_h[idx, 1], 1.0)
            s = np.minimum(np.maximum(t, 0.0), self.noise_h[idx, 0]) / h
            k = np.minimum(s.astype(int), self.noise_c.shape[2] - 1)
            u = (s - k)[:, None]
            c = self.noise_c[idx[:, None], :, k[:, None], np.arange(6)[None]]        # (m, 6, 4)
            M = Z.copy()
            M[noisy, :6] += (c[..., 0] + u * (c[..., 1] + u * (c[..., 2] + u * c[..., 3])))[noisy]
        out = self.loop(*M.T, *yd.tolist(), *self.ctrl, *P.T)
        out = [np.broadcast_to(np.asarray(o, dtype=float), (Z.shape[0],)) for o in out]
        f = np.stack(out[:8], axis=1)
        lim = self.limits[idx]
        tau = np.clip(np.stack(out[8:10], axis=1), -lim, lim)
        sat = (tau[:, 0] != out[8]) | (tau[:, 1] != out[9]) | noisy
        if sat.any():
            dd = self.forward(*Z[sat, :6].T, *tau[sat].T, *P[sat].T)
            f[sat, 3:6] = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (sat.sum(),)) for v in dd], axis=1)
            f[sat, :3] = Z[sat, 3:6]
        rho = np.where(noisy, Z[:, 6] + self.g0 * np.sin(Z[:, :3].sum(axis=1)), out[10])
        return f, tau, rho


def _events(Z, sign0, rho_min, g0, blowup):
    with np.errstate(invalid="ignore"):
        return np.stack([sign0 * (Z[:, 6] + g0 * np.sin(Z[:, :3].sum(axis=1))) - rho_min,
                         np.abs(np.sin(Z[:, 1])) - ELBOW, blowup - np.abs(Z).max(axis=1)], axis=1)


def _rms(V):
    return np.sqrt(np.mean(V * V, axis=1))


def _interp(tt, t_old, h, Y_old, Q):
    """Dense output at times ``tt`` (scalar or per run) for runs with ``Y_old`` (m, 8), ``Q`` (m, 8, 4)."""
    x = np.broadcast_to((np.asarray(tt, dtype=float) - t_old) / h, (Y_old.shape[0],))
    p = np.stack([x, x * x, x * x * x, x * x * x * x], axis=1)
    return h * np.einsum("rim,rm->ri", Q, p) + Y_old


def run_batch(z0, t_out, knots, D, starts, durations, T, ctrl, plants, limits, noise_c, noise_h, rtol, atol, rho_min,
              g0, blowup, max_nfev, sign0, zs, taus, rhos, status, stop_time, nfev):
    """Integrate every run; fills ``zs`` (N, nt, 8), ``taus``, ``rhos``, ``status``, ``stop_time``, ``nfev``."""
    loop = _Loop(D, starts, durations, T, ctrl, plants, limits, noise_c, noise_h)
    n, nt = z0.shape[0], t_out.size
    active = np.arange(n)
    Z = z0.copy()
    count = 0

    def store(rows, idx, tt, Y):
        f, tau, rho = loop(tt, Y, idx)
        zs[idx, rows] = Y
        taus[idx, rows] = tau
        rhos[idx, rows] = rho

    def freeze(idx, te, Y, code, first=None):
        """Runs ``idx`` stop at ``te`` in states ``Y``: their rows after ``te`` (from ``first`` on, when given:
        the rows not yet written) hold the stop."""
        for r, tr, y in zip(idx, te, Y):
            rows = np.arange(np.searchsorted(t_out, tr, side="right") if first is None else first, nt)
            if rows.size:
                f, tau, rho = loop(tr, y[None], np.array([r]))
                zs[r, rows], taus[r, rows], rhos[r, rows] = y, tau[0], rho[0]
        status[idx], stop_time[idx], nfev[idx] = code, te, count

    n_phases = knots.size - 1
    j = 0
    for ph in range(n_phases):
        a, b = knots[ph], knots[ph + 1]
        last = ph == n_phases - 1
        if active.size == 0:
            break
        with np.errstate(all="ignore"):
            f, _, _ = loop(a, Z, active)
        count += 1
        bad = ~np.all(np.isfinite(f), axis=1)
        if bad.any():                   # nothing to integrate from a state whose slope is not finite
            freeze(active[bad], np.full(bad.sum(), a), Z[bad], 3, first=j)
            active, Z, f = active[~bad], Z[~bad], f[~bad]
            if active.size == 0:
                break
        scale = atol + np.abs(Z) * rtol
        d0, d1 = _rms(Z / scale), _rms(f / scale)
        h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 > 0, d1, 1.0))
        h0 = float(min(h0.min(), abs(b - a)))
        with np.errstate(all="ignore"):
            f1, _, _ = loop(a + h0, Z + h0 * f, active)
            d2 = _rms((f1 - f) / scale) / h0
        count += 1
        dmax = np.maximum(d1, d2)
        h1 = np.where((d1 <= 1e-15) & (d2 <= 1e-15), max(1e-6, h0 * 1e-3),
                      (0.01 / np.where(dmax > 0, dmax, 1)) ** 0.2)
        h_abs = float(min(100 * h0, h1.min(), abs(b - a)))
        if not h_abs > 0:              # NaN (a slope that is not finite at a + h0)
            h_abs = 1e-6 * abs(b - a)
        g_old = _events(Z, sign0[active], rho_min, g0, blowup)
        t = a
        while t < b and active.size:
            min_step = 10 * abs(np.nextafter(t, np.inf) - t)
            h_abs = max(h_abs, min_step)
            rejected = False
            while True:
                if not h_abs >= min_step:
                    freeze(active, np.full(active.size, t), Z, 3)
                    active = active[:0]
                    break
                if count > max_nfev:           # the budget, also while steps are rejected
                    freeze(active, np.full(active.size, t), Z, 4)
                    active = active[:0]
                    break
                t_new = min(t + h_abs, b)
                h = t_new - t
                h_abs = abs(h)
                K = np.empty((7, active.size, 8))
                K[0] = f
                with np.errstate(all="ignore"):
                    for s in range(1, 6):
                        K[s], _, _ = loop(t + RK_C[s] * h, Z + np.tensordot(RK_A[s, :s], K[:s], axes=1) * h, active)
                    Y_new = Z + h * np.tensordot(RK_B, K[:6], axes=1)
                    K[6], _, _ = loop(t + h, Y_new, active)
                count += 6
                with np.errstate(invalid="ignore", over="ignore"):
                    err = _rms(np.tensordot(RK_E, K, axes=1) * h / (atol + np.maximum(np.abs(Z), np.abs(Y_new)) * rtol))
                error_norm = float(err.max()) if np.all(np.isfinite(err)) and np.all(np.isfinite(Y_new)) else np.inf
                if error_norm < 1:
                    factor = MAX_FACTOR if error_norm == 0 else min(MAX_FACTOR, SAFETY * error_norm ** -0.2)
                    h_abs *= min(1.0, factor) if rejected else factor
                    break
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** -0.2)
                rejected = True
            if active.size == 0:
                break
            Q = np.einsum("kri,km->rim", K, RK_P)
            g_new = _events(Y_new, sign0[active], rho_min, g0, blowup)
            t_end = np.full(active.size, t_new)
            which = np.full(active.size, -1)
            for e in range(3):
                hit = np.flatnonzero((g_old[:, e] >= 0) & (g_new[:, e] <= 0))
                if hit.size:
                    lo, hi = np.full(hit.size, t), np.full(hit.size, t_new)
                    for _ in range(200):
                        mid = 0.5 * (lo + hi)
                        if np.all(hi - lo <= 2 * (4 * EPS + 4 * EPS * np.abs(mid))):
                            break
                        gm = _events(_interp(mid, t, h, Z[hit], Q[hit]), sign0[active[hit]], rho_min, g0, blowup)[:, e]
                        lo, hi = np.where(gm > 0, mid, lo), np.where(gm > 0, hi, mid)
                    root = 0.5 * (lo + hi)
                    earlier = (which[hit] < 0) | (root < t_end[hit])
                    which[hit[earlier]], t_end[hit[earlier]] = e, root[earlier]
            if count > max_nfev:
                root = t_new - 1e-12 * (1.0 + abs(t_new))
                earlier = (which < 0) | (root < t_end)
                which[earlier], t_end[earlier] = 3, root
            while j < nt and t_out[j] <= t_new and (last or t_out[j] < b):
                keep = t_out[j] <= t_end
                if keep.any():
                    store(j, active[keep], t_out[j], _interp(t_out[j], t, h, Z[keep], Q[keep]))
                j += 1
            stopped = which >= 0
            if stopped.any():
                freeze(active[stopped], t_end[stopped], _interp(t_end[stopped], t, h, Z[stopped], Q[stopped]),
                       which[stopped] + 1)
                go = ~stopped
                active, Y_new, K, Q, g_new = active[go], Y_new[go], K[:, go], Q[go], g_new[go]
                Z = Z[go]
            Z_old, Z, f, g_old = Z, Y_new, K[6], g_new
            t_prev, t = t, t_new
        if not last and active.size:
            Z = _interp(b, t_prev, h, Z_old, Q)
    status[active], stop_time[active], nfev[active] = 0, T, count
