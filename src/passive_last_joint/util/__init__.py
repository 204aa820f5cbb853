"""Shared helpers of every layer: input checks, blocked evaluation, the opt-in disk cache.

Nothing here knows about robots or the paper; every other subpackage may use it.

- :mod:`.checks`: validators whose one-line ``ValueError`` names the argument;
- :mod:`.arrays`: evaluating generated functions on long inputs block by block;
- :mod:`.cache`: :func:`disk_cached` studies and :func:`lambdified` generated code on disk, private and verified;
- :mod:`.codec`: the cache's data format (plain data and arrays, no pickle);
- :mod:`.files`: :func:`atomic_write`, a file whole or not at all.
"""

from .arrays import evaluate_blocked
from .cache import ENV, disk_cached, fingerprint_files, lambdified
from .checks import (broadcast_finite, broadcast_scalars, check_K_g0, check_tolerances, close, duration, finite,
                     one_of, trailing_vector, vector)

__all__ = ["ENV", "broadcast_finite", "broadcast_scalars", "check_K_g0", "check_tolerances", "close", "disk_cached",
           "duration", "evaluate_blocked", "finite", "fingerprint_files", "lambdified", "one_of", "trailing_vector",
           "vector"]
