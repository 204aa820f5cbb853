"""First use from threads and forks, in fresh processes: lazily generated maps and the compiled batch.

Each case runs in a subprocess (the first use of a process is what is tested) on a cache folder of
its own: cold (everything generated and compiled by the threads at once), then warm (loaded).
Results are compared as hashes of their bytes; the cold computation read nothing from a cache.
"""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from passive_last_joint.util.cache import ENV

TIMEOUT = 900          # seconds per process: a cold one compiles the batch kernel (about a minute)

_PRELUDE = textwrap.dedent("""
    import hashlib, json, sys, threading
    import numpy as np
    import passive_last_joint as plj

    def plan():
        p = plj.plan_transfer(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, np.radians(45.0)), 10.0,
                              K=2 / 3, g0=0.0, xi=(-0.1, -0.1))
        return p.sample(np.linspace(0.0, 10.0, 41)).flat.tobytes() + repr(p.min_abs_rho()).encode()

    ARM = plj.Arm3R(lengths=(1.5, 1.5, 1.0), masses=(10.0, 5.0, 1.0), g0=0.0)
    PLANTS = [ARM, plj.Arm3R(lengths=(1.5, 1.5, 1.0), masses=(10.0, 5.0, 1.1), g0=0.0)]

    def batch():
        p = plj.plan_transfer(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, np.radians(45.0)), 10.0,
                              K=ARM.K, g0=0.0, xi=(-0.1, -0.1))
        q0 = ARM.inverse_kinematics(0.5, 0.9, np.radians(15.0))
        r = plj.simulate_tracking_batch(ARM, p, q0, xi0=-0.1, plants=PLANTS, t_eval=np.linspace(0.0, 10.0, 6))
        return r.q.tobytes() + r.tau.tobytes() + r.status.tobytes()

    def digest(data):
        return hashlib.sha256(data).hexdigest()
""")

_THREADS = _PRELUDE + textwrap.dedent("""
    work = {"plan": plan, "batch": batch}[sys.argv[1]]
    barrier, out, errors = threading.Barrier(8), [None] * 8, []

    def run(i):
        try:
            barrier.wait()
            out[i] = digest(work())
        except BaseException as exc:
            errors.append(f"{type(exc).__name__}: {exc}"[:300])

    threads = [threading.Thread(target=run, args=(i,)) for i in range(8)]
    [t.start() for t in threads]
    [t.join() for t in threads]
    print(json.dumps({"results": out, "errors": errors}))
""")

_FORK = _PRELUDE + textwrap.dedent("""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    def child(_):
        return digest(batch())

    parent = digest(batch())
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as ex:
        children = list(ex.map(child, range(2), timeout=600))
    print(json.dumps({"results": [parent, *children], "errors": []}))
""")

_MONTE_CARLO = textwrap.dedent("""
    import json, pickle
    from concurrent.futures import ThreadPoolExecutor
    from passive_last_joint.studies import monte_carlo as mc

    SMALL = dict(curve_levels=(0.01, 0.1), curve_runs=8, map_factors=(0.9, 1.1), limit_fractions=(1.0,),
                 limit_runs=4, noise_runs=2, chunk=4)
    PEAK = {"zero-gravity": (120.0, 30.0), "inverted-slow": (150.0, 40.0)}
    with ThreadPoolExecutor(2) as ex:                      # first use of everything, from two threads
        threaded = mc.study(PEAK, executor=ex, **SMALL)
    serial = mc.study(PEAK, **SMALL)
    same = pickle.dumps(threaded.summary()) == pickle.dumps(serial.summary())
    print(json.dumps({"results": [same], "errors": []}))
""")


def _run(code, folder, *args, env=None):
    environment = {**os.environ, ENV: str(folder), **(env or {})}
    r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=environment,
                       timeout=TIMEOUT)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["errors"] == [], out["errors"]
    return out["results"], r.stderr


def _no_warnings(stderr):
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert lines == [], lines


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("first-use") / "cache"


def test_plan_transfer_from_eight_threads_cold_and_warm(tmp_path):
    cold, err = _run(_THREADS, tmp_path / "plan-cache", "plan")
    _no_warnings(err)
    warm, err = _run(_THREADS, tmp_path / "plan-cache", "plan")
    _no_warnings(err)
    assert len(set(cold)) == 1 and warm == cold
    uncached, _ = _run(_THREADS, tmp_path / "unused", "plan", env={ENV: ""})
    assert uncached == cold


def test_the_batch_from_eight_threads_cold_then_warm_then_after_damage(cache):
    cold, err = _run(_THREADS, cache, "batch")       # compiles, from 8 threads at once
    _no_warnings(err)
    assert len(set(cold)) == 1
    warm, err = _run(_THREADS, cache, "batch")
    _no_warnings(err)
    assert warm == cold
    # numba's own (pickle-based) cache is inside the private folder
    assert list((cache / "numba" / "numba-cache").rglob("*.nbi")) and not (cache / "numba" / "__pycache__").exists()
    # a damaged kernel module is not imported: it is written again (and compiled again), with one line
    (module,) = (cache / "numba").glob("batch_*.py")
    text = module.read_bytes()
    at = text.index(b"def run_batch(")
    marker = cache.parent / "ran"
    module.write_bytes(text[:at] + f"import pathlib; pathlib.Path({str(marker)!r}).touch()\n".encode() + text[at:])
    healed, err = _run(_THREADS.replace("range(8)", "range(1)").replace("[None] * 8", "[None]")
                       .replace("Barrier(8)", "Barrier(1)"), cache, "batch")
    assert healed == cold[:1]
    assert len(err.strip().splitlines()) == 1 and "batch_" in err and not marker.exists()
    assert module.read_bytes() == text


def test_a_forked_pool_after_a_batch(cache):
    """numba's workqueue layer (maps.compiled): a fork after a parallel region works; GNU OpenMP's does not."""
    results, err = _run(_FORK, cache)
    assert len(set(results)) == 1 and len(results) == 3
    assert "OpenMP" not in err


def test_monte_carlo_on_a_thread_pool_in_a_fresh_process(cache):
    (same,), _ = _run(_MONTE_CARLO, cache)
    assert same is True
