"""The minimum-time program in flat-output space, vectorised, with its exact chain-rule Jacobian (issue 22).

The CP is a piecewise septic (25) over ``P`` pieces with fractions ``f_i`` of the duration ``T``, of
class C^3 at the knots.  Each knot carries its flat data, the CP's derivatives 0..3, stored
*normalised* by ``T``: ``G^(j) = y^(j) T^j`` (in zero gravity the shape then does not depend on
``T``: time scaling).  A knot is either

* **fixed**, a given state (start, via, goal): its free numbers are ``xi T^2`` and ``eta T^3``, and
  ``G`` follows from :func:`maps.flat.flat_from_state_scalar`; or
* **free**, an intermediate flat state of the richer output: its eight ``G`` are free.

On piece ``i`` at normalised time ``lambda`` the ``k``-th derivative is
``y^(k) = W_k(lambda) b_i / (f_i T)^k`` with ``b_i = (G_i^(j) f_i^j, G_{i+1}^(j) f_i^j)`` and
``W_k = D_k M`` (``M`` the exact matrix of (25), ``D_k`` the derivatives of the powers of
``lambda``): linear in ``G``, with closed-form derivatives in ``f_i`` and ``T``.  The torques
and ``sin^2 q2`` are pointwise functions of the flat output up to its 4th derivative
(:func:`feasibility.torques_from_flat`); their derivatives in those ten inputs are central
differences, all grid points and all ten inputs in one vectorised evaluation.  So one Jacobian
costs 21 evaluations of the pointwise map on the grid, whatever the number of variables, instead
of one plan per variable.  ``|rho| = |(y1'', y2'' + g0)|`` (24) is analytic.

The constraints (``>= 0`` when met): ``(L' -+ tau_j) / L_j`` at every grid point,
``|rho| / margin - 1`` at every grid point, ``sign0 rho / margin - 1`` at the fixed knots (the
sign of rho, which selects the branch of theta), ``sin^2 q2 / s_min^2 - 1``; the fractions sum
to 1.  The grid is checked afterwards (:mod:`.minimum_time`); this module only poses and solves.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize

from ..maps import flat as F
from ..maps.septic import FALLING, septic_solve
from ..planning import LinkState, plan_via
from .feasibility import torques_from_flat

__all__ = ["FlatProgram"]

#: Largest relative violation of SLSQP's end point that is handed on to the verification.
FAR = 0.05
#: Relative step of the central differences of the pointwise map.
_STEP = 1e-6


def _basis(lam):
    """``W[k]`` (5, n, 8): the k-th derivative in lambda of the septic at ``lam`` as a map of its 8 boundary values
    (in lambda units)."""
    lam = np.asarray(lam, dtype=float)
    eye = np.eye(8)
    M = septic_solve(eye[:4], eye[4:], 1.0)            # (25)'s matrix: coefficients of the unit boundary values
    out = np.empty((5, lam.size, 8))
    for k in range(5):
        D = np.zeros((lam.size, 8))
        for m in range(k, 8):
            D[:, m] = FALLING[k, m] * lam ** (m - k)
        out[k] = D @ M
    return out


class FlatProgram:
    """The program of the module docstring, around a starting plan.

    Parameters
    ----------
    arm : Arm3R
    plan : Plan
        The starting point (its knots, times, xi, eta, the flat data at its knots).
    fixed : sequence of int
        Indices of the plan's knots that are given states (the others are free flat states).
    free_times : bool
        Whether the fractions of the pieces vary.
    L, margin, smin2 : the limits the program works against (``L`` (2,), margin, ``sin^2 q2`` minimum).
    sign0 : float
        The sign of rho along the motion.
    n_grid : int
        Points per piece (``lambda`` uniform in [0, 1], both ends).
    extra : list of arrays, optional
        More ``lambda`` per piece (the exchange method's points).
    """

    def __init__(self, arm, plan, fixed, free_times, L, margin, smin2, sign0, n_grid, extra=None):
        self.arm, self.K, self.g0 = arm, plan.K, plan.g0
        self.L, self.margin, self.smin2, self.sign0 = np.asarray(L, float), float(margin), float(smin2), sign0
        self.n = len(plan.states)
        self.P = self.n - 1
        self.fixed = tuple(sorted(fixed))
        self.free = tuple(k for k in range(self.n) if k not in self.fixed)
        self.states = plan.states
        self.free_times = free_times
        T = plan.T
        lams = []
        for i in range(self.P):
            lam = np.linspace(0.0, 1.0, n_grid)
            if extra is not None and len(extra[i]):
                lam = np.unique(np.concatenate([lam, np.clip(extra[i], 0.0, 1.0)]))
            lams.append(lam)
        self.lams = lams
        self.W = [_basis(lam) for lam in lams]
        self.sizes = [lam.size for lam in lams]
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)])
        self.N = int(self.offsets[-1])
        # the starting point z0 = (T, fractions, per knot: fixed -> (xi T^2, eta T^3), free -> G (4, 2))
        frac = np.diff(plan.times) / T
        G0 = plan.flat(np.array(plan.times), 3) * (T ** np.arange(4.0))[None, :, None]
        z = [T, *frac]
        self.slots = {}
        for k in range(self.n):
            self.slots[k] = len(z)
            if k in self.fixed:
                z += [plan.xi[k] * T**2, plan.eta[k] * T**3]
            else:
                z += list(G0[k].ravel())
        self.z0 = np.array(z, dtype=float)
        mag = np.maximum(np.abs(G0).max(axis=(0, 2)), 1e-2)          # per derivative order
        scale = [0.1 * T] + [0.1 / self.P] * self.P
        for k in range(self.n):
            scale += [mag[2], mag[3]] if k in self.fixed else list(0.1 * np.repeat(mag, 2))
        self.scale = np.array(scale)
        self.nz = self.z0.size
        self.nfev = 0

    # --------------------------------------------------------------------- knots

    def _fixed_G(self, k, T, p):
        s = self.states[k]
        f = F.flat_from_state_scalar(*s.as_tuple(), p[0] / T**2, p[1] / T**3, self.K, self.g0)
        return f * (T ** np.arange(4.0))[:, None]

    def _knots(self, z, jac):
        """``G`` (n, 4, 2) and, with ``jac``, ``dG/dz`` (n, 4, 2, nz)."""
        T = z[0]
        G = np.empty((self.n, 4, 2))
        dG = np.zeros((self.n, 4, 2, self.nz)) if jac else None
        for k in range(self.n):
            i = self.slots[k]
            if k in self.fixed:
                p = z[i: i + 2]
                G[k] = self._fixed_G(k, T, p)
                if jac:
                    for col, (dT, dp) in ((0, (1, (0, 0))), (i, (0, (1, 0))), (i + 1, (0, (0, 1)))):
                        h = _STEP * max(abs(T) if col == 0 else abs(p[col - i]), 1e-3 * self.scale[col] + 1e-12)
                        up = self._fixed_G(k, T + h * dT, p + h * np.array(dp))
                        dn = self._fixed_G(k, T - h * dT, p - h * np.array(dp))
                        dG[k, ..., col] = (up - dn) / (2 * h)
            else:
                G[k] = z[i: i + 8].reshape(4, 2)
                if jac:
                    dG[k, ..., i: i + 8] = np.eye(8).reshape(4, 2, 8)
        return G, dG

    # --------------------------------------------------------------------- flat output on the grid

    def flat(self, z, jac=False):
        """Flat output (N, 5, 2) in physical units on the grid, and with ``jac`` its derivatives (N, 5, 2, nz)."""
        T = z[0]
        frac = z[1: 1 + self.P]
        G, dG = self._knots(z, jac)
        out = np.empty((self.N, 5, 2))
        d = np.zeros((self.N, 5, 2, self.nz)) if jac else None
        j4 = np.arange(4.0)
        for i in range(self.P):
            f = frac[i]
            fj = f ** j4
            b = np.concatenate([G[i] * fj[:, None], G[i + 1] * fj[:, None]])           # (8, 2)
            sl = slice(self.offsets[i], self.offsets[i + 1])
            W = self.W[i]
            ks = (f * T) ** np.arange(5.0)
            vals = np.einsum("knr,rc->nkc", W, b) / ks[None, :, None]
            out[sl] = vals
            if not jac:
                continue
            db = np.concatenate([dG[i] * fj[:, None, None], dG[i + 1] * fj[:, None, None]])   # (8, 2, nz)
            d[sl] = np.einsum("knr,rcz->nkcz", W, db) / ks[None, :, None, None]
            kk = np.arange(5.0)[None, :, None]
            d[sl, :, :, 0] += -kk * vals / T
            dfj = j4 * f ** np.maximum(j4 - 1, 0)
            bf = np.concatenate([G[i] * dfj[:, None], G[i + 1] * dfj[:, None]])
            d[sl, :, :, 1 + i] += np.einsum("knr,rc->nkc", W, bf) / ks[None, :, None] - kk * vals / f
        return out, d

    # --------------------------------------------------------------------- constraints

    def _pointwise(self, flat, jac):
        """``(tau (N, 2), sin2 (N,))`` and with ``jac`` their derivatives in the ten flat inputs (N, 3, 5, 2)."""
        if not jac:
            tau, sin2 = torques_from_flat(self.arm, flat, self.sign0)
            return tau, sin2, None
        N = flat.shape[0]
        h = _STEP * (1.0 + np.abs(flat))                                      # (N, 5, 2)
        stack = [flat]
        for k in range(5):
            for c in range(2):
                for sgn in (1.0, -1.0):
                    g = flat.copy()
                    g[:, k, c] += sgn * h[:, k, c]
                    stack.append(g)
        tau, sin2 = torques_from_flat(self.arm, np.concatenate(stack), self.sign0)
        out = np.concatenate([tau, sin2[:, None]], axis=1).reshape(21, N, 3)
        diff = (out[1::2] - out[2::2]).reshape(5, 2, N, 3) / (2 * np.moveaxis(h, 0, -1))[..., None]
        return out[0, :, :2], out[0, :, 2], np.transpose(diff, (2, 3, 0, 1))

    def constraints(self, z, L, jac=False):
        """The constraint vector at ``z`` (against limits ``L``) and with ``jac`` its Jacobian (m, nz)."""
        self.nfev += 1
        flat, dflat = self.flat(z, jac)
        tau, sin2, dphi = self._pointwise(flat, jac)
        acc = flat[:, 2].copy()
        acc[:, 1] += self.g0
        r = np.hypot(acc[:, 0], acc[:, 1])
        T = z[0]
        rho_k, drho_k = [], []
        for k in self.fixed:
            i = self.slots[k]
            rho_k.append(self.sign0 * (z[i] / T**2 + self.g0 * math.sin(self.states[k].theta)) / self.margin - 1)
            if jac:
                row = np.zeros(self.nz)
                row[i] = self.sign0 / T**2 / self.margin
                row[0] = -2 * self.sign0 * z[i] / T**3 / self.margin
                drho_k.append(row)
        # where the torques are not defined (out of the workspace, at the elbow singularity, rho = 0) the
        # sin q2 or the rho constraints are violated and say so smoothly; the torque rows are left neutral
        bad = ~np.all(np.isfinite(tau), axis=1)
        tau = np.where(bad[:, None], 0.0, tau)
        g_tau = np.concatenate([(L - tau) / self.L, (L + tau) / self.L], axis=1).ravel()
        g_tau = np.where(np.repeat(bad, 4), 1.0, g_tau)
        sin2 = np.where(np.isfinite(sin2), sin2, -1.0)
        g_sin = np.minimum(sin2 / self.smin2 - 1, 1e3)
        g = np.concatenate([g_tau, r / self.margin - 1, np.array(rho_k), g_sin])
        if not jac:
            return g
        dphi = np.where(np.isfinite(dphi), dphi, 0.0)
        dout = np.einsum("npkc,nkcz->npz", dphi, dflat)                        # (N, 3, nz)
        dtau = dout[:, :2] / self.L[None, :, None]
        J_tau = np.concatenate([-dtau, dtau], axis=1).reshape(4 * self.N, self.nz)
        J_tau[np.repeat(bad, 4)] = 0.0
        J_rho = (acc[:, 0, None] * dflat[:, 2, 0] + acc[:, 1, None] * dflat[:, 2, 1]) / (r[:, None] * self.margin)
        J_sin = np.where(sin2[:, None] / self.smin2 - 1 > 1e3, 0.0, dout[:, 2] / self.smin2)
        return g, np.vstack([J_tau, J_rho, np.array(drho_k).reshape(-1, self.nz), J_sin])

    # --------------------------------------------------------------------- the plan of a point, the solve

    def plan(self, z, check=False):
        """The :class:`planning.Plan` of ``z`` (free knots recovered by (23), theta continuous)."""
        T = z[0]
        frac = np.asarray(z[1: 1 + self.P])
        times = np.concatenate([[0.0], np.cumsum(frac) / frac.sum() * T])
        times[-1] = T
        G, _ = self._knots(z, False)
        states, xi, eta = [], [], []
        for k in range(self.n):
            if k in self.fixed:
                i = self.slots[k]
                states.append(self.states[k])
                xi.append(z[i] / T**2)
                eta.append(z[i + 1] / T**3)
            else:
                fl = G[k] / (T ** np.arange(4.0))[:, None]
                s = F.state_from_flat(fl, K=self.K, g0=self.g0, sign=self.sign0)
                states.append(LinkState(float(s.x), float(s.y), float(s.theta), float(s.dx), float(s.dy),
                                        float(s.dtheta)))
                xi.append(float(s.xi))
                eta.append(float(s.eta))
        p = plan_via(states, times, K=self.K, g0=self.g0, xi=xi, eta=eta, check=False)
        if self.free:            # theta of the free knots on the winding of the motion
            th = p.sample(np.array([times[k] for k in self.free])).theta
            for k, t in zip(self.free, th):
                s = states[k]
                states[k] = LinkState(s.x, s.y, float(t), s.dx, s.dy, s.dtheta)
        return plan_via(states, times, K=self.K, g0=self.g0, xi=xi, eta=eta, check=check)

    def solve(self, L, maxiter, near=1e-3, restarts=4):
        """SLSQP on the scaled variables from ``z0``, restarted where its line search stops while fewer than
        ``maxiter`` iterations are done (``restarts`` runs at most): ``(z, nit)``.  ``z`` is the shortest point
        within ``near`` of feasible, else SLSQP's end point when it is within :data:`FAR` (the caller's verification
        stretches ``T`` until it holds, or refuses it), else ``None``."""
        x0, s = self.z0, self.scale
        T0 = x0[0]
        best = [None]
        memo = {}

        def both(u):
            key = u.tobytes()
            if key not in memo:
                z = x0 + u * s
                g, J = self.constraints(z, L, jac=True)
                memo.clear()
                memo[key] = (g, J * s[None, :])
                if np.all(g >= -near) and (best[0] is None or z[0] < best[0][0]):
                    best[0] = z.copy()
            return memo[key]

        cons = [{"type": "ineq", "fun": lambda u: both(u)[0], "jac": lambda u: both(u)[1]}]
        if self.free_times:
            cons.append({"type": "eq", "fun": lambda u: np.array([np.sum(x0[1:1 + self.P] + u[1:1 + self.P]
                                                                          * s[1:1 + self.P]) - 1.0]),
                         "jac": lambda u: np.concatenate([[0.0], s[1:1 + self.P], np.zeros(self.nz - 1 - self.P)])[None]})
        bounds = [(-(1 - 1e-3) * T0 / s[0], None)]
        for i in range(self.P):
            lo = (0.02 / self.P - x0[1 + i]) / s[1 + i]
            bounds.append((lo, None) if self.free_times else (0.0, 0.0))
        bounds += [(None, None)] * (self.nz - 1 - self.P)
        u = np.zeros(self.nz)
        nit = 0
        for _ in range(restarts):
            res = minimize(lambda u: (x0[0] + u[0] * s[0]) / T0, u,
                           jac=lambda u: np.eye(1, self.nz)[0] * s[0] / T0, method="SLSQP", bounds=bounds,
                           constraints=cons, options={"maxiter": int(maxiter), "ftol": 1e-9})
            nit += int(res.nit)
            both(res.x)
            self.last = (res.message, float(np.min(both(res.x)[0])), float(x0[0] + res.x[0] * s[0]))
            if res.success or nit >= maxiter:
                break
            u = res.x               # SLSQP stopped on its line search: start it again where it is
        if best[0] is None and self.last[1] >= -FAR and res.x[0] < 0:      # shorter than the start, nearly feasible
            return x0 + res.x * s, nit
        return best[0], nit
