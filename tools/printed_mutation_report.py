"""Run the case-data mutants of paper.py (`make mutation`) and keep the run: JSON for the book, Markdown to read.

``claims.printed_mutation.all_results("cases")``: every number of the cases of section 5 mutated, the
claims that read it run against each mutant (a budget of CPU seconds of claim evaluation per mutant,
``CASE_BUDGET``, the same at any load: the readers not started within it are listed).  Writes
``benchmarks/printed-mutation-cases.json`` (read by the Verification and Report pages and by
``tests/claims/test_printed_mutation.py``, which holds every survivor to a reviewed reason) and
``benchmarks/printed-mutation-cases-<date>.md``.

    python tools/printed_mutation_report.py [--part cases|forms] [--out-dir benchmarks] [--resume]

``--resume``: only the undecided survivors of the stored run run again (those with readers they have not met:
left by the budget, or readers found since), against those readers only (a claim that kept its verdict against
a mutant keeps it: the evaluation is deterministic), the fewest readers left first; within a mutant, in the order
of CPU time per kill of the same target in the stored run (``cost / (1 + kills)``, the costs as stored); the file
is rewritten after every mutant, so a stopped resumption keeps what it decided.  ``--budget S``: CPU seconds per
mutant (0: none); ``--targets A,B``: only the mutants of these targets; ``--record F``: read and write F instead
of the stored run (two resumptions on disjoint targets run side by side, each on its own copy).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import os
import subprocess
import time
from collections import Counter
from pathlib import Path

from passive_last_joint.claims import printed_mutation as pm
from passive_last_joint.claims import printed_mutation_store as store

ROOT = Path(__file__).resolve().parents[1]


def _commit():
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def markdown(results, head):
    s = pm.summary(results)[head["part"]]
    lines = [f"# The {head['part']} of paper.py under mutation ({head['date']})", "",
             f"Command: `make mutation` (`tools/printed_mutation_report.py --part {head['part']}`), commit "
             f"{head['commit']}, {head['minutes']:.0f} min wall on the shared 2-core machine"
             + (f" ({head['cpu_minutes']:.1f} min CPU, load average {head['load']} at the start)" if 'cpu_minutes' in head else "")
             + (f"; at most {head['budget']:g} s of CPU time of claim evaluation per mutant (`CASE_BUDGET`), "
                "cheapest claims first (by their CPU time on earlier mutants)." if head['budget'] else
                "; no CPU budget: every reader of a mutant runs until one kills it.") + head.get("note", ""), "",
             f"**{s['killed']} of {s['killed'] + s['survived']} non-equivalent mutants killed "
             f"({100 * s['kill_rate']:.1f} %)**; {s['equivalent']} equivalent, {s['survived']} survive.", "",
             "| target | mutants | killed | survived |", "|---|---|---|---|"]
    by = {}
    for r in results:
        by.setdefault(r.mutant.target, Counter())[r.status] += 1
    for t, c in by.items():
        lines.append(f"| `{t}` | {sum(c.values())} | {c['killed']} | {c['survived']} |")
    lines += ["", "## Survivors", "",
              "Each with the claims that ran against it and those left by the budget; the review of each "
              "(a check that kills it, or why it is equivalent) is in `REVIEWED_CASES` of "
              "`tests/claims/test_printed_mutation.py`.", ""]
    for r in results:
        if r.status == "survived":
            lines.append(f"- `{r.mutant.key}` (line {r.mutant.line}): ran {len(r.ran)} claims in {r.seconds:.0f} s CPU, "
                         f"left {len(r.left)}" + (f" ({', '.join(r.left)})" if r.left else ""))
    lines += ["", "## Killed", ""]
    for r in results:
        if r.status == "killed":
            lines.append(f"- `{r.mutant.key}`: `{r.by}` {r.how}")
    spent = {}
    for r in results:
        for claim, seconds in r.costs:
            spent.setdefault(claim, []).append(seconds)
    if spent:
        lines += ["", "## Profile", "", "CPU seconds of each claim against one mutant (the runs that recorded it: the "
                  "disk cache off, the in-process caches that read the mutated name cleared), dearest first:", "",
                  "| claim | mutants | median s | max s | total s |", "|---|---|---|---|---|"]
        for claim, v in sorted(spent.items(), key=lambda kv: -sum(kv[1])):
            v = sorted(v)
            lines.append(f"| `{claim}` | {len(v)} | {v[len(v) // 2]:.1f} | {v[-1]:.1f} | {sum(v):.0f} |")
    return "\n".join(lines) + "\n"


def _left(r):
    """The readers of a stored survivor ``r`` that it has not met (left by the budget, or found since)."""
    return [c.id for c in pm._claims_for(r.mutant, {"value"}) if c.id not in r.ran]


def _resume(path, head, t0, budget=pm.CASE_BUDGET, targets=None):
    """Run the undecided survivors of the stored run ``path`` again (``--resume``), storing after each one."""
    results = list(store.load(path))
    minutes = store.header(path)["minutes"]
    todo = sorted((i for i, r in enumerate(results) if r.status == "survived" and _left(r)
                   and (targets is None or r.mutant.target in targets)), key=lambda i: len(_left(results[i])))
    first = {}
    for r in results:
        if r.status == "killed":
            first.setdefault(r.mutant.target, Counter())[r.by] += 1
    costs = {}
    for r in results:                   # the CPU time of each claim on a mutant, as stored (the last one)
        costs.update(dict(r.costs))
    for n, i in enumerate(todo, 1):
        r = results[i]
        new = pm.run([r.mutant], budget=budget, done={r.mutant.key: r.ran}, costs=costs, first=first)[0]
        results[i] = dataclasses.replace(new, costs=r.costs + new.costs)
        head["minutes"] = minutes + (time.monotonic() - t0) / 60
        store.write(path, results, **head)
        new = results[i]
        print(f"[{n}/{len(todo)}] {r.mutant.key}: {new.status} {new.by} {new.how} (left {len(new.left)})", flush=True)
    return tuple(results)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--part", choices=("cases", "forms"), default="cases")
    p.add_argument("--out-dir", type=Path, default=ROOT / "benchmarks")
    p.add_argument("--resume", action="store_true", help="run the stored run's undecided survivors again")
    p.add_argument("--budget", type=float, default=pm.CASE_BUDGET, help="CPU seconds per mutant (0: no limit)")
    p.add_argument("--targets", help="with --resume: only the mutants of these targets (comma-separated)")
    p.add_argument("--record", type=Path, help="with --resume: the record to resume (default: the stored run)")
    a = p.parse_args(argv)
    t0, cpu0 = time.monotonic(), pm.cpu_seconds()
    load = " ".join(f"{v:.1f}" for v in os.getloadavg())
    today = dt.date.today().isoformat()
    budget = a.budget or None
    head = {"part": a.part, "date": today, "commit": _commit(), "minutes": 0.0, "budget": a.budget}
    path = a.record or a.out_dir / f"printed-mutation-{a.part}.json"
    if a.resume:
        results = _resume(path, head, t0, budget, a.targets and set(a.targets.split(",")))
    else:
        results = pm.all_results(a.part)
        head["minutes"] = (time.monotonic() - t0) / 60
        store.write(path, results, **head)
    head = {**head, "cpu_minutes": (pm.cpu_seconds() - cpu0) / 60, "load": load}
    (a.out_dir / f"printed-mutation-{a.part}-{today}.md").write_text(markdown(results, head), encoding="utf-8")
    s = pm.summary(results)[a.part]
    print(f"{a.part}: {s['killed']} of {s['killed'] + s['survived']} killed, {s['equivalent']} equivalent")


if __name__ == "__main__":
    main()
