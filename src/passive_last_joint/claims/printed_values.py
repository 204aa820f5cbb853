"""The value of a printed form of :mod:`paper`, and whether a mutant's value is the same (an equivalent mutant).

:func:`differs` decides exactly (the canonical difference modulo cos^2 + sin^2 = 1,
:func:`derivation.linearization.trig_difference`), after two cheap looks that can only say *differs* or
*same* when that is certain: structurally equal SymPy values are the same, and a difference that is
clearly nonzero at one point (30 digits, every symbol a number in (0.3, 1.7)) is a difference.  Only
the values that pass both (the same function written otherwise) reach the exact reduction.
"""

from __future__ import annotations

import random

__all__ = ["printed_value", "differs"]

#: The kinds of :func:`paper.printed_boundary_conditions`.
BOUNDARY_KINDS = ("rest_zero_gravity", "inverted", "hanging", "intermediate_theta0")


def printed_value(name, function):
    """What a printed function gives, as a dict of comparable SymPy values."""
    if name == "printed":
        return function()
    if name == "printed_septic":
        a, v, _ = function()
        return {"a": a, "v": v}
    if name == "printed_regularity":
        import sympy as sp
        return dict(zip(("27", "28", "29"), function(*sp.symbols("y1s y2s y1g y2g ths thg xis xig T", real=True))))
    return {kind: function(kind) for kind in BOUNDARY_KINDS}


def _entries(x):
    return list(x) if getattr(x, "is_Matrix", False) else [x]


def _clearly_nonzero(a, b):
    """True when ``a - b`` is far from 0 at one point (so ``a != b``); False when it cannot tell."""
    import sympy as sp

    try:
        ea, eb = _entries(a), _entries(b)
        if len(ea) != len(eb):
            return True
        rng = random.Random(20)
        for x, y in zip(ea, eb):
            x, y = sp.sympify(x), sp.sympify(y)
            point = {s: sp.Rational(rng.randint(300, 1700), 1000) for s in sorted(x.free_symbols | y.free_symbols,
                                                                                  key=str)}
            vx, vy = (complex(e.evalf(30, subs=point)) for e in (x, y))
            if abs(vx - vy) > 1e-15 * max(1.0, abs(vx), abs(vy)):
                return True
    except Exception:       # not numbers at that point (a pole, a shape): the exact reduction decides
        return False
    return False


def differs(a, b):
    """Whether two printed values (dicts, lists, SymPy expressions or matrices) differ, exactly."""
    from ..derivation.linearization import trig_difference

    if isinstance(a, dict) or isinstance(b, dict):
        if not (isinstance(a, dict) and isinstance(b, dict)) or set(a) != set(b):
            return True
        return any(differs(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) != len(b) or any(differs(x, y) for x, y in zip(a, b))
    if a == b:
        return False
    if _clearly_nonzero(a, b):
        return True
    try:
        d = trig_difference(a, b)
    except Exception:       # shapes differ, or not expressions at all
        return True
    return any(e != 0 for e in d) if hasattr(d, "is_Matrix") and d.is_Matrix else d != 0
