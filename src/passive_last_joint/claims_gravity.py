"""Claims of section 5.2.1: inverted transfers and swing-up (chapters 6-7, Figs. 9-15).

Each entry is a :class:`claims.Claim`; the measurement is a library function.
"""

from .claims import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, within  # noqa: F401

CLAIMS = ()
