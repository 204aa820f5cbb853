"""An opt-in disk cache for the expensive, deterministic studies and for generated code.

The chapters, the claims report, the tests and the command line ask for the same studies
in separate processes.  With the environment variable ``PASSIVE_LAST_JOINT_CACHE`` set
to a folder, a function decorated with :func:`disk_cached` stores its result there, and any
later process asking the same question loads it.  The key is the function, its arguments,
the versions of Python and the numeric packages, and a hash of every source file of this
package: change any line of the library and every entry is stale.  Without the variable
(the default) no result is read or written.

The cache holds data, verified, in a private folder:

- results are ``.npz`` archives of plain data and arrays (:mod:`.codec`: JSON and
  ``numpy.load(..., allow_pickle=False)``, never pickle), with a checksum;
- generated sources (``lambdified/*.py``, ``numba/*.py``) carry a hash of their content on
  their first line and are verified before they run; lambdified code must moreover use only
  the numeric names of lambdify's namespace (no builtins, no attribute access, no import);
- the folder (and each sub-folder) is created with mode 0700, and one that another user owns
  or that group or others may write is not used: whoever can write the cache can change what
  the library computes, and numba's own cache of compiled code (kept in the same folder)
  is pickle-based;
- a damaged, cut-off or mismatching entry is recomputed and rewritten (one line on stderr the
  first time in a process); an unusable location (a file, a folder that cannot be written, one
  others may write) means computing without the cache, after one line on stderr; a failed
  write keeps the computed value and leaves no temporary file.

The lazily generated functions and modules are built under one process-wide lock, so that
threads asking for them at once get one complete build.  ``make test`` and ``make book``
point the cache into ``_build/`` (removed by ``make clean``).
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import hashlib
import os
import shutil
import stat
import sys
import tempfile
import threading
from pathlib import Path

from . import codec
from .files import atomic_write

ENV = "PASSIVE_LAST_JOINT_CACHE"

__all__ = ["ENV", "cache_folder", "disk_cached", "fingerprint_files", "generated_module", "lambdify", "lambdified",
           "lambdified_source", "source_key"]

#: One lock for every lazy build of generated code in this process (re-entrant: builds nest).
_BUILD_LOCK = threading.RLock()
_WARNED = set()
#: First line of a verified generated source: ``# passive_last_joint cache <key> sha256 <hex>``.
_SOURCE_HEADER = "# passive_last_joint cache "


def _warn(topic, message):
    """One line on stderr, once per process and ``topic``."""
    if topic not in _WARNED:
        _WARNED.add(topic)
        print(f"passive_last_joint: {message}", file=sys.stderr)


def _private(path):
    """Create ``path`` (mode 0700) if missing; the reason it cannot serve as a private cache, or None."""
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.stat(path)
    except OSError as exc:
        return f"cannot be created or read ({exc.strerror or exc})"
    if not stat.S_ISDIR(st.st_mode):
        return "is not a folder"
    if hasattr(os, "getuid") and st.st_uid != os.getuid():
        return f"belongs to another user (uid {st.st_uid})"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return (f"can be written by group or others (mode {stat.S_IMODE(st.st_mode):04o}), who could then change "
                f"what the library computes; make it private (chmod go-w)")
    if not os.access(path, os.W_OK | os.X_OK):
        return "cannot be written"
    return None


def cache_folder(*parts):
    """The cache folder ``$PASSIVE_LAST_JOINT_CACHE/<parts>``, private; None without the variable or if unusable.

    An unusable folder gets one line on stderr (once per process), and the caller computes without it.
    """
    root = os.environ.get(ENV)
    if not root:
        return None
    folder = Path(root)
    for path in [folder] + [folder.joinpath(*parts[:k]) for k in range(1, len(parts) + 1)]:
        why = _private(path)
        if why is not None:
            _warn(("location", str(path)), f"cache folder {str(path)[:200]} {why}: computing without the cache")
            return None
    return folder.joinpath(*parts)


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


def source_key():
    """A hash of the package's sources and the numeric packages' versions (the key of every cache entry)."""
    return hashlib.sha256(_environment_key().encode()).hexdigest()[:20]


@contextlib.contextmanager
def _exclusive(lock_path):
    """An advisory lock on ``lock_path`` (POSIX ``flock``; none where that is missing or the file cannot be opened)."""
    try:
        import fcntl
    except ImportError:         # pragma: no cover - not POSIX: at worst a study runs twice
        yield
        return
    try:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o600)
    except OSError:
        yield                   # the write will fail too, and say so
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)            # releases the lock


def _write(path, data):
    """Write ``data`` to ``path`` whole or not at all; False (one line on stderr) if it cannot be written."""
    try:
        with atomic_write(path, mode=0o600, durable=False) as fh:
            fh.write(data)
        return True
    except OSError as exc:
        _warn(("write", str(path.parent)), f"cannot write the cache entry {path.name} in {str(path.parent)[:200]} "
                                           f"({exc.strerror or exc}): the result is used without being kept")
        return False


def _read(path):
    """The bytes of ``path``; None if it is missing or unreadable (unreadable: one line on stderr)."""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        _damaged(path, f"cannot be read ({exc.strerror or exc})")
        return None


def _damaged(path, why):
    _warn("damaged", f"cache entry {path.name} {why}: recomputed and rewritten (further damaged entries of this "
                     f"process silently)")


def disk_cached(func=None, *, ignore=()):
    """Decorator: keep ``func``'s result on disk when ``PASSIVE_LAST_JOINT_CACHE`` is set.

    For functions of hashable, ``repr``-stable arguments (numbers, strings, tuples) whose
    results :mod:`.codec` stores (plain data, arrays, dataclasses of the package; anything else
    raises a ``TypeError`` naming it when the result is first written).  Keyword arguments named
    in ``ignore`` (say, a progress flag) do not change the result and are left out of the key.
    A missing, damaged or mismatching entry is recomputed and rewritten; entries are written
    atomically under a lock, so that of several processes (or threads) asking at once one
    computes and the others load.
    """
    if func is None:
        return functools.partial(disk_cached, ignore=ignore)

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        folder = cache_folder()
        if folder is None:
            return func(*args, **kwargs)
        named = sorted((k, v) for k, v in kwargs.items() if k not in ignore)
        text = f"{func.__module__}.{func.__qualname__}|{args!r}|{named!r}|{_environment_key()}"
        key = hashlib.sha256(text.encode()).hexdigest()
        path = folder / f"{func.__qualname__}-{key[:20]}.npz"
        # One process computes, the others wait for it and load (parallel test workers and
        # notebook kernels ask for the same studies at the same time).
        with _exclusive(path.with_name(path.name + ".lock")):
            data = _read(path)
            if data is not None:
                try:
                    return codec.decode(data, key)
                except codec.CorruptEntry as exc:
                    _damaged(path, str(exc))
            value = func(*args, **kwargs)
            _write(path, codec.encode(value, key))
        return value

    return wrapper


# ----------------------------------------------------------------- generated sources

def _read_source(path, key):
    """The verified text of a generated source written by :func:`_write_source`; None if missing or damaged."""
    data = _read(path)
    if data is None:
        return None
    head, sep, body = data.partition(b"\n")
    expected = f"{_SOURCE_HEADER}{key} sha256 {hashlib.sha256(body).hexdigest()}".encode()
    if not sep or head != expected:
        _damaged(path, "does not match its content hash")
        return None
    try:
        return body.decode("utf-8")
    except UnicodeDecodeError:      # pragma: no cover - the hash matched a text we wrote
        _damaged(path, "is not UTF-8")
        return None


def _write_source(path, key, text):
    body = text.encode("utf-8")
    return _write(path, f"{_SOURCE_HEADER}{key} sha256 {hashlib.sha256(body).hexdigest()}\n".encode() + body)


def lambdify(args, exprs, *more, **options):
    """``sympy.lambdify(args, exprs, *more, **options)`` under the build lock.

    SymPy fills its per-module namespaces (``"math"``, ``"numpy"``) in place on first use, and a
    thread that lambdifies meanwhile gets a namespace with a few of its names (then a NameError).
    Every lambdify of the package goes through here.
    """
    import sympy as sp

    with _BUILD_LOCK:
        return sp.lambdify(args, exprs, *more, **options)


#: Python builtins that lambdified code may name (the generated code of this package names none).
_ALLOWED_BUILTINS = frozenset({"range"})
#: numpy functions (not ufuncs) that SymPy's printers emit and that only compute.
_ALLOWED_NUMPY = frozenset({"array", "select", "where", "amax", "amin", "sum", "prod", "dot", "transpose", "ones",
                            "zeros", "full", "asarray", "broadcast_to", "stack", "concatenate", "isnan", "isinf",
                            "iscomplex", "real", "imag", "angle", "sinc", "heaviside", "nan", "inf", "pi", "e",
                            "euler_gamma"})


@functools.lru_cache(maxsize=None)
def _lambdify_namespace(modules):
    """The globals ``lambdify`` gives its generated code for ``modules``, restricted to names that compute.

    Kept: numpy ufuncs, the functions of ``math`` / ``cmath``, numbers, :data:`_ALLOWED_NUMPY` and
    :data:`_ALLOWED_BUILTINS`; dropped: modules (``builtins``, ``numpy``), file functions
    (``numpy.load``), ``__builtins__`` and everything else.  Read-only: copy it.
    """
    import numbers

    import numpy as np

    full = lambdify((), 0, modules=modules).__globals__
    kept = {}
    for name, value in full.items():
        module = getattr(value, "__module__", None) or ""
        if name.startswith("__"):
            continue
        if (isinstance(value, np.ufunc) or isinstance(value, (numbers.Number, np.generic))
                or (type(value).__name__ == "builtin_function_or_method" and module in ("math", "cmath"))
                or (name in _ALLOWED_NUMPY and module.startswith("numpy"))
                or (name in _ALLOWED_BUILTINS and module == "builtins")):
            kept[name] = value
    return kept


def _from_source(source, modules, name):
    """Execute lambdify-generated ``source`` in its restricted namespace; None if it does anything else.

    Refused: a global name outside :func:`_lambdify_namespace`, any attribute access, import or
    nested class, and builtins (the code runs with an empty ``__builtins__``).
    """
    import dis

    namespace = dict(_lambdify_namespace(modules))
    try:
        code = compile(source, f"<lambdified {name}>", "exec")
    except (SyntaxError, ValueError):
        return None
    stack, needed = [code], set()
    while stack:
        c = stack.pop()
        for i in dis.get_instructions(c):
            if i.opname in ("LOAD_GLOBAL", "LOAD_NAME", "DELETE_GLOBAL", "STORE_GLOBAL", "LOAD_FROM_DICT_OR_GLOBALS"):
                needed.add(i.argval)
            if "ATTR" in i.opname or "METHOD" in i.opname or i.opname.startswith(("IMPORT", "LOAD_BUILD_CLASS")):
                return None
        stack.extend(k for k in c.co_consts if hasattr(k, "co_code"))
    if not needed <= namespace.keys():
        return None
    namespace["__builtins__"] = {}
    try:
        exec(code, namespace)
    except Exception:
        return None
    func = namespace.get("_lambdifygenerated")
    return func if callable(func) else None


_LAMBDIFIED = {}


def _lambdified(name, build, modules, cse):
    """``(function, source)`` of :func:`lambdified`, built once per process and cache folder (under the lock)."""
    import inspect

    with _BUILD_LOCK:
        folder = cache_folder("lambdified")
        memo = (name, modules, cse, folder)
        if memo in _LAMBDIFIED:
            return _LAMBDIFIED[memo]
        path = None
        if folder is not None:
            key = hashlib.sha256(f"{name}|{modules}|{cse}|{_environment_key()}".encode()).hexdigest()[:20]
            path = folder / f"{name}-{key}.py"
            source = _read_source(path, key)
            if source is not None:
                func = _from_source(source, modules, name)
                if func is not None:
                    _LAMBDIFIED[memo] = func, source
                    return func, source
                _damaged(path, "names something outside lambdify's numeric namespace")
        args, exprs = build()
        func = lambdify(args, exprs, modules=modules, cse=cse)
        source = inspect.getsource(func)
        # keep only what can be rebuilt from its source alone (every global name resolves)
        if path is not None and _from_source(source, modules, name) is not None:
            _write_source(path, key, source)
        _LAMBDIFIED[memo] = func, source
        return func, source


def lambdified(name, build, *, modules, cse=True):
    """``sympy.lambdify(*build(), modules=modules, cse=cse)``, kept on disk as its generated source.

    ``build()`` returns ``(args, exprs)``; it runs only when the source is not on disk, so
    a process that finds it skips the symbolic derivation and the code generation behind
    it (about 2 s per process for the 3R arm's maps).  The source is the very text
    ``lambdify`` generated, verified against its content hash and executed in ``lambdify``'s
    namespace for ``modules`` (restricted to what computes), so the function is the same, bit
    for bit.  Without ``PASSIVE_LAST_JOINT_CACHE`` this is plain ``lambdify``.  Thread-safe: one
    build per process.

    Parameters
    ----------
    name : str
        Unique name of the function within the package (part of the key).
    build : callable () -> (args, exprs)
    modules : str
        ``"numpy"`` or ``"math"``, as for ``lambdify``.
    cse : bool
    """
    return _lambdified(name, build, modules, cse)[0]


def lambdified_source(name, build, *, modules, cse=True):
    """The source text of :func:`lambdified` ``(name, build, modules=..., cse=...)``.

    For code generators that compile the same generated function another way (numba): the
    text is the one :func:`lambdified` executes, read from the disk cache when it is there.
    """
    return _lambdified(name, build, modules, cse)[1]


# ----------------------------------------------------------------- generated modules

_MODULES = {}


@functools.lru_cache(maxsize=None)
def _process_folder():
    """A private temporary folder of this process (mode 0700), removed when it exits."""
    path = Path(tempfile.mkdtemp(prefix="passive-last-joint-"))
    owner = os.getpid()

    def remove():
        if os.getpid() == owner:           # not from a forked child that exits normally
            shutil.rmtree(path, ignore_errors=True)

    atexit.register(remove)
    return path


def generated_module(kind, name, text, module_name, *, numba_cache=False):
    """Import generated Python ``text`` as the module ``module_name``, once per process (thread-safe).

    The text is kept as ``<cache>/<kind>/<name>.py`` with its content hash, and executed from
    the verified text (a missing or damaged file is written again); without a usable cache
    folder, in a private temporary folder of the process, removed at exit.  With
    ``numba_cache``, numba's cache of the module's ``cache=True`` functions (pickle-based) goes
    to ``<folder>/numba-cache`` (``numba.config.CACHE_DIR`` while the module runs), never to a
    folder outside the private one.

    Returns
    -------
    module
    """
    import importlib.util

    with _BUILD_LOCK:
        if module_name in _MODULES:
            return _MODULES[module_name]
        folder = cache_folder(kind)
        if folder is None:
            folder = _process_folder() / kind
            folder.mkdir(mode=0o700, exist_ok=True)
        path = folder / f"{name}.py"
        key = hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]
        if _read_source(path, key) != text:
            _write_source(path, key, text)
            if _read_source(path, key) != text:          # could not be written: from the process's folder
                path = _process_folder() / kind / f"{name}.py"
                path.parent.mkdir(mode=0o700, exist_ok=True)
                _write_source(path, key, text)
        spec = importlib.util.spec_from_file_location(module_name, path)
        module = importlib.util.module_from_spec(spec)
        code = compile("\n" + text, str(path), "exec")     # line numbers as in the file (under its hash line)
        sys.modules[module_name] = module
        try:
            if numba_cache:
                import numba

                previous = numba.config.CACHE_DIR
                numba.config.CACHE_DIR = str(path.parent / "numba-cache")
                try:
                    exec(code, module.__dict__)
                finally:
                    numba.config.CACHE_DIR = previous
            else:
                exec(code, module.__dict__)
        except BaseException:
            sys.modules.pop(module_name, None)
            raise
        _MODULES[module_name] = module
        return module
