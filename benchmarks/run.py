#!/usr/bin/env python
"""Benchmarks of passive_last_joint, measured side by side in one run.

    make bench                                # the default set, well under a minute
    make bench BENCH_ARGS="--book --test"     # plus a clean `make book` and a `make test`
    .venv/bin/python benchmarks/run.py --help

The default set:

- ``plan_transfer`` for the zero-gravity case of section 5.1.1 (with and
  without the exact regularity check);
- the same rest-to-rest problem solved by ``control.flatsys.point_to_point``
  (``PolyFamily(8, T)``): its coefficients must agree with ours to 1e-9, and
  the time ratio is printed;
- ``Plan.sample`` and ``Arm3R.nominal_torques`` on 10^5 times, separately and
  together, and how their cost grows with the number of samples;
- ``simulate_tracking`` over the 10 s case at rtol = atol = 1e-9 from the
  off-path start (the first call, which derives and lambdifies the closed
  loop, is measured separately in fresh processes), and how its cost grows
  with the simulated horizon;
- ``import passive_last_joint`` in a fresh process, with its peak memory;
- ``engines.simulate_tracking_mujoco`` (the controller sampled at 1 kHz on MuJoCo) on the same 10 s
  case and start, run alternately with ``simulate_tracking`` (rtol = atol = 1e-9): their ratio,
  target at most :data:`ENGINE_RATIO_TARGET`;
- ``simulate_tracking(engine="numba")`` (one run on the compiled kernel, after its compile) against
  the default DOP853 run at the same tolerance (rtol = atol = 1e-9), alternated in one run: their
  ratio, target at least :data:`NUMBA_SPEEDUP_TARGET`.

``--only STEP`` (repeatable) runs one fast benchmark alone, say ``--only numba_single``, and merges
its rows into ``benchmarks/results.json``: every other row keeps its own measurement, and the
row's notes give the date and load of its own run.

``--baseline REF`` also runs the fast set on the git commit ``REF`` (exported to
a scratch folder and imported through ``PYTHONPATH``) in the same run, and
prints before/after ratios: the way to show what a change did.

Opt-in (slow, run once each, one after the other in one scratch copy of the working
tree, so that the repository's own ``_build/`` is left alone; issue 21): ``--book`` times
the set-up (a venv of the copy's own, from the pip cache) with ``make book`` as on a
fresh clone, ``make book`` again with nothing changed, with one chapter's prose edited,
and ``make pdf``; ``--test`` times ``make test`` right after, with peak memory.

Each fast benchmark is run ``--repeat`` times after a warm-up call; a repeat
times enough calls to last about 50 ms. The table gives the median per call,
the minimum and the spread (interquartile range / median): the machine is
shared, so medians and ratios measured in the same run are what to compare.
Results go to ``benchmarks/results.json`` (machine info without host names);
book and test results from an earlier run are kept, with their own date,
when those flags are not given. The book's "Performance" page reads that file.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gc
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results.json"
SCHEMA = 1

# Targets of the performance issue, in seconds.
TARGETS = {
    "plan_transfer": 100e-6,
    "sample_and_torques": 50e-3,
    "simulate_tracking": 0.12,
    "import": 1.0,
    # issue 21 (the targets set before chapters 12-13, book 120 s and test 180 s, are retired)
    "book_fresh": 180.0,      # fresh clone, set-up (venv, npm ci) included
    "book_noop": 10.0,        # make book again, nothing changed
    "book_prose": 15.0,       # one chapter's prose edited: that chapter's execution + 15 s
    "pdf": 120.0,             # make pdf after make book (TeX installed)
    "test": 150.0,            # make test right after make book, set-up done
    "minimum_time": 1.0,
    "scorecard": 30.0,        # issue 24: the whole robustness scorecard on the numba batch, 2 cores
}
#: The chapter whose prose the benchmark edits (a sentence appended after its last cell).
PROSE_CHAPTER = "04_zero_gravity"

# MuJoCo closed loop at 1 kHz over simulate_tracking at rtol 1e-9, same case, same run.
ENGINE_RATIO_TARGET = 5.0
ENGINE_RATE = 1000.0
# A single run on the compiled kernel (engine="numba") against the default DOP853 run, same tolerance (issue 19).
NUMBA_SPEEDUP_TARGET = 20.0

# The zero-gravity case of section 5.1.1.
CASE = dict(start=(0.5, 1.0, 0.0), goal=(1.5, 2.0, 45.0), T=10.0, K=2.0 / 3.0, g0=0.0, xi=(-0.1, -0.1),
            eta=(0.0, 0.0))
N_SAMPLES = 100_000
SAMPLE_SIZES = (100, 1_000, 10_000, 100_000)
HORIZONS = (1.0, 2.5, 5.0, 7.5, 10.0)
OUTPUT_RATE = 100.0      # Hz: simulate_tracking's default t_eval (1001 points on 10 s)


# ---------------------------------------------------------------- timing helpers

def _stats(per_call):
    xs = sorted(per_call)
    q1, _, q3 = statistics.quantiles(xs, n=4, method="inclusive") if len(xs) > 1 else (xs[0],) * 3
    med = statistics.median(xs)
    return {"median_s": med, "min_s": xs[0], "q1_s": q1, "q3_s": q3, "spread": (q3 - q1) / med if med else 0.0,
            "repeats": len(xs)}


def time_calls(fn, repeat, min_time=0.05):
    """Per-call times of ``fn()``: one warm-up call, then ``repeat`` repeats of ``number`` calls."""
    fn()
    number, t = 1, 0.0
    while True:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        t = time.perf_counter() - t0
        if t >= min_time or number >= 1 << 20:
            break
        number = max(number * 2, int(number * min_time / max(t, 1e-9) * 1.2))
    per_call = []
    for _ in range(repeat):
        gc.collect()
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        per_call.append((time.perf_counter() - t0) / number)
    out = _stats(per_call)
    out["number"] = number
    return out


def time_fresh(setup, fn, repeat, warm=True):
    """Times of ``fn(setup())``, one call per repeat, each on fresh arguments (set-up not timed)."""
    if warm:
        fn(setup())
    per_call = []
    for _ in range(repeat):
        arg = setup()
        gc.collect()
        t0 = time.perf_counter()
        fn(arg)
        per_call.append(time.perf_counter() - t0)
    out = _stats(per_call)
    out["number"] = 1
    return out


def fmt_time(s):
    if s is None or not math.isfinite(s):
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if abs(s) >= scale or unit == "ns":
            v = s / scale
            return f"{v:.3g} {unit}" if v < 100 else f"{v:.0f} {unit}"
    return f"{s:g} s"


# ---------------------------------------------------------------- child processes

_TIME_V = "/usr/bin/time"


class _TreeRSS(threading.Thread):
    """Samples the summed RSS of a process and all its descendants (Linux /proc), every ``dt`` s."""

    def __init__(self, pid, dt=0.25):
        super().__init__(daemon=True)
        self.pid, self.dt, self.peak_kb, self._halt = pid, dt, 0, threading.Event()

    @staticmethod
    def _table():
        parent, rss = {}, {}
        for entry in os.scandir("/proc"):
            if not entry.name.isdigit():
                continue
            try:
                with open(f"/proc/{entry.name}/stat") as f:
                    stat = f.read()
                fields = stat[stat.rindex(")") + 2:].split()
                parent[int(entry.name)] = int(fields[1])
                rss[int(entry.name)] = int(fields[21]) * (os.sysconf("SC_PAGE_SIZE") // 1024)
            except (OSError, ValueError, IndexError):
                continue
        return parent, rss

    def run(self):
        if not Path("/proc/self/stat").exists():
            return
        while not self._halt.is_set():
            parent, rss = self._table()
            tree, grew = {self.pid}, True
            while grew:
                new = {p for p, pp in parent.items() if pp in tree and p not in tree}
                tree |= new
                grew = bool(new)
            self.peak_kb = max(self.peak_kb, sum(rss.get(p, 0) for p in tree))
            self._halt.wait(self.dt)

    def stop(self):
        self._halt.set()
        self.join()


def run_child(cmd, *, cwd=ROOT, env=None, log=None, tree=False):
    """Run ``cmd``; return wall time, exit status, peak RSS of its largest process (MB) and,
    with ``tree``, the peak summed RSS of its process tree (MB, sampled)."""
    out = open(log, "w") if log else subprocess.DEVNULL
    try:
        with tempfile.NamedTemporaryFile("r", suffix=".time") as tf:
            use_time = os.access(_TIME_V, os.X_OK)
            full = [_TIME_V, "-v", "-o", tf.name, *cmd] if use_time else list(cmd)
            t0 = time.perf_counter()
            p = subprocess.Popen(full, cwd=cwd, env=env, stdout=out, stderr=subprocess.STDOUT)
            sampler = _TreeRSS(p.pid) if tree else None
            if sampler:
                sampler.start()
            _, status, usage = os.wait4(p.pid, 0)
            wall = time.perf_counter() - t0
            p.returncode = os.waitstatus_to_exitcode(status)
            if sampler:
                sampler.stop()
            maxrss_kb = usage.ru_maxrss
            if use_time:
                m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", tf.read())
                if m:
                    maxrss_kb = int(m.group(1))
    finally:
        if log:
            out.close()
    res = {"wall_s": wall, "returncode": p.returncode, "peak_rss_mb": maxrss_kb / 1024,
           "memory_method": "/usr/bin/time -v (largest single process)" if use_time
           else "os.wait4 ru_maxrss (largest single process)",
           # user + system CPU of the child and of every process it waited for (make, pytest, its
           # workers and subprocesses): on a shared machine less inflated by the load than the wall time
           "cpu_s": usage.ru_utime + usage.ru_stime}
    if sampler:
        res["peak_tree_rss_mb"] = sampler.peak_kb / 1024
    return res


# ---------------------------------------------------------------- the case

def _case():
    import passive_last_joint as plj
    from passive_last_joint import paper

    start = plj.LinkState(CASE["start"][0], CASE["start"][1], math.radians(CASE["start"][2]))
    goal = plj.LinkState(CASE["goal"][0], CASE["goal"][1], math.radians(CASE["goal"][2]))
    arm = paper.case_arm(paper.ZERO_GRAVITY)
    return plj, paper, start, goal, arm


def _plan(plj, start, goal, check=True):
    return plj.plan_transfer(start, goal, CASE["T"], K=CASE["K"], g0=CASE["g0"], xi=CASE["xi"],
                             eta=CASE["eta"], check=check)


# ---------------------------------------------------------------- benchmarks

def bench_planning(repeat):
    plj, _, start, goal, _ = _case()
    return {
        "plan": time_calls(lambda: _plan(plj, start, goal), repeat),
        "plan_nocheck": time_calls(lambda: _plan(plj, start, goal, check=False), repeat),
    }


def bench_flatsys(repeat):
    """The rest-to-rest problem of 5.1.1 by control.flatsys.point_to_point, PolyFamily(8, T).

    point_to_point imposes the state *and* the input of its FlatSystem at both
    ends and requires ncoefs >= 2 (nstates + ninputs); the paper's (25) imposes
    derivatives 0..3 of each CP coordinate (8 numbers per end, the
    robot + compensator state) and leaves the 4th free. Three formulations:

    chain   the CP's own chain of three integrators, state (y, y', y'') and
            input y''' (nstates + ninputs = 6 + 2): a genuine control system
            whose (state, input) is the 4-derivative flag; the robot enters
            through flat.flat_from_state (boundary values) and
            flat.state_from_flat (the trajectory's ends mapped back).
    robot   the robot state (x, y, theta, dx, dy, dtheta) as "state" and the
            compensator (xi, eta) as "input", forward = flat_from_state,
            reverse = state_from_flat: the same 16 numbers, but bookkeeping,
            since eta = xi' and no ODE x' = f(x, (xi, eta)) exists.
    full    the extended system as it is, 8 states (robot + compensator),
            inputs (sigma1, sigma2), flag up to y'''' (= v of (22)): honest,
            but point_to_point refuses PolyFamily(8) (16 < 20 coefficients);
            PolyFamily(10) solves a different problem (v imposed at the ends,
            9th degree).
    """
    import control
    import control.flatsys as fs

    try:                    # the subpackage layout; --baseline may measure a commit before it
        from passive_last_joint.maps import flat as F
    except ImportError:
        from passive_last_joint import flat as F

    plj, _, start, goal, _ = _case()
    K, g0, T = CASE["K"], CASE["g0"], CASE["T"]
    xi, eta = CASE["xi"], CASE["eta"]
    plan = _plan(plj, start, goal)
    ours = plan.coefficients[0]
    sign = plan.rho_signs[0]

    def strict_p2p(sys, x0, u0, xf, uf, n):
        # "basis too small" only warns and returns a least-squares answer: make it an error
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            return fs.point_to_point(sys, [0.0, T], x0, u0, xf, uf, basis=fs.PolyFamily(n, T))

    # -- chain of three integrators of the CP
    def chain_forward(x, u, params=None):
        return [np.array([x[0], x[2], x[4], u[0]]), np.array([x[1], x[3], x[5], u[1]])]

    def chain_reverse(zflag, params=None):
        z1, z2 = zflag
        return np.array([z1[0], z2[0], z1[1], z2[1], z1[2], z2[2]]), np.array([z1[3], z2[3]])

    def chain_update(t, x, u, params=None):
        return np.array([x[2], x[3], x[4], x[5], u[0], u[1]])

    chain = fs.FlatSystem(chain_forward, chain_reverse, updfcn=chain_update, inputs=2, states=6,
                          name="cp_triple_integrator")

    def chain_point(state, xi_k, eta_k):
        Y = F.flat_from_state(*state.as_tuple(), xi_k, eta_k, K=K, g0=g0)      # (4, 2)
        return Y[:3].ravel(), Y[3].copy()

    def solve_chain():
        x0, u0 = chain_point(start, xi[0], eta[0])
        xf, uf = chain_point(goal, xi[1], eta[1])
        return strict_p2p(chain, x0, u0, xf, uf, 8)

    # -- robot coordinates, compensator as "input"
    def robot_forward(x, u, params=None):
        Y = F.flat_from_state(*x, *u, K=K, g0=g0)
        return [Y[:, 0].copy(), Y[:, 1].copy()]

    def robot_reverse(zflag, params=None):
        s = F.state_from_flat(np.stack(zflag, axis=-1), K=K, g0=g0, sign=sign)
        return (np.array([s.x, s.y, s.theta, s.dx, s.dy, s.dtheta], dtype=float),
                np.array([s.xi, s.eta], dtype=float))

    robot = fs.FlatSystem(robot_forward, robot_reverse, inputs=2, states=6, name="robot_compensator_as_input")

    def solve_robot():
        return strict_p2p(robot, np.array(start.as_tuple()), np.array([xi[0], eta[0]]),
                          np.array(goal.as_tuple()), np.array([xi[1], eta[1]]), 8)

    # -- the full extended system: 8 states, inputs sigma; flag up to v = R (A sigma + b)
    def full_forward(x, u, params=None):
        Y = F.flat_from_state(*x, K=K, g0=g0)
        th = x[2]
        A = F.decoupling_matrix(th, x[6], K=K, g0=g0)
        b = F.drift(th, x[5], x[6], x[7], K=K, g0=g0)
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        v = R @ (A @ np.asarray(u, dtype=float) + b)
        return [np.append(Y[:, 0], v[0]), np.append(Y[:, 1], v[1])]

    def full_reverse(zflag, params=None):
        Z = np.stack(zflag, axis=-1)
        s = F.state_from_flat(Z[:4], K=K, g0=g0, sign=sign)
        x = np.array([s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.xi, s.eta], dtype=float)
        return x, F.linearizing_control(s.theta, s.dtheta, s.xi, s.eta, Z[4], K=K, g0=g0)

    full = fs.FlatSystem(full_forward, full_reverse, inputs=2, states=8, name="robot_plus_compensator")

    def rest_input(state, xi_k, eta_k):
        # the sigma that keeps the compensated robot at rest: v = 0 (its flat outputs stand still)
        return F.linearizing_control(state.theta, state.dtheta, xi_k, eta_k, np.zeros(2), K=K, g0=g0)

    out = {"python_control": control.__version__, "basis": "PolyFamily(8, T=10): phi_k = (t/T)^k",
           "formulations": {}}

    # time and check the two formulations that point_to_point accepts with PolyFamily(8)
    for name, solve, sys in (("chain", solve_chain, chain), ("robot", solve_robot, robot)):
        traj = solve()
        theirs = np.array(traj.coeffs, dtype=float).T                 # (8, 2), in lambda = t / T
        diff = float(np.abs(theirs - ours).max())
        # the trajectory's ends through the system's reverse map, then as robot + compensator states
        xs, us = traj.eval([0.0, T])
        ends = []
        for k, (state, xi_k, eta_k) in enumerate(((start, xi[0], eta[0]), (goal, xi[1], eta[1]))):
            if name == "chain":   # (y, y', y'') and y''' of both outputs -> (23)
                Z = np.vstack([xs[:, k].reshape(3, 2), us[:, k]])
                s = F.state_from_flat(Z, K=K, g0=g0, sign=sign)
                got = np.array([s.x, s.y, s.theta, s.dx, s.dy, s.dtheta, s.xi, s.eta], dtype=float)
            else:                 # reverse is state_from_flat already
                got = np.concatenate([xs[:, k], us[:, k]])
            ends.append(float(np.abs(got - np.array([*state.as_tuple(), xi_k, eta_k])).max()))
        timing = time_calls(solve, repeat)
        out["formulations"][name] = {
            "system": sys.name, "nstates": sys.nstates, "ninputs": sys.ninputs,
            "max_abs_coefficient_difference": diff, "agrees_1e-9": diff <= 1e-9,
            "max_abs_end_state_error": max(ends), **timing,
        }

    # the full extended system: refused with PolyFamily(8); PolyFamily(10) is another problem
    x0 = np.array([*start.as_tuple(), xi[0], eta[0]])
    xf = np.array([*goal.as_tuple(), xi[1], eta[1]])
    u0, uf = rest_input(start, xi[0], eta[0]), rest_input(goal, xi[1], eta[1])
    try:
        strict_p2p(full, x0, u0, xf, uf, 8)
        refusal = None
    except (ValueError, UserWarning) as e:
        refusal = f"{type(e).__name__}: {e}"
    traj10 = strict_p2p(full, x0, u0, xf, uf, 10)
    t = np.linspace(0.0, T, 2001)
    c10 = np.array(traj10.coeffs, dtype=float).T                  # (10, 2)
    lam = t / T
    cp10 = (lam[:, None] ** np.arange(10)) @ c10
    cp8 = plan.flat(t, 0)[:, 0]
    out["formulations"]["full"] = {
        "system": full.name, "nstates": full.nstates, "ninputs": full.ninputs,
        "polyfamily_8": refusal or "accepted (unexpected)",
        "polyfamily_10_max_cp_path_difference_m": float(np.abs(cp10 - cp8).max()),
    }
    return out


def _sample_and_torques(arm, plan, t):
    """States and torques at ``t``, as a user needing both gets them (one sampling where the API allows)."""
    import inspect

    s = plan.sample(t)
    if "sample" in inspect.signature(arm.nominal_torques).parameters:
        return s, arm.nominal_torques(plan, t, sample=s)
    return s, arm.nominal_torques(plan, t)          # older versions sample again


def bench_sampling(repeat, sizes=SAMPLE_SIZES, n_main=N_SAMPLES):
    plj, _, start, goal, arm = _case()
    make = lambda: _plan(plj, start, goal)        # a fresh plan per repeat: as a user would sample it

    def rows(n, reps):
        t = np.linspace(0.0, CASE["T"], n)
        if n >= 10_000:    # the lambdified functions are warm (see below)
            s = time_fresh(make, lambda p: p.sample(t), reps, warm=False)
            tq = time_fresh(make, lambda p: arm.nominal_torques(p, t), reps, warm=False)
            both = time_fresh(make, lambda p: _sample_and_torques(arm, p, t), reps, warm=False)
        else:   # short calls: many per repeat on one plan (its theta references are built once)
            p = make()
            s = time_calls(lambda: p.sample(t), reps)
            tq = time_calls(lambda: arm.nominal_torques(p, t), reps)
            both = time_calls(lambda: _sample_and_torques(arm, p, t), reps)
        return s, tq, both

    arm.nominal_torques(make(), np.linspace(0.0, CASE["T"], 11))    # one-time: lambdify the arm and maps
    main = rows(n_main, repeat)
    scaling = {"n": [], "sample_s": [], "torques_s": [], "together_s": []}
    for n in sizes:
        s, tq, both = main if n == n_main else rows(n, max(3, repeat // 2))
        scaling["n"].append(n)
        scaling["sample_s"].append(s["median_s"])
        scaling["torques_s"].append(tq["median_s"])
        scaling["together_s"].append(both["median_s"])
    return {"sample": main[0], "torques": main[1], "together": main[2], "scaling": scaling}


def _tracking_setup():
    plj, paper, start, goal, arm = _case()
    x0, y0, th0 = paper.TRACKING_START
    q0 = arm.inverse_kinematics(x0, y0, math.radians(th0))
    return plj, arm, q0


_FIRST_CALL = r"""
import json, math, sys, time
t0 = time.perf_counter()
import passive_last_joint as plj
from passive_last_joint import paper
simulate_tracking = plj.simulate_tracking
t1 = time.perf_counter()
arm = paper.case_arm(paper.ZERO_GRAVITY)
plan = plj.plan_transfer(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, math.radians(45.0)), 10.0,
                         K=2 / 3, g0=0.0, xi=(-0.1, -0.1))
x0, y0, th0 = paper.TRACKING_START
q0 = arm.inverse_kinematics(x0, y0, math.radians(th0))
t2 = time.perf_counter()
r = simulate_tracking(arm, plan, q0, xi0=-0.1, rtol=1e-9, atol=1e-9)
t3 = time.perf_counter()
r2 = simulate_tracking(arm, plan, q0, xi0=-0.1, rtol=1e-9, atol=1e-9)
t4 = time.perf_counter()
json.dump({"import_s": t1 - t0, "setup_s": t2 - t1, "first_s": t3 - t2, "second_s": t4 - t3,
           "status": r.status, "nfev": r.nfev}, sys.stdout)
"""


def bench_tracking(repeat, first_repeat, horizons=HORIZONS):
    try:                    # the subpackage layout; --baseline may measure a commit before it
        from passive_last_joint.planning import plan_window
    except ImportError:
        from passive_last_joint.analysis import plan_window

    plj, arm, q0 = _tracking_setup()
    simulate_tracking = plj.simulate_tracking
    plan = _plan(plj, *_case()[2:4])
    kw = dict(xi0=CASE["xi"][0], rtol=1e-9, atol=1e-9)
    info = {}

    def run(p=plan, t_eval=None):
        r = simulate_tracking(arm, p, q0, t_eval=t_eval, **kw)
        info.update(status=r.status, nfev=r.nfev)
        return r

    steady = time_fresh(lambda: None, lambda _: run(), repeat)
    steady.update(nfev=info["nfev"], status=info["status"], simulated_s=CASE["T"],
                  rhs_per_s=info["nfev"] / steady["median_s"], real_time_factor=CASE["T"] / steady["median_s"])

    first = []
    for _ in range(first_repeat):
        p = subprocess.run([sys.executable, "-c", _FIRST_CALL], cwd=ROOT, capture_output=True, text=True,
                           check=True)
        first.append(json.loads(p.stdout))
    # the same in fresh processes that find the generated code on disk (PASSIVE_LAST_JOINT_CACHE,
    # as under make test and make book): one process to fill the cache, then the measured ones
    cached = []
    with tempfile.TemporaryDirectory(prefix="plj-cache-") as folder:
        env = dict(os.environ, PASSIVE_LAST_JOINT_CACHE=folder)
        for k in range(first_repeat + 1):
            p = subprocess.run([sys.executable, "-c", _FIRST_CALL], cwd=ROOT, capture_output=True, text=True,
                               check=True, env=env)
            if k:
                cached.append(json.loads(p.stdout))
    first_stats = _stats([f["first_s"] for f in first])
    first_stats.update(number=1, second_call_median_s=statistics.median(f["second_s"] for f in first),
                       setup_median_s=statistics.median(f["setup_s"] for f in first),
                       status=first[0]["status"], nfev=first[0]["nfev"])

    scaling = {"t_end": [], "wall_s": [], "nfev": [], "n_out": []}
    reps = max(3, repeat // 2)
    for t_end in horizons:
        p = plan if t_end == plan.T else plan_window(plan, t_end)
        t_eval = np.linspace(0.0, t_end, int(round(t_end * OUTPUT_RATE)) + 1)
        if t_end == plan.T:
            wall = steady["median_s"]
        else:
            wall = time_fresh(lambda: None, lambda _: run(p, t_eval), reps)["median_s"]
        run(p, t_eval)
        scaling["t_end"].append(t_end)
        scaling["wall_s"].append(wall)
        scaling["nfev"].append(info["nfev"])
        scaling["n_out"].append(t_eval.size)
    cached_stats = _stats([f["first_s"] for f in cached])
    cached_stats.update(number=1, setup_median_s=statistics.median(f["setup_s"] for f in cached))
    return {"steady": steady, "first": first_stats, "first_cached": cached_stats, "scaling": scaling}


def bench_engine(repeat):
    """``simulate_tracking_mujoco`` at 1 kHz against ``simulate_tracking`` (rtol 1e-9), alternated in one run."""
    try:
        from passive_last_joint.engines import simulate_tracking_mujoco
    except ImportError:      # --baseline on a commit before the engines subpackage
        return None
    plj, arm, q0 = _tracking_setup()
    plan = _plan(plj, *_case()[2:4])
    kw = dict(xi0=CASE["xi"][0])
    info = {}

    def continuous():
        r = plj.simulate_tracking(arm, plan, q0, rtol=1e-9, atol=1e-9, **kw)
        info["continuous_status"] = r.status

    def engine():
        r = simulate_tracking_mujoco(arm, plan, q0, control_rate=ENGINE_RATE, **kw)
        info.update(engine_status=r.status, samples=r.nfev, substeps=r.extra["substeps"])

    continuous(), engine()                      # warm-up: generated code, MuJoCo model
    times = {"continuous": [], "engine": []}
    for _ in range(repeat):
        for key, fn in (("continuous", continuous), ("engine", engine)):
            t0 = time.perf_counter()
            fn()
            times[key].append(time.perf_counter() - t0)
    out = {key: _stats(v) for key, v in times.items()}
    out["ratio"] = out["engine"]["median_s"] / out["continuous"]["median_s"]
    out.update(info)
    return out


def bench_minimum_time(repeat):
    """Issue 22: ``optimize.minimum_time_transfer`` (septic, then spline) against the CasADi/IPOPT OCP (told about
    rho at its nodes), each case of the chapter in one run; the OCP once per case (it takes seconds)."""
    try:
        from passive_last_joint.optimize.ocp import minimum_time_ocp
        from passive_last_joint.studies import minimum_time as mt
    except ImportError:      # --baseline on a commit before issue 22
        return None
    out = {}
    for name in mt.CASES:
        c = mt.case(name)
        p = c.plan
        t, x, tau = mt.ocp_guess(name)
        sign = math.copysign(1.0, p.xi[0] + c.arm.g0 * math.sin(p.states[0].theta))
        row, times = {}, {"septic": [], "spline": [], "ocp": []}
        for _ in range(max(1, repeat // 2)):            # the study's own call (mt._run), not its cache
            t0 = time.perf_counter()
            row["septic_T"] = mt._run(c, "septic", 1.0)[0].T
            times["septic"].append(time.perf_counter() - t0)
        mt.solve(name, "septic")        # the spline's own solve (one start), then the shorter of it and this septic
        t0 = time.perf_counter()
        row["spline_T"] = mt._run(c, "spline", 1.0)[0].T
        times["spline"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        r = minimum_time_ocp(c.arm, x[0], x[-1], mt.planned_limits(c), guess_t=t, guess_x=x, guess_u=tau,
                             rho_margin=c.rho_margin, rho_sign=sign)
        times["ocp"].append(time.perf_counter() - t0)
        row.update(ocp_T=r.T, ocp_status=r.status, knots=mt.KNOTS, **{k: _stats(v) for k, v in times.items()})
        row["ratio_septic"] = row["ocp"]["median_s"] / row["septic"]["median_s"]
        row["ratio_spline"] = row["ocp"]["median_s"] / row["spline"]["median_s"]
        print(f" {name}: T* {row['septic_T']:.4g} / {row['spline_T']:.4g} / OCP {r.T:.4g} s; times "
              f"{times['septic'][0]:.2f} / {times['spline'][0]:.2f} / {times['ocp'][0]:.2f} s", end="", flush=True,
              file=sys.stderr)
        out[name] = row
    return out


def bench_numba_single(repeat):
    """``simulate_tracking(engine="numba")`` against the default DOP853 run at rtol = atol = 1e-9, alternated."""
    plj, arm, q0 = _tracking_setup()
    from passive_last_joint import simulation

    if "numba" not in getattr(simulation, "ENGINES", ()):     # --baseline on a commit before issue 19
        return None
    plan = _plan(plj, *_case()[2:4])
    kw = dict(xi0=CASE["xi"][0], rtol=1e-9, atol=1e-9)
    info = {}

    def dop853():
        r = plj.simulate_tracking(arm, plan, q0, **kw)
        info.update(dop853_status=r.status, dop853_nfev=r.nfev, cp_dop853=r.cp)

    def numba():
        r = plj.simulate_tracking(arm, plan, q0, engine="numba", **kw)
        info.update(numba_status=r.status, numba_nfev=r.nfev, cp_numba=r.cp)

    dop853(), numba()                       # warm-up: generated code, the kernel's compile or load
    times = {"dop853": [], "numba": []}
    for _ in range(repeat):
        for key, fn in (("dop853", dop853), ("numba", numba)):
            t0 = time.perf_counter()
            fn()
            times[key].append(time.perf_counter() - t0)
    out = {key: _stats(v) for key, v in times.items()}
    out["speedup"] = out["dop853"]["median_s"] / out["numba"]["median_s"]
    out["cp_gap_m"] = float(np.linalg.norm(info.pop("cp_dop853") - info.pop("cp_numba"), axis=1).max())
    out.update(info)
    return out


def bench_scorecard():
    """``studies.scorecard.scorecard`` computed afresh (its disk cache bypassed), once: wall time, batch time, load."""
    from passive_last_joint.simulation.batch import compiled_kernel
    try:
        from passive_last_joint.studies import scorecard as sc
    except ImportError:                     # --baseline on a commit before issue 24
        return None
    compiled_kernel()                       # the kernel's compile or load, not timed
    # numba compiles run_batch at its first call (tens of seconds; the row batch_compile_over_load times it):
    # one batch of 21 short runs (1 s each) first, so that the row times the scorecard, not the compiler
    sc.scorecard.__wrapped__(cases=("inverted-fast",), axes=("delay",))
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    card = sc.scorecard.__wrapped__()
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "batch_s": card.seconds, "runs": card.runs, "load": load,
            "load_after": os.getloadavg()[0], "stopped": card.stopped()}


def bench_import(repeat):
    cmd = [sys.executable, "-c", "import passive_last_joint"]
    base = [sys.executable, "-c", "pass"]
    run_child(cmd)      # warm the file cache
    runs = [run_child(cmd) for _ in range(repeat)]
    bases = [run_child(base)["wall_s"] for _ in range(repeat)]
    out = _stats([r["wall_s"] for r in runs])
    out.update(number=1, peak_rss_mb=max(r["peak_rss_mb"] for r in runs), memory_method=runs[0]["memory_method"],
               interpreter_start_median_s=statistics.median(bases))
    return out


# ---------------------------------------------------------------- batched closed loops

BATCH_RUNS = 10_000
BATCH_SINGLE_RUNS = 10
BATCH_LEVEL = 0.05

_BATCH = r"""
import json, resource, sys, time
import numpy as np
mode, n, n_single, level = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
import passive_last_joint as plj
from passive_last_joint.simulation.batch import batch_memory, compiled_kernel
from passive_last_joint.studies import robustness as rb
s = rb.setup("zero-gravity")
plants = [rb.perturbed_arm(s.arm, f) for f in rb.mismatch_factors(level, n, 1)]
kw = dict(xi0=s.xi0, eta0=s.eta0, rtol=1e-7, atol=1e-7)
plj.simulate_tracking(s.arm, s.plan, s.q0, s.dq0, t_eval=s.t_eval, **kw)     # the generated code, not timed
t0 = time.perf_counter()
compiled_kernel()
plj.simulate_tracking_batch(s.arm, s.plan, s.q0, s.dq0, plants=plants[:2], t_eval=s.t_eval, **kw)
out = {"first_call_s": time.perf_counter() - t0}
if mode == "measure":
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    r = plj.simulate_tracking_batch(s.arm, s.plan, s.q0, s.dq0, plants=plants, t_eval=s.t_eval, **kw)
    out["batch_s"] = time.perf_counter() - t0
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out["rss_before_mb"] = rss0 / 1024
    out["estimate_mb"] = batch_memory(n, s.t_eval.size) / 2**20
    out["statuses"] = {k: int(v) for k, v in zip(*np.unique(r.status, return_counts=True))}
    for method in ("DOP853", "RK45"):
        t0 = time.perf_counter()
        for p in plants[:n_single]:
            plj.simulate_tracking(s.arm, s.plan, s.q0, s.dq0, plant=p, t_eval=s.t_eval, method=method, **kw)
        out[f"single_{method}_s"] = (time.perf_counter() - t0) / n_single
json.dump(out, sys.stdout)
"""


def bench_batch(runs=BATCH_RUNS, single=BATCH_SINGLE_RUNS, level=BATCH_LEVEL):
    """simulate_tracking_batch against a loop of simulate_tracking (the 10 s zero-gravity case, rtol = atol =
    1e-7, ``runs`` plants at +-``level``): in fresh processes, the first with an empty cache (numba compiles),
    the second finding the compiled code on disk (loads, then measures)."""
    with tempfile.TemporaryDirectory(prefix="plj-cache-") as folder:
        env = dict(os.environ, PASSIVE_LAST_JOINT_CACHE=folder)
        out = {}
        for mode in ("compile", "measure"):
            p = subprocess.run([sys.executable, "-c", _BATCH, mode, str(runs), str(single), str(level)], cwd=ROOT,
                               capture_output=True, text=True, check=True, env=env)
            out[mode] = json.loads(p.stdout)
    m = out["measure"]
    return {"runs": runs, "single_runs": single, "level": level, "compile_s": out["compile"]["first_call_s"],
            "load_s": m["first_call_s"], "batch_s": m["batch_s"], "per_run_s": m["batch_s"] / runs,
            "runs_per_s": runs / m["batch_s"], "single_DOP853_s": m["single_DOP853_s"],
            "single_RK45_s": m["single_RK45_s"], "peak_rss_mb": m["peak_rss_mb"], "rss_before_mb": m["rss_before_mb"],
            "estimate_mb": m["estimate_mb"], "statuses": m["statuses"]}


# ---------------------------------------------------------------- book and test (opt-in)

_SKIP_COPY = shutil.ignore_patterns(".git", ".venv", "node_modules", "_build", ".nbmake", ".hypothesis",
                                    ".pytest_cache", "__pycache__", ".ipynb_checkpoints", "*.egg-info")


def scratch_copy(link_setup=True):
    """The working tree copied to a temporary folder; with ``link_setup``, .venv and node_modules linked in."""
    where = Path(tempfile.mkdtemp(prefix="plj-bench-")) / "repo"
    shutil.copytree(ROOT, where, ignore=_SKIP_COPY, symlinks=True)   # copy2: mtimes kept, stamps stay valid
    for name in (".venv", "node_modules") if link_setup else ():
        if (ROOT / name).exists():
            (where / name).symlink_to(ROOT / name)
    return where


_PYTEST_SUMMARY = re.compile(r"^=+ (.*?) in ([0-9.]+)s", re.M)


def _pytest_runs(log):
    """``[(summary, seconds)]`` of every pytest run in a make log, in order."""
    return [(m.group(1), float(m.group(2))) for m in _PYTEST_SUMMARY.finditer(Path(log).read_text(errors="replace"))]


def _junit_times(repo, report):
    """``{test: seconds}`` from a junit report of the scratch copy's last make (``_build/test-reports``)."""
    import xml.etree.ElementTree as ET

    path = repo / "_build" / "test-reports" / report
    if not path.is_file():
        return {}
    return {f"{case.get('classname')}::{case.get('name')}": float(case.get("time", 0))
            for case in ET.parse(path).getroot().iter("testcase")}


def _notebook_times(repo):
    """Seconds of each chapter's nbmake execution, from the junit report of the last make book."""
    runs = {**_junit_times(repo, "notebooks.xml"), **_junit_times(repo, "notebooks-last.xml")}   # the report runs last
    return {name.split("::")[-1].split(".")[0]: t for name, t in runs.items()}


def _short_test(name):
    """``tests.claims.test_x::test_y[0.5]`` -> ``test_x::test_y[0.5]``."""
    module, _, test = name.partition("::")
    return f"{module.rsplit('.', 1)[-1]}::{test}"


def _slowest(times, n=6):
    """The ``n`` longest of ``{name: seconds}``, longest first, as ``[[name, seconds]]``."""
    return [[k, v] for k, v in sorted(times.items(), key=lambda kv: -kv[1])[:n]]


def bench_book_and_test(log_dir, book=True, test=True):
    """The book's cases of issue 21, one after the other in one fresh scratch copy (one run each).

    ``book``: set-up (``make venv node_modules/.stamp``: a venv of its own from the pip cache, npm ci)
    then ``make book``, as on a fresh clone; ``make book`` again (nothing changed); one chapter's
    prose edited and ``make book``; ``make pdf``.  ``test``: ``make test`` right after (after a
    ``make book`` of its own when ``book`` is not given).
    """
    repo = scratch_copy(link_setup=False)
    log_dir = Path(log_dir)
    out = {}

    partial = log_dir / "book-and-test.partial.json"

    def keep():                      # what is measured so far, for --slow-from after an interrupted run
        partial.write_text(json.dumps(out, indent=1, default=float) + "\n")

    def run(key, *targets):
        log = log_dir / f"make-{key}.log"
        load = os.getloadavg()
        res = run_child(["make", *targets], cwd=repo, log=log, tree=True)
        res.update(measured_at=_now(), loadavg_start=list(load), loadavg_end=list(os.getloadavg()),
                   command="make " + " ".join(targets), log=str(log), pytest=_pytest_runs(log))
        if res["returncode"] != 0:
            res["log_tail"] = log.read_text(errors="replace").splitlines()[-25:]
        print(f" {key} {res['wall_s']:.0f} s", end="", flush=True, file=sys.stderr)
        return res

    try:
        setup = run("setup", "venv", "node_modules/.stamp")
        first = run("book_first", "book")
        executions = _notebook_times(repo)
        nbmake = sum(t for summary, t in first["pytest"])
        out["book_fresh"] = dict(first, wall_s=setup["wall_s"] + first["wall_s"],
                                 returncode=setup["returncode"] or first["returncode"],
                                 peak_rss_mb=max(setup["peak_rss_mb"], first["peak_rss_mb"]),
                                 phases={"setup_s": setup["wall_s"], "nbmake_s": nbmake,
                                         "sphinx_and_rest_s": first["wall_s"] - nbmake},
                                 executions_s=executions)
        keep()
        if book:
            out["book_noop"] = run("book_noop", "book")
            keep()
            chapter = repo / "book" / f"{PROSE_CHAPTER}.md"
            chapter.write_text(chapter.read_text(encoding="utf-8")
                               + "\nA sentence that the benchmark adds to the prose.\n", encoding="utf-8")
            out["book_prose"] = dict(run("book_prose", "book"), chapter=PROSE_CHAPTER,
                                     chapter_execution_s=executions.get(PROSE_CHAPTER))
            keep()
            out["pdf"] = run("pdf", "pdf")
            keep()
        if test:
            out["test"] = run("test", "test")
            unit = _junit_times(repo, "unit.xml")
            out["test"].update(unit_tests=len(unit), unit_test_s=sum(unit.values()), slowest_unit=_slowest(unit),
                               not_included="make test-reproducible (the report recomputed without the cache; "
                                            ".ci/run runs it after make test)")
            keep()
    finally:
        shutil.rmtree(repo.parent, ignore_errors=True)
    return out


# ---------------------------------------------------------------- report

def _now():
    return _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat()


def machine_info():
    import control
    import scipy
    import sympy

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu_count": os.cpu_count(),
        "cpu_affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "cpu_model": cpu,
        "machine": platform.machine(),
        "system": platform.system(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "sympy": sympy.__version__,
        "control": control.__version__,
        "blas_threads_env": {k: os.environ[k] for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
                             if k in os.environ},
    }


def _row(rid, label, stats, target_key=None, notes="", failed=False, target_s=None):
    target = target_s if target_s is not None else TARGETS.get(target_key) if target_key else None
    med = stats.get("median_s", stats.get("wall_s"))
    if failed:
        verdict = "failed"
    elif target is None:
        verdict = "-"
    else:
        verdict = "within target" if med <= target else "over"
    row = {"id": rid, "label": label, "median_s": med, "min_s": stats.get("min_s"),
           "spread": stats.get("spread"), "repeats": stats.get("repeats", 1), "number": stats.get("number", 1),
           "target_s": target, "verdict": verdict, "notes": notes}
    for k in ("peak_rss_mb", "peak_tree_rss_mb", "returncode", "measured_at", "loadavg_start"):
        if k in stats:
            row[k] = stats[k]
    return row


def _apart_note(step):
    """The date and load of a benchmark measured apart from the default set (``--only``), for its row's notes."""
    apart = step.get("measured_apart")
    if not apart:
        return ""
    load = ", ".join(f"{x:.1f}" for x in apart["loadavg_start"])
    return f"; measured apart ({apart['command']}) at {apart['measured_at']}, load average {load}"


def build_report(r):
    rows, ratios = [], []
    p = r["planning"]
    rows.append(_row("plan_transfer", "plan_transfer, section 5.1.1 (check=True)", p["plan"], "plan_transfer",
                     "exact min|rho| check included"))
    rows.append(_row("plan_transfer_nocheck", "plan_transfer, check=False", p["plan_nocheck"],
                     notes="no regularity check"))
    fsr = r["flatsys"]["formulations"]
    for name, label in (("chain", "flatsys.point_to_point, CP triple integrator"),
                        ("robot", "flatsys.point_to_point, robot state + (xi, eta) as input")):
        f = fsr[name]
        ok = f["agrees_1e-9"]
        rows.append(_row(f"point_to_point_{name}", label, f, failed=not ok,
                         notes=f"coefficients differ by {f['max_abs_coefficient_difference']:.1e} "
                               f"({'<=' if ok else '>'} 1e-9)"))
        ratios.append({"id": f"point_to_point_{name}_over_plan_transfer",
                       "label": f"point_to_point ({name}) / plan_transfer",
                       "value": f["median_s"] / p["plan"]["median_s"]})
    ratios.append({"id": "plan_check_over_nocheck", "label": "plan_transfer check=True / check=False",
                   "value": p["plan"]["median_s"] / p["plan_nocheck"]["median_s"]})
    s = r["sampling"]
    n = f"{N_SAMPLES:.0e}".replace("e+0", "e")
    rows.append(_row("sample", f"Plan.sample, {n} times", s["sample"], notes="fresh plan per repeat"))
    rows.append(_row("nominal_torques", f"Arm3R.nominal_torques, {n} times", s["torques"],
                     notes="samples the plan itself"))
    rows.append(_row("sample_and_torques", f"sample + nominal_torques, {n} times", s["together"],
                     "sample_and_torques", "states and torques, the torques from that sample (sample=)"))
    ratios.append({"id": "torques_over_sample", "label": "nominal_torques / Plan.sample",
                   "value": s["torques"]["median_s"] / s["sample"]["median_s"]})
    tr = r["tracking"]
    st = tr["steady"]
    rows.append(_row("simulate_tracking", "simulate_tracking, 10 s, rtol=atol=1e-9", st, "simulate_tracking",
                     f"{st['nfev']} RHS evaluations, {st['rhs_per_s']:.3g} per s, real-time factor "
                     f"{st['real_time_factor']:.3g}; status {st['status']}"))
    rows.append(_row("simulate_tracking_first", "simulate_tracking, first call (fresh process)", tr["first"],
                     notes="derives and lambdifies the closed loop"))
    ratios.append({"id": "first_over_steady", "label": "simulate_tracking first call / later call",
                   "value": tr["first"]["median_s"] / tr["first"]["second_call_median_s"]})
    if "first_cached" in tr:
        rows.append(_row("simulate_tracking_first_cached", "simulate_tracking, first call, generated code on disk",
                         tr["first_cached"], notes="fresh process, PASSIVE_LAST_JOINT_CACHE filled by an earlier "
                                                   "one (as under make test / make book)"))
        ratios.append({"id": "first_over_first_cached",
                       "label": "first call without / with the generated code on disk",
                       "value": tr["first"]["median_s"] / tr["first_cached"]["median_s"]})
    im = r["import"]
    rows.append(_row("import", "import passive_last_joint (fresh process)", im, "import",
                     f"interpreter start alone {fmt_time(im['interpreter_start_median_s'])}"))
    eng = r.get("engine")
    if eng:
        ratio = eng["ratio"]
        rows.append(_row("simulate_tracking_mujoco", f"simulate_tracking_mujoco, 10 s, {ENGINE_RATE:g} Hz (MuJoCo)",
                         eng["engine"], failed=ratio > ENGINE_RATIO_TARGET,
                         notes=f"{eng['samples']} controller evaluations, {eng['substeps']} engine step(s) of RK4 per "
                               f"period; {ratio:.2f}x simulate_tracking at rtol 1e-9 in the same run (target <= "
                               f"{ENGINE_RATIO_TARGET:g}x: {'within' if ratio <= ENGINE_RATIO_TARGET else 'over'}); "
                               f"status {eng['engine_status']}"))
        ratios.append({"id": "mujoco_over_simulate_tracking",
                       "label": f"simulate_tracking_mujoco ({ENGINE_RATE:g} Hz) / simulate_tracking (rtol 1e-9), "
                                f"target <= {ENGINE_RATIO_TARGET:g}",
                       "value": ratio})
    nb = r.get("numba_single")
    if nb:
        speedup = nb["speedup"]
        rows.append(_row("simulate_tracking_numba", "simulate_tracking(engine='numba'), 10 s, rtol=atol=1e-9",
                         nb["numba"], failed=speedup < NUMBA_SPEEDUP_TARGET,
                         notes=f"{nb['numba_nfev']} RHS evaluations (RK45 pair, compiled) against {nb['dop853_nfev']} "
                               f"of DOP853; {speedup:.1f}x faster than the default run in the same run (target >= "
                               f"{NUMBA_SPEEDUP_TARGET:g}x: {'within' if speedup >= NUMBA_SPEEDUP_TARGET else 'under'});"
                               f" CP paths within {nb['cp_gap_m']:.1e} m; status {nb['numba_status']}"
                               + _apart_note(nb)))
        ratios.append({"id": "dop853_over_numba_single",
                       "label": f"simulate_tracking DOP853 / engine='numba' (rtol 1e-9), target >= "
                                f"{NUMBA_SPEEDUP_TARGET:g}", "value": speedup})
    scd = r.get("scorecard")
    if scd:
        rows.append(_row("scorecard", f"studies.scorecard.scorecard ({scd['runs']} runs, numba batch)",
                         {"median_s": scd["wall_s"], "number": 1}, target_key="scorecard",
                         notes=f"one run, disk cache bypassed: {scd['batch_s']:.1f} s in the batches; load average "
                               f"{scd['load']:.1f} before, {scd['load_after']:.1f} after on {os.cpu_count()} cores "
                               f"(target <= {TARGETS['scorecard']:g} s)"))
    b = r.get("batch")
    if b:
        one = {"median_s": b["per_run_s"], "number": b["runs"], "peak_rss_mb": b["peak_rss_mb"]}
        rows.append(_row("simulate_tracking_batch", f"simulate_tracking_batch, 10 s, rtol=atol=1e-7, per run "
                         f"({b['runs']} runs)", one,
                         notes=f"{b['runs_per_s']:.0f} runs/s on {os.cpu_count()} cores ({b['batch_s']:.1f} s for "
                               f"{b['runs']} plants at +-{100 * b['level']:g} %; statuses {b['statuses']}); peak RSS "
                               f"{b['peak_rss_mb']:.0f} MB (result arrays {b['estimate_mb']:.0f} MB); numba compile "
                               f"{b['compile_s']:.1f} s once, then {b['load_s']:.2f} s from the disk cache"))
        for method in ("DOP853", "RK45"):
            rows.append(_row(f"simulate_tracking_loop_{method}", f"simulate_tracking loop, {method}, rtol=atol=1e-7, "
                             "per run", {"median_s": b[f"single_{method}_s"], "number": b["single_runs"]},
                             notes=f"the first {b['single_runs']} plants of the batch, one call each"))
            ratios.append({"id": f"loop_{method}_over_batch", "label": f"loop of single runs ({method}) / batch, "
                           "per run", "value": b[f"single_{method}_s"] / b["per_run_s"]})
        ratios.append({"id": "batch_compile_over_load", "label": "batch: numba compile / load from disk cache",
                       "value": b["compile_s"] / b["load_s"]})
    for name, mtr in (r.get("minimum_time") or {}).items():
        if name == "measured_apart":                 # the date of an --only run, not a case
            continue
        for method in ("septic", "spline"):
            rows.append(_row(f"minimum_time_{method}_{name}", f"minimum_time_transfer, {method}, case {name}", mtr[method],
                             "minimum_time", f"T* = {mtr[method + '_T']:.4g} s ({mtr[method + '_T'] / mtr['ocp_T']:.3f} "
                                             f"of the OCP's {mtr['ocp_T']:.4g} s, target <= 1.05); the OCP (rho at its "
                                             f"nodes) took {mtr['ocp']['median_s']:.1f} s, {mtr['ratio_' + method]:.1f}x "
                                             "our time (target >= 10x)"))
            ratios.append({"id": f"ocp_over_minimum_time_{method}_{name}",
                           "label": f"OCP (CasADi/IPOPT) / minimum_time_transfer ({method}), case {name}, target >= 10",
                           "value": mtr["ratio_" + method]})
            ratios.append({"id": f"minimum_time_T_{method}_over_ocp_{name}",
                           "label": f"T* of minimum_time_transfer ({method}) / T* of the OCP, case {name}, "
                                    "target <= 1.05", "value": mtr[method + "_T"] / mtr["ocp_T"]})
        rows.append(_row(f"minimum_time_ocp_{name}", f"OCP, CasADi/IPOPT, rho at its nodes, case {name}", mtr["ocp"],
                         notes=f"T* = {mtr['ocp_T']:.4g} s, {mtr['ocp_status']}"))
    slow = r.get("slow", {})
    labels = {"book_fresh": "make book, fresh clone, set-up included",
              "book_noop": "make book again, nothing changed",
              "book_prose": f"make book, one chapter's prose edited ({PROSE_CHAPTER})",
              "pdf": "make pdf after make book",
              "test": "make test right after make book, set-up done"}
    for key, label in labels.items():
        b = slow.get(key)
        if not b:
            continue
        note = f"exit status {b['returncode']}; measured {b['measured_at']}"
        if b.get("peak_tree_rss_mb") is not None:
            note += f"; all its processes together peaked at {b['peak_tree_rss_mb']:.0f} MB (sampled)"
        target = None
        if key == "book_fresh" and b.get("phases"):
            ph = b["phases"]
            slowest = sorted(b.get("executions_s", {}).items(), key=lambda kv: -kv[1])[:3]
            note += (f"; set-up {ph['setup_s']:.0f} s, chapters under nbmake {ph['nbmake_s']:.0f} s (2 at a time; "
                     "slowest " + ", ".join(f"{k} {v:.0f} s" for k, v in slowest) + f"), Sphinx and the rest "
                     f"{ph['sphinx_and_rest_s']:.0f} s")
        if key == "book_prose" and b.get("chapter_execution_s") is not None:
            target = b["chapter_execution_s"] + TARGETS["book_prose"]
            note += (f"; target = the chapter's execution under nbmake ({b['chapter_execution_s']:.0f} s) + "
                     f"{TARGETS['book_prose']:.0f} s; nothing executed, the page read again")
        if b.get("cpu_s") is not None:
            note += f"; {b['cpu_s']:.0f} s of CPU (user + system, every process it waited for)"
        if b.get("not_included"):
            note += f"; not part of this row: {b['not_included']}"
        if b.get("pytest"):
            note += "; pytest runs: " + ", ".join(f"{summary} in {t:.0f} s" for summary, t in b["pytest"])
        if b.get("slowest_unit"):
            note += (f"; the {b['unit_tests']} unit tests took {b['unit_test_s']:.0f} s of worker time, the longest "
                     + ", ".join(f"{_short_test(name)} {t:.0f} s" for name, t in b["slowest_unit"]))
        if b.get("loadavg_start"):
            note += "; load average at its start " + " ".join(f"{x:.1f}" for x in b["loadavg_start"])
        if b.get("carried_over"):
            note += " (earlier run)"
        rows.append(_row(key, label, b, key, note, failed=b["returncode"] != 0,
                         target_s=target if key == "book_prose" else None))
    return rows, ratios


def print_report(doc):
    m = doc["machine"]
    print(f"\npassive_last_joint benchmarks, {doc['measured_at']}")
    print(f"{m['cpu_count']} CPUs ({m['cpu_model']}), Python {m['python']}, numpy {m['numpy']}, "
          f"scipy {m['scipy']}, control {m['control']}; load average at start "
          f"{' '.join(f'{x:.2f}' for x in doc['loadavg_start'])}, at end "
          f"{' '.join(f'{x:.2f}' for x in doc['loadavg_end'])}\n")
    head = f"{'benchmark':<58} {'median':>9} {'min':>9} {'spread':>7} {'peak MB':>8} {'target':>8}  verdict"
    print(head)
    print("-" * len(head))
    for row in doc["rows"]:
        spread = f"{100 * row['spread']:.0f}%" if row.get("spread") is not None else "-"
        mem = row.get("peak_rss_mb")
        print(f"{row['label']:<58} {fmt_time(row['median_s']):>9} {fmt_time(row['min_s']):>9} {spread:>7} "
              f"{(f'{mem:.0f}' if mem is not None else '-'):>8} {fmt_time(row['target_s']):>8}  {row['verdict']}")
    print("\nnotes:")
    for row in doc["rows"]:
        if row["notes"]:
            print(f"  {row['label']}: {row['notes']}")
    print("\nratios (same run):")
    for q in doc["ratios"]:
        print(f"  {q['label']:<52} {q['value']:8.3g}")
    if doc.get("baseline"):
        b = doc["baseline"]
        print(f"\nbefore ({b['ref']} = {b['commit'][:10]}) and after (this tree), same run:")
        for row in b["rows"]:
            print(f"  {row['label']:<52} {fmt_time(row['before_s']):>9} -> {fmt_time(row['after_s']):>9}  "
                  f"x{row['speedup']:.3g}")
    f = doc["flatsys"]["formulations"]
    print("\ncontrol.flatsys.point_to_point, PolyFamily(8, T) (coefficients of (t/T)^k, as ours):")
    for name in ("chain", "robot"):
        g = f[name]
        print(f"  {name:<6} {g['system']} (nstates {g['nstates']} + ninputs {g['ninputs']}): coefficients "
              f"differ by {g['max_abs_coefficient_difference']:.1e}; ends mapped back by state_from_flat "
              f"differ by {g['max_abs_end_state_error']:.1e}")
    g = f["full"]
    print(f"  full   {g['system']} (nstates {g['nstates']} + ninputs {g['ninputs']}): PolyFamily(8) -> "
          f"{g['polyfamily_8']}; PolyFamily(10) imposes v at the ends too (a 9th-degree plan, another problem): "
          f"its CP path differs from (25) by up to {g['polyfamily_10_max_cp_path_difference_m']:.3g} m")
    print("  The honest formulation is 'chain': the CP's chain of three integrators (state y, y', y''; input "
          "y''') is a\n  genuine control system whose (state, input) are the 16 boundary values of (25); "
          "'robot' gets the same\n  numbers by calling (xi, eta) an input, which it is not (eta = xi'); 'full' "
          "is the true state but\n  point_to_point then also imposes the input, so it cannot pose the paper's "
          "problem.")


# The fast benchmarks compared with --baseline: (id, label, key path into the raw results).
BASELINE_ROWS = (
    ("plan_transfer", "plan_transfer (check=True)", ("planning", "plan")),
    ("plan_transfer_nocheck", "plan_transfer (check=False)", ("planning", "plan_nocheck")),
    ("sample", "Plan.sample, 1e5 times", ("sampling", "sample")),
    ("nominal_torques", "Arm3R.nominal_torques, 1e5 times", ("sampling", "torques")),
    ("sample_and_torques", "sample + nominal_torques, 1e5 times", ("sampling", "together")),
    ("simulate_tracking", "simulate_tracking, 10 s, rtol 1e-9", ("tracking", "steady")),
    ("simulate_tracking_first", "simulate_tracking, first call (fresh process)", ("tracking", "first")),
    ("import", "import passive_last_joint", ("import",)),
)


def _fast_steps(repeat, first_call_repeat, flatsys=True):
    steps = [("planning", lambda: bench_planning(repeat))]
    if flatsys:
        steps.append(("flatsys", lambda: bench_flatsys(repeat)))
    steps += [("sampling", lambda: bench_sampling(repeat)),
              ("tracking", lambda: bench_tracking(repeat, first_call_repeat)),
              ("import", lambda: bench_import(repeat))]
    if flatsys:                      # not on a --baseline commit
        steps.append(("engine", lambda: bench_engine(repeat)))
        steps.append(("numba_single", lambda: bench_numba_single(repeat)))
    steps.append(("batch", bench_batch))
    if flatsys:
        steps.append(("minimum_time", lambda: bench_minimum_time(repeat)))
        steps.append(("scorecard", bench_scorecard))
    return steps


#: The fast benchmarks by name (``--only``).
FAST_STEPS = ("planning", "flatsys", "sampling", "tracking", "import", "engine", "numba_single", "batch",
              "minimum_time", "scorecard")


def _run_steps(steps, prefix=""):
    raw = {}
    for name, step in steps:
        t0 = time.perf_counter()
        print(f"  {prefix}{name} ...", end="", flush=True, file=sys.stderr)
        raw[name] = step()
        print(f" {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return raw


def bench_baseline(ref, repeat, first_call_repeat):
    """The fast set on git ``ref`` (exported to a scratch folder), in a child process of this run."""
    commit = subprocess.run(["git", "rev-parse", "--verify", f"{ref}^{{commit}}"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.strip()
    where = Path(tempfile.mkdtemp(prefix="plj-baseline-"))
    try:
        archive = subprocess.run(["git", "archive", commit, "src"], cwd=ROOT, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
        out = where / "raw.json"
        # PYTHONPATH comes before the editable install: every process of the child, its
        # probes included, imports the baseline's package
        env = dict(os.environ, PYTHONPATH=str(where / "src"))
        subprocess.run([sys.executable, str(Path(__file__).resolve()), "--raw-json", str(out), "--repeat",
                        str(repeat), "--first-call-repeat", str(first_call_repeat)], cwd=ROOT, env=env, check=True)
        raw = json.loads(out.read_text())
    finally:
        shutil.rmtree(where, ignore_errors=True)
    return {"ref": ref, "commit": commit, "raw": raw}


def baseline_rows(baseline_raw, raw):
    rows = []
    for rid, label, path in BASELINE_ROWS:
        before, after = baseline_raw, raw
        for key in path:
            before, after = before[key], after[key]
        rows.append({"id": rid, "label": label, "before_s": before["median_s"], "after_s": after["median_s"],
                     "speedup": before["median_s"] / after["median_s"]})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--book", action="store_true",
                    help="also time, in one fresh scratch copy: set-up and make book, make book again with nothing "
                         "changed, with one chapter's prose edited, make pdf (minutes)")
    ap.add_argument("--test", action="store_true", help="also time make test right after make book (minutes)")
    ap.add_argument("--only", metavar="STEP", action="append", choices=FAST_STEPS,
                    help="run only this fast benchmark (repeatable; one of " + ", ".join(FAST_STEPS) + ") and merge "
                         "its rows into the results file, keeping every other row with its own date")
    ap.add_argument("--slow-from", type=Path, metavar="JSON",
                    help="take the --book/--test results from this file (book-and-test.partial.json, which a run "
                         "writes after each case) instead of measuring them")
    ap.add_argument("--no-default", action="store_true",
                    help="skip the default set (keep its results from results.json); with --book/--test")
    ap.add_argument("--repeat", type=int, default=5, help="repeats of each fast benchmark (default 5)")
    ap.add_argument("--first-call-repeat", type=int, default=3,
                    help="fresh processes for the first simulate_tracking call (default 3)")
    ap.add_argument("--output", type=Path, default=RESULTS, help=f"results file (default {RESULTS.relative_to(ROOT)})")
    ap.add_argument("--no-save", action="store_true", help="print only, do not write the results file")
    ap.add_argument("--baseline", metavar="REF",
                    help="also run the fast set on git REF (say, the commit before a change) in this run, "
                         "and print before/after ratios")
    ap.add_argument("--raw-json", type=Path, help=argparse.SUPPRESS)   # internal: the child of --baseline
    args = ap.parse_args(argv)
    if args.repeat < 3:
        ap.error("--repeat must be at least 3")
    # What is measured is the library itself, not the results cache of the Makefile
    # (src/passive_last_joint/_cache.py): a first call must derive and generate its code.
    os.environ.pop("PASSIVE_LAST_JOINT_CACHE", None)
    if args.raw_json:
        args.raw_json.write_text(json.dumps(_run_steps(_fast_steps(args.repeat, args.first_call_repeat,
                                                                    flatsys=False), "baseline: "), default=float))
        return 0

    previous = {}
    if args.output.is_file():
        try:
            previous = json.loads(args.output.read_text())
        except ValueError:
            previous = {}
    if (args.no_default or args.only) and not previous.get("raw"):
        ap.error(f"--no-default and --only need an earlier {args.output} with the default set")

    load0 = os.getloadavg()
    t_start = time.perf_counter()
    if args.no_default or args.only:
        raw = previous["raw"]
        doc_head = {k: previous[k] for k in ("measured_at", "loadavg_start", "loadavg_end", "machine", "command",
                                              "duration_s")}
        if args.only:
            apart = {"measured_at": _now(), "loadavg_start": list(os.getloadavg()),
                     "command": "benchmarks/run.py " + " ".join(argv or sys.argv[1:])}
            steps = [step for step in _fast_steps(args.repeat, args.first_call_repeat) if step[0] in args.only]
            for name, value in _run_steps(steps).items():
                raw[name] = dict(value, measured_apart=apart) if isinstance(value, dict) else value
    else:
        raw = _run_steps(_fast_steps(args.repeat, args.first_call_repeat))
        if args.baseline:
            raw["baseline"] = bench_baseline(args.baseline, args.repeat, args.first_call_repeat)
        doc_head = {"measured_at": _now(), "loadavg_start": list(load0), "loadavg_end": list(os.getloadavg()),
                    "machine": machine_info(), "command": "benchmarks/run.py " + " ".join(argv or sys.argv[1:]),
                    "duration_s": time.perf_counter() - t_start}

    slow = {}
    if args.slow_from:
        slow = json.loads(args.slow_from.read_text())
    elif args.book or args.test:
        print("  make (one scratch copy, one run each):", end="", flush=True, file=sys.stderr)
        slow = bench_book_and_test(tempfile.gettempdir(), book=args.book, test=args.test)
        print(file=sys.stderr)
    for key, value in previous.get("raw", {}).get("slow", {}).items():
        if key not in slow and key in TARGETS:
            slow[key] = dict(value, carried_over=True)
    raw["slow"] = slow

    rows, ratios = build_report(raw)
    doc = {"schema": SCHEMA, **doc_head, "targets_s": TARGETS, "case": CASE, "rows": rows, "ratios": ratios,
           "flatsys": raw["flatsys"], "scaling": {"samples": raw["sampling"]["scaling"],
                                                  "horizon": raw["tracking"]["scaling"]},
           "raw": raw}
    if "baseline" in raw:
        doc["baseline"] = {"ref": raw["baseline"]["ref"], "commit": raw["baseline"]["commit"],
                           "rows": baseline_rows(raw["baseline"]["raw"], raw)}
    print_report(doc)
    if not args.no_save:
        args.output.write_text(json.dumps(doc, indent=1, sort_keys=False, default=float) + "\n")
        print(f"\nwritten: {args.output}")
    fs_ok = all(raw["flatsys"]["formulations"][k]["agrees_1e-9"] for k in ("chain", "robot"))
    return 0 if fs_ok else 1


if __name__ == "__main__":
    sys.exit(main())
