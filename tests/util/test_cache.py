"""The opt-in results cache: off without the variable, keyed by arguments and sources, robust to bad files."""

import pickle

import pytest

from passive_last_joint.util import cache as _cache


@pytest.fixture
def counted():
    calls = []

    @_cache.disk_cached(ignore=("verbose",))
    def square(x, *, verbose=False):
        calls.append(x)
        return {"x": x, "square": x * x}

    return square, calls


def test_off_without_the_variable(counted, monkeypatch, tmp_path):
    square, calls = counted
    monkeypatch.delenv(_cache.ENV, raising=False)
    assert square(3) == square(3) == {"x": 3, "square": 9}
    assert calls == [3, 3]
    assert not any(tmp_path.iterdir())


def test_second_call_loads_and_arguments_are_part_of_the_key(counted, monkeypatch, tmp_path):
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    assert square(3) == {"x": 3, "square": 9}
    assert square(3, verbose=True) == {"x": 3, "square": 9}      # ignored keyword: same entry
    assert square(4) == {"x": 4, "square": 16}
    assert calls == [3, 4]
    assert len(list(tmp_path.glob("*.pickle"))) == 2


def test_a_change_of_the_sources_makes_entries_stale(counted, monkeypatch, tmp_path):
    """Pins down the private key of the cache (``_environment_key``): another key, a stale entry."""
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    square(5)
    monkeypatch.setattr(_cache, "_environment_key", lambda: "another version of the library")
    square(5)
    assert calls == [5, 5]


def test_a_corrupt_entry_is_recomputed(counted, monkeypatch, tmp_path):
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    square(6)
    (entry,) = tmp_path.glob("*.pickle")
    entry.write_bytes(b"not a pickle")
    assert square(6) == {"x": 6, "square": 36}
    assert calls == [6, 6]
    assert pickle.loads(entry.read_bytes()) == {"x": 6, "square": 36}


def test_the_fingerprint_sees_every_source_file(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    files = list(tmp_path.glob("*.py"))
    before = _cache.fingerprint_files(files, tmp_path)
    (tmp_path / "b.py").write_text("y = 3\n")
    assert _cache.fingerprint_files(files, tmp_path) != before
    (tmp_path / "b.py").write_text("y = 2\n")
    assert _cache.fingerprint_files(files, tmp_path) == before


# ----------------------------------------------------------------- generated code on disk

def _build_counter(calls):
    import sympy as sp

    x, y = sp.symbols("x y", real=True)
    exprs = [sp.sin(x) * sp.cos(y) + sp.sin(x) ** 2, sp.atan2(y, x) / (1 + sp.sin(x) ** 2), sp.Integer(3)]

    def build():
        calls.append(1)
        return (x, y), exprs

    return build


@pytest.mark.parametrize("modules", ["numpy", "math"])
def test_lambdified_from_disk_is_the_same_function(monkeypatch, tmp_path, modules):
    import numpy as np
    import sympy as sp

    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    calls = []
    first = _cache.lambdified("test.f", _build_counter(calls), modules=modules)
    again = _cache.lambdified("test.f", _build_counter(calls), modules=modules)
    assert calls == [1]                                   # the second one never built anything
    assert len(list((tmp_path / "lambdified").glob("test.f-*.py"))) == 1
    args, exprs = _build_counter([])()
    fresh = sp.lambdify(args, exprs, modules=modules, cse=True)
    rng = np.random.default_rng(1)
    points = rng.normal(size=(50, 2)) if modules == "math" else [rng.normal(size=(2, 1000))]
    for p in points:
        assert [np.asarray(v).tobytes() for v in again(*p)] == [np.asarray(v).tobytes() for v in fresh(*p)]
        assert [np.asarray(v).tobytes() for v in first(*p)] == [np.asarray(v).tobytes() for v in fresh(*p)]


def test_lambdified_source_with_an_unknown_name_is_not_trusted(monkeypatch, tmp_path):
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    calls = []
    _cache.lambdified("test.g", _build_counter(calls), modules="math")
    (entry,) = (tmp_path / "lambdified").glob("test.g-*.py")
    entry.write_text(entry.read_text().replace("sin(", "no_such_function("))
    f = _cache.lambdified("test.g", _build_counter(calls), modules="math")
    assert calls == [1, 1]                                # rebuilt, not executed from the file
    assert f(0.5, 0.25)[2] == 3


def test_parallel_processes_compute_once(tmp_path):
    """Two processes asking at once: one computes (under the lock), the other waits and loads."""
    import os
    import subprocess
    import sys

    code = (
        "import pathlib, sys, time\n"
        "from passive_last_joint.util import cache as _cache\n"
        "@_cache.disk_cached\n"
        "def slow(x):\n"
        "    with open(sys.argv[1], 'a') as fh: fh.write('computed\\n')\n"
        "    time.sleep(1.0)\n"
        "    return x + 1\n"
        "print(slow(41))\n"
    )
    log = tmp_path / "log.txt"
    env = dict(os.environ, **{_cache.ENV: str(tmp_path / "cache")})
    procs = [subprocess.Popen([sys.executable, "-c", code, str(log)], env=env, stdout=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=60)[0].strip() for p in procs]
    assert outs == ["42", "42"]
    assert log.read_text().count("computed") == 1
