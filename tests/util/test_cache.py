"""The opt-in results cache: off without the variable, keyed by arguments and sources, data only, private, healed."""

import errno
import json
import os
import pickle
import stat
import subprocess
import sys
import threading

import numpy as np
import pytest

from passive_last_joint.util import cache as _cache
from passive_last_joint.util import files


@pytest.fixture(autouse=True)
def fresh_process_state():
    """Each test as a new process would see it: no lambdified function kept in memory, no warning given yet."""
    _cache._LAMBDIFIED.clear()
    _cache._WARNED.clear()
    yield
    _cache._LAMBDIFIED.clear()
    _cache._WARNED.clear()


@pytest.fixture
def counted():
    calls = []

    @_cache.disk_cached(ignore=("verbose",))
    def square(x, *, verbose=False):
        calls.append(x)
        return {"x": x, "square": x * x, "array": np.arange(x, dtype=float) ** 2}

    return square, calls


def _equal(a, b):
    return a.keys() == b.keys() and a["x"] == b["x"] and a["square"] == b["square"] and \
        a["array"].tobytes() == b["array"].tobytes()


def _stderr_lines(capsys):
    return [line for line in capsys.readouterr().err.splitlines() if line.strip()]


def test_off_without_the_variable(counted, monkeypatch, tmp_path):
    square, calls = counted
    monkeypatch.delenv(_cache.ENV, raising=False)
    assert _equal(square(3), square(3))
    assert calls == [3, 3]
    assert not any(tmp_path.iterdir())


def test_second_call_loads_and_arguments_are_part_of_the_key(counted, monkeypatch, tmp_path):
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    first = square(3)
    assert _equal(square(3, verbose=True), first)      # ignored keyword: same entry
    assert square(4)["square"] == 16
    assert calls == [3, 4]
    entries = sorted(tmp_path.glob("*.npz"))
    assert len(entries) == 2
    with np.load(entries[0], allow_pickle=False) as z:   # a plain npz: no pickle needed to read it
        assert {"tree", "sha256"} <= set(z.files)


def test_a_change_of_the_sources_makes_entries_stale(counted, monkeypatch, tmp_path):
    """Pins down the private key of the cache (``_environment_key``): another key, a stale entry."""
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    square(5)
    monkeypatch.setattr(_cache, "_environment_key", lambda: "another version of the library")
    square(5)
    assert calls == [5, 5]


def test_a_corrupt_entry_is_recomputed_and_rewritten_with_one_line(counted, monkeypatch, tmp_path, capsys):
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    square(6)
    (entry,) = tmp_path.glob("*.npz")
    good = entry.read_bytes()
    at = good.index(b'"square"') + 2                   # a byte of the JSON tree inside the archive
    for bad in (b"not an archive", good[: len(good) // 2], good[:at] + b"Q" + good[at + 1:]):
        entry.write_bytes(bad)
        assert _equal(square(6), {"x": 6, "square": 36, "array": np.arange(6.0) ** 2})
    assert calls == [6, 6, 6, 6]
    assert len(_stderr_lines(capsys)) == 1              # once per process, not once per entry
    assert _equal(square(6), {"x": 6, "square": 36, "array": np.arange(6.0) ** 2}) and calls == [6, 6, 6, 6]


def test_a_consistently_rewritten_member_is_caught_by_the_checksum(counted, monkeypatch, tmp_path):
    """Random damage inside the archive already fails zip's CRC-32; a member rewritten whole (a valid archive,
    CRCs right, as a tool or a partial update would leave it) is caught by the entry's own checksum."""
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    square(7)
    (entry,) = tmp_path.glob("*.npz")
    with np.load(entry, allow_pickle=False) as z:
        members = {name: z[name] for name in z.files}
    (name,) = [n for n, a in members.items() if a.dtype == float]
    members[name] = members[name] + 1.0
    with open(entry, "wb") as fh:
        np.savez(fh, allow_pickle=False, **members)
    assert square(7)["array"].tobytes() == (np.arange(7.0) ** 2).tobytes()
    assert calls == [7, 7]


def test_an_entry_of_another_key_is_not_served(counted, monkeypatch, tmp_path):
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    square(2)
    square(3)
    two, three = sorted(tmp_path.glob("*.npz"), key=lambda p: p.stat().st_mtime_ns)
    three.write_bytes(two.read_bytes())                 # a complete, valid entry under the wrong name
    assert square(3)["square"] == 9
    assert calls == [2, 3, 3]


def test_a_pickled_entry_never_runs(monkeypatch, tmp_path):
    """Entries that pickle would execute (an object array, an old .pickle file) are data that is recomputed."""
    marker = tmp_path / "ran"
    calls = []

    @_cache.disk_cached
    def f(x):
        calls.append(x)
        return np.array([x])

    monkeypatch.setenv(_cache.ENV, str(tmp_path / "c"))
    f(1)
    (entry,) = (tmp_path / "c").glob("*.npz")

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    with open(entry, "wb") as fh:
        np.savez(fh, tree=np.array([Payload()], dtype=object), allow_pickle=True)
    entry.with_name(entry.stem + ".pickle").write_bytes(pickle.dumps(Payload()))
    assert f(1).tolist() == [1]
    assert calls == [1, 1] and not marker.exists()


def test_results_that_cannot_be_stored_are_refused_when_written(monkeypatch, tmp_path):
    monkeypatch.setenv(_cache.ENV, str(tmp_path))

    @_cache.disk_cached
    def bad():
        return {"fine": 1.0, "handle": threading.Lock()}

    with pytest.raises(TypeError, match=r"cannot store the result\['handle'\]: a _thread.lock"):
        bad()
    assert not list(tmp_path.glob("*.npz"))


def test_sets_of_symbols_come_back_as_sets(monkeypatch, tmp_path):
    """A claim's value may hold a set of SymPy symbols (issue 20's printed parts): stored, read back equal."""
    import sympy as sp

    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    calls = []

    def make():
        @_cache.disk_cached
        def value():
            calls.append(1)
            return {"task": set(sp.symbols("theta_g xi_s y1g")), "kinds": frozenset({"R", "P"})}
        return value

    first = make()()
    again = make()()                  # a second decoration: nothing in memory, the entry read from disk
    assert calls == [1] and list(tmp_path.glob("*.npz"))
    assert again == first and type(again["task"]) is set and type(again["kinds"]) is frozenset


# ----------------------------------------------------------------- a private, usable location

def test_the_folders_are_made_private(monkeypatch, tmp_path, counted):
    square, _ = counted
    root = tmp_path / "new" / "cache"
    monkeypatch.setenv(_cache.ENV, str(root))
    square(2)
    _cache.lambdified("test.private", _build_counter([]), modules="math")
    for folder in (root, root / "lambdified"):
        assert stat.S_IMODE(folder.stat().st_mode) & 0o077 == 0, oct(folder.stat().st_mode)
    for entry in [*root.glob("*.npz"), *(root / "lambdified").glob("*.py")]:
        assert stat.S_IMODE(entry.stat().st_mode) & 0o077 == 0


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o1777, 0o702])
def test_a_folder_others_can_write_is_not_used(counted, monkeypatch, tmp_path, capsys, mode):
    square, calls = counted
    root = tmp_path / "shared"
    root.mkdir()
    root.chmod(mode)
    monkeypatch.setenv(_cache.ENV, str(root))
    assert square(3)["square"] == 9 and square(3)["square"] == 9
    assert calls == [3, 3] and not list(root.iterdir())
    (line,) = _stderr_lines(capsys)
    assert "written by group or others" in line and str(root) in line


def test_a_folder_of_another_user_is_not_used(counted, monkeypatch, tmp_path, capsys):
    if os.getuid() != 0:
        pytest.skip("needs root to give a folder away")
    square, calls = counted
    root = tmp_path / "theirs"
    root.mkdir(mode=0o700)
    os.chown(root, 65534, 65534)
    monkeypatch.setenv(_cache.ENV, str(root))
    square(3)
    square(3)
    assert calls == [3, 3]
    assert "belongs to another user" in _stderr_lines(capsys)[0]


def test_a_private_subfolder_made_public_is_not_used(monkeypatch, tmp_path, capsys):
    root = tmp_path / "c"
    monkeypatch.setenv(_cache.ENV, str(root))
    calls = []
    _cache.lambdified("test.sub", _build_counter(calls), modules="math")
    (root / "lambdified").chmod(0o777)
    _cache._LAMBDIFIED.clear()
    _cache.lambdified("test.sub", _build_counter(calls), modules="math")
    assert calls == [1, 1]
    assert "lambdified can be written by group or others" in _stderr_lines(capsys)[0]


@pytest.mark.parametrize("where", ["file", "under a file"])
def test_an_unusable_location_computes_without_the_cache(counted, monkeypatch, tmp_path, capsys, where):
    square, calls = counted
    blocker = tmp_path / "blocker"
    blocker.write_text("a file, not a folder\n")
    monkeypatch.setenv(_cache.ENV, str(blocker if where == "file" else blocker / "cache"))
    assert square(3)["square"] == 9 and square(3)["square"] == 9
    assert calls == [3, 3]
    assert len(_stderr_lines(capsys)) == 1
    assert blocker.read_text() == "a file, not a folder\n"


@pytest.mark.parametrize("where", ["file", "under a file", "others can write"])
def test_the_command_line_plans_with_an_unusable_cache(tmp_path, where):
    blocker = tmp_path / "blocker"
    if where == "others can write":
        blocker.mkdir()
        blocker.chmod(0o777)
        location = blocker
    else:
        blocker.write_text("x")
        location = blocker if where == "file" else blocker / "cache"
    r = subprocess.run([sys.executable, "-m", "passive_last_joint", "plan", "--start", "0.5,1,0", "--goal", "1.5,2,45",
                        "--T", "10", "--xi", "-0.1,-0.1"], capture_output=True, text=True,
                       env=dict(os.environ, **{_cache.ENV: str(location)}), timeout=300)
    assert r.returncode == 0, r.stderr
    assert "min |rho| = 0.0253104" in r.stdout
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_failed_write_keeps_the_value_and_leaves_no_temporary_file(counted, monkeypatch, tmp_path, capsys):
    square, calls = counted
    monkeypatch.setenv(_cache.ENV, str(tmp_path))

    def full_disk(src, dst):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "replace", full_disk)
    assert square(4)["square"] == 16
    assert square(4)["square"] == 16 and calls == [4, 4]
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(files.TMP_SUFFIX)]
    assert not list(tmp_path.glob("*.npz"))
    (line,) = _stderr_lines(capsys)
    assert "No space left on device" in line


def test_threads_asking_at_once_compute_once(monkeypatch, tmp_path):
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    calls, barrier = [], threading.Barrier(8)

    @_cache.disk_cached
    def slow(x):
        calls.append(x)
        return np.full(1000, x)

    results = [None] * 8

    def work(i):
        barrier.wait()
        results[i] = slow(3)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert calls == [3]
    assert all(r.tolist() == [3] * 1000 for r in results)


def test_the_fingerprint_sees_every_source_file(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    paths = list(tmp_path.glob("*.py"))
    before = _cache.fingerprint_files(paths, tmp_path)
    (tmp_path / "b.py").write_text("y = 3\n")
    assert _cache.fingerprint_files(paths, tmp_path) != before
    (tmp_path / "b.py").write_text("y = 2\n")
    assert _cache.fingerprint_files(paths, tmp_path) == before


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
    import sympy as sp

    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    calls = []
    first = _cache.lambdified("test.f", _build_counter(calls), modules=modules)
    _cache._LAMBDIFIED.clear()                            # as another process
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


def _entry(tmp_path, name):
    (path,) = (tmp_path / "lambdified").glob(f"{name}-*.py")
    head, _, body = path.read_text().partition("\n")
    return path, head, body


def _rehash(path, head, body):
    """Write ``body`` under a header with its correct hash: what only someone who can write the folder can do."""
    import hashlib

    key = head.split()[3]
    path.write_text(f"# passive_last_joint cache {key} sha256 {hashlib.sha256(body.encode()).hexdigest()}\n{body}")


def test_a_changed_generated_source_is_rebuilt(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    calls = []
    _cache.lambdified("test.g", _build_counter(calls), modules="math")
    path, head, body = _entry(tmp_path, "test.g")
    path.write_text(f"{head}\n{body.replace('sin(', 'cos(')}")      # still valid code, another function
    _cache._LAMBDIFIED.clear()
    f = _cache.lambdified("test.g", _build_counter(calls), modules="math")
    assert calls == [1, 1]                                           # rebuilt, not executed from the file
    assert f(0.5, 0.25)[0] == np.sin(0.5) * np.cos(0.25) + np.sin(0.5) ** 2
    assert _entry(tmp_path, "test.g")[2] == body                     # and rewritten
    assert len(_stderr_lines(capsys)) == 1


@pytest.mark.parametrize("line", [
    "__import__('pathlib').Path({marker!r}).touch()",
    "builtins.__import__('pathlib').Path({marker!r}).touch()",
    "open({marker!r}, 'w').close()",
    "load({marker!r}, allow_pickle=True)",
    "sin.__class__.__subclasses__()",
])
def test_a_generated_source_that_does_more_than_compute_never_runs(monkeypatch, tmp_path, line):
    """Even with a matching hash (written by someone who can write the folder), names outside the math are refused."""
    marker = tmp_path / "ran"
    monkeypatch.setenv(_cache.ENV, str(tmp_path))
    calls = []
    _cache.lambdified("test.h", _build_counter(calls), modules="numpy")
    path, head, body = _entry(tmp_path, "test.h")
    _rehash(path, head, line.format(marker=str(marker)) + "\n" + body)
    _cache._LAMBDIFIED.clear()
    f = _cache.lambdified("test.h", _build_counter(calls), modules="numpy")
    assert calls == [1, 1] and not marker.exists()
    assert f(0.5, 0.25)[2] == 3


def test_the_namespace_holds_only_what_computes():
    for modules in ("math", "numpy"):
        ns = _cache._lambdify_namespace(modules)
        assert {"sin", "cos", "sqrt", "atan2" if modules == "math" else "arctan2"} <= ns.keys()
        assert not {"__import__", "__builtins__", "builtins", "open", "eval", "exec", "numpy", "math", "load",
                    "save", "fromfile", "memmap", "ctypeslib", "getattr"} & ns.keys()


def test_sympy_namespaces_built_by_threads_at_once_are_complete():
    """Fresh process: 8 threads lambdify at once (SymPy fills its module namespaces in place on first use)."""
    code = (
        "import json, threading, sympy as sp\n"
        "from passive_last_joint.util import cache\n"
        "x = sp.Symbol('x')\n"
        "b = threading.Barrier(8); out = []\n"
        "def work(m):\n"
        "    b.wait()\n"
        "    f = cache.lambdify((x,), [sp.sin(x) + sp.sqrt(x)], modules=m)\n"
        "    out.append((float(f(0.25)[0]), len(cache._lambdify_namespace(m))))\n"
        "ts = [threading.Thread(target=work, args=(('math', 'numpy')[i % 2],)) for i in range(8)]\n"
        "[t.start() for t in ts]; [t.join() for t in ts]\n"
        "print(json.dumps([len(out), sorted(set(out))]))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != _cache.ENV}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    count, values = json.loads(r.stdout)
    assert count == 8
    assert len({v for v, _ in values}) == 1 and len(values) == 2       # one value; one namespace size per module
    assert all(n > 40 for _, n in values)


def test_parallel_processes_compute_once(tmp_path):
    """Two processes asking at once: one computes (under the lock), the other waits and loads."""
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


def test_without_the_variable_generated_modules_live_in_a_folder_removed_at_exit(tmp_path):
    """No /tmp/passive-last-joint-* folder is left per process (nor removed by a forked child's exit)."""
    code = (
        "import os, sys\n"
        "from passive_last_joint.util import cache\n"
        "m = cache.generated_module('numba', 'kernel_x', 'VALUE = 6 * 7\\n', 'plj_test_exit')\n"
        "folder = os.path.dirname(m.__file__)\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    sys.exit(0)          # a child that exits normally runs the parent's atexit handlers\n"
        "os.waitpid(pid, 0)\n"
        "print(m.VALUE, folder, os.path.isdir(folder), oct(os.stat(os.path.dirname(folder)).st_mode & 0o777))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != _cache.ENV}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    value, folder, alive_after_fork, mode = r.stdout.split()
    assert value == "42" and alive_after_fork == "True" and mode == "0o700"
    assert not os.path.exists(folder)


@pytest.mark.parametrize("node", [
    {"t": "object", "cls": "os:system", "v": []},
    {"t": "dataclass", "cls": "subprocess:CompletedProcess", "v": []},
    {"t": "namedtuple", "cls": "passive_last_joint.util.codec:__builtins__", "v": []},
    {"t": "object", "cls": "passive_last_joint.planning.plan:LinkState", "v": []},     # a dataclass, not storable
    {"t": "sympy.expr", "f": "sympify", "v": ["__import__('os')"]},
])
def test_an_entry_naming_anything_else_is_refused_when_read(node):
    """Even a well-formed entry with a right checksum only rebuilds the package's own classes and SymPy's math."""
    import io
    import json as _json

    from passive_last_joint.util import codec

    tree = _json.dumps({"format": codec.FORMAT, "key": "k", "value": node}).encode()
    members = {"tree": np.frombuffer(tree, dtype=np.uint8)}
    members["sha256"] = np.frombuffer(codec._digest(members).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **members)
    with pytest.raises(codec.CorruptEntry):
        codec.decode(buf.getvalue(), "k")
