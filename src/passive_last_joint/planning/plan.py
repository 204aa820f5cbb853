"""State-to-state planning through the flat output, section 5.

A plan is a chain of phases; on each phase the centre of percussion follows
the 7th-degree polynomial (25) between the flat coordinates of two knot
states (with their compensator values ``xi``, ``eta``).  The robot and
compensator trajectories follow by the inverse map (23), the nominal inputs by
(21) and (15).  Regularity is checked exactly (:mod:`.rho`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..maps import flat as F
from ..maps.septic import septic_derivatives, septic_solve
from ..util.checks import check_K_g0, duration, finite, positive, vector
from ..util.codec import storable
from ..util.files import atomic_write
from .precision import PLAN_LIMIT, check_K_representable, check_plannable, check_rho_representable
from .rho import RHO_RTOL, certainly_regular, min_abs_rho

__all__ = [
    "RHO_RTOL", "LinkState", "SingularPlanError", "Plan", "PlanSample", "plan_transfer", "plan_via",
    "plan_window", "boundary_conditions", "csv_rows",
]

#: Most rows :meth:`Plan.to_csv` writes.
CSV_MAX_ROWS = 10_000_000


def csv_rows(T, rate):
    """Rows of :meth:`Plan.to_csv` at ``rate`` Hz over ``[0, T]`` before the last sample at ``T``;
    a one-line ValueError beyond :data:`CSV_MAX_ROWS` (checkable before planning)."""
    T, rate = duration(T), positive("rate", rate, "samples per second")
    rows = math.floor(T * rate + 1e-9) + 1.0 if T * rate < 1e8 else math.inf
    if rows > CSV_MAX_ROWS:
        raise ValueError(f"rate {rate:g} Hz over T = {T:g} s gives more than 10^7 rows "
                         f"({T * rate:.3g}); choose a rate <= {CSV_MAX_ROWS / T:.3g} Hz")
    return int(rows)


class SingularPlanError(ValueError):
    """The planned motion meets the singularity rho = 0 (20), or rho changes sign."""


@dataclass(frozen=True)
class LinkState:
    """State of the last link: base position, orientation and their rates (SI, radians)."""

    x: float
    y: float
    theta: float
    dx: float = 0.0
    dy: float = 0.0
    dtheta: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"LinkState.{f.name} must be a real number, got {v!r}") from None
            if not math.isfinite(v):
                raise ValueError(f"LinkState.{f.name} must be finite, got {v!r}")
            object.__setattr__(self, f.name, v)

    def as_tuple(self):
        return (self.x, self.y, self.theta, self.dx, self.dy, self.dtheta)


def boundary_conditions(state, xi, eta=0.0, *, K, g0):
    """Flat coordinates of a knot: derivatives 0..3 of the CP, eqs. (13), (14), (16), (19).

    Returns
    -------
    ndarray, shape (4, 2)
    """
    K, g0 = check_K_g0(K, g0)
    xi, eta = float(finite("xi", xi)), float(finite("eta", eta))
    return F.flat_from_state_scalar(*state.as_tuple(), xi, eta, K, g0)


@dataclass(frozen=True)
class PlanSample:
    """A plan sampled at times ``t``: arrays of shape (N,), ``flat`` (N, 5, 2).

    ``ddx, ddy`` are the Cartesian accelerations (15) of the base of the last
    link, ``ddtheta`` its angular acceleration; ``flat[:, 4]`` is the nominal
    input ``v`` of (22); ``phase`` the index of the phase each time falls in
    (an interior knot belongs to the later phase).
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    dtheta: np.ndarray
    ddx: np.ndarray
    ddy: np.ndarray
    ddtheta: np.ndarray
    xi: np.ndarray
    eta: np.ndarray
    rho: np.ndarray
    flat: np.ndarray
    sigma: np.ndarray
    phase: np.ndarray


@dataclass(frozen=True)
class _Phase:
    t0: float
    T: float            # duration
    coeffs: np.ndarray  # (8, 2), in lambda = (t - t0) / T
    sign: float         # sign of rho on the phase

    def flat(self, tau, order=4):
        return septic_derivatives(self.coeffs, self.T, tau, order)

    def rho_vector_polys(self, g0):
        """``(ydd1, ydd2 + g0)`` as two polynomials in lambda (low order first): |.| = |rho| (24)."""
        j = np.arange(2, 8)
        acc = (j * (j - 1))[:, None] * self.coeffs[2:] / self.T**2
        w1, w2 = acc[:, 0].copy(), acc[:, 1].copy()
        w2[0] += g0
        return w1, w2


def _wrapped_theta(phase, tau, K, g0):
    return F.state_from_flat(phase.flat(tau, 3), K=K, g0=g0, sign=phase.sign).theta


def _reference_grid(phase, theta0, K, g0, max_step=0.5, n0=65, levels=40):
    """A grid on which theta can be unwrapped: adjacent wrapped values differ by < ``max_step``.

    Intervals with a larger step are bisected (only the new midpoints are
    evaluated), at most ``levels`` times: near a singularity theta jumps by pi
    and no grid resolves it, so refinement stops there.
    """
    tau = np.linspace(0.0, phase.T, n0)
    th = _wrapped_theta(phase, tau, K, g0)
    for _ in range(levels):
        step = np.abs(np.angle(np.exp(1j * np.diff(th))))
        big = step > max_step
        if not big.any():
            break
        mid = 0.5 * (tau[:-1][big] + tau[1:][big])
        tau = np.concatenate([tau, mid])
        th = np.concatenate([th, _wrapped_theta(phase, mid, K, g0)])
        order = np.argsort(tau, kind="stable")
        tau, th = tau[order], th[order]
    th = np.unwrap(th)
    return tau, th + (theta0 - th[0])


def _unwrap_to_reference(reference, tau, wrapped):
    ref_t, ref_theta = reference
    i = np.clip(np.searchsorted(ref_t, tau), 0, ref_t.size - 1)
    j = np.clip(i - 1, 0, ref_t.size - 1)
    nearest = np.where(np.abs(ref_t[j] - tau) < np.abs(ref_t[i] - tau), j, i)
    ref = ref_theta[nearest]
    return wrapped + 2 * np.pi * np.round((ref - wrapped) / (2 * np.pi))


@storable           # a study's result may hold a plan: the results cache stores its attributes
class Plan:
    """A planned motion of the last link (one or more phases). Make it with
    :func:`plan_transfer` or :func:`plan_via`.

    Attributes
    ----------
    T : float
        Final time.
    times : tuple of float
        Knot times (``times[0] = 0``).
    states, xi, eta : tuples
        Knot states and compensator values.
    K, g0 : float
    """

    def __init__(self, phases, states, times, xi, eta, K, g0):
        self._phases = tuple(phases)
        self.states = tuple(states)
        self.times = tuple(float(t) for t in times)
        self.xi = tuple(float(v) for v in xi)
        self.eta = tuple(float(v) for v in eta)
        self.K = float(K)
        self.g0 = float(g0)
        self._references = None

    def _theta_references(self):
        """Per phase, the grid on which theta is unwrapped, chained so theta is continuous.

        Built on first use (sampling), not when planning: planning stays cheap.
        """
        if self._references is None:
            refs, theta0 = [], self.states[0].theta
            for ph in self._phases:
                ref_t, ref_th = _reference_grid(ph, theta0, self.K, self.g0)
                refs.append((ref_t, ref_th))
                theta0 = float(ref_th[-1])
            self._references = refs
        return self._references

    @property
    def T(self):
        return self.times[-1]

    @property
    def n_phases(self):
        return len(self._phases)

    @property
    def coefficients(self):
        """Per phase, the (8, 2) coefficients a_ij of (25) in that phase's normalised time."""
        return tuple(p.coeffs.copy() for p in self._phases)

    @property
    def rho_signs(self):
        """Per phase, the sign of rho (fixed by the phase's start state)."""
        return tuple(p.sign for p in self._phases)

    def _locate(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1:
            raise ValueError(f"t must be a scalar or a 1-D array, got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise ValueError("t must be finite")
        eps = 1e-12 * self.T
        if t.size and (t.min() < -eps or t.max() > self.T + eps):
            raise ValueError(f"t must lie in [0, T] = [0, {self.T:g}] s, got [{t.min():g}, {t.max():g}]")
        starts = np.array(self.times[:-1])
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, self.n_phases - 1)
        return t, k

    def flat(self, t, order=4):
        """Flat coordinates at ``t``: shape (N, order + 1, 2)."""
        t, k = self._locate(t)
        if self.n_phases == 1:
            return self._phases[0].flat(t, order)
        out = np.empty((t.size, order + 1, 2))
        for i, ph in enumerate(self._phases):
            m = k == i
            if m.any():
                out[m] = ph.flat(t[m] - ph.t0, order)
        return out

    def phase_flat(self, index, t, order=4):
        """Flat coordinates of phase ``index`` at absolute times ``t`` in its closed interval.

        At an interior knot, :meth:`flat` gives the later phase; this gives
        either side, e.g. to measure the jump of the 4th derivative there.
        """
        if not 0 <= index < self.n_phases:
            raise ValueError(f"index must be in [0, {self.n_phases - 1}], got {index}")
        ph = self._phases[index]
        t = np.atleast_1d(np.asarray(t, dtype=float))
        eps = 1e-12 * max(1.0, self.T)
        if t.size and (t.min() < ph.t0 - eps or t.max() > ph.t0 + ph.T + eps):
            raise ValueError(f"t must lie in phase {index}: [{ph.t0:g}, {ph.t0 + ph.T:g}] s")
        return ph.flat(t - ph.t0, order)

    def sample(self, t):
        """Robot, compensator and nominal inputs along the plan at times ``t``.

        Parameters
        ----------
        t : float or array_like, shape (N,), values in [0, T]

        Returns
        -------
        PlanSample
        """
        t, k = self._locate(t)
        flat = self.flat(t, 4)
        sign = np.array([p.sign for p in self._phases])[k]
        wrapped = F.theta_from_flat(flat, sign, self.g0)
        theta = np.empty_like(wrapped)
        refs = self._theta_references()
        for i, ph in enumerate(self._phases):
            m = k == i
            if m.any():
                theta[m] = _unwrap_to_reference(refs[i], t[m] - ph.t0, wrapped[m])
        # (23), (21), (15) in one generated call (flat._motion_exprs)
        xi, dtheta, eta, x, y, dx, dy, s1, s2, ax, ay, ddtheta, rho = F.motion_from_flat(
            wrapped, flat, self.K, self.g0)
        return PlanSample(
            t=t, x=x, y=y, theta=theta, dx=dx, dy=dy, dtheta=dtheta, ddx=ax, ddy=ay, ddtheta=ddtheta,
            xi=xi, eta=eta, rho=rho, flat=flat, sigma=np.stack([s1, s2], axis=-1), phase=k,
        )

    def to_csv(self, path, rate, *, arm=None):
        """Write the plan sampled at ``rate`` Hz (from 0 to T inclusive) to a CSV file with a header.

        Columns: ``t, x, y, theta, dx, dy, dtheta, xi, eta, rho``; with an ``arm``
        also its joint positions ``q1..qn``, speeds ``dq1..dqn`` and the nominal
        torques of its active joints ``tau1..tau(n-1)``. SI units, radians.  The file is
        written to a temporary file beside ``path`` and renamed over it (:func:`util.files.atomic_write`):
        a write that fails or is interrupted leaves ``path`` as it was and no partial file.

        Parameters
        ----------
        path : str or path-like
        rate : float
            Samples per second, > 0.
        arm : Arm3R or robots.PassiveLastJointArm, optional

        Returns
        -------
        int
            Number of rows written.
        """
        rate = positive("rate", rate, "samples per second")
        n = csv_rows(self.T, rate)
        t = np.arange(n) / rate
        if t[-1] < self.T - 1e-12:
            t = np.append(t, self.T)
        s = self.sample(t)
        names = ["t", "x", "y", "theta", "dx", "dy", "dtheta", "xi", "eta", "rho"]
        cols = [getattr(s, k) for k in names]
        if arm is not None:
            with np.errstate(all="ignore"):
                q, dq, _ = arm.joint_trajectory(self, t)
                tau = arm.nominal_torques(self, t, sample=s)
            bad = ~(np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(dq), axis=1) & np.all(np.isfinite(tau), axis=1))
            if bad.any():
                raise ValueError(
                    f"the arm's joint motion or torques are not finite in double precision at {int(bad.sum())} "
                    f"of {t.size} samples (first t = {t[bad][0]:g} s): its lengths and masses are too far "
                    f"from the scale of the plan")
            n = q.shape[1]
            names += [f"q{i}" for i in range(1, n + 1)] + [f"dq{i}" for i in range(1, n + 1)]
            names += [f"tau{i}" for i in range(1, tau.shape[1] + 1)]
            cols += [*q.T, *dq.T, *tau.T]
        with atomic_write(path) as fh:      # whole or not at all: a failed or interrupted write keeps the old file
            np.savetxt(fh, np.column_stack(cols), delimiter=",", header=",".join(names), comments="", fmt="%.12g")
        return t.size

    def rho_extrema(self):
        """Per phase: ``(min |rho|, its time, max |rho|)``, exact (:func:`rho.min_abs_rho` on (24)).

        Returns
        -------
        list of (float, float, float)
        """
        out = []
        for ph in self._phases:
            value, lam, top = min_abs_rho(*ph.rho_vector_polys(self.g0))
            out.append((value, ph.t0 + lam * ph.T, top))
        return out

    def min_abs_rho(self):
        """Exact minimum of |rho| over [0, T] and the time where it is attained.

        Returns
        -------
        (value, time) : tuple of float
        """
        value, time, _ = min(self.rho_extrema(), key=lambda e: e[0])
        return value, time

    def __repr__(self):
        v, tm = self.min_abs_rho()
        return (f"Plan({self.n_phases} phase(s), T={self.T:g} s, K={self.K:g}, g0={self.g0:g}, "
                f"min|rho|={v:.4g} at t={tm:.4g} s)")


def _as_states(states):
    out = []
    for i, s in enumerate(states):
        if not isinstance(s, LinkState):
            raise ValueError(f"states[{i}] must be a LinkState, got {type(s).__name__}")
        out.append(s)
    return out


def _vector(name, values, n):
    return vector(name, values, n, "values (one per knot)")


def _knot_flat(state, xi, eta, K, g0):
    """Flat coordinates of a knot (the unchecked fast path); inf where a term overflows.

    The generated scalar code is Python float arithmetic: it overflows to inf (or nan) without a
    numpy warning, except for ``**``, which raises.
    """
    try:
        return F.flat_from_state_scalar(*state.as_tuple(), xi, eta, K, g0)
    except OverflowError:          # a Python float power (x ** 2) beyond the largest double
        return np.full((4, 2), np.inf)


def _singular_message(i, times, value, when, top, floor):
    tol = RHO_RTOL * max(top, floor)
    return (f"rho vanishes at t = {when:.6g} s on phase {i} [{times[i]:g}, {times[i + 1]:g}] s, within "
            f"the tolerance: min |rho| = {value:.3g} m/s^2 is not above {tol:.3g} m/s^2 "
            f"(RHO_RTOL = {RHO_RTOL:g} times the larger of max |rho| = {top:.3g} and K / T^2 = {floor:.3g}); "
            f"change the compensator values xi (and eta) at the knots, the duration, or add an "
            f"intermediate state with plan_via; pass check=False to inspect the plan")


def _rho_floor(K, D):
    """``K / D^2`` (m/s^2): the scale of rho in the units of the problem, capped at PLAN_LIMIT."""
    return min(K / D / D, PLAN_LIMIT)


def plan_via(states, times, *, K, g0, xi, eta=None, check=True):
    """Plan a multi-phase motion through knot states at given times.

    Parameters
    ----------
    states : sequence of LinkState
        Knot states (at least two): start, intermediate states, goal.
    times : sequence of float
        Increasing knot times with ``times[0] = 0``.
    K : float
        Distance of the centre of percussion from the passive joint, > 0.
    g0 : float
        Gravity along -y in the plane of motion, ``9.81 cos(psi)``.
    xi, eta : sequence of float
        Compensator values at each knot (``eta`` defaults to zeros). They are
        the free parameters of the boundary conditions.
    check : bool
        When true (default), raise :class:`SingularPlanError` if rho vanishes
        or changes sign on any phase.

    Returns
    -------
    Plan
    """
    states = _as_states(states)
    n = len(states)
    if n < 2:
        raise ValueError(f"states must hold at least two LinkStates (start and goal), got {n}")
    times = _vector("times", times, n)
    if times[0] != 0.0:
        raise ValueError(f"times[0] must be 0, got {times[0]:g}")
    if not np.all(np.diff(times) > 0):
        raise ValueError(f"times must be strictly increasing, got {times.tolist()}")
    xi = _vector("xi", xi, n).tolist()
    eta = [0.0] * n if eta is None else _vector("eta", eta, n).tolist()
    K, g0 = check_K_g0(K, g0)
    check_K_representable(K)
    times = times.tolist()

    # arguments are checked: the unchecked fast paths of boundary_conditions and (25)
    bc = [_knot_flat(s, a, b, K, g0) for s, a, b in zip(states, xi, eta)]
    rho_knots = [a + g0 * math.sin(s.theta) for s, a in zip(states, xi)]
    check_plannable(bc, times)   # numbers double precision cannot plan: one line, the range
    phases = []
    for i in range(n - 1):
        duration = times[i + 1] - times[i]
        coeffs = septic_solve(bc[i], bc[i + 1], duration)
        r0, r1 = rho_knots[i], rho_knots[i + 1]
        sign = math.copysign(1.0, r0 if r0 != 0 else r1)
        if check and (r0 == 0 or r1 == 0):
            raise SingularPlanError(
                f"rho = xi + g0 sin(theta) is 0 at knot {i if r0 == 0 else i + 1} "
                f"(t = {times[i] if r0 == 0 else times[i + 1]:g} s): choose xi there so that rho != 0")
        if check and r0 * r1 < 0:
            raise SingularPlanError(
                f"rho changes sign on phase {i} [{times[i]:g}, {times[i + 1]:g}] s: "
                f"rho = {r0:.4g} at the start and {r1:.4g} at the end; choose xi at the knots so "
                f"that xi + g0 sin(theta) has one sign, or add a knot")
        phases.append(_Phase(float(times[i]), duration, coeffs, sign))
    if check:
        check_rho_representable(times, rho_knots)

    plan = Plan(phases, states, times, xi, eta, K, g0)
    # The exact test (roots of a degree-9 polynomial per phase) only when the cheap
    # certificate cannot prove regularity: it does on regular plans, in ~20 us.
    # The tolerance is relative to max |rho| and, in the units of the problem, to K / T^2
    # (positions scaled by K, time by T): the verdict does not depend on the units.
    floors = [_rho_floor(K, ph.T) for ph in phases]
    if check and not all(certainly_regular(*ph.rho_vector_polys(g0), floor=f) for ph, f in zip(phases, floors)):
        for i, (value, when, top) in enumerate(plan.rho_extrema()):
            if value <= RHO_RTOL * max(top, floors[i]):
                raise SingularPlanError(_singular_message(i, times, value, when, top, floors[i]))
    return plan


def plan_transfer(start, goal, T, *, K, g0, xi, eta=(0.0, 0.0), check=True):
    """Plan a single-phase transfer from ``start`` to ``goal`` in time ``T``.

    Parameters
    ----------
    start, goal : LinkState
    T : float
        Duration, > 0.
    K, g0 : float
        See :func:`plan_via`.
    xi, eta : pair of float
        Compensator values ``(xi_s, xi_g)`` and ``(eta_s, eta_g)`` at start and goal.
    check : bool
        Raise :class:`SingularPlanError` when rho vanishes or changes sign.

    Returns
    -------
    Plan

    Examples
    --------
    The zero-gravity case of section 5.1.1:

    >>> import math, passive_last_joint as plj
    >>> plan = plj.plan_transfer(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.pi / 4),
    ...                          10.0, K=2 / 3, g0=0.0, xi=(-0.1, -0.1))
    >>> round(plan.T, 1)
    10.0
    """
    T = duration(T)
    xi = _vector("xi", xi, 2)
    eta = _vector("eta", eta, 2)
    return plan_via([start, goal], [0.0, T], K=K, g0=g0, xi=xi, eta=eta, check=check)


def plan_window(plan, t_end, t_start=0.0):
    """The part ``[t_start, t_end]`` of a plan, as a :class:`planning.Plan` of its own starting at 0.

    :func:`simulation.simulate_tracking` integrates over the whole plan; a window
    lets it run on a shorter horizon, or from a later start, with the same
    desired motion. The window is planned with :func:`planning.plan_via`
    through the plan's states and compensator values at ``t_start``, at the
    knots inside the window and at ``t_end``: the 7th-degree polynomial of each
    piece is fixed by derivatives 0-3 at its two ends, so it *is* the
    original one (to round-off, about 1e-13 here).

    Parameters
    ----------
    plan : Plan
    t_end, t_start : float
        ``0 <= t_start < t_end <= plan.T``.

    Returns
    -------
    Plan
        ``window.flat(t) == plan.flat(t + t_start)`` for ``t`` in ``[0, t_end - t_start]``.
    """
    t_start, t_end = float(t_start), float(t_end)
    if not (0.0 <= t_start < t_end <= plan.T):
        raise ValueError(f"need 0 <= t_start < t_end <= T = {plan.T:g}, got [{t_start:g}, {t_end:g}]")
    knots = [t_start] + [t for t in plan.times[1:-1] if t_start < t < t_end] + [t_end]
    s = plan.sample(knots)
    states = [LinkState(s.x[k], s.y[k], s.theta[k], s.dx[k], s.dy[k], s.dtheta[k]) for k in range(len(knots))]
    return plan_via(states, [t - t_start for t in knots], K=plan.K, g0=plan.g0, xi=s.xi, eta=s.eta)
