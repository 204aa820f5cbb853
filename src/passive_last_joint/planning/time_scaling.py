"""Path and timing law separated (section 6.1): a cubic CP path ``p(s)`` and a septic timing law ``s(t)``.

Section 6.1 suggests replacing the time polynomials (25) by a low-order path ``y = p(s)`` of
the centre of percussion with geometric boundary conditions and a scalar timing law
``s = s(t)`` with the differential ones.  For rest-to-rest transfers the chain rule
(:func:`chain_rule`, SymPy) forces the path to leave and reach each knot along the CP
acceleration ``A = R(theta) (xi, -g0 cos theta)`` (:func:`end_directions`); the timing law is
then itself the septic (25) in ``s`` and the path the cubic Hermite curve with the two
tangents (:func:`plan_time_scaled`).  The CP trajectory has degree 21 in time, and
:meth:`TimeScaledPlan.min_abs_rho` minimises ``rho^2`` (degree 38) exactly up to rounding,
by Chebyshev interpolation of degree 40.  The derivation, and why a straight path must meet
rho = 0, are in chapter 9.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import sympy as sp
from numpy.polynomial import Chebyshev

from ..maps import flat as F
from ..maps.septic import septic_coefficients, septic_derivatives
from ..util.checks import check_K_g0, duration, vector
from ..util.codec import storable
from .plan import RHO_RTOL, LinkState, PlanSample, SingularPlanError, boundary_conditions

__all__ = ["TimeScaledPlan", "plan_time_scaled", "chain_rule", "end_directions", "hermite_coefficients"]

# Relative size below which an end acceleration (or jerk) counts as zero.
_ZERO = 1e-9


@lru_cache(maxsize=None)
def chain_rule():
    """Derivatives 1..4 of ``y(t) = p(s(t))`` in ``p^(k)(s)`` and ``s^(k)(t)``, derived with SymPy.

    Both functions are replaced by their Taylor polynomials of order 4 about an
    arbitrary instant (``s(t0 + h) = s0 + sum s_k h^k / k!``, ``p(s0 + d) = sum
    p_k d^k / k!``); the k-th derivative of the composition is ``k!`` times the
    coefficient of ``h^k``.

    Returns
    -------
    (derivatives, p, s)
        ``derivatives``: list of 4 SymPy expressions (orders 1..4) in the
        symbols ``p[1..4]`` (path derivatives) and ``s[1..4]`` (time
        derivatives of ``s``); ``p``, ``s``: those symbol tuples (index 0 unused).
    """
    h = sp.Symbol("h")
    p = sp.symbols("p0:5")
    s = sp.symbols("s0:5")
    ds = sum(s[k] * h**k / sp.factorial(k) for k in range(1, 5))
    y = sp.expand(sum(p[k] * ds**k / sp.factorial(k) for k in range(5)))
    out = [sp.expand(sp.factorial(k) * y.coeff(h, k)) for k in range(1, 5)]
    return out, p, s


def hermite_coefficients(p0, m0, p1, m1):
    """Cubic Hermite curve with ``p(0) = p0``, ``p'(0) = m0``, ``p(1) = p1``, ``p'(1) = m1``.

    Returns
    -------
    ndarray, shape (4, 2)
        Power coefficients in ``s`` (constant first).
    """
    p0, m0, p1, m1 = (np.asarray(v, dtype=float) for v in (p0, m0, p1, m1))
    return np.array([p0, m0, 3 * (p1 - p0) - 2 * m0 - m1, 2 * (p0 - p1) + m0 + m1])


def _check_rest(name, state):
    if not isinstance(state, LinkState):
        raise ValueError(f"{name} must be a LinkState, got {type(state).__name__}")
    if any(v != 0.0 for v in (state.dx, state.dy, state.dtheta)):
        raise ValueError(f"{name} must be a rest state (dx = dy = dtheta = 0): time scaling is implemented "
                         f"for rest-to-rest transfers only, got rates ({state.dx}, {state.dy}, {state.dtheta})")


def end_directions(start, goal, *, K, g0, xi, eta=(0.0, 0.0)):
    """Directional boundary conditions of the path at a rest start and goal.

    Returns
    -------
    list of two tuples ``(u, a2, a3)``
        ``u``: unit tangent direction of the path, oriented along increasing
        ``s``; ``a2``, ``a3``: the boundary values ``alpha * dds`` and
        ``alpha * s3`` of the timing law for a tangent of length ``alpha``
        (so ``dds = a2 / alpha``, ``s3 = a3 / alpha``).

    Raises
    ------
    ValueError
        When the CP jerk ``eta e`` is not parallel to the CP acceleration at
        an end (no path through that end meets both).
    """
    bcs = [boundary_conditions(st, a, b, K=K, g0=g0) for st, a, b in zip((start, goal), xi, eta)]
    chord = bcs[1][0] - bcs[0][0]
    if np.hypot(*chord) == 0:
        raise ValueError("start and goal have the same centre of percussion: no path to time-scale")
    chord = chord / np.hypot(*chord)
    scale = 1.0 + abs(g0) + max(abs(v) for v in (*xi, *eta))
    out = []
    for end, bc in enumerate(bcs):
        A, J = bc[2], bc[3]
        nA, nJ = float(np.hypot(*A)), float(np.hypot(*J))
        sign = 1.0 if end == 0 else -1.0   # start: s'' > 0 along +u; goal: s'' < 0, tangent -u
        if nA > _ZERO * scale:
            u = A / nA
            if abs(u[0] * J[1] - u[1] * J[0]) > _ZERO * scale:
                raise ValueError(
                    f"at the {'start' if end == 0 else 'goal'} the CP jerk eta e = ({J[0]:.3g}, {J[1]:.3g}) is not "
                    f"parallel to the CP acceleration ({A[0]:.3g}, {A[1]:.3g}): a time-scaled path cannot meet "
                    f"both; choose eta = 0 there (or a vertical link in gravity)")
            out.append((sign * u, nA, sign * float(J @ u)))
        elif nJ > _ZERO * scale:
            out.append((J / nJ, 0.0, nJ))   # s3 > 0 at both ends keeps s monotone
        else:
            out.append((chord, 0.0, 0.0))
    return out


@storable           # cached in the studies' results, as Plan
class TimeScaledPlan:
    """A rest-to-rest plan ``y(t) = p(s(t))``: cubic CP path, septic timing law. Make it with
    :func:`plan_time_scaled`.

    It offers what :meth:`passive_last_joint.Arm3R.nominal_torques` needs (``K``,
    ``g0``, ``sample``) and the same ``flat``, ``min_abs_rho`` as
    :class:`planning.Plan`.

    Attributes
    ----------
    T, K, g0 : float
    states : (LinkState, LinkState)
    times : (0, T)
    xi, eta : pairs of float
    tangents : (float, float)
        Lengths ``alpha_s, alpha_g`` of the path tangents.
    path_coefficients : ndarray (4, 2)
        Power coefficients of ``p(s)``.
    timing_coefficients : ndarray (8,)
        Coefficients of ``s`` in ``lambda = t / T`` (as (25)).
    sign : float
        Sign of rho along the plan.
    """

    n_phases = 1

    def __init__(self, start, goal, T, K, g0, xi, eta, tangents, path, timing, sign):
        self.states = (start, goal)
        self.T = float(T)
        self.times = (0.0, self.T)
        self.K, self.g0 = float(K), float(g0)
        self.xi, self.eta = tuple(map(float, xi)), tuple(map(float, eta))
        self.tangents = tuple(map(float, tangents))
        self.path_coefficients = path
        self.timing_coefficients = timing
        self.sign = float(sign)
        self._reference = None

    # -- pieces -------------------------------------------------------------

    def _times(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise ValueError("t must be a finite scalar or 1-D array")
        eps = 1e-12 * max(1.0, self.T)
        if t.size and (t.min() < -eps or t.max() > self.T + eps):
            raise ValueError(f"t must lie in [0, T] = [0, {self.T:g}] s, got [{t.min():g}, {t.max():g}]")
        return t

    def timing(self, t, order=4):
        """Timing law and its time derivatives: shape (N, order + 1)."""
        return septic_derivatives(self.timing_coefficients, self.T, self._times(t), order)

    def path(self, s, order=3):
        """Path ``p(s)`` and its ``s``-derivatives: shape (N, order + 1, 2)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        c = self.path_coefficients
        out = []
        for k in range(order + 1):
            if k > 3:
                out.append(np.zeros((s.size, 2)))
                continue
            ck = np.array([math.perm(j, k) * c[j] for j in range(k, 4)])   # d^k/ds^k, powers s^(j-k)
            out.append(np.stack([np.polyval(ck[::-1, i], s) for i in range(2)], axis=-1))
        return np.stack(out, axis=1)

    def flat(self, t, order=4):
        """Flat coordinates (derivatives 0..order of the CP), shape (N, order + 1, 2), by the chain rule."""
        sd = self.timing(t, 4)
        pd = self.path(sd[:, 0], 3)
        s1, s2, s3, s4 = (sd[:, k, None] for k in range(1, 5))
        p1, p2, p3 = pd[:, 1], pd[:, 2], pd[:, 3]
        out = [pd[:, 0], p1 * s1, p2 * s1**2 + p1 * s2, p3 * s1**3 + 3 * p2 * s1 * s2 + p1 * s3,
               6 * p3 * s1**2 * s2 + p2 * (3 * s2**2 + 4 * s1 * s3) + p1 * s4]
        return np.stack(out[: order + 1], axis=1)

    # -- regularity ---------------------------------------------------------

    def _rho_squared(self, lam):
        f = self.flat(np.asarray(lam) * self.T, 2)[:, 2]
        return f[:, 0] ** 2 + (f[:, 1] + self.g0) ** 2

    def min_abs_rho(self):
        """Minimum of |rho| over [0, T] and its time.

        ``rho^2`` is a polynomial of degree 38 in ``lambda``: it is
        interpolated exactly (Chebyshev, degree 40) and its minimum taken over
        the ends and the real roots of its derivative in [0, 1].

        Returns
        -------
        (value, time) : tuple of float
        """
        cheb = Chebyshev.interpolate(self._rho_squared, 40, domain=[0.0, 1.0])
        roots = cheb.deriv().roots()
        lam = np.clip(np.real(roots[np.abs(np.imag(roots)) < 1e-6]), 0.0, 1.0)
        lam = np.concatenate([[0.0, 1.0], lam])
        vals = np.sqrt(np.maximum(self._rho_squared(lam), 0.0))
        i = int(np.argmin(vals))
        return float(vals[i]), float(lam[i] * self.T)

    def _max_abs_rho(self):
        lam = np.linspace(0.0, 1.0, 201)
        return float(np.sqrt(self._rho_squared(lam).max()))

    # -- robot state --------------------------------------------------------

    def _theta_reference(self):
        if self._reference is None:
            n = 257
            for _ in range(8):
                tt = np.linspace(0.0, self.T, n)
                th = F.state_from_flat(self.flat(tt, 3), K=self.K, g0=self.g0, sign=self.sign).theta
                if np.abs(np.angle(np.exp(1j * np.diff(th)))).max() < 0.3:
                    break
                n = 2 * n - 1
            th = np.unwrap(th)
            self._reference = (tt, th + (self.states[0].theta - th[0]))
        return self._reference

    def sample(self, t):
        """Robot, compensator and nominal inputs at times ``t``, as a :class:`planning.PlanSample`."""
        t = self._times(t)
        flat = self.flat(t, 4)
        st = F.state_from_flat(flat, K=self.K, g0=self.g0, sign=self.sign)
        ref_t, ref_th = self._theta_reference()
        ref = np.interp(t, ref_t, ref_th)
        theta = st.theta + 2 * np.pi * np.round((ref - st.theta) / (2 * np.pi))
        sigma = F.linearizing_control(theta, st.dtheta, st.xi, st.eta, flat[:, 4], K=self.K, g0=self.g0)
        acc = F.base_accelerations(theta, st.dtheta, st.xi, sigma[:, 1], K=self.K, g0=self.g0)
        return PlanSample(t=t, x=st.x, y=st.y, theta=theta, dx=st.dx, dy=st.dy, dtheta=st.dtheta,
                          ddx=acc[:, 0], ddy=acc[:, 1], ddtheta=acc[:, 2], xi=st.xi, eta=st.eta, rho=st.rho,
                          flat=flat, sigma=sigma, phase=np.zeros(t.size, dtype=int))

    # -- geometry -----------------------------------------------------------

    def path_length(self):
        """Length of the CP path ``int_0^1 |p'(s)| ds`` (20-point Gauss-Legendre, exact to rounding for
        a smooth cubic)."""
        x, w = np.polynomial.legendre.leggauss(20)
        s = 0.5 * (x + 1.0)
        d = self.path(s, 1)[:, 1]
        return float(0.5 * np.sum(w * np.hypot(d[:, 0], d[:, 1])))

    def min_speed_parameter(self, n=2001):
        """Minimum of ``ds/dt`` on a uniform grid: negative when the CP backs up along its path."""
        return float(self.timing(np.linspace(0.0, self.T, n), 1)[:, 1].min())

    def __repr__(self):
        v, tm = self.min_abs_rho()
        return (f"TimeScaledPlan(T={self.T:g} s, K={self.K:g}, g0={self.g0:g}, tangents=({self.tangents[0]:.4g}, "
                f"{self.tangents[1]:.4g}) m, min|rho|={v:.4g} at t={tm:.4g} s)")


def plan_time_scaled(start, goal, T, *, K, g0, xi, eta=(0.0, 0.0), tangents=None, check=True):
    """Plan a rest-to-rest transfer as a cubic CP path ``p(s)`` with a septic timing law ``s(t)``.

    Parameters
    ----------
    start, goal : LinkState
        Rest states (zero rates).
    T : float
        Duration, > 0.
    K, g0 : float
        As in :func:`planning.plan_transfer`.
    xi, eta : pair of float
        Compensator values at start and goal. ``eta e`` must be parallel to
        the CP acceleration at each end (see the module notes).
    tangents : pair of float > 0, optional
        Lengths ``alpha_s, alpha_g`` (m) of the path tangents ``p'(0)``,
        ``p'(1)``; default: both equal to the distance between the CPs.
    check : bool
        Raise :class:`planning.SingularPlanError` when rho vanishes on [0, T]
        or has opposite signs at the ends.

    Returns
    -------
    TimeScaledPlan

    Examples
    --------
    >>> import math, passive_last_joint as plj
    >>> from passive_last_joint.time_scaling import plan_time_scaled
    >>> p = plan_time_scaled(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4), 10.0,
    ...                      K=2 / 3, g0=0.0, xi=(-0.1, -0.1))
    >>> round(p.min_abs_rho()[0], 3) > 0
    True
    """
    _check_rest("start", start)
    _check_rest("goal", goal)
    T = duration(T)
    K, g0 = check_K_g0(K, g0)
    xi = vector("xi", xi, 2)
    eta = vector("eta", eta, 2)
    (u0, a20, a30), (u1, a21, a31) = end_directions(start, goal, K=K, g0=g0, xi=xi, eta=eta)
    c0 = np.array([start.x + K * math.cos(start.theta), start.y + K * math.sin(start.theta)])
    c1 = np.array([goal.x + K * math.cos(goal.theta), goal.y + K * math.sin(goal.theta)])
    if tangents is None:
        d = float(np.hypot(*(c1 - c0)))
        tangents = (d, d)
    tangents = vector("tangents", tangents, 2)
    if np.any(tangents <= 0):
        raise ValueError(f"tangents must be > 0 (lengths of p'(0), p'(1) in m), got {tangents.tolist()}")
    al0, al1 = map(float, tangents)
    path = hermite_coefficients(c0, al0 * u0, c1, al1 * u1)
    timing = septic_coefficients(np.array([0.0, 0.0, a20 / al0, a30 / al0]),
                                 np.array([1.0, 0.0, -a21 / al1 if a21 else 0.0, a31 / al1]), T)
    # goal: s'' = -|A_g| / alpha_g with tangent -u_g already folded into u1 (u1 = -u_g): a21 = |A_g| >= 0.
    r0 = xi[0] + g0 * math.sin(start.theta)
    r1 = xi[1] + g0 * math.sin(goal.theta)
    if check and (r0 == 0 or r1 == 0):
        raise SingularPlanError("rho = xi + g0 sin(theta) is 0 at an end: choose xi so that rho != 0")
    if check and r0 * r1 < 0:
        raise SingularPlanError(f"rho has opposite signs at the ends ({r0:.4g}, {r1:.4g}): choose xi so that "
                                "xi + g0 sin(theta) has one sign")
    sign = math.copysign(1.0, r0 if r0 != 0 else r1)
    plan = TimeScaledPlan(start, goal, T, K, g0, xi, eta, (al0, al1), path, timing, sign)
    if check:
        v, when = plan.min_abs_rho()
        if v <= RHO_RTOL * max(plan._max_abs_rho(), 1.0):
            raise SingularPlanError(f"rho vanishes at t = {when:.6g} s on the time-scaled path "
                                    f"(min |rho| = {v:.3g}): change the tangents or xi")
    return plan
