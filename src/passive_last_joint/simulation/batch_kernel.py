"""The compiled batch integrator: one Dormand-Prince 5(4) run per closed loop, the runs over ``numba.prange``.

Plain Python over float arrays.  :func:`maps.compiled.compiled_module` copies this module's source
(without the block of plain bindings below) under the numba-compiled generated closed loop and
compiles it with ``cache=True``; imported as it is, the same functions run as plain Python on the
math-lambdified closed loop (slow, but the very same algorithm).

Each run is integrated as ``scipy.integrate.solve_ivp(method="RK45")`` inside
:func:`simulation.phases.integrate_phases` integrates it, step for step: the same tableau
(Dormand & Prince 1980, Shampine's dense output), the same error norm (RMS over the state of
``err / (atol + rtol max(|y|, |y_new|))``, a step accepted when it is below 1), the same step
control (safety 0.9, factors in [0.2, 10], no growth right after a rejection, the minimum step
``10 ulp(t)``), the same initial step (Hairer, Norsett & Wanner, II.4), a restart at each knot of
the plan from the dense output there, the same terminal events (located on the dense output to
4 eps) and the same evaluation budget.  The tolerances therefore mean what they mean for
``simulate_tracking(method="RK45")``, and the tests compare the two run by run.

Status codes: 0 completed, 1 singular, 2 elbow singular, 3 diverged, 4 stalled (the order of
:data:`simulation.result.STATUSES`).  The kernel cannot spin: a state, slope or step that is not finite
ends the run with ``diverged`` (a NaN compares false with everything, so every test of a step is
written to fail on NaN), and the evaluation budget is counted inside the retry loop of rejected
steps too.
"""

import math

import numpy as np

# --- plain bindings (the compiled copy replaces this block) ---
from ..maps.generated import closed_loop_function, open_loop_functions

closed_loop = closed_loop_function()
forward_dynamics = open_loop_functions()[2]
prange = range


def kernel(func):
    return func


kernel_parallel = kernel
kernel_inline = kernel
# --- end of plain bindings ---

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
EPS = 2.220446049250313e-16
RK_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
RK_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]])
RK_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
RK_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
RK_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])
ELBOW = 1e-6
#: Accepted steps a delayed run keeps (its dense output, a ring): at least delay / step of them are read.
HISTORY = 4096


@kernel
def desired(t, D, starts, durations, T, yd):
    """The plan's flat coordinates 0..4 at ``t`` into ``yd`` (:func:`simulation.reference.desired_flat_function`)."""
    k = starts.shape[0] - 1
    while k > 0 and t < starts[k]:
        k -= 1
    lam = (min(max(t, 0.0), T) - starts[k]) / durations[k]
    for r in range(10):
        s = 0.0
        for j in range(8):
            s += D[k, r, j] * lam ** j
        yd[r] = s


@kernel
def delayed_row(tq, hist, hn):
    """The row of ``hist`` (the ring of accepted steps) whose step holds time ``tq``: -1 before the first
    step (the start state), -2 when it is older than the ring keeps."""
    size = hist.shape[0]
    count = hn[0]
    oldest = max(0, count - size)
    for j in range(count - 1, oldest - 1, -1):
        row = j % size
        if hist[row, 0] <= tq:
            return row
    return -1 if count <= size else -2


@kernel
def set_interval(t, fx, dp):
    """The disturbance's interval of a step from ``t`` (into ``fx[4]``, ``fx[5]``); returns where it ends: the
    next hold boundary or pulse edge.  A step never crosses it, so the torques are smooth on every step."""
    hold = fx[2]
    i = int(t / hold)
    if (i + 1) * hold <= t:
        i += 1
    fx[4], fx[5] = i, t
    end = (i + 1) * hold
    for q in range(int(fx[3])):
        if t < dp[q, 0] < end:
            end = dp[q, 0]
        if t < dp[q, 1] < end:
            end = dp[q, 1]
    return end


@kernel_inline
def held_slope(z, p, u, f):
    """The sampled clock's plant slope into ``f``: the first branch of :func:`rhs` without the torques and
    rho, which a stage of a step between two samples does not need."""
    dd = forward_dynamics(z[0], z[1], z[2], z[3], z[4], z[5], u[1], u[2], p[0], p[1], p[2], p[3], p[4], p[5], p[6])
    f[0], f[1], f[2] = z[3], z[4], z[5]
    f[3], f[4], f[5] = dd[0], dd[1], dd[2]
    f[6], f[7] = z[7], u[3]


@kernel
def rhs(t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f, tau, u):
    """The closed loop's state derivative into ``f``, the commanded (clipped) torques into ``tau``; returns rho.

    ``nh = (T_noise, hold)``: with ``hold > 0`` the controller reads the joint state plus the
    cubic-spline noise of :class:`simulation.SensorNoise` (per-interval coefficients ``nc``,
    shape (4, intervals, 6)) and the plant moves on its true state, as in :func:`simulate_tracking`.
    ``fx = (k, delay, hold of dv, pulses, interval, its time)`` are the effects of :mod:`simulation.effects`: with
    ``delay > 0`` the controller reads the state ``delay`` back on the dense output ``hist``
    (rows ``t_old, h, y_old (8), Q (8 x 4)``; ``zr`` before the first step); the plant gets
    ``k`` times the clipped torques plus the held disturbance ``dv`` and the pulses ``dp``.
    On the sampled clock (``u[0] > 0``) the plant moves under the torques ``u[1], u[2]`` held since the last
    sample and the compensator under its held ``sigma1 = u[3]`` (:func:`control`).
    """
    if u[0] > 0:                 # the sampled clock: the plant under the held torques, the controller idle
        held_slope(z, p, u, f)
        tau[0], tau[1] = u[4], u[5]
        return z[6] + c[11] * math.sin(z[0] + z[1] + z[2])     # rho of the true state
    desired(t, D, starts, durations, T, yd)
    m0, m1, m2, m3, m4, m5 = z[0], z[1], z[2], z[3], z[4], z[5]
    delayed = fx[1] > 0
    if delayed:
        row = delayed_row(t - fx[1], hist, hn)
        if row == -1:
            m0, m1, m2, m3, m4, m5 = zr[0], zr[1], zr[2], zr[3], zr[4], zr[5]
        elif row == -2:          # older than the ring keeps: no reading, the run fails (never a wrong one)
            m0 = math.nan
        else:
            hh = hist[row, 1]
            x = min((t - fx[1] - hist[row, 0]) / hh, 1.0)
            x2 = x * x
            x3 = x2 * x
            x4 = x3 * x
            r = hist[row]
            m0 = hh * (r[10] * x + r[11] * x2 + r[12] * x3 + r[13] * x4) + r[2]
            m1 = hh * (r[14] * x + r[15] * x2 + r[16] * x3 + r[17] * x4) + r[3]
            m2 = hh * (r[18] * x + r[19] * x2 + r[20] * x3 + r[21] * x4) + r[4]
            m3 = hh * (r[22] * x + r[23] * x2 + r[24] * x3 + r[25] * x4) + r[5]
            m4 = hh * (r[26] * x + r[27] * x2 + r[28] * x3 + r[29] * x4) + r[6]
            m5 = hh * (r[30] * x + r[31] * x2 + r[32] * x3 + r[33] * x4) + r[7]
    noisy = nh[1] > 0
    if noisy:
        s = min(max(t, 0.0), nh[0]) / nh[1]
        k = min(int(s), nc.shape[1] - 1)
        u = s - k
        m0 += nc[0, k, 0] + u * (nc[1, k, 0] + u * (nc[2, k, 0] + u * nc[3, k, 0]))
        m1 += nc[0, k, 1] + u * (nc[1, k, 1] + u * (nc[2, k, 1] + u * nc[3, k, 1]))
        m2 += nc[0, k, 2] + u * (nc[1, k, 2] + u * (nc[2, k, 2] + u * nc[3, k, 2]))
        m3 += nc[0, k, 3] + u * (nc[1, k, 3] + u * (nc[2, k, 3] + u * nc[3, k, 3]))
        m4 += nc[0, k, 4] + u * (nc[1, k, 4] + u * (nc[2, k, 4] + u * nc[3, k, 4]))
        m5 += nc[0, k, 5] + u * (nc[1, k, 5] + u * (nc[2, k, 5] + u * nc[3, k, 5]))
    out = closed_loop(m0, m1, m2, m3, m4, m5, z[6], z[7],
                      yd[0], yd[1], yd[2], yd[3], yd[4], yd[5], yd[6], yd[7], yd[8], yd[9],
                      c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11],
                      p[0], p[1], p[2], p[3], p[4], p[5], p[6])
    for i in range(8):
        f[i] = out[i]
    t1 = min(max(out[8], -limit[0]), limit[0])
    t2 = min(max(out[9], -limit[1]), limit[1])
    a1, a2 = t1, t2
    acted = fx[0] != 1.0 or fx[2] > 0
    if acted:                    # the actuators: k times the command, plus the disturbance
        a1, a2 = fx[0] * t1, fx[0] * t2
        if fx[2] > 0:            # the values of the step's interval (fx[4], fx[5]: set_interval)
            i = min(int(fx[4]), dv.shape[0] - 1)
            a1 += dv[i, 0]
            a2 += dv[i, 1]
            for q in range(int(fx[3])):
                if dp[q, 0] <= fx[5] < dp[q, 1]:
                    if dp[q, 2] == 0:
                        a1 += dp[q, 3]
                    else:
                        a2 += dp[q, 3]
    if noisy or delayed or acted or t1 != out[8] or t2 != out[9]:    # the plant's own dynamics, applied torques
        dd = forward_dynamics(z[0], z[1], z[2], z[3], z[4], z[5], a1, a2, p[0], p[1], p[2], p[3], p[4], p[5], p[6])
        f[0], f[1], f[2] = z[3], z[4], z[5]
        f[3], f[4], f[5] = dd[0], dd[1], dd[2]
    tau[0], tau[1] = t1, t2
    if noisy or delayed:
        return z[6] + c[11] * math.sin(z[0] + z[1] + z[2])     # rho of the true state
    return out[10]


@kernel_inline
def blowup_value(z, blowup):
    """``blowup`` less the largest ``|z|`` (NaN if ``z`` has one): event 2 of :func:`event_values`."""
    m = 0.0
    for v in z:
        if v != v:
            m = v
            break
        m = max(m, abs(v))
    return blowup - m


@kernel
def event_values(z, sign0, rho_min, g0, blowup, g):
    """The terminal events of :func:`simulation.phases.stop_events` (singular, elbow, diverged) into ``g``."""
    g[0] = sign0 * (z[6] + g0 * math.sin(z[0] + z[1] + z[2])) - rho_min
    g[1] = abs(math.sin(z[1])) - ELBOW
    g[2] = blowup_value(z, blowup)


@kernel
def interpolate(tt, t_old, h, y_old, Q, out):
    """Shampine's dense output of the last step at ``tt``."""
    x = (tt - t_old) / h
    p2 = x * x
    p3 = p2 * x
    p4 = p3 * x
    for i in range(y_old.shape[0]):
        out[i] = h * (Q[i, 0] * x + Q[i, 1] * p2 + Q[i, 2] * p3 + Q[i, 3] * p4) + y_old[i]


@kernel
def dense_output(K, Q):
    """Shampine's dense-output coefficients ``Q`` (n, 4) of the step of stages ``K``."""
    for i in range(Q.shape[0]):
        for m in range(4):
            acc = 0.0
            for k in range(7):
                acc += K[k, i] * RK_P[k, m]
            Q[i, m] = acc


@kernel
def rms(v):
    s = 0.0
    for x in v:
        s += x * x
    return math.sqrt(s / v.shape[0])


@kernel
def event_root(e, t_old, t_new, h, y_old, Q, sign0, rho_min, g0, blowup, y, g):
    """Event ``e``'s zero in ``[t_old, t_new]`` on the dense output, by bisection to 4 eps (as brentq's)."""
    lo, hi = t_old, t_new
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if hi - lo <= 2.0 * (4 * EPS + 4 * EPS * abs(mid)):
            break
        interpolate(mid, t_old, h, y_old, Q, y)
        event_values(y, sign0, rho_min, g0, blowup, g)
        if g[e] > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@kernel
def store(j, tt, y, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f, tau, u, zs, taus, rhos):
    """Output row ``j``: the state, the applied torques and rho at ``tt``."""
    rho = rhs(tt, y, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f, tau, u)
    for i in range(8):
        zs[j, i] = y[i]
    taus[j, 0], taus[j, 1] = tau[0], tau[1]
    rhos[j] = rho


@kernel
def finite_vector(v):
    for x in v:
        if not math.isfinite(x):
            return False
    return True


@kernel
def freeze(j, t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f, tau, u, zs, taus, rhos):
    """Every output row from ``j`` on holds the state ``z`` at the stop ``t``."""
    for jj in range(j, zs.shape[0]):
        store(jj, t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f, tau, u, zs, taus, rhos)


@kernel
def disturbance_mean(t0, t1, fx, dv, dp, w):
    """The disturbance's exact mean over ``[t0, t1]`` into ``w`` (:meth:`simulation.TorqueDisturbance.mean`):
    the held values (``dv``, hold ``fx[2]``) weighted by their overlap, then the pulses ``dp``."""
    hold = fx[2]
    last = dv.shape[0] - 1
    w[0], w[1] = 0.0, 0.0
    for k in range(max(0, int(t0 / hold) - 1), int(t1 / hold) + 2):
        lo, hi = max(t0, k * hold), min(t1, (k + 1) * hold)
        if hi > lo:
            w[0] += (hi - lo) * dv[min(k, last), 0]
            w[1] += (hi - lo) * dv[min(k, last), 1]
    for q in range(int(fx[3])):
        overlap = min(t1, dp[q, 1]) - max(t0, dp[q, 0])
        if overlap > 0:
            w[int(dp[q, 2])] += overlap * dp[q, 3]
    w[0] /= t1 - t0
    w[1] /= t1 - t0


@kernel
def next_sample(k, rate, T):
    """Sampling instant ``k`` of the sampled clock: ``k / rate`` below ``T``, else ``T``
    (:func:`simulation.sampled.sample_times`)."""
    tk = k / rate
    return tk if tk < T * (1 - 1e-12) else T


@kernel_inline
def control(k, t, t_next, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, rate, sign0, rho_min, g0,
            blowup, readings, yd, w, u):
    """The digital controller at sample ``k`` (time ``t``, the next sample ``t_next``), in the order of
    :func:`simulation.sampled.run_sampled`: the plant's state ``z`` plus the noise at ``t`` is the reading; a
    delayed controller takes the reading of ``lag`` samples ago (the ring ``readings``, ``lag + 1`` rows); the
    generated controller of that reading and the compensator's ``(xi, eta)`` gives ``sigma1`` and the torques;
    the stops at the sample (diverged, singular, elbow); then the torques clipped, times ``k``, plus the
    disturbance's mean over the period, held in ``u`` with ``sigma1`` and the period's start ``(xi, eta, h)``.

    Returns -1 to go on, else the status of a stop at ``t``: 1 singular, 2 elbow singular, 3 diverged.
    """
    desired(t, D, starts, durations, T, yd)
    size = readings.shape[0]
    noisy = nh[1] > 0
    s = 0.0
    i = 0
    if noisy:
        s = min(max(t, 0.0), nh[0]) / nh[1]
        i = min(int(s), nc.shape[1] - 1)
        s -= i
    row = k % size
    for r in range(6):
        v = z[r]
        if noisy:
            v += nc[0, i, r] + s * (nc[1, i, r] + s * (nc[2, i, r] + s * nc[3, i, r]))
        readings[row, r] = v
    m = readings[max(0, k - (size - 1)) % size]
    out = closed_loop(m[0], m[1], m[2], m[3], m[4], m[5], z[6], z[7],
                      yd[0], yd[1], yd[2], yd[3], yd[4], yd[5], yd[6], yd[7], yd[8], yd[9],
                      c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10], c[11],
                      p[0], p[1], p[2], p[3], p[4], p[5], p[6])
    sigma1 = out[7]
    t1 = min(max(out[8], -limit[0]), limit[0])
    t2 = min(max(out[9], -limit[1]), limit[1])
    u[4], u[5] = t1, t2
    ok = math.isfinite(sigma1) and math.isfinite(out[8]) and math.isfinite(out[9])
    for r in range(8):
        ok = ok and abs(z[r]) <= blowup
    if not ok:
        return 3
    if not sign0 * (z[6] + g0 * math.sin(z[0] + z[1] + z[2])) >= rho_min:
        return 1
    if abs(math.sin(z[1])) < ELBOW:
        return 2
    if not t_next > t:           # the last sample: nothing to hold
        return 0
    period = 1.0 / rate
    h = t_next - t
    if abs(h - period) <= 1e-9 * period:
        h = period
    a1, a2 = t1, t2
    if fx[0] != 1.0:
        a1, a2 = fx[0] * t1, fx[0] * t2
    if fx[2] > 0:                # the disturbance's mean over the period: its true impulse
        disturbance_mean(t, t + h, fx, dv, dp, w)
        a1 += w[0]
        a2 += w[1]
    u[1], u[2], u[3] = a1, a2, sigma1
    u[6], u[7], u[8] = z[6], z[7], h
    return -1


@kernel
def run_one(z0, t_out, knots, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, rtol, atol, rho_min, g0, blowup,
            max_nfev, sign0, rate, zs, taus, rhos):
    """One closed loop from ``z0``; fills the output rows; returns ``(status, stop time, evaluations)``.

    ``rate > 0``: the sampled clock (:func:`control` at each ``k / rate``, the torques held between, one
    phase over ``[0, T]``, the stops checked at the samples, a divergence inside a period reported at its end,
    ``max_nfev`` per period); ``rate = 0``: the continuous clock.
    """
    n = z0.shape[0]
    nt = t_out.shape[0]
    z = z0.copy()
    y_old = np.empty(n)
    y_new = np.empty(n)
    y = np.empty(n)
    f = np.empty(n)
    f1 = np.empty(n)
    K = np.empty((7, n))
    Q = np.empty((n, 4))
    yd = np.empty(10)
    tau = np.empty(2)
    g_old = np.empty(3)
    g_new = np.empty(3)
    g = np.empty(3)
    zr = z0.copy()
    sampled = rate > 0
    hist = np.empty((HISTORY if fx[1] > 0 and not sampled else 1, 2 + 5 * n))
    hn = np.zeros(1, dtype=np.int64)
    u = np.zeros(9)              # the sampled clock's held values (:func:`control`); u[0] = 0: continuous
    readings = np.empty((int(fx[1] * rate + 0.5) + 1 if sampled else 1, 6))
    w = np.empty(2)
    ks = 0                       # the next sample
    budget = max_nfev
    nfev = 0
    j = 0
    n_phases = 1 if sampled else knots.shape[0] - 1
    edge = math.inf
    for ph in range(n_phases):
        a, b = knots[ph], knots[ph + 1]
        last = ph == n_phases - 1
        if fx[2] > 0 and not sampled:
            edge = set_interval(a, fx, dp)
        if sampled:              # sample 0; then edge is the next sample, where a step ends
            u[0] = 1.0
            b = T
            edge = next_sample(1, rate, T)
            code = control(0, a, edge, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, rate, sign0,
                           rho_min, g0, blowup, readings, yd, w, u)
            ks = 1
            if code >= 0:
                freeze(j, a, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, y, tau, u, zs, taus, rhos)
                return code, a, nfev
        rhs(a, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f, tau, u)
        nfev += 1
        if not finite_vector(f):          # a slope that is not finite at the start: nothing to integrate
            freeze(j, a, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, y, tau, u, zs, taus, rhos)
            return 3, a, nfev
        # initial step (scipy.integrate._ivp.common.select_initial_step, error order 4)
        interval = abs(b - a)
        for i in range(n):
            y[i] = z[i] / (atol + abs(z[i]) * rtol)
        d0 = rms(y)
        for i in range(n):
            y[i] = f[i] / (atol + abs(z[i]) * rtol)
        d1 = rms(y)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h0 = min(h0, interval)
        for i in range(n):
            y[i] = z[i] + h0 * f[i]
        rhs(a + h0, y, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f1, tau, u)
        nfev += 1
        for i in range(n):
            y[i] = (f1[i] - f[i]) / (atol + abs(z[i]) * rtol)
        d2 = rms(y) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1 / 5)
        h_abs = min(100 * h0, h1, interval)
        if not h_abs > 0:                 # NaN (a slope that is not finite at a + h0) or zero
            h_abs = 1e-6 * interval
        event_values(z, sign0, rho_min, g0, blowup, g_old)
        t = a
        t_prev = a
        h = 0.0
        while t < b:
            min_step = 10 * abs(np.nextafter(t, np.inf) - t)
            if sampled and t >= edge:     # a sampling instant: the compensator's exact step, the controller
                z[6] = u[6] + u[8] * u[7] + 0.5 * u[8] * u[8] * u[3]
                z[7] = u[7] + u[8] * u[3]
                t_next = next_sample(ks + 1, rate, T)
                code = control(ks, t, t_next, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, rate, sign0,
                               rho_min, g0, blowup, readings, yd, w, u)
                ks += 1
                if code >= 0:
                    freeze(j, t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, y, tau, u, zs, taus, rhos)
                    return code, t, nfev
                edge = t_next
                budget = nfev + max_nfev
                held_slope(z, p, u, f)
                nfev += 1
                g_old[2] = blowup_value(z, blowup)    # the sampled clock's only event inside a period
            if fx[2] > 0 and not sampled and t >= edge:   # a new interval of the disturbance: its slope, not the last step's
                edge = set_interval(t, fx, dp)
                rhs(t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f, tau, u)
                nfev += 1
            if h_abs < min_step:
                h_abs = min_step
            rejected = False
            while True:
                if not h_abs >= min_step:   # scipy's "step size too small" (or a NaN step): the integrator failed
                    freeze(j, t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, y, tau, u, zs, taus, rhos)
                    return 3, t, nfev
                if nfev > budget:         # the budget, also while steps are rejected
                    freeze(j, t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, y, tau, u, zs, taus, rhos)
                    return 4, t, nfev
                if fx[1] > 0 and not sampled and h_abs > fx[1]:     # the method of steps: the delayed state is known
                    h_abs = fx[1]
                if t + h_abs > edge and edge - t >= min_step:   # end the step at the disturbance's next edge
                    h_abs = edge - t
                t_new = t + h_abs
                if t_new - b > 0:
                    t_new = b
                if sampled and t_new > edge - min_step:    # the step ends at the sample
                    t_new = edge
                h = t_new - t
                h_abs = abs(h)
                for i in range(n):
                    K[0, i] = f[i]
                for s in range(1, 6):
                    for i in range(n):
                        acc = 0.0
                        for k in range(s):
                            acc += K[k, i] * RK_A[s, k]
                        y[i] = z[i] + acc * h
                    if sampled:
                        held_slope(y, p, u, K[s])
                    else:
                        rhs(t + RK_C[s] * h, y, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, K[s], tau, u)
                for i in range(n):
                    acc = 0.0
                    for k in range(6):
                        acc += K[k, i] * RK_B[k]
                    y_new[i] = z[i] + h * acc
                if sampled:
                    held_slope(y_new, p, u, K[6])
                else:
                    rhs(t + h, y_new, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, K[6], tau, u)
                nfev += 6
                for i in range(n):
                    acc = 0.0
                    for k in range(7):
                        acc += K[k, i] * RK_E[k]
                    y[i] = acc * h / (atol + max(abs(z[i]), abs(y_new[i])) * rtol)
                error_norm = rms(y)
                if not finite_vector(y_new):     # an infinite state can pass the error test (inf / inf): reject
                    error_norm = math.inf
                if error_norm < 1:
                    if error_norm == 0:
                        factor = MAX_FACTOR
                    else:
                        factor = min(MAX_FACTOR, SAFETY * error_norm ** -0.2)
                    if rejected:
                        factor = min(1.0, factor)
                    h_abs *= factor
                    break
                shrink = SAFETY * error_norm ** -0.2
                h_abs *= shrink if shrink > MIN_FACTOR else MIN_FACTOR       # NaN error: the smallest factor
                rejected = True
            if sampled:                   # the divergence event only; the dense output only where it is read
                big = 0.0
                for i in range(n):
                    big = max(big, abs(y_new[i]))
                g_new[2] = blowup - big
                if (g_old[2] >= 0 and g_new[2] <= 0) or nfev > budget or (j < nt and t_out[j] < t_new):
                    dense_output(K, Q)
            else:
                dense_output(K, Q)
                event_values(y_new, sign0, rho_min, g0, blowup, g_new)
            which, t_end = -1, t_new
            for e in range(3):
                if (e == 2 or not sampled) and g_old[e] >= 0 and g_new[e] <= 0:
                    root = event_root(e, t, t_new, h, z, Q, sign0, rho_min, g0, blowup, y, g)
                    if which < 0 or root < t_end:
                        which, t_end = e, root
            if nfev > budget:           # the budget event of integrate_phases
                root = t_new - 1e-12 * (1.0 + abs(t_new))
                if which < 0 or root < t_end:
                    which, t_end = 3, root
            while j < nt and (t_out[j] < t_end if sampled else t_out[j] <= t_end and (last or t_out[j] < b)):
                interpolate(t_out[j], t, h, z, Q, y)
                store(j, t_out[j], y, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f1, tau, u, zs, taus, rhos)
                j += 1
            if which >= 0:
                interpolate(t_end, t, h, z, Q, y)
                for jj in range(j, nt):
                    store(jj, t_end, y, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, f1, tau, u, zs, taus, rhos)
                return which + 1, edge if sampled else t_end, nfev
            if fx[1] > 0 and not sampled:   # the accepted step's dense output, for the delayed reading
                row = hn[0] % hist.shape[0]
                hist[row, 0], hist[row, 1] = t, h
                for i in range(n):
                    hist[row, 2 + i] = z[i]
                    for m in range(4):
                        hist[row, 2 + n + 4 * i + m] = Q[i, m]
                hn[0] += 1
            for i in range(n):
                y_old[i] = z[i]
                z[i] = y_new[i]
                f[i] = K[6, i]
            for e in range(3):
                g_old[e] = g_new[e]
            t_prev = t
            t = t_new
        if sampled:        # the last sample, at T
            z[6] = u[6] + u[8] * u[7] + 0.5 * u[8] * u[8] * u[3]
            z[7] = u[7] + u[8] * u[3]
            code = control(ks, t, t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, rate, sign0,
                           rho_min, g0, blowup, readings, yd, w, u)
            freeze(j, t, z, D, starts, durations, T, c, p, limit, nc, nh, fx, dv, dp, hist, hn, zr, yd, y, tau, u, zs, taus, rhos)
            return max(code, 0), t, nfev
        if not last:       # the next phase starts from the dense output at the knot, as in integrate_phases
            interpolate(b, t_prev, h, y_old, Q, z)
    return 0, T, nfev


@kernel_parallel
def run_batch(z0, t_out, knots, D, starts, durations, T, c, plants, limits, noise_c, noise_h, effects, held, pulses,
              rtol, atol, rho_min, g0, blowup, max_nfev, sign0, rate, zs, taus, rhos, status, stop_time, nfev):
    """Every run of the batch (rows of ``z0``, ``plants``, ``limits``, ``noise_c``, ``noise_h``, ``effects``,
    ``held``, ``pulses``, ``sign0``); ``rate``: the control rate of the sampled clock (Hz), 0 for the continuous one."""
    for i in prange(z0.shape[0]):
        s, ts, nf = run_one(z0[i], t_out, knots, D, starts, durations, T, c, plants[i], limits[i], noise_c[i],
                            noise_h[i], effects[i], held[i], pulses[i], rtol, atol, rho_min, g0, blowup, max_nfev,
                            sign0[i], rate, zs[i], taus[i], rhos[i])
        status[i] = s
        stop_time[i] = ts
        nfev[i] = nf
