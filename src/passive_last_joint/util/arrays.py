"""Evaluating generated (lambdified) array functions on long inputs."""

from __future__ import annotations

import numpy as np

#: Points per block: the temporaries of a generated function (a few hundred operations) then
#: stay in the cache and in numpy's small-allocation pool; on 10^5 points this is ~1.5-2x faster
#: than one call on whole arrays, whose every temporary is a fresh, page-faulted mapping.
BLOCK = 16384


def evaluate_blocked(func, arrays, scalars=(), block=BLOCK):
    """``func(*arrays, *scalars)`` evaluated block by block along the first axis.

    Parameters
    ----------
    func : callable
        Returns a list of outputs, each an array of the inputs' shape or a scalar.
    arrays : sequence of ndarray, shape (N,)
    scalars : sequence of float
        Passed unchanged to every call.
    block : int

    Returns
    -------
    ndarray, shape (n_outputs, N)
    """
    n = arrays[0].shape[0]
    out = None
    for start in range(0, max(n, 1), block):
        part = func(*[a[start:start + block] for a in arrays], *scalars)
        if out is None:
            out = np.empty((len(part), n))
        for j, v in enumerate(part):
            out[j, start:start + block] = v       # broadcasts constant outputs
    return out
