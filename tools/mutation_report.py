"""Write the dated report of a mutmut run (`make mutation`): the score, every surviving mutant, the equivalent ones.

Reads mutmut's own records under ``mutants/`` (the ``.meta`` file beside each mutated source: the
exit code of the killing suite per mutant) and the diff of each survivor (``mutmut show``), and
writes ``benchmarks/mutation-<date>.md`` and ``benchmarks/mutation-score.md`` (the table that
book/verification.md includes, so the page's score is the run's, never typed).  Exit codes as
mutmut reads them: 1 (a test failed) is killed, 0 survived, 33 no test reaches the mutant, 34
skipped, 36/24/-24 a timeout (killed), -11/-9 a crash (killed), None not run yet.

A survivor named in ``benchmarks/mutation-equivalent.toml`` (``"mutant" = "why it cannot change
what the code computes"``) is equivalent: it counts apart, out of the score.  A name there that a
test kills, or that is no mutant at all, is an error (one not run yet is listed, not counted) (the list must not hide a real survivor, or
outlive the source it was written for).

    python tools/mutation_report.py [--minutes M] [--command CMD] [--load-start L] [--out PATH]
"""

from __future__ import annotations

import argparse
import ast
import difflib
import functools
import datetime as dt
import json
import os
import re
import sys
import tomllib
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EQUIVALENT = ROOT / "benchmarks" / "mutation-equivalent.toml"
SCORE = ROOT / "benchmarks" / "mutation-score.md"
KIND = {1: "killed", 0: "survived", 33: "no tests", 34: "skipped", 36: "timeout", 24: "timeout", -24: "timeout",
        -11: "crash", -9: "crash", 152: "timeout", 5: "no tests", None: "not run"}


def records():
    """Mutant name -> kind, from every ``.meta`` file of ``mutants/``."""
    out = {}
    for meta in sorted((ROOT / "mutants").rglob("*.meta")):
        for name, code in json.loads(meta.read_text())["exit_code_by_key"].items():
            out[name] = KIND.get(code, f"exit {code}")
    return out


@functools.lru_cache(maxsize=None)
def _functions(path):
    """Function name -> source lines, for every function (also methods) of a mutated file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    lines = path.read_text(encoding="utf-8").splitlines()
    return {n.name: lines[n.lineno - 1:n.end_lineno] for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}


def show(name):
    """The changed lines of a mutant against the original function (mutmut keeps both in the mutated file)."""
    module, _, function = re.split(r"(\.)(?=x[_ǁ])", name, maxsplit=1)[0], None, name[len(re.split(r"\.(?=x[_ǁ])", name)[0]) + 1:]
    path = ROOT / "mutants" / "src" / (module.replace(".", "/") + ".py")
    funcs = _functions(path)
    base = function.rsplit("__mutmut_", 1)[0]
    old, new = funcs.get(f"{base}__mutmut_orig", []), funcs.get(function, [])
    new = [ln.replace(function, f"{base}__mutmut_orig") for ln in new[:1]] + new[1:]   # a mutated default shows
    diff = [ln for ln in difflib.unified_diff(old, new, lineterm="", n=0)
            if ln.startswith(("-", "+")) and not ln.startswith(("---", "+++"))]
    return "\n".join(ln.rstrip()[:150] for ln in diff[:6])


def equivalents(path=EQUIVALENT):
    """Mutant name -> the reason it is equivalent (``benchmarks/mutation-equivalent.toml``)."""
    if not path.exists():
        return {}
    return dict(tomllib.loads(path.read_text(encoding="utf-8")).get("equivalent", {}))


def summary(rec, equivalent):
    """Counts per module and overall: killed (with timeouts and crashes), survived, equivalent, no tests, not run."""
    module = lambda n: re.split(r"\.x[_ǁ]", n)[0]
    bad = sorted(n for n in equivalent if rec.get(n, "unknown") not in ("survived", "not run"))
    if bad:
        raise SystemExit("benchmarks/mutation-equivalent.toml names mutants that a test kills or that do not exist: "
                         + ", ".join(f"{n} ({rec.get(n, 'unknown')})" for n in bad))
    rows = {}
    for name, kind in rec.items():
        c = rows.setdefault(module(name), Counter())
        if kind in ("killed", "timeout", "crash"):
            c["killed"] += 1
        elif kind == "survived":
            c["equivalent" if name in equivalent else "survived"] += 1
        else:
            c[kind] += 1
    total = sum(rows.values(), Counter())
    return rows, total


def score_text(c):
    n = c["killed"] + c["survived"]
    return f"{100 * c['killed'] / n:.1f} %" if n else "-"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, help="wall time of the run, for the report")
    p.add_argument("--command", default="make mutation", help="the command that ran mutmut, for the report")
    p.add_argument("--load-start", default="", help="load average (1, 5, 15 min) when the run started")
    p.add_argument("--out", type=Path)
    p.add_argument("--score-out", type=Path, default=SCORE)
    p.add_argument("--note", default="", help="a line on what the run covered (e.g. stopped at the deadline)")
    a = p.parse_args(argv)
    rec = records()
    if not rec:
        sys.exit("no mutmut records under mutants/: run `make mutation` first")
    equivalent = equivalents()
    rows, total = summary(rec, equivalent)
    today = dt.date.today().isoformat()
    out = a.out or ROOT / "benchmarks" / f"mutation-{today}.md"
    load_end = " ".join(f"{v:.1f}" for v in os.getloadavg())
    complete = [m for m, c in sorted(rows.items()) if not c["not run"]]
    partial = [m for m, c in sorted(rows.items()) if c["not run"]]
    done = sum((rows[m] for m in complete), Counter())
    table = ["| module | killed | survived | equivalent | no tests | not run | score |",
             "|---|---|---|---|---|---|---|"]
    for m, c in sorted(rows.items()):
        table.append(f"| `{m}` | {c['killed']} | {c['survived']} | {c['equivalent']} | {c['no tests']} | "
                     f"{c['not run']} | {score_text(c)} |")
    table.append(f"| all | {total['killed']} | {total['survived']} | {total['equivalent']} | {total['no tests']} | "
                 f"{total['not run']} | {score_text(total)} |")
    run = (f"{today}, `{a.command}` (mutmut 3.8.1, configuration in `[tool.mutmut]` of `pyproject.toml`)"
           + (f", wall time {a.minutes:.0f} min" if a.minutes else "")
           + (f", load average {a.load_start} at the start, {load_end} at the end (1, 5, 15 min) on 2 cores"
              if a.load_start else f", load average {load_end} at the end (1, 5, 15 min) on 2 cores"))
    headline = (f"**Score: {total['killed']} of {total['killed'] + total['survived']} non-equivalent mutants that a "
                f"test reaches are killed ({score_text(total)})**; {total['equivalent']} equivalent mutants "
                f"(listed with their reasons) count apart, {total['no tests']} are reached by no test of the "
                f"killing suite, {total['not run']} were not run.")
    coverage = (f"Complete modules (every mutant decided): {', '.join(f'`{m}`' for m in complete) or 'none'}; "
                f"their score: {done['killed']} of {done['killed'] + done['survived']} ({score_text(done)})."
                + (f" Not complete: {', '.join(f'`{m}`' for m in partial)}." if partial else ""))
    lines = [f"# Mutation score of planning/ and maps/ ({today})", "", f"Run: {run}.", "",
             "Killing suite: the unit tests of `tests/planning` and `tests/maps`, without the two searches over "
             "all finite doubles and without `tests/maps/test_first_use.py` (threads, forks and the cache's first "
             "use: minutes a run, and every function they reach is reached by the value tests).", ""]
    if a.note:
        lines += [a.note, ""]
    lines += [headline, "", coverage, "", *table, "",
              "\"no tests\": no test of the killing suite calls the mutated function (mutmut's own "
              "record of which tests reach which function). Decorated functions (`lru_cache`, "
              "`property`) are not mutated by mutmut 3.", "", "## Surviving mutants", ""]
    for name in sorted(n for n, k in rec.items() if k == "survived" and n not in equivalent):
        lines += [f"- `{name}`", "", "  ```diff", *("  " + ln for ln in show(name).splitlines()), "  ```", ""]
    lines += ["## Equivalent mutants", "", "From `benchmarks/mutation-equivalent.toml`: each survives because it "
              "cannot change what the code computes, for the reason given.", ""]
    for name in sorted(equivalent):
        lines += [f"- `{name}`" + (" (not run in this run)" if rec[name] == "not run" else "") + f": {equivalent[name]}",
                  "", "  ```diff",
                  *("  " + ln for ln in show(name).splitlines()), "  ```", ""]
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    a.score_out.write_text("\n".join([
        "<!-- written by tools/mutation_report.py from the run's records under mutants/; do not edit -->", "",
        f"Run: {run}. The report, with every surviving and every equivalent mutant: "
        f"`benchmarks/{out.name}`.", "", headline, "", coverage, "", *table]) + "\n", encoding="utf-8")
    print(f"{out}: {total['killed']} / {total['killed'] + total['survived']} killed ({score_text(total)}), "
          f"{total['equivalent']} equivalent, {total['not run']} not run")


if __name__ == "__main__":
    main()
