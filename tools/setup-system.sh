#!/usr/bin/env bash
# The programs from outside the pinned environment that the build and the tests run, checked
# up front by `make` and `.ci/run` (the one place that knows them):
#
#   tools/setup-system.sh python     print the path of a supported Python (3.11, 3.12 or 3.13)
#   tools/setup-system.sh npm        npm, which installs MathJax (package-lock.json)
#   tools/setup-system.sh chromium   Chromium, for tests/book/test_browser.py
#   tools/setup-system.sh make       make (for .ci/run, which runs before make)
#   tools/setup-system.sh tex        XeLaTeX, latexmk and the TeX packages and fonts of `make pdf`,
#                                    and poppler's pdftotext, pdfimages, pdffonts (tests/book/test_pdf.py)
#
# Several names may be given. A missing Debian package (make, npm, chromium, TeX) is installed
# with apt-get when the user is root and apt-get is available, after one line saying so;
# otherwise the script stops at once with one line naming the command to run. A missing
# Python cannot be installed this way: one line names the versions looked for.
# `CHROMIUM=/path` names the browser explicitly (as for the browser test); it must run.
set -euo pipefail

# The interpreters looked for, in order; `python3` counts when it is one of these versions.
PYTHONS=(python3.11 python3.12 python3.13)
SUPPORTED="3.11, 3.12 or 3.13"
# The browser's names on PATH (Debian's package is `chromium`).
CHROMIUMS=(chromium chromium-browser google-chrome)
# `make pdf` (jupyter-book's LaTeX builder, XeLaTeX, GNU FreeFont) and its test: the programs
# looked for, and the Debian packages that bring them (about 1.5 GB, a few minutes).
TEX_PROGRAMS=(xelatex latexmk makeindex kpsewhich pdftotext pdfimages pdffonts)
TEX_FILES=(fncychap.sty tgtermes.sty capt-of.sty needspace.sty wrapfig.sty upquote.sty)
TEX_FONT=/usr/share/fonts/opentype/freefont/FreeSerif.otf
TEX_PACKAGES=(texlive-latex-extra texlive-fonts-extra texlive-xetex latexmk texlive-fonts-recommended
              texlive-latex-recommended fonts-freefont-otf poppler-utils)

say() { echo "setup-system: $*" >&2; }

find_python() {
  local name path
  for name in "${PYTHONS[@]}" python3; do
    path="$(command -v "$name" 2>/dev/null)" || continue
    if "$path" -c 'import sys; sys.exit(not ((3, 11) <= sys.version_info[:2] <= (3, 13)))' 2>/dev/null; then
      echo "$path"
      return 0
    fi
  done
  return 1
}

find_chromium() {
  local name
  if [ -n "${CHROMIUM:-}" ]; then
    [ -x "$CHROMIUM" ] && [ ! -d "$CHROMIUM" ] && { echo "$CHROMIUM"; return 0; }
    return 2
  fi
  for name in "${CHROMIUMS[@]}"; do
    command -v "$name" 2>/dev/null && return 0
  done
  return 1
}

find_tex() {
  local name
  for name in "${TEX_PROGRAMS[@]}"; do
    command -v "$name" >/dev/null 2>&1 || return 1
  done
  for name in "${TEX_FILES[@]}"; do
    [ -n "$(kpsewhich "$name" 2>/dev/null)" ] || return 1
  done
  [ -f "$TEX_FONT" ]
}

can_apt() { [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; }

# Install the Debian packages "$@" (root, apt-get), or stop with one line.
provide() {
  local log
  if ! can_apt; then
    say "error: $* not found; install it (Debian: sudo apt-get install -y $*)${CHROMIUM_HINT:-}"
    exit 1
  fi
  say "$* not found: installing it with apt-get install -y $* (a minute or more)"
  log="$(mktemp)"
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"; } >"$log" 2>&1; then
    say "error: apt-get install -y $* failed (log: $log)"
    exit 1
  fi
  rm -f "$log"
}

missing=()
for tool in "$@"; do
  case "$tool" in
    python)
      if ! find_python; then
        say "error: no supported Python found: install Python $SUPPORTED (python3.11, python3.12 or python3.13 on PATH)"
        exit 1
      fi ;;
    make|npm)
      command -v "$tool" >/dev/null 2>&1 || missing+=("$tool") ;;
    chromium)
      rc=0; find_chromium >/dev/null || rc=$?
      if [ "$rc" = 2 ]; then
        say "error: CHROMIUM=$CHROMIUM is not an executable: unset CHROMIUM or point it at Chromium"
        exit 1
      fi
      [ "$rc" = 0 ] || { missing+=(chromium); CHROMIUM_HINT=" or set CHROMIUM=/path/to/chromium"; } ;;
    tex)
      find_tex || missing+=("${TEX_PACKAGES[@]}") ;;
    *)
      say "error: unknown tool '$tool' (python, make, npm, chromium or tex)"
      exit 2 ;;
  esac
done
if [ "${#missing[@]}" -gt 0 ]; then
  provide "${missing[@]}"
fi
