"""The command line run in this process, through ``main(argv)``: no interpreter start-up per case.

A subprocess of ``python -m passive_last_joint`` spends its second or so importing the package;
here ``main`` runs with stdout and stderr captured and every warning recorded.  An exception that
``main`` does not turn into one line propagates and fails the calling test (as a traceback would
show on a subprocess's stderr); argparse's own errors end in ``SystemExit``, whose code is returned.
"""

from __future__ import annotations

import contextlib
import io
import warnings

from passive_last_joint.__main__ import main


def run_in_process(argv):
    """``(status, stdout, stderr, [warning messages])`` of ``main(argv)``."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        try:
            status = main(argv)
        except SystemExit as exc:          # argparse's own errors (our parser: one line, status 2)
            status = exc.code
    return status, out.getvalue(), err.getvalue(), [str(w.message) for w in caught]
