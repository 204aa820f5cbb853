"""Any damage to any kind of cache file gives the value of a computation without the cache.

Random byte changes and truncations of a result entry (``*.npz``), of a lambdified source
(``lambdified/*.py``) and of a generated module (``numba/*.py``, through the same
:func:`util.cache.generated_module` that imports the batch kernel; the real kernel is damaged in
``tests/maps/test_first_use.py``).  Correct means equal, byte for byte, to the value computed
without any cache; afterwards the file on disk is sound again.
"""

import itertools
import tempfile
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import passive_last_joint as plj
from passive_last_joint.util import cache as _cache
from passive_last_joint.util import codec

DAMAGE = st.one_of(
    st.tuples(st.just("flip"), st.integers(0, 2**31), st.integers(1, 255)),       # xor one byte
    st.tuples(st.just("set"), st.integers(0, 2**31), st.integers(0, 255)),        # overwrite one byte
    st.tuples(st.just("cut"), st.integers(0, 2**31), st.just(0)),                 # truncate
    st.tuples(st.just("insert"), st.integers(0, 2**31), st.integers(0, 255)),     # one byte more
)


def _damaged(data, damage):
    kind, at, byte = damage
    at %= len(data) + (kind in ("cut", "insert"))
    if kind == "flip":
        return data[:at] + bytes([data[at] ^ byte]) + data[at + 1:]
    if kind == "set":
        return data[:at] + bytes([byte]) + data[at + 1:]
    if kind == "cut":
        return data[:at]
    return data[:at] + bytes([byte]) + data[at:]


def _same(a, b):
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, (sp.Basic, sp.MatrixBase)):
        return sp.srepr(a) == sp.srepr(b)
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return repr(a) == repr(b)
    if hasattr(a, "__dict__"):
        return _same(vars(a), vars(b))
    return a == b


def _study():
    """A result of the kinds the studies return: a plan, a dataclass, arrays, SymPy values, numbers."""
    theta, K = sp.symbols("theta K", real=True)
    plan = plj.plan_transfer(plj.LinkState(0.5, 1.0, 0.0), plj.LinkState(1.5, 2.0, 0.7), 10.0, K=2 / 3, g0=0.0,
                             xi=(-0.1, -0.1))
    return {"plan": plan, "start": plan.states[0], "flat": plan.flat(np.linspace(0, 10, 7), 2),
            ("status", 1): np.array(["completed", "diverged"]), "expr": sp.sin(theta) ** 2 / K + sp.Rational(3, 7),
            "matrix": sp.Matrix([[0, theta], [1, 2]]), "numbers": (1, -0.0, float("inf"), np.float64(2.5), 1 + 2j)}


@pytest.fixture(scope="module")
def folder():
    with tempfile.TemporaryDirectory() as tmp:
        yield Path(tmp) / "cache"


@settings(max_examples=150, deadline=None)
@given(damage=DAMAGE)
def test_a_damaged_result_entry_gives_the_uncached_value(folder, damage):
    calls = []

    @_cache.disk_cached
    def study():
        calls.append(1)
        return _study()

    reference = _study()                               # computed without any cache
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(_cache.ENV, str(folder / "results"))
        study()
        (entry,) = (folder / "results").glob("*.npz")
        good = entry.read_bytes()
        entry.write_bytes(_damaged(good, damage))
        assert _same(study(), reference)
        key = entry.name                               # and the entry is sound again (rewritten, or never harmed)
        assert _same(codec.decode(entry.read_bytes(), _key_of(study, folder / "results", key)), reference)


def _key_of(func, folder, name):
    """The full key of ``func()``'s entry (its file name holds the first 20 characters)."""
    import hashlib

    text = f"{func.__module__}.{func.__qualname__}|()|[]|{_cache._environment_key()}"
    key = hashlib.sha256(text.encode()).hexdigest()
    assert name.endswith(f"-{key[:20]}.npz")
    return key


def _build():
    x, y = sp.symbols("x y", real=True)
    return (x, y), [sp.sin(x) * sp.cos(y) + sp.sqrt(1 + x**2), sp.atan2(y, x) / (1 + sp.sin(x) ** 2), sp.Integer(3)]


@pytest.mark.parametrize("modules", ["numpy", "math"])
@settings(max_examples=100, deadline=None)
@given(damage=DAMAGE)
def test_a_damaged_lambdified_source_gives_the_uncached_function(folder, modules, damage):
    points = np.random.default_rng(3).normal(size=(5, 2))
    fresh = sp.lambdify(*_build(), modules=modules, cse=True)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(_cache.ENV, str(folder / "sources"))
        _cache._LAMBDIFIED.clear()
        _cache.lambdified(f"test.damage.{modules}", _build, modules=modules)
        (path,) = (folder / "sources" / "lambdified").glob(f"test.damage.{modules}-*.py")
        good = path.read_bytes()
        path.write_bytes(_damaged(good, damage))
        _cache._LAMBDIFIED.clear()                     # as a new process
        f = _cache.lambdified(f"test.damage.{modules}", _build, modules=modules)
        for p in points:
            assert [np.asarray(v).tobytes() for v in f(*p)] == [np.asarray(v).tobytes() for v in fresh(*p)]
        assert path.read_bytes() == good


_COUNTER = itertools.count()
_MODULE = "def f(x):\n    return 3 * x + 1\n\n\nVALUE = f(2)\n"


@settings(max_examples=100, deadline=None)
@given(damage=DAMAGE)
def test_a_damaged_generated_module_is_written_again_before_it_runs(folder, damage):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(_cache.ENV, str(folder / "modules"))
        _cache.generated_module("numba", "kernel_test", _MODULE, f"plj_test_damage_{next(_COUNTER)}")
        path = folder / "modules" / "numba" / "kernel_test.py"
        good = path.read_bytes()
        path.write_bytes(_damaged(good, damage))
        module = _cache.generated_module("numba", "kernel_test", _MODULE, f"plj_test_damage_{next(_COUNTER)}")
        assert module.VALUE == 7 and module.f(5) == 16
        assert path.read_bytes() == good
