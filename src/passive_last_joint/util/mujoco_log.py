"""MuJoCo's warning texts collected in a list, instead of its default ``MUJOCO_LOG.TXT`` in the working folder.

Used wherever the library compiles or steps a MuJoCo model (:mod:`engines`, :mod:`robots.files`).
"""

from __future__ import annotations

import contextlib

__all__ = ["engine_warnings"]


@contextlib.contextmanager
def engine_warnings():
    """Collect MuJoCo's warning texts in a list instead of its default ``MUJOCO_LOG.TXT`` in the working folder.

    The simulations read the warnings from ``data.warning`` (:func:`engines.model.unstable`); the texts are kept
    only so that nothing is written to disk.
    """
    import mujoco

    texts = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(texts.append)
    try:
        yield texts
    finally:
        mujoco.set_mju_user_warning(previous)
