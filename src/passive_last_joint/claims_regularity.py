"""Claims of section 5.1 on regularity, conditions (27)-(29) (chapter 3).

Each entry is a :class:`claims.Claim`; the measurement is a library function.
"""

from .claims import Claim, REPRODUCED, PARTLY, NOT_REPRODUCED, within  # noqa: F401

CLAIMS = ()
