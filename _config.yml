# Jupyter Book 1 (Sphinx based) configuration. Build with `make book`, i.e.
#   jupyter-book build --all -W -n --keep-going .
# from the repository root. See https://jupyterbook.org/en/stable/customize/config.html
title: "Planar robots with a passive last joint: a reproducible study"
author: "The passive_last_joint authors"
copyright: "2024"
logo: ""

# Only the pages listed in _toc.yml are built; everything else is ignored.
only_build_toc_files: true
exclude_patterns:
  - ".*"          # hidden files/folders at the root (.venv, .pytest_cache, .hypothesis, .git, .ci)
  - "**/.*"       # hidden files/folders anywhere (.ipynb_checkpoints, .pytest_cache/README.md)
  - "_build"
  - ".venv"
  - "node_modules"
  - "README.md"
  - "src"
  - "tests"
  - "benchmarks"

# Every chapter is executed on every build; a failing cell fails the build.
execute:
  execute_notebooks: force
  allow_errors: false
  raise_on_error: true
  timeout: 300

parse:
  myst_enable_extensions:
    - dollarmath
    - amsmath
    - colon_fence
    - deflist

bibtex_bibfiles:
  - book/references.bib

# Everything stays local: no repository, issue, edit or launch buttons.
html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""
  thebe: false

sphinx:
  config:
    numfig: true
    math_numfig: true
    # "De Luca and Oriolo (2002)" / "(Isidori, 1995)", as the paper cites.
    bibtex_reference_style: author_year
