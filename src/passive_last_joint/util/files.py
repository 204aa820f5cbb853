"""Writing a file whole or not at all: a temporary file in the target's folder, then ``os.replace``.

A reader of the target sees either its old content or the complete new one, never a cut-off
file; a write that fails or is interrupted (an ``OSError``, a full disk, Ctrl-C) removes its
temporary file and leaves the target as it was.  The cache entries (:mod:`.cache`) and the CSV
export (:meth:`planning.Plan.to_csv`) are written this way.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from pathlib import Path

__all__ = ["TMP_SUFFIX", "atomic_write"]

#: Suffix of the temporary files (hidden: ``.<name>.<random>.tmp`` beside the target).
TMP_SUFFIX = ".tmp"


@contextlib.contextmanager
def atomic_write(path, *, mode=0o666, durable=True):
    """Context manager: a binary file object whose content replaces ``path`` when the block ends normally.

    Parameters
    ----------
    path : str or path-like
        The target.  One that exists and is not a regular file (``/dev/stdout``, a FIFO) is written
        in place, as ``open(path, "wb")`` would.  A symbolic link is followed: its target is replaced.
    mode : int
        Permissions of a new file, before the umask (``0o666``: those of ``open``; ``0o600``: private).
    durable : bool
        ``fsync`` the data before the rename, so that a crash cannot leave an empty target.

    The temporary file has a unique name (several threads or processes may write the same target at
    once: the last rename wins, each rename is of a complete file) and is removed on any exception,
    ``KeyboardInterrupt`` included.
    """
    path = Path(path)
    if path.exists() and not path.is_file():
        with open(path, "wb") as fh:
            yield fh
        return
    target = Path(os.path.realpath(path))
    tmp = target.with_name(f".{target.name}.{uuid.uuid4().hex[:16]}{TMP_SUFFIX}")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
    fd = os.open(tmp, flags, mode)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
