"""The data format of the results cache: plain data and numpy arrays, as JSON and ``.npz``, never code.

:func:`encode` turns a value into the bytes of one ``.npz`` archive (``numpy.savez``, no pickle):
the arrays are its members ``a0``, ``a1``, ...; everything else is a JSON tree in the member
``tree``; the member ``sha256`` is a digest of both (and of the entry's key), so that
:func:`decode` (``numpy.load(..., allow_pickle=False)``) detects a changed or cut-off file and a
file that belongs to another key.  Reading it never runs code: the only objects it creates are
``None``, ``bool``, ``int``, ``float``, ``complex``, ``str``, ``list``, ``tuple``, ``set``, ``dict``, numpy
arrays and scalars of a plain dtype (no ``object``), and instances of dataclasses and named
tuples defined in this package, and of its classes marked :func:`storable` (their ``__dict__``),
rebuilt attribute by attribute without calling their ``__init__`` (as pickle does), and the SymPy
values the claims measure (rationals, symbols with their assumptions, dense matrices, and
expressions of :data:`SYMPY_FUNCTIONS`, rebuilt by calling those classes, never by parsing text).  A value holding anything else is refused by :func:`encode` with a
:class:`TypeError` that names where it sits, so that a study whose result cannot be stored is
found the first time it is cached.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import io
import json
import math

import numpy as np

__all__ = ["FORMAT", "CorruptEntry", "encode", "decode", "storable"]

#: Version of the format (part of every entry: another version is a mismatching entry).
FORMAT = "passive_last_joint.cache/1"
#: The package whose dataclasses and named tuples may be stored.
PACKAGE = "passive_last_joint"
#: Array dtypes kinds that hold plain data: bool, signed and unsigned int, float, complex, bytes, str.
_KINDS = "biufcSU"
_MAX_DEPTH = 200
#: SymPy classes an expression may be built of (each is called with its stored arguments).
SYMPY_FUNCTIONS = frozenset({"Add", "Mul", "Pow", "sin", "cos", "tan", "cot", "asin", "acos", "atan", "atan2",
                             "sinh", "cosh", "tanh", "exp", "log", "Abs", "sign", "re", "im", "conjugate", "floor",
                             "ceiling", "Min", "Max", "Heaviside"})
#: SymPy singletons stored by name (``sympy.S.<name>``); 0, 1, -1, 1/2 are rationals.
SYMPY_CONSTANTS = frozenset({"Pi", "Exp1", "ImaginaryUnit", "Infinity", "NegativeInfinity", "ComplexInfinity", "NaN",
                             "EulerGamma", "GoldenRatio"})
_SYMPY_MATRICES = ("MutableDenseMatrix", "ImmutableDenseMatrix")


#: Plain classes (not dataclasses) whose instances may be stored, by ``module:qualname`` (:func:`storable`).
_STORABLE = {}


def storable(cls):
    """Class decorator: instances of ``cls`` (a class of this package) may be cached as their ``__dict__``.

    For plain classes whose state is their instance attributes (no ``__slots__``, no custom pickling).
    """
    if not _storable_class(cls) or "__slots__" in vars(cls) or any(
            m in vars(cls) for m in ("__getstate__", "__setstate__", "__reduce__", "__reduce_ex__")):
        raise TypeError(f"{cls.__qualname__} cannot be marked storable: a class of {PACKAGE} whose state is its "
                        "__dict__ only")
    _STORABLE[_class_name(cls)] = cls
    return cls


class CorruptEntry(ValueError):
    """An entry that cannot be read back: damaged, cut off, of another key or of another format."""


def _class_name(cls):
    return f"{cls.__module__}:{cls.__qualname__}"


def _storable_class(cls):
    return (cls.__module__ == PACKAGE or cls.__module__.startswith(PACKAGE + ".")) and "<locals>" not in cls.__qualname__


def _is_namedtuple(cls):
    return issubclass(cls, tuple) and cls is not tuple and isinstance(getattr(cls, "_fields", None), tuple)


def _refuse(where, value, why=""):
    t = type(value)
    raise TypeError(f"the results cache cannot store {where}: a {t.__module__}.{t.__qualname__}{why} (it stores "
                    f"None, bool, int, float, complex, str, list, tuple, set, dict, numpy arrays and scalars of plain "
                    f"dtypes, dataclasses and named tuples of {PACKAGE}, and SymPy rationals, symbols, dense "
                    f"matrices and expressions of util.codec.SYMPY_FUNCTIONS; convert the result to those)")


def _sympy_node(v, enc):
    """The tree node of a SymPy value, its parts encoded by ``enc(part, suffix)``; None if not storable."""
    import sympy as sp

    name = type(v).__name__
    if isinstance(v, sp.MatrixBase):
        if name not in _SYMPY_MATRICES or type(v) is not getattr(sp, name):
            return None
        return {"t": "sympy.matrix", "cls": name, "shape": list(v.shape),
                "v": [enc(e, f"[{i}]") for i, e in enumerate(v)]}
    if not isinstance(v, sp.Basic):
        return None
    if isinstance(v, sp.Rational):              # Integer, Zero, One, Half, ... too
        return {"t": "sympy.rational", "v": [int(v.p), int(v.q)]}
    if type(v) is sp.Symbol:
        # the assumptions it was made with (SymPy >= 1.12), so that it prints the same; else all of them
        assumptions = sorted(getattr(v, "_assumptions_orig", v.assumptions0).items())
        if not all(type(a) is str and type(b) is bool for a, b in assumptions):
            return None
        return {"t": "sympy.symbol", "name": v.name, "v": [[a, b] for a, b in assumptions]}
    if name in SYMPY_CONSTANTS and getattr(sp.S, name, None) is v:
        return {"t": "sympy.constant", "v": name}
    if name in SYMPY_FUNCTIONS and type(v) is getattr(sp, name, None):
        return {"t": "sympy.expr", "f": name, "v": [enc(a, f".args[{i}]") for i, a in enumerate(v.args)]}
    return None


def encode(value, key):
    """The bytes of the ``.npz`` entry holding ``value`` under ``key`` (a str); TypeError if it cannot be stored."""
    arrays = []
    active = set()

    def array_node(tag, a):
        arrays.append(a)
        return {"t": tag, "i": len(arrays) - 1}

    def enc(v, where, depth):
        if depth > _MAX_DEPTH:
            raise TypeError(f"the results cache cannot store {where}: nested more than {_MAX_DEPTH} levels deep")
        t = type(v)
        if v is None or t is bool or t is int or t is str:
            return v
        if t is float:
            return v if math.isfinite(v) else {"t": "float", "v": repr(v)}     # JSON has no inf / nan
        if t is complex:
            return {"t": "complex", "v": [enc(v.real, where, depth), enc(v.imag, where, depth)]}
        if t is np.ndarray:
            if v.dtype.kind not in _KINDS or v.dtype.fields is not None:
                _refuse(where, v, f" of dtype {v.dtype}")
            return array_node("array", v)
        if isinstance(v, np.generic) and t.__module__ == "numpy":
            if v.dtype.kind not in _KINDS:
                _refuse(where, v)
            return array_node("scalar", np.asarray(v))
        if id(v) in active:
            raise TypeError(f"the results cache cannot store {where}: it contains itself")
        active.add(id(v))
        try:
            if t is list:
                return [enc(x, f"{where}[{i}]", depth + 1) for i, x in enumerate(v)]
            if t is tuple:
                return {"t": "tuple", "v": [enc(x, f"{where}[{i}]", depth + 1) for i, x in enumerate(v)]}
            if t in (set, frozenset):         # in a fixed order: the same set gives the same bytes
                items = sorted(v, key=lambda x: (type(x).__name__, str(x)))
                return {"t": t.__name__, "v": [enc(x, f"{where} item", depth + 1) for x in items]}
            if t is dict:
                return {"t": "dict", "v": [[enc(k, f"{where} key {k!r:.40}", depth + 1),
                                            enc(x, f"{where}[{k!r:.40}]", depth + 1)] for k, x in v.items()]}
            if dataclasses.is_dataclass(t) and _storable_class(t):
                names = [f.name for f in dataclasses.fields(t)]
                extra = sorted(set(getattr(v, "__dict__", {})) - set(names))
                if extra:
                    _refuse(where, v, f" with attributes {extra} besides its fields")
                return {"t": "dataclass", "cls": _class_name(t),
                        "v": [[n, enc(getattr(v, n), f"{where}.{n}", depth + 1)] for n in names]}
            if _is_namedtuple(t) and _storable_class(t):
                return {"t": "namedtuple", "cls": _class_name(t),
                        "v": [[n, enc(x, f"{where}.{n}", depth + 1)] for n, x in zip(t._fields, v)]}
            if _STORABLE.get(_class_name(t)) is t:
                return {"t": "object", "cls": _class_name(t),
                        "v": [[n, enc(x, f"{where}.{n}", depth + 1)] for n, x in vars(v).items()]}
            if t.__module__.startswith("sympy."):
                node = _sympy_node(v, lambda part, suffix: enc(part, where + suffix, depth + 1))
                if node is not None:
                    return node
        finally:
            active.discard(id(v))
        _refuse(where, v)

    tree = json.dumps({"format": FORMAT, "key": key, "value": enc(value, "the result", 0)},
                      separators=(",", ":"), allow_nan=False).encode("utf-8")
    members = {"tree": np.frombuffer(tree, dtype=np.uint8)}
    members.update((f"a{i}", a) for i, a in enumerate(arrays))
    members["sha256"] = np.frombuffer(_digest(members).encode("ascii"), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, allow_pickle=False, **members)
    return buf.getvalue()


def _digest(members):
    h = hashlib.sha256(FORMAT.encode())
    for name in sorted(members):
        if name == "sha256":
            continue
        a = members[name]
        h.update(f"\0{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def decode(data, key):
    """The value of an entry made by :func:`encode` ``(value, key)``; :class:`CorruptEntry` if it is not one."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            members = {name: z[name] for name in z.files}
        stored = members.get("sha256")
        if stored is None or stored.dtype != np.uint8 or stored.tobytes().decode("ascii") != _digest(members):
            raise CorruptEntry("its checksum does not match its content")
        doc = json.loads(members["tree"].tobytes().decode("utf-8"))
    except CorruptEntry:
        raise
    except Exception as exc:       # any damage: a bad zip, a cut-off member, a broken header, bad UTF-8
        raise CorruptEntry(f"it cannot be read ({type(exc).__name__})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CorruptEntry("it is of another format")
    if doc.get("key") != key:
        raise CorruptEntry("it belongs to another key")
    try:
        return _decode_node(doc.get("value"), members)
    except CorruptEntry:
        raise
    except Exception as exc:
        raise CorruptEntry(f"its content does not decode ({type(exc).__name__})") from None


def _class(spec, kind):
    module, _, qualname = spec.partition(":")
    if not (module == PACKAGE or module.startswith(PACKAGE + ".")) or not qualname:
        raise CorruptEntry(f"it names a class outside {PACKAGE}")
    if any(part.startswith("__") for part in qualname.split(".")):
        raise CorruptEntry("it names a dunder attribute")
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    if kind == "object":
        ok = _STORABLE.get(spec) is obj
    else:
        ok = isinstance(obj, type) and (dataclasses.is_dataclass(obj) if kind == "dataclass" else _is_namedtuple(obj))
    if not ok or _class_name(obj) != spec:
        raise CorruptEntry(f"{spec} is not a {kind} of {PACKAGE}")
    return obj


def _decode_node(node, members):
    if node is None or type(node) in (bool, int, float, str):
        return node
    if type(node) is list:
        return [_decode_node(x, members) for x in node]
    if type(node) is not dict:
        raise CorruptEntry("it holds an unknown node")
    tag = node.get("t")
    if tag == "float":
        value = float(node["v"])
        if math.isfinite(value):
            raise CorruptEntry("a finite float stored as text")
        return value
    if tag == "complex":
        re_, im = (_decode_node(x, members) for x in node["v"])
        return complex(float(re_), float(im))
    if tag in ("array", "scalar"):
        a = members[f"a{int(node['i'])}"]
        if a.dtype.kind not in _KINDS:
            raise CorruptEntry("an array of a dtype that is not plain data")
        return a[()] if tag == "scalar" else a
    if tag == "tuple":
        return tuple(_decode_node(x, members) for x in node["v"])
    if tag in ("set", "frozenset"):
        return (set if tag == "set" else frozenset)(_decode_node(x, members) for x in node["v"])
    if tag == "dict":
        return {_decode_node(k, members): _decode_node(v, members) for k, v in node["v"]}
    if tag.startswith("sympy."):
        return _decode_sympy(tag, node, members)
    if tag == "object":
        cls = _class(node["cls"], tag)
        obj = object.__new__(cls)
        for n, v in node["v"]:
            if type(n) is not str or n.startswith("__"):
                raise CorruptEntry("it holds a bad attribute name")
            obj.__dict__[n] = _decode_node(v, members)
        return obj
    if tag in ("dataclass", "namedtuple"):
        cls = _class(node["cls"], tag)
        names = [n for n, _ in node["v"]]
        expected = [f.name for f in dataclasses.fields(cls)] if tag == "dataclass" else list(cls._fields)
        if names != expected:
            raise CorruptEntry(f"the fields of {node['cls']} changed")
        values = [_decode_node(v, members) for _, v in node["v"]]
        if tag == "namedtuple":
            return tuple.__new__(cls, values)
        obj = object.__new__(cls)
        for n, v in zip(names, values):
            object.__setattr__(obj, n, v)
        return obj
    raise CorruptEntry("it holds an unknown node")


def _decode_sympy(tag, node, members):
    import sympy as sp

    if tag == "sympy.rational":
        p, q = node["v"]
        if type(p) is not int or type(q) is not int or q <= 0:
            raise CorruptEntry("a bad rational")
        return sp.Rational(p, q)
    if tag == "sympy.symbol":
        assumptions = {a: b for a, b in node["v"]}
        if type(node["name"]) is not str or not all(type(a) is str and type(b) is bool for a, b in assumptions.items()):
            raise CorruptEntry("a bad symbol")
        return sp.Symbol(node["name"], **assumptions)
    if tag == "sympy.constant":
        if node["v"] not in SYMPY_CONSTANTS:
            raise CorruptEntry("an unknown SymPy constant")
        return getattr(sp.S, node["v"])
    if tag == "sympy.expr":
        if node["f"] not in SYMPY_FUNCTIONS:
            raise CorruptEntry("an unknown SymPy function")
        return getattr(sp, node["f"])(*[_decode_node(a, members) for a in node["v"]])
    if tag == "sympy.matrix":
        rows, cols = node["shape"]
        if node["cls"] not in _SYMPY_MATRICES or type(rows) is not int or type(cols) is not int:
            raise CorruptEntry("a bad SymPy matrix")
        return getattr(sp, node["cls"])(rows, cols, [_decode_node(e, members) for e in node["v"]])
    raise CorruptEntry("it holds an unknown node")
