"""Differential flatness with ``control.flatsys`` next to dynamic feedback linearization (section 2.1).

Two questions of section 2.1 of the paper, answered on its zero-gravity case:

1. *Planning.* A flatness planner (``control.flatsys.point_to_point``) and the
   paper's inversion of the linearizing coordinates (:func:`planning.plan_transfer`)
   give the same trajectory, provided the flat system is posed so that
   point_to_point imposes what (25) imposes: derivatives 0..3 of the centre of
   percussion (CP) at both ends, i.e. robot *and* compensator state.
   :func:`boundary_flat_system` is that formulation; :func:`extended_flat_system`
   is the dynamically extended system of section 4 as a genuine control system
   (8 states, inputs ``sigma``), on which point_to_point poses another problem.
   :func:`pitfalls` measures what goes wrong with the natural mistakes.
2. *Tracking.* The linearizing controller (26) recovers an initial state error
   exponentially; a flatness feed-forward (the nominal torques) plus a PD on the
   active joints, designed "in the original coordinates", does not:
   :func:`simulate_feedforward_pd` and :func:`section21_comparison`.

All maps come from the lambdified SymPy expressions of :mod:`maps.flat` (13)-(23);
nothing is typed by hand.  Expensive results are cached per process.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import paper
from ..maps import flat as F
from ..maps.generated import open_loop_functions
from ..planning import LinkState
from ..simulation import SimulationResult, initial_state_on_plan, simulate_open_loop, simulate_tracking
from ..simulation.checks import joint_vector, output_times
from ..simulation.defaults import OUTPUT_POINTS
from ..simulation.open_loop import open_loop_result
from ..simulation.phases import integrate_phases, stop_events
from ..simulation.reference import nominal_torque_function, planned_joint_motion_function
from ..util.cache import disk_cached
from ..util.checks import check_K_g0, check_tolerances
from . import zero_gravity as zg

__all__ = [
    "extended_flat_system", "boundary_flat_system", "FlatsysPlan", "point_to_point_transfer",
    "zero_gravity_point_to_point", "compare_with_plan", "Pitfall", "pitfalls", "SINGULAR_TASK", "singular_transfer", "pd_gains",
    "desired_joint_function", "simulate_feedforward_pd", "Section21", "section21_comparison",
    "SECTION21_OMEGAS", "passive_link_variation",
]

#: Bandwidths (rad/s) of the PD on the active joints: the paper's pole radius 2 and a stiff 10.
SECTION21_OMEGAS = (2.0, 10.0)


def _rot(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _check_sign(sign):
    if sign not in (1, -1, 1.0, -1.0):
        raise ValueError(f"sign must be +1 or -1 (the sign of rho on the plan), got {sign!r}")
    return float(sign)


# ------------------------------------------------------------------ flat systems

def extended_flat_system(K, g0, sign):
    """The dynamically extended system of section 4 as a ``control.flatsys.FlatSystem``.

    State ``(x, y, theta, dx, dy, dtheta, xi, eta)`` (robot after the PFL (12)
    and compensator (17)-(18)), input ``(sigma1, sigma2)``, flat output the CP
    (13).  Its flag holds derivatives 0..4 of each output: 0..3 are the
    linearizing coordinates (13), (14), (16), (19) of the state, the 4th is
    ``R(theta) (A sigma + b)`` (the input enters there).  A genuine control
    system: the update function is (12) under the feedback (15) and the two
    integrators ``xi' = eta``, ``eta' = sigma1``.

    Parameters
    ----------
    K, g0 : float
    sign : +1 or -1
        Sign of rho, the branch of the inverse map (23).

    Returns
    -------
    control.flatsys.FlatSystem
        8 states, 2 inputs.
    """
    import control.flatsys as fs

    K, g0 = check_K_g0(K, g0)
    sign = _check_sign(sign)

    def forward(x, u, params=None):
        x = np.asarray(x, dtype=float)
        Y = F.flat_from_state(*x, K=K, g0=g0)                                   # (4, 2)
        A = F.decoupling_matrix(x[2], x[6], K=K, g0=g0)
        b = F.drift(x[2], x[5], x[6], x[7], K=K, g0=g0)
        v = _rot(x[2]) @ (A @ np.asarray(u, dtype=float) + b)                 # y'''' = R (A sigma + b)
        return [np.append(Y[:, 0], v[0]), np.append(Y[:, 1], v[1])]

    def reverse(zflag, params=None):
        Z = np.stack([np.asarray(z, dtype=float) for z in zflag], axis=-1)     # (5, 2)
        s = F.state_from_flat(Z[:4], K=K, g0=g0, sign=sign)                    # (23)
        x = np.array([s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.xi, s.eta], dtype=float)
        return x, np.asarray(F.linearizing_control(s.theta, s.dtheta, s.xi, s.eta, Z[4], K=K, g0=g0), float)  # (21)

    def update(t, x, u, params=None):
        acc = F.base_accelerations(x[2], x[5], x[6], u[1], K=K, g0=g0)          # (15) into (12)
        return np.array([x[3], x[4], x[5], acc[0], acc[1], acc[2], x[7], u[0]])

    return fs.FlatSystem(forward, reverse, updfcn=update, inputs=["sigma1", "sigma2"],
                         states=["x", "y", "theta", "dx", "dy", "dtheta", "xi", "eta"],
                         name="extended_link")


def boundary_flat_system(K, g0, sign, *, derivatives=4):
    """The CP planning problem of (25) as a ``FlatSystem``: robot state, compensator as "input".

    point_to_point imposes ``forward(x, u)`` at both ends and nothing else.
    With ``x`` the link state ``(x, y, theta, dx, dy, dtheta)``, ``u`` the
    compensator ``(xi, eta)`` and ``forward`` = (13), (14), (16), (19), it
    imposes derivatives 0..3 of the CP, exactly the boundary conditions of
    (25); ``reverse`` is (23).  This is bookkeeping rather than a control
    system: ``eta = xi'`` is part of the state of (17)-(18), not an input, so
    no update function is given (point_to_point never calls one).

    Parameters
    ----------
    K, g0 : float
    sign : +1 or -1
        Sign of rho on the plan.
    derivatives : int
        How many derivatives (0, 1, ...) the forward map returns: 4 is right.
        3 drops the jerk (19), 5 appends a zero 4th derivative ("at rest"):
        the pitfalls of :func:`pitfalls`.  ``reverse`` needs at least 4.

    Returns
    -------
    control.flatsys.FlatSystem
        6 states, 2 inputs.
    """
    import control.flatsys as fs

    K, g0 = check_K_g0(K, g0)
    sign = _check_sign(sign)
    if derivatives < 1:
        raise ValueError(f"derivatives must be >= 1, got {derivatives}")

    def forward(x, u, params=None):
        Y = F.flat_from_state(*np.asarray(x, dtype=float), *np.asarray(u, dtype=float), K=K, g0=g0)
        Y = np.vstack([Y, np.zeros((max(derivatives - 4, 0), 2))])[:derivatives]
        return [Y[:, 0].copy(), Y[:, 1].copy()]

    def reverse(zflag, params=None):
        s = F.state_from_flat(np.stack([np.asarray(z, dtype=float) for z in zflag], axis=-1), K=K, g0=g0,
                              sign=sign)
        return (np.array([s.x, s.y, s.theta, s.dx, s.dy, s.dtheta], dtype=float),
                np.array([s.xi, s.eta], dtype=float))

    return fs.FlatSystem(forward, reverse, inputs=["xi", "eta"],
                         states=["x", "y", "theta", "dx", "dy", "dtheta"], name=f"link_boundary_{derivatives}")


# ------------------------------------------------------------------ planning with point_to_point

@dataclass(frozen=True)
class FlatsysPlan:
    """A point_to_point solution.

    Attributes
    ----------
    trajectory : control.flatsys.SystemTrajectory
    coefficients : ndarray, shape (N, 2)
        Coefficients of ``(t/T)^k`` per output (the basis of :class:`planning.Plan`).
    warnings : tuple of str
        Warnings python-control issued (empty in strict mode, which raises).
    ncoefs : int
    """

    trajectory: object
    coefficients: np.ndarray
    warnings: tuple
    ncoefs: int

    def flat(self, t, order=4):
        """Derivatives 0..order of the CP at times ``t`` from the coefficients: (N, order + 1, 2)."""
        T = self.trajectory.basis.T
        t = np.atleast_1d(np.asarray(t, dtype=float))
        lam = t / T
        n = self.coefficients.shape[0]
        out = np.zeros((t.size, order + 1, 2))
        for k in range(order + 1):
            for j in range(k, n):
                fall = math.factorial(j) / math.factorial(j - k)
                out[:, k] += fall * lam[:, None] ** (j - k) * self.coefficients[j] / T**k
        return out


def point_to_point_transfer(sys, T, x0, u0, xf, uf, ncoefs=8, *, strict=True):
    """``control.flatsys.point_to_point`` with ``PolyFamily(ncoefs, T)``, warnings as errors when strict.

    ``PolyFamily(N)`` holds N coefficients (degree N - 1, despite its
    docstring's "degree"): the septic (25) is ``PolyFamily(8, T)``.  When the
    flag has more entries than coefficients can match, point_to_point only
    warns ("basis too small; solution may not exist") and returns the
    least-squares fit: ``strict=True`` turns that into an exception.

    Returns
    -------
    FlatsysPlan
    """
    import control.flatsys as fs

    with warnings.catch_warnings(record=not strict) as caught:
        warnings.simplefilter("error" if strict else "always")
        traj = fs.point_to_point(sys, [0.0, float(T)], x0, u0, xf, uf, basis=fs.PolyFamily(int(ncoefs), float(T)))
    msgs = tuple(str(w.message) for w in (caught or ()))
    return FlatsysPlan(traj, np.array(traj.coeffs, dtype=float).T, msgs, int(ncoefs))


@lru_cache(maxsize=None)
def _zero_gravity_case():

    c = paper.ZERO_GRAVITY
    start, goal = (LinkState(px, py, math.radians(th)) for px, py, th in c.states)
    plan = paper.case_plan(c)
    return c, start, goal, plan


@lru_cache(maxsize=None)
def zero_gravity_point_to_point(ncoefs=8):
    """The rest-to-rest transfer of section 5.1.1 by point_to_point on :func:`boundary_flat_system` (cached).

    Strict: any python-control warning raises.

    Returns
    -------
    FlatsysPlan
    """
    c, start, goal, plan = _zero_gravity_case()
    sys = boundary_flat_system(c.K, c.g0, plan.rho_signs[0])
    return point_to_point_transfer(sys, c.T, start.as_tuple(), (c.xi[0], c.eta[0]), goal.as_tuple(),
                                   (c.xi[1], c.eta[1]), ncoefs)


@lru_cache(maxsize=None)
def compare_with_plan(n=201):
    """point_to_point against :func:`planning.plan_transfer` on the zero-gravity case (cached).

    Returns
    -------
    dict
        ``coefficients``: max |difference| of the (8, 2) coefficients;
        ``states``: max |difference| of ``(x, y, theta, dx, dy, dtheta, xi, eta)``
        from ``SystemTrajectory.eval`` (the FlatSystem's reverse map) against
        ``Plan.sample`` on ``n`` times (theta compared modulo 2 pi: eval
        returns the atan2 branch, the plan unwraps); ``ends``: max |error| of
        the eval'd end states against the boundary data; ``min_abs_rho``:
        min |rho| of the eval'd trajectory on the grid, with the plan's exact
        minimum ``plan_min_abs_rho``.
    """
    c, start, goal, plan = _zero_gravity_case()
    p2p = zero_gravity_point_to_point(8)
    t = np.linspace(0.0, c.T, n)
    xs, us = p2p.trajectory.eval(t)
    s = plan.sample(t)
    ours = np.stack([s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.xi, s.eta])
    theirs = np.vstack([xs, us])
    diff = theirs - ours
    diff[2] = np.angle(np.exp(1j * diff[2]))                               # theta modulo 2 pi
    ends = np.abs(theirs[:, [0, -1]] - np.array([[*start.as_tuple(), c.xi[0], c.eta[0]],
                                                   [*goal.as_tuple(), c.xi[1], c.eta[1]]]).T).max()
    rho = F.rho(theirs[2], theirs[6], g0=c.g0)
    return {"coefficients": float(np.abs(p2p.coefficients - plan.coefficients[0]).max()),
            "states": float(np.abs(diff).max()), "ends": float(ends),
            "min_abs_rho": float(np.abs(rho).min()), "t_min_abs_rho": float(t[np.argmin(np.abs(rho))]),
            "plan_min_abs_rho": plan.min_abs_rho()[0], "t_plan_min_abs_rho": plan.min_abs_rho()[1]}


#: A straight-line task (the CP along the link's line, sec. 5.1: always singular): start, goal, T, xi.
SINGULAR_TASK = ((0.5, 1.0, 0.0), (1.5, 1.0, 0.0), 10.0, (-0.1, -0.1))


@lru_cache(maxsize=None)
def singular_transfer(n=4001):
    """A singular task (:data:`SINGULAR_TASK`) posed to both techniques: point_to_point and plan_transfer.

    point_to_point plans the flat output and reconstructs the state by its reverse map (23); along a
    straight line rho = |ydd| passes through 0 and the reconstructed link turns by pi between two
    samples.  ``plan_transfer`` (the linearization's planner, exact regularity test) refuses the task.

    Returns
    -------
    dict
        ``rho_ends`` (|rho| at the ends), ``min_abs_rho`` (on the ``n`` times of point_to_point's plan),
        ``theta_jump`` (largest |change of the reconstructed theta| between two samples, modulo 2 pi,
        rad), ``t_jump``, ``warnings`` (how many point_to_point issued), ``planner`` (the
        planner's verdict: ``"refused"`` or ``"accepted"``), ``exact_min_abs_rho`` (the planner's exact
        minimum, ``check=False``).
    """
    from ..planning import SingularPlanError, plan_transfer

    (x0, xg, T, xi), K = SINGULAR_TASK, paper.K_PAPER
    start, goal = LinkState(*x0[:2], x0[2]), LinkState(*xg[:2], xg[2])
    sol = point_to_point_transfer(boundary_flat_system(K, 0.0, int(np.sign(xi[0]))), T, start.as_tuple(),
                                  (xi[0], 0.0), goal.as_tuple(), (xi[1], 0.0), 8, strict=False)
    t = np.linspace(0.0, T, n)
    rho = np.hypot(*sol.flat(t, 2)[:, 2].T)
    xs, _ = sol.trajectory.eval(t)
    dth = np.abs(np.angle(np.exp(1j * np.diff(xs[2]))))
    try:
        plan_transfer(start, goal, T, K=K, g0=0.0, xi=xi)
        planner = "accepted"
    except SingularPlanError:
        planner = "refused"
    exact = plan_transfer(start, goal, T, K=K, g0=0.0, xi=xi, check=False).min_abs_rho()[0]
    return {"rho_ends": float(min(rho[0], rho[-1])), "min_abs_rho": float(rho.min()),
            "theta_jump": float(dth.max()), "t_jump": float(t[int(np.argmax(dth))]), "warnings": len(sol.warnings),
            "planner": planner, "exact_min_abs_rho": float(exact)}


@dataclass(frozen=True)
class Pitfall:
    """One way of posing the transfer to point_to_point, and what came out.

    Attributes
    ----------
    label : str
    system : str
        ``"boundary"`` or ``"extended"``, its number of derivatives, basis size.
    outcome : str
        ``"error"`` (an exception), ``"warning"`` or ``"silent"``.
    message : str
        The exception's or warning's text (empty when silent).
    coefficient_difference : float
        Max |coefficients - ours| (nan after an error; extra coefficients compared to 0).
    boundary_error : float
        Max |derivatives 0..3 at the ends - the boundary data of (25)| (nan after an error).
    cp_path_difference : float
        Max |CP(t) - CP_plan(t)| over [0, T], m.
    min_abs_rho : float
        Min |rho| along the solution on a fine grid (|rho| = |(y1'', y2'' + g0)|, (24)).
    """

    label: str
    system: str
    outcome: str
    message: str
    coefficient_difference: float
    boundary_error: float
    cp_path_difference: float
    min_abs_rho: float


@lru_cache(maxsize=None)
def pitfalls(n=4001):
    """Natural ways of getting point_to_point wrong on the zero-gravity transfer, measured (cached).

    - ``right``: boundary system, 4 derivatives, ``PolyFamily(8)``;
    - ``too-few-derivatives``: the forward map drops the jerk (3 derivatives):
      rank 12 = flag size, so no warning; a minimum-norm solution that misses
      the jerk (19) (``eta``, ``dtheta``) at the ends;
    - ``too-many-derivatives``: the forward map appends a zero 4th derivative
      ("rest"): 20 conditions, 16 coefficients, only a warning, and a
      least-squares answer that meets no condition exactly;
    - ``basis-too-big``: ``PolyFamily(10)``: 16 conditions, 20 coefficients,
      no warning, the minimum-norm coefficients (not (25));
    - ``extended-8``: the genuine extended system with ``PolyFamily(8)``:
      refused, ``ValueError`` (needs 2 (8 + 2) = 20 coefficients);
    - ``extended-10``: the extended system with ``PolyFamily(10)`` and the
      default ``u0 = uf = 0``: it imposes the 4th derivative too (here
      ``sigma = 0`` at rest gives ``v = 0``), a 9th-degree polynomial.

    Returns
    -------
    tuple of Pitfall
    """
    c, start, goal, plan = _zero_gravity_case()
    sign = plan.rho_signs[0]
    t = np.linspace(0.0, c.T, n)
    ref = plan.flat(t, 3)
    bc = np.stack([ref[0], ref[-1]])                                      # (2, 4, 2) boundary data
    ours = plan.coefficients[0]
    x0, xf = start.as_tuple(), goal.as_tuple()
    u0, uf = (c.xi[0], c.eta[0]), (c.xi[1], c.eta[1])
    ext0, extf = (*x0, *u0), (*xf, *uf)
    cases = (
        ("right", "boundary, 4 derivatives, PolyFamily(8)", boundary_flat_system(c.K, c.g0, sign), x0, u0, xf, uf, 8),
        ("too-few-derivatives", "boundary, 3 derivatives, PolyFamily(8)",
         boundary_flat_system(c.K, c.g0, sign, derivatives=3), x0, u0, xf, uf, 8),
        ("too-many-derivatives", "boundary, 5 derivatives (4th = 0), PolyFamily(8)",
         boundary_flat_system(c.K, c.g0, sign, derivatives=5), x0, u0, xf, uf, 8),
        ("basis-too-big", "boundary, 4 derivatives, PolyFamily(10)", boundary_flat_system(c.K, c.g0, sign),
         x0, u0, xf, uf, 10),
        ("extended-8", "extended, 5 derivatives, PolyFamily(8)", extended_flat_system(c.K, c.g0, sign),
         ext0, (0.0, 0.0), extf, (0.0, 0.0), 8),
        ("extended-10", "extended, 5 derivatives, PolyFamily(10), u = 0 at the ends",
         extended_flat_system(c.K, c.g0, sign), ext0, (0.0, 0.0), extf, (0.0, 0.0), 10),
    )
    out = []
    for label, system, sys, a0, b0, af, bf, ncoefs in cases:
        try:
            sol = point_to_point_transfer(sys, c.T, a0, b0, af, bf, ncoefs, strict=False)
        except ValueError as e:
            out.append(Pitfall(label, system, "error", f"{type(e).__name__}: {e}", math.nan, math.nan, math.nan,
                               math.nan))
            continue
        coeffs = np.zeros((max(ncoefs, 8), 2))
        coeffs[:ncoefs] = sol.coefficients
        padded = np.zeros_like(coeffs)
        padded[:8] = ours
        f = sol.flat(t, 3)
        w = f[:, 2] + np.array([0.0, c.g0])
        out.append(Pitfall(
            label, system, "warning" if sol.warnings else "silent", "; ".join(sol.warnings),
            float(np.abs(coeffs - padded).max()), float(np.abs(np.stack([f[0], f[-1]]) - bc).max()),
            float(np.linalg.norm(f[:, 0] - ref[:, 0], axis=1).max()), float(np.hypot(w[:, 0], w[:, 1]).min())))
    return tuple(out)


# ------------------------------------------------------------------ flatness feed-forward + PD (section 2.1)

def pd_gains(arm, q, omega, zeta=1.0):
    """PD gains on joints 1, 2 from their own inertia: ``Kp = M_ii omega^2``, ``Kd = 2 zeta M_ii omega``.

    Each active joint, taken alone (the others locked), is then a
    second-order system with natural frequency ``omega`` and damping
    ``zeta``: with ``omega = 2``, ``zeta = 1`` a double pole at -2, the
    bandwidth of the paper's tracking poles.

    Returns
    -------
    (kp, kd) : ndarrays, shape (2,)
    """
    if not (omega > 0 and zeta > 0):
        raise ValueError(f"omega and zeta must be > 0, got {omega!r}, {zeta!r}")
    m = np.diag(arm.mass_matrix(np.asarray(q, dtype=float)))[:2]
    return m * omega**2, 2.0 * zeta * m * omega


def desired_joint_function(arm, plan):
    """Scalar planned joint state of the active joints: ``f(t) -> (q1, q2, dq1, dq2)``.

    The route of :meth:`robots.Arm3R.joint_trajectory` -- (23), the arm's
    inverse kinematics and the 2R Jacobian -- without per-call array overhead
    (the simulation calls it at every step).  ``q1`` comes from ``atan2``
    (wrapped): compare angles modulo 2 pi.
    """

    arm.check_plan(plan)
    motion = planned_joint_motion_function(arm, plan)

    def f(t):
        q1, q2, _, dq1, dq2, _, _, _ = motion(t)
        return q1, q2, dq1, dq2

    return f


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def simulate_feedforward_pd(arm, plan, q0, dq0=(0.0, 0.0, 0.0), *, kp, kd, t_eval=None, rtol=1e-9, atol=1e-9,
                            method="DOP853", blowup=1e6, max_nfev=50_000):
    """A flatness-only tracker on the full arm: nominal torques plus a PD on the active joints.

    ``tau = tau_nom(t) + Kp (q_d(t) - q) + Kd (dq_d(t) - dq)`` on joints 1, 2,
    with ``tau_nom`` the plan's nominal torques (:meth:`robots.Arm3R.nominal_torques`,
    the flatness feed-forward) and ``q_d`` the planned joint motion
    (:meth:`robots.Arm3R.joint_trajectory`); the angle error is taken modulo
    2 pi.  Integrated as :func:`simulation.simulate_open_loop` is (same events,
    phase by phase).

    Parameters
    ----------
    arm : Arm3R
    plan : Plan
    q0, dq0 : array_like, shape (3,)
    kp, kd : float or pair of float
        Gains of joints 1 and 2 (N m/rad, N m s/rad); see :func:`pd_gains`.
    t_eval, rtol, atol, method, blowup, max_nfev
        As for :func:`simulation.simulate_open_loop`.

    Returns
    -------
    SimulationResult
        ``tau`` the applied torques; ``xi``, ``eta`` the plan's; ``rho`` of
        the actual theta with them; ``extra["gains"] = (kp, kd)``.
    """

    check_tolerances(rtol, atol)
    arm.check_plan(plan)
    t_out = output_times(plan, t_eval, OUTPUT_POINTS)
    q0, dq0 = joint_vector("q0", q0, 3), joint_vector("dq0", dq0, 3)
    kp = np.broadcast_to(np.asarray(kp, dtype=float), (2,)).copy()
    kd = np.broadcast_to(np.asarray(kd, dtype=float), (2,)).copy()
    if not (np.all(np.isfinite(kp)) and np.all(np.isfinite(kd)) and np.all(kp >= 0) and np.all(kd >= 0)):
        raise ValueError(f"kp and kd must be finite and >= 0, got {kp}, {kd}")
    nominal = nominal_torque_function(arm, plan)
    desired = desired_joint_function(arm, plan)
    _, _, forward = open_loop_functions()
    params = (*arm.lengths, *arm.masses, arm.g0)
    kp1, kp2, kd1, kd2 = (float(v) for v in (*kp, *kd))

    def torques(t, z):
        t1, t2 = nominal(t)
        q1d, q2d, dq1d, dq2d = desired(t)
        return (t1 + kp1 * _wrap(q1d - z[0]) + kd1 * (dq1d - z[3]),
                t2 + kp2 * _wrap(q2d - z[1]) + kd2 * (dq2d - z[4]))

    def rhs(t, z):
        return np.array([z[3], z[4], z[5], *forward(*z.tolist(), *torques(t, z), *params)])

    events = stop_events(None, 0.0, 1.0, blowup)[1:]     # no linearizing controller: elbow and blow-up only
    t, z, status, message, t_stop, nfev = integrate_phases(
        rhs, np.concatenate([q0, dq0]), plan, t_out, events, rtol, atol, method, max_nfev)
    tc = np.clip(t, 0, plan.T)
    tau = np.array([torques(tk, zk) for tk, zk in zip(tc, z)]).reshape(-1, 2)
    return open_loop_result(arm, plan, t, z, tau, status, message, t_stop, nfev, extra={"gains": (kp, kd)},
                            goal=False)


@dataclass(frozen=True)
class Section21:
    """The tracking comparison of section 2.1 on the zero-gravity case, from the paper's off-path start.

    Attributes
    ----------
    plan, arm, q0 :
        The plan of section 5.1.1, its arm and the start ``(0.5, 0.9, 15 deg)`` at rest.
    linearizing : SimulationResult
        :func:`zero_gravity.paper_tracking` (poles at -2, ``xi(0) = -0.1``).
    pd : dict
        ``omega -> SimulationResult`` of :func:`simulate_feedforward_pd` with :func:`pd_gains`.
    gains : dict
        ``omega -> (kp, kd)``.
    open_loop : SimulationResult
        The nominal torques alone from the same start.
    """

    plan: object
    arm: object
    q0: np.ndarray
    linearizing: object
    pd: dict
    gains: dict
    open_loop: object

    def runs(self):
        """``(label, result)`` pairs in display order."""
        out = [("linearizing (26), poles -2", self.linearizing)]
        out += [(f"feed-forward + PD, omega = {w:g}", r) for w, r in self.pd.items()]
        return out + [("feed-forward alone", self.open_loop)]

    def theta_error(self, result):
        """``theta_d(t) - theta(t)`` (rad) of a run."""
        return self.plan.sample(np.clip(result.t, 0, self.plan.T)).theta - result.q.sum(axis=1)

    def summary(self, result, window=(8.0, 10.0)):
        """Dict: status, initial and final |CP error| (m), final |base position error| (m), final
        |theta error| (deg), max |CP error| on ``window`` and overall."""
        e = np.linalg.norm(result.cp_error, axis=1)
        late = (result.t >= window[0]) & (result.t <= window[1])
        th = self.theta_error(result)
        x, y, _ = self.arm.forward_kinematics(result.q[-1])
        d = self.plan.sample([min(result.t[-1], self.plan.T)])
        return {"status": result.status, "t_stop": float(result.t_stop), "cp_initial": float(e[0]),
                "cp_final": float(e[-1]), "base_final": float(np.hypot(x - d.x[0], y - d.y[0])),
                "theta_initial_deg": float(np.degrees(abs(th[0]))), "theta_final_deg": float(np.degrees(abs(th[-1]))),
                "cp_late_max": float(e[late].max()) if late.any() else math.nan, "cp_max": float(e.max())}


@lru_cache(maxsize=None)
@disk_cached
def section21_comparison(omegas=SECTION21_OMEGAS, n=201, rtol=1e-8, q3_offset=None):
    """Linearizing feedback vs flatness feed-forward (+ PD), from one initial error (cached).

    Same plan, same start, same output grid and tolerances for every run.

    Parameters
    ----------
    omegas : tuple of float
        PD bandwidths, gains by :func:`pd_gains` at the start configuration.
    n : int
        Output times on [0, T].
    rtol : float
        ``rtol = atol`` of the integrator.
    q3_offset : float, optional
        None: the paper's off-path start ``paper.TRACKING_START`` at rest (the
        linearizing run is :func:`zero_gravity.paper_tracking`, the run of chapter
        5). A number: the plan's own start with the passive joint turned by
        this angle (rad), a small error for the local question.

    Returns
    -------
    Section21
    """

    plan, arm = zg.case()
    t = np.linspace(0.0, plan.T, n)
    if q3_offset is None:
        q0 = zg.tracking_start(arm)
        lin = zg.paper_tracking(n=n, rtol=rtol).result
    else:
        qs, _, xi0, eta0 = initial_state_on_plan(arm, plan)
        q0 = qs + np.array([0.0, 0.0, float(q3_offset)])
        lin = simulate_tracking(arm, plan, q0, xi0=xi0, eta0=eta0, t_eval=t, rtol=rtol, atol=rtol)
    pd, gains = {}, {}
    for w in omegas:
        gains[w] = pd_gains(arm, q0, w)
        pd[w] = simulate_feedforward_pd(arm, plan, q0, kp=gains[w][0], kd=gains[w][1], t_eval=t, rtol=rtol,
                                        atol=rtol)
    ol = simulate_open_loop(arm, plan, q0, np.zeros(3), t_eval=t, rtol=rtol, atol=rtol)
    return Section21(plan, arm, q0, lin, pd, gains, ol)


@lru_cache(maxsize=None)
def passive_link_variation(delta=1e-3, n=201, grid=4001):
    """Orientation error of the link when its base follows the zero-gravity plan exactly (cached).

    The passive joint obeys (12), ``K theta'' = sin(theta) ax - cos(theta) ay``
    (g0 = 0); with the base accelerations ``(ax, ay)`` of the plan held fixed,
    a small orientation error obeys the variational equation
    ``delta'' = (xi + K dtheta^2) / K * delta`` (the base acceleration along the
    link, ``xi + K dtheta^2`` by (15), over K).  It is the limit of a joint PD
    of infinite stiffness around the nominal torques.

    Parameters
    ----------
    delta : float
        Initial error ``theta - theta_d`` (rad), at rest.
    n : int
        Output times on [0, T].
    grid : int
        Samples of the coefficient along the plan (cubic spline in between).

    Returns
    -------
    (t, error) : ndarrays, shape (n,)
    """
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline


    plan, _ = zg.case()
    tg = np.linspace(0.0, plan.T, grid)
    smp = plan.sample(tg)
    coef = CubicSpline(tg, (smp.xi + plan.K * smp.dtheta**2) / plan.K)
    t = np.linspace(0.0, plan.T, n)
    sol = solve_ivp(lambda tt, z: [z[1], coef(tt) * z[0]], (0.0, plan.T), [float(delta), 0.0], t_eval=t,
                    rtol=1e-10, atol=1e-14 * max(abs(delta), 1e-300))
    return sol.t, sol.y[0]
