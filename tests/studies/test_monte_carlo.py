"""The batched Monte Carlo of chapter 10: Wilson intervals, and the same bytes on any executor."""

import multiprocessing
import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from scipy.stats import binomtest

from passive_last_joint.studies import monte_carlo as mc
from passive_last_joint.studies import robustness as rb

SMALL = dict(curve_levels=(0.01, 0.1), curve_runs=24, map_factors=(0.9, 1.0, 1.1), limit_fractions=(0.8, 1.0),
             limit_runs=10, noise_runs=4, chunk=8)
FREE_PEAK = {"zero-gravity": (120.0, 30.0), "inverted-slow": (150.0, 40.0)}


@pytest.mark.parametrize("k, n", [(0, 10), (1, 10), (5, 10), (10, 10), (37, 2000), (1999, 2000)])
def test_wilson_matches_scipy(k, n):
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = mc.wilson(k, n)
    assert abs(lo - ci.low) < 1e-12 and abs(hi - ci.high) < 1e-12


@pytest.fixture(scope="module")
def serial():
    return mc.study(FREE_PEAK, **SMALL)


def test_small_study_shapes(serial):
    for case in rb.CASES:
        assert serial.curves[case].status.size == 24
        assert serial.maps[case]["status"].shape == (3, 3)
        assert serial.limits[case].status.size == 10
        assert serial.noise[case].status.size == 4
        assert [r["n"] for r in serial.curves[case].curve()] == [12, 12]
    # the map's centre cell is the unperturbed plant: it completes
    assert serial.maps["zero-gravity"]["status"][1, 1] == 0


def test_chunking_does_not_change_the_numbers(serial):
    other = mc.study(FREE_PEAK, **{**SMALL, "chunk": 5})
    assert pickle.dumps(other.summary()) == pickle.dumps(serial.summary())


def test_process_pool_gives_the_same_bytes(serial):
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        par = mc.study(FREE_PEAK, executor=ex, **SMALL)
    assert pickle.dumps(par.summary()) == pickle.dumps(serial.summary())


def test_dask_local_cluster_gives_the_same_bytes(serial):
    import distributed                 # pinned in requirements.txt
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            par = mc.study(FREE_PEAK, executor=client.get_executor(), **SMALL)
    assert pickle.dumps(par.summary()) == pickle.dumps(serial.summary())
