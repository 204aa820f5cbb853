"""Write the dated report of a mutmut run (`make mutation`): the score and every surviving mutant.

Reads mutmut's own records under ``mutants/`` (the ``.meta`` file beside each mutated source: the
exit code of the killing suite per mutant) and the diff of each survivor (``mutmut show``), and
writes ``benchmarks/mutation-<date>.md``.  Exit codes as mutmut reads them: 1 (a test failed) is
killed, 0 survived, 33 no test reaches the mutant, 34 skipped, 36/24/-24 a timeout (killed),
-11/-9 a crash (killed), None not run yet.

    python tools/mutation_report.py [--minutes M] [--out PATH]
"""

from __future__ import annotations

import argparse
import ast
import difflib
import functools
import datetime as dt
import json
import re
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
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
    diff = [ln for ln in difflib.unified_diff(old[1:], new[1:], lineterm="", n=0)
            if ln.startswith(("-", "+")) and not ln.startswith(("---", "+++"))]
    return "\n".join(ln.rstrip()[:150] for ln in diff[:6])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, help="wall time of the run, for the report")
    p.add_argument("--out", type=Path)
    p.add_argument("--note", default="", help="a line on what the run covered (e.g. stopped at the deadline)")
    a = p.parse_args(argv)
    rec = records()
    if not rec:
        sys.exit("no mutmut records under mutants/: run `make mutation` first")
    kinds = Counter(rec.values())
    killed = kinds["killed"] + kinds["timeout"] + kinds["crash"]
    decided = killed + kinds["survived"]
    module = lambda n: re.split(r"\.x[_ǁ]", n)[0]
    by_module = {}
    for name, kind in rec.items():
        by_module.setdefault(module(name), Counter())[kind] += 1
    today = dt.date.today().isoformat()
    out = a.out or ROOT / "benchmarks" / f"mutation-{today}.md"
    lines = [f"# Mutation score of planning/ and maps/ ({today})", "",
             "Command: `make mutation` (mutmut 3.8.1, `mutmut run --max-children 1`, configuration in "
             "`[tool.mutmut]` of `pyproject.toml`: the unit tests of `tests/planning` and `tests/maps` without the "
             "two searches over all finite doubles).", ""]
    if a.minutes:
        lines += [f"Wall time: {a.minutes:.0f} min on the shared 2-core machine, one worker.", ""]
    if a.note:
        lines += [a.note, ""]
    lines += [f"**Score: {killed} of {decided} mutants that a test reaches and that were run are killed "
              f"({100 * killed / decided:.1f} %).**" if decided else "No mutant was run.", "",
              "| module | killed | survived | timeout | no tests | not run |", "|---|---|---|---|---|---|"]
    for m, c in sorted(by_module.items()):
        lines.append(f"| `{m}` | {c['killed']} | {c['survived']} | {c['timeout']} | {c['no tests']} | {c['not run']} |")
    total = Counter(rec.values())
    lines.append(f"| all | {total['killed']} | {total['survived']} | {total['timeout']} | {total['no tests']} | "
                 f"{total['not run']} |")
    lines += ["", "\"no tests\": no test of the killing suite calls the mutated function (mutmut's own "
              "record of which tests reach which function). Decorated functions (`lru_cache`, "
              "`property`) are not mutated by mutmut 3.", "", "## Surviving mutants", ""]
    for name in sorted(n for n, k in rec.items() if k == "survived"):
        lines += [f"- `{name}`", "", "  ```diff", *("  " + ln for ln in show(name).splitlines()), "  ```", ""]
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"{out}: {killed} / {decided} killed")


if __name__ == "__main__":
    main()
