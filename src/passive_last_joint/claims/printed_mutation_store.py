"""A run of :mod:`claims.printed_mutation` kept as a dated record: written by ``make mutation``, read by the book.

The printed forms run in ``make test`` (their result is shared through the disk cache); the case data
do not: their readers are the simulations of the whole report, recomputed without the disk cache for
every mutant.  ``make mutation`` runs them (``tools/printed_mutation_report.py``) and keeps every
:class:`~claims.printed_mutation.MutantResult` in a JSON file under ``benchmarks/`` with the date, the
commit and the wall time of the run (:func:`write`); the Verification and Report pages read it back
(:func:`load`) and count it with :func:`claims.printed_mutation.summary`, so the kill rate they show is
computed from the stored run, not typed.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from ..util.files import atomic_write
from .printed_mutation import Mutant, MutantResult

__all__ = ["write", "load", "header"]

#: The format of the file; a file of another format is refused by :func:`load`.
FORMAT = "printed-mutation/1"


def write(path, results, *, part, date, commit, minutes, budget):
    """Write ``results`` (a tuple of ``MutantResult``) and what the run was, as JSON, whole or not at all."""
    records = []
    for r in results:
        d = dataclasses.asdict(r)
        d["ran"], d["left"], d["costs"] = list(r.ran), list(r.left), [list(c) for c in r.costs]
        records.append(d)
    data = {"format": FORMAT, "part": part, "date": date, "commit": commit, "minutes": minutes, "budget": budget,
            "results": records}
    with atomic_write(Path(path)) as fh:
        fh.write((json.dumps(data, indent=1, ensure_ascii=False) + "\n").encode("utf-8"))


def _read(path):
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    if data.get("format") != FORMAT:
        raise ValueError(f"{path}: not a printed-mutation record (format {data.get('format')!r}, "
                         f"expected {FORMAT!r})")
    return data


def load(path):
    """The ``MutantResult`` s of a file written by :func:`write`."""
    out = []
    for d in _read(path)["results"]:
        m = Mutant(**d.pop("mutant"))
        out.append(MutantResult(m, **{**d, "ran": tuple(d["ran"]), "left": tuple(d["left"]),
                                      "costs": tuple(tuple(c) for c in d.get("costs", ()))}))
    return tuple(out)


def header(path):
    """What the run of a file was: ``part``, ``date``, ``commit``, ``minutes``, ``budget``."""
    data = _read(path)
    return {k: data[k] for k in ("part", "date", "commit", "minutes", "budget")}
