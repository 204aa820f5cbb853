"""The set-up on a bare machine: every program the Makefile runs is installed by it or checked up front.

``tools/setup-system.sh`` is the one place that finds (or, as root with apt-get, installs) the
programs from outside the pinned venv; ``make test`` calls it before any test runs and
``.ci/run`` is a wrapper around the same steps.  Here the Makefile's recipes (every target,
variables expanded) are read command by command, and the script is run on simulated machines: no
Chromium and no apt-get, no Chromium but root with apt-get (a stand-in ``apt-get`` that records
its arguments), an explicit ``CHROMIUM`` that points nowhere, no supported Python.  Nothing is
installed or removed for real.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SETUP = ROOT / "tools" / "setup-system.sh"

# The base system every recipe may assume: bash and its builtins, coreutils.
BASE = {"echo", "rm", "mkdir", "cp", "touch", "exit", "command", "id", "test", "[", "true", "false",
        "cd", "printf", ":", "set", "trap", "cat", "mktemp", "wait"}
SHELL_WORDS = {"if", "then", "else", "elif", "fi", "for", "do", "done", "while", "!", "case", "esac"}
# Programs the tests run that the Makefile itself does not name.
USED_BY_TESTS = {"chromium": "tests/book/test_browser.py", "tex": "tests/book/test_pdf.py"}


def _clean_env(**extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE") and k != "MFLAGS"}
    env.pop("CHROMIUM", None)
    env.update(extra)
    return env


def _recipes():
    """Every recipe line of the Makefile with its variables expanded (read, never run: ``make -n``
    would still run each line that holds ``$(MAKE)``)."""
    text = (ROOT / "Makefile").read_text().replace("\\\n", " ")
    text = re.sub(r"^define .*?^endef$", "", text, flags=re.M | re.S)   # run_pytest's body: $(1)
    defs = dict(re.findall(r"^(?:export )?([A-Z_]+)[ \t]*[:?]?=[ \t]*(.*)$", text, re.M))
    defs.update(MAKE="make", CURDIR=str(ROOT))
    lines = []
    for line in re.findall(r"^\t(.*)$", text, re.M):
        # $(call run_pytest,COMMAND,WHERE): the command is the first argument
        line = re.sub(r"\$\(call run_pytest,(.*),[^,]*\)$", r"\1", line)
        for _ in range(5):
            line = re.sub(r"\$\(([A-Z_]+)\)", lambda m: defs.get(m.group(1), m.group(0)), line)
        lines.append(line.lstrip("@").replace("$$", "$"))
    return "\n".join(lines)


def _unquoted(text):
    """Shell text without its quoted strings, but with the command substitutions inside double quotes."""
    text = re.sub(r"'[^']*'", " ", text)
    return re.sub(r'"((?:\\.|[^"\\])*)"', lambda m: " ; ".join(re.findall(r"\$\([^)]*\)|\$\w+", m.group(1))) or " ",
                  text)


def _commands(text):
    """The first word of each simple command in shell text (a heuristic tokenizer, enough here)."""
    words = []
    text = _unquoted(text)
    parts = re.split(r"(\$\(|`|&&|\|\||[;|(){}\n])", text)
    # a segment after a closing ) or } goes on with the arguments of the command before it
    for before, segment in zip([";"] + parts[1::2], parts[::2]):
        if before in (")", "}"):
            continue
        tokens = segment.split()
        while tokens and (tokens[0] in SHELL_WORDS or re.match(r"^[A-Za-z_][A-Za-z0-9_]*=", tokens[0])):
            tokens.pop(0)
        if tokens:
            words.append(tokens[0].strip("'\""))
    return words


def _setup_tools(text):
    """Tools named in ``tools/setup-system.sh ...`` calls, and variables assigned from them."""
    tools, variables = set(), {}
    for m in re.finditer(r'(?:(\w+)="\$\()?tools/setup-system\.sh((?: [a-z]+)+)', text):
        names = m.group(2).split()
        tools.update(names)
        if m.group(1):
            variables[m.group(1)] = names[0]
    return tools, variables


def _console_scripts():
    return {ep.name for ep in metadata.entry_points(group="console_scripts")}


def test_every_program_of_the_makefile_is_installed_by_it_or_checked_up_front():
    text = _recipes()
    checked, variables = _setup_tools(text)
    scripts = _console_scripts()
    venv_bin = ".venv/bin/"
    unexplained = []
    words = _commands(text)
    # the reader sees the programs (it would pass vacuously on an empty list)
    assert {"npm", "$py", ".venv/bin/pytest", ".venv/bin/lint-imports", ".venv/bin/jupyter-book",
            "tools/setup-system.sh"} <= set(words), sorted(set(words))
    for word in words:
        if word in BASE or word == "make":
            continue
        if word.startswith(venv_bin):
            name = word[len(venv_bin):]
            # the venv's python, or a console script of a package the venv rule installs
            if name != "python" and name not in scripts:
                unexplained.append(word)
            continue
        if word.startswith("tools/") or word.startswith("benchmarks/"):
            if not (ROOT / word).is_file():
                unexplained.append(word)
            continue
        if word.startswith("$"):
            name = word.lstrip("$").strip("{}")
            if variables.get(name) not in checked:
                unexplained.append(word)
            continue
        if word not in checked:
            unexplained.append(word)
    assert not unexplained, f"programs neither installed by the Makefile nor checked up front: {unexplained}"
    # the venv rule installs the pins, and the lab rule JupyterLab's: the console scripts above
    assert "$(PIP) install --quiet --no-compile -r requirements.txt" in (ROOT / "Makefile").read_text()
    for tool, user in USED_BY_TESTS.items():
        assert tool in checked, f"{tool} (run by {user}) is not checked by the Makefile"


def test_make_test_checks_every_program_before_anything_else():
    text = (ROOT / "Makefile").read_text()
    recipe = re.search(r"^test:[^\n]*\n((?:\t[^\n]*\n)+)", text, re.M)
    assert recipe, "no recipe for test"
    first = recipe.group(1).splitlines()[0]
    assert re.search(r"\$\(SETUP\) python npm chromium", first), first
    assert re.search(r"^test:\s*$", text, re.M), "`make test` must have no prerequisite run before the check"
    ci = (ROOT / ".ci" / "run").read_text()
    assert "tools/setup-system.sh make npm chromium" in ci and "apt-get" not in ci.replace(
        "apt-get installs", ""), "`.ci/run` must use tools/setup-system.sh, not its own copy"


@pytest.fixture
def bare_bin(tmp_path):
    """A PATH directory like /usr/bin, without Chromium and apt-get (and no other PATH entry)."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    hidden = {"chromium", "chromium-browser", "google-chrome", "apt-get"}
    for d in ("/usr/local/bin", "/usr/bin"):
        for p in sorted(Path(d).iterdir()) if Path(d).is_dir() else []:
            if p.name not in hidden and not (bindir / p.name).exists():
                (bindir / p.name).symlink_to(p)
    return bindir


def _run_setup(args, path, **env):
    return subprocess.run([shutil.which("bash"), str(SETUP), *args], capture_output=True, text=True,
                          env=_clean_env(PATH=path, **env), timeout=60)


def _one_line(r):
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


def test_no_chromium_and_no_apt_stops_with_one_line_naming_the_command(bare_bin):
    r = _run_setup(["chromium"], str(bare_bin))
    assert r.returncode == 1
    assert "apt-get install -y chromium" in _one_line(r)


def test_no_chromium_as_root_with_apt_installs_it_after_one_line(bare_bin, tmp_path):
    record = tmp_path / "apt.log"
    fake_apt = bare_bin / "apt-get"
    fake_apt.write_text(f"""#!/bin/bash
echo "$@" >> {record}
if [ "$1" = install ]; then printf '#!/bin/sh\\n' > {bare_bin}/chromium; chmod +x {bare_bin}/chromium; fi
""")
    fake_apt.chmod(0o755)
    (bare_bin / "id").unlink()
    (bare_bin / "id").write_text("#!/bin/sh\necho 0\n")   # root
    (bare_bin / "id").chmod(0o755)
    r = _run_setup(["chromium"], str(bare_bin))
    assert r.returncode == 0, r.stderr
    assert "installing it with apt-get install -y chromium" in _one_line(r)
    assert record.read_text().splitlines() == ["update -qq", "install -y -qq chromium"]
    assert _run_setup(["chromium"], str(bare_bin)).stderr == ""     # found now, silently


def test_chromium_variable_pointing_nowhere_is_one_line(tmp_path):
    r = _run_setup(["chromium"], os.environ["PATH"], CHROMIUM=str(tmp_path / "nowhere"))
    assert r.returncode == 1
    assert "CHROMIUM=" in _one_line(r)


def test_python_versions(tmp_path):
    bindir = tmp_path / "bin"
    bindir.mkdir()
    for tool in ("bash", "id", "mktemp", "rm"):
        (bindir / tool).symlink_to(shutil.which(tool))
    r = _run_setup(["python"], str(bindir))
    assert r.returncode == 1 and "3.11, 3.12 or 3.13" in _one_line(r)
    # python3 counts only when it is a supported version
    fake = bindir / "python3"
    fake.write_text("#!/bin/bash\nexit 1\n")        # "not a supported version"
    fake.chmod(0o755)
    assert _run_setup(["python"], str(bindir)).returncode == 1
    (bindir / "python3.12").symlink_to(sys.executable)   # this interpreter stands in for 3.12
    r = _run_setup(["python"], str(bindir))
    assert r.returncode == 0 and r.stdout.strip() == str(bindir / "python3.12")


def test_make_test_without_chromium_stops_first_with_one_line(bare_bin, tmp_path):
    """`make test` on a machine without Chromium or apt-get: one line, before any other step."""
    path = os.pathsep.join([str(bare_bin)] + [d for d in os.environ["PATH"].split(os.pathsep)
                                               if not d.startswith(("/usr", "/bin", "/sbin"))])
    r = subprocess.run(["make", "--no-print-directory", "test"], cwd=ROOT, capture_output=True, text=True,
                       env=_clean_env(PATH=path), timeout=120)
    assert r.returncode != 0
    assert r.stdout == "", r.stdout                # nothing ran before the check
    ours = [line for line in r.stderr.splitlines() if not line.startswith("make")]
    assert len(ours) == 1 and "apt-get install -y chromium" in ours[0], r.stderr
