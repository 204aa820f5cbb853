"""Claims of section 5.1.1: the zero-gravity transfer and tracking (chapters 4-5, Figs. 4-8).

Each entry is a :class:`claims.Claim`; the measurement is a library function.
"""

from .claims import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, within  # noqa: F401

CLAIMS = ()
