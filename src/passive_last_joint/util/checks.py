"""Input validators shared by every layer: each raises a one-line ``ValueError`` naming the argument."""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["MAX_STEPS", "PARAM_RTOL", "broadcast_finite", "broadcast_scalars", "check_K_g0", "check_tolerances",
           "close", "count", "duration", "finite", "number", "one_of", "positive", "positive_number", "steps_for",
           "trailing_vector", "vector"]


def finite(name, value):
    """``value`` as a float (scalar) or float array, all finite; ValueError naming ``name`` otherwise."""
    if isinstance(value, float) or type(value) is int:  # scalars (np.float64 too), without numpy overhead
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
        return np.float64(value)
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return a


def vector(name, value, n, what="values"):
    """A finite float array of shape (n,); ValueError naming the argument otherwise."""
    if type(value) in (tuple, list) and len(value) == n and all(isinstance(v, float) or type(v) is int
                                                                for v in value):
        # short sequences of numbers (the planner's knots): plain Python checks are cheaper
        if all(map(math.isfinite, value)):
            return np.array(value, dtype=float)
        raise ValueError(f"{name} must be finite, got {value!r}")
    a = np.asarray(value, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} must have {n} {what}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return a


def broadcast_finite(**named):
    """Float arrays, finite, broadcastable against each other; ValueError naming the culprit."""
    out = [finite(name, v) for name, v in named.items()]
    try:
        np.broadcast_shapes(*(a.shape for a in out))
    except ValueError:
        shapes = ", ".join(f"{n} {a.shape}" for n, a in zip(named, out))
        raise ValueError(f"arguments must broadcast against each other, got {shapes}") from None
    return out


def check_K_g0(K, g0):
    """``(K, g0)`` as floats: ``K`` finite and > 0 (the CP distance), ``g0`` finite."""
    K = float(finite("K", K))
    g0 = float(finite("g0", g0))
    if K <= 0:
        raise ValueError(f"K must be > 0 (distance of the centre of percussion), got {K}")
    return K, g0


def trailing_vector(value, name, n=3, allowed=None):
    """A finite float array with trailing axis of length ``n`` (or one of ``allowed``)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {value!r}") from None
    ok = allowed if allowed is not None else (n,)
    if arr.ndim == 0 or arr.shape[-1] not in ok:
        want = " or ".join(f"(..., {k})" for k in ok)
        raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def broadcast_scalars(names, values):
    """Broadcast finite float arrays; the error names the offending argument."""
    arrs = []
    for name, v in zip(names, values):
        try:
            a = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number or an array of numbers, got {v!r}") from None
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite")
        arrs.append(a)
    try:
        return np.broadcast_arrays(*arrs)
    except ValueError:
        shapes = ", ".join(f"{n}: {a.shape}" for n, a in zip(names, arrs))
        raise ValueError(f"arguments do not broadcast together ({shapes})") from None


#: Relative tolerance of :func:`close` (a plan's K and g0 against an arm's).
PARAM_RTOL = 1e-12


def close(a, b):
    """``|a - b| <= PARAM_RTOL max(|a|, |b|)``: the same physical parameter, up to round-off."""
    return abs(a - b) <= PARAM_RTOL * max(abs(a), abs(b))


def _short(value, limit=60):
    """``repr(value)`` cut to ``limit`` characters (an echoed argument stays one short line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def number(name, value, unit=""):
    """``value`` as a float: a real number (not a string, not a boolean); a one-line ValueError otherwise.

    Python's ``float("100")`` and ``float(True)`` succeed; an argument that is a count, a rate or a
    tolerance must not: ``"100"`` is a mistake of the caller, not a number.
    """
    what = f" ({unit})" if unit else ""
    if isinstance(value, (str, bytes, bool, np.bool_)) or value is None:
        raise ValueError(f"{name} must be a number{what}, got {_short(value)}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number{what}, got {_short(value)}") from None


def count(name, value, minimum=1):
    """``value`` as an int >= ``minimum``: a whole, finite number (``1e4`` is fine; ``inf``, ``2.5``, ``True`` are not)."""
    v = number(name, value)
    if not math.isfinite(v) or v != math.floor(v) or v < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {_short(value)}")
    return int(v)


def positive(name, value, unit=""):
    """``value`` as a float, finite and > 0; a one-line ValueError naming ``name`` (and ``unit``) otherwise."""
    what = f" ({unit})" if unit else ""
    v = number(name, value, unit)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be finite and > 0{what}, got {v}")
    return v


def positive_number(name, value, unit=""):
    """:func:`positive` for a number only: an int or a float (numpy's too); a bool, a string, an array or ``None``
    is refused in one line naming ``name``, before any conversion."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        what = f" ({unit})" if unit else ""
        text = repr(value)
        text = text if len(text) <= 40 else text[:40] + "..."
        raise ValueError(f"{name} must be a number{what}, got {type(value).__name__} {text}")
    return positive(name, value, unit)


#: The most steps one run may take: engine steps of MuJoCo, control periods of a sampled loop.  A step or a rate
#: that would need more over the run is refused before anything is allocated (:func:`steps_for`).  At the bound,
#: MuJoCo's open-loop replay of a 3R arm takes about 2 minutes and 1 GB here (measured: 10^5 steps, 12 s, 96 MB).
MAX_STEPS = 10**6


def steps_for(name, value, duration, *, rate=False, unit="s", limit=MAX_STEPS):
    """``(v, n)``: a step (or, with ``rate=True``, a frequency) checked, and the steps it takes over ``duration``.

    ``value`` must be a number (:func:`positive_number`: not a bool or a string), finite and > 0; ``n`` is
    ``ceil(duration / value)`` (``ceil(duration * value)`` for a rate), at least 1, and must not exceed
    ``limit`` (default :data:`MAX_STEPS`).  Otherwise a one-line ValueError naming ``name``.  Nothing is
    allocated: callers check before they build a model or an output array.

    Parameters
    ----------
    name : str
        The argument, e.g. ``"timestep"`` or ``"control_rate"``.
    value : number
        The step (``unit``, default s) or the rate (``unit``, e.g. ``"Hz"``).
    duration : float
        The run's length (s), finite and > 0.
    rate, unit, limit
        As above.

    Returns
    -------
    (float, int)
    """
    v = positive_number(name, value, unit)
    count = duration * v if rate else duration / v       # may overflow to inf: then it is never rounded
    n = max(1, math.ceil(count * (1 - 1e-12))) if count <= 2 * limit else None
    if n is None or n > limit:
        raise ValueError(f"{name} = {v:.6g}{' ' + unit if unit else ''} needs {count:.3g} steps over "
                         f"{duration:g} s; at most {limit} are allowed (util.checks.MAX_STEPS)")
    return v, n


def duration(T):
    """``T`` as a float, finite and > 0; ValueError otherwise."""
    return positive("T", T)


def check_tolerances(rtol, atol):
    """Integrator tolerances finite and > 0, or a one-line ValueError."""
    for name, v in (("rtol", rtol), ("atol", atol)):
        positive(name, v)


def one_of(name, value, options):
    """``value`` if it is one of ``options`` (a name of a case, a family, an objective ...), else a ValueError."""
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(repr(o) for o in options)}, got {value!r}")
    return value
