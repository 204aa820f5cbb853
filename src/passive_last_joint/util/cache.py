"""An opt-in disk cache for the expensive, deterministic studies (Monte Carlo, optimisation).

The chapters, the claims report, the tests and the command line ask for the same studies
in separate processes.  With the environment variable ``PASSIVE_LAST_JOINT_CACHE`` set
to a folder, a function decorated with :func:`disk_cached` stores its result there (a
pickle), and any later process asking the same question loads it.  The key is the
function, its arguments, the versions of Python and the numeric packages, and a hash of
every source file of this package: change any line of the library and every entry is
stale.  Without the variable (the default) nothing is read or written.

``make test`` and ``make book`` point it into ``_build/`` (removed by ``make clean``).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import pickle
import sys
from pathlib import Path

ENV = "PASSIVE_LAST_JOINT_CACHE"

__all__ = ["ENV", "disk_cached", "fingerprint_files", "lambdified", "lambdified_source", "source_key"]


def fingerprint_files(files, root):
    """SHA-256 over the paths (relative to ``root``) and contents of ``files``, in sorted order."""
    h = hashlib.sha256()
    for p in sorted(Path(f) for f in files):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def _environment_key():
    import numpy
    import scipy
    import sympy

    package = Path(__file__).resolve().parent.parent     # the whole package, not util/ alone
    versions = f"{sys.version}|numpy {numpy.__version__}|scipy {scipy.__version__}|sympy {sympy.__version__}"
    try:                                                  # the engine of chapter 12, without importing it
        from importlib.metadata import version

        versions += f"|mujoco {version('mujoco')}"
    except ImportError:                                   # PackageNotFoundError: not installed
        pass
    return versions + "|" + fingerprint_files(package.rglob("*.py"), package)


@contextlib.contextmanager
def _exclusive(lock_path):
    """An advisory lock on ``lock_path`` (POSIX ``flock``; no lock where that is missing)."""
    try:
        import fcntl
    except ImportError:         # pragma: no cover - not POSIX: at worst a study runs twice
        yield
        return
    with open(lock_path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def disk_cached(func=None, *, ignore=()):
    """Decorator: keep ``func``'s result on disk when ``PASSIVE_LAST_JOINT_CACHE`` is set.

    For functions of hashable, ``repr``-stable arguments (numbers, strings, tuples) whose
    results pickle.  Keyword arguments named in ``ignore`` (say, a progress flag) do not
    change the result and are left out of the key.  A missing or unreadable entry is
    recomputed; entries are written atomically (temporary file, then rename) under a lock,
    so that of several processes asking at once one computes and the others load.
    """
    if func is None:
        return functools.partial(disk_cached, ignore=ignore)

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        folder = os.environ.get(ENV)
        if not folder:
            return func(*args, **kwargs)
        named = sorted((k, v) for k, v in kwargs.items() if k not in ignore)
        text = f"{func.__module__}.{func.__qualname__}|{args!r}|{named!r}|{_environment_key()}"
        path = Path(folder) / f"{func.__qualname__}-{hashlib.sha256(text.encode()).hexdigest()[:20]}.pickle"
        path.parent.mkdir(parents=True, exist_ok=True)
        # One process computes, the others wait for it and load (parallel test workers and
        # notebook kernels ask for the same studies at the same time).
        with _exclusive(path.with_name(path.name + ".lock")):
            try:
                with open(path, "rb") as fh:
                    return pickle.load(fh)
            except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError):
                pass
            value = func(*args, **kwargs)
            tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            with open(tmp, "wb") as fh:
                pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)
        return value

    return wrapper


def lambdified(name, build, *, modules, cse=True):
    """``sympy.lambdify(*build(), modules=modules, cse=cse)``, kept on disk as its generated source.

    ``build()`` returns ``(args, exprs)``; it runs only when the source is not on disk, so
    a process that finds it skips the symbolic derivation and the code generation behind
    it (about 2 s per process for the 3R arm's maps).  The source is the very text
    ``lambdify`` generated and is executed in ``lambdify``'s own namespace for ``modules``,
    so the function is the same, bit for bit.  Without ``PASSIVE_LAST_JOINT_CACHE`` this
    is plain ``lambdify``.

    Parameters
    ----------
    name : str
        Unique name of the function within the package (part of the key).
    build : callable () -> (args, exprs)
    modules : str
        ``"numpy"`` or ``"math"``, as for ``lambdify``.
    cse : bool
    """
    import sympy as sp

    folder = os.environ.get(ENV)
    path = None
    if folder:
        key = hashlib.sha256(f"{name}|{modules}|{cse}|{_environment_key()}".encode()).hexdigest()[:20]
        path = Path(folder) / "lambdified" / f"{name}-{key}.py"
        try:
            source = path.read_text(encoding="utf-8")
        except OSError:
            pass
        else:
            func = _from_source(source, modules, name)
            if func is not None:
                return func
    args, exprs = build()
    func = sp.lambdify(args, exprs, modules=modules, cse=cse)
    if path is not None:
        import inspect

        source = inspect.getsource(func)
        # keep only what can be rebuilt from its source alone (every global name resolves)
        if _from_source(source, modules, name) is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
            tmp.write_text(source, encoding="utf-8")
            os.replace(tmp, path)
    return func


def lambdified_source(name, build, *, modules, cse=True):
    """The source text of :func:`lambdified` ``(name, build, modules=..., cse=...)``.

    For code generators that compile the same generated function another way (numba): the
    text is the one :func:`lambdified` executes, read from the disk cache when it is there.
    """
    import inspect

    folder = os.environ.get(ENV)
    if folder:
        key = hashlib.sha256(f"{name}|{modules}|{cse}|{_environment_key()}".encode()).hexdigest()[:20]
        path = Path(folder) / "lambdified" / f"{name}-{key}.py"
        if not path.exists():
            lambdified(name, build, modules=modules, cse=cse)
        try:
            return path.read_text(encoding="utf-8")
        except OSError:
            pass
    import sympy as sp

    args, exprs = build()
    return inspect.getsource(sp.lambdify(args, exprs, modules=modules, cse=cse))


def source_key():
    """A hash of the package's sources and the numeric packages' versions (the key of every cache entry)."""
    return hashlib.sha256(_environment_key().encode()).hexdigest()[:20]


@functools.lru_cache(maxsize=None)
def _lambdify_namespace(modules):
    """The globals ``lambdify`` gives its generated code for ``modules`` (read-only: copy it)."""
    import sympy as sp

    return sp.lambdify((), 0, modules=modules).__globals__


def _from_source(source, modules, name):
    """Execute lambdify-generated ``source`` in lambdify's namespace; None if a global name is missing."""
    import builtins
    import dis

    namespace = dict(_lambdify_namespace(modules))
    try:
        code = compile(source, f"<lambdified {name}>", "exec")
    except SyntaxError:
        return None
    stack, needed = [code], set()
    while stack:
        c = stack.pop()
        needed.update(i.argval for i in dis.get_instructions(c) if i.opname in ("LOAD_GLOBAL", "LOAD_NAME"))
        stack.extend(k for k in c.co_consts if hasattr(k, "co_code"))
    if not needed <= namespace.keys() | vars(builtins).keys():
        return None
    exec(code, namespace)
    func = namespace.get("_lambdifygenerated")
    return func if callable(func) else None
