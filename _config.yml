# Jupyter Book 1 (Sphinx based) configuration. Build with `make book` (which executes the
# chapters two at a time first, see the Makefile), or serially with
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
  - "book/_ext"   # the local Sphinx extension below, not a page

# Every chapter is executed on every build; a failing cell fails the build.
execute:
  execute_notebooks: force
  allow_errors: false
  raise_on_error: true
  timeout: 900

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

# `make pdf`: the whole book as one PDF (jupyter-book build --builder pdflatex), typeset by
# XeLaTeX (the pages hold Unicode: Greek letters, minus signs, micro signs), fonts GNU FreeFont.
latex:
  latex_engine: xelatex
  latex_documents:
    targetname: book.tex

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""
  thebe: false

sphinx:
  # book/_ext/offline_assets.py: MathJax from the book's own static files (npm
  # package pinned in package.json), no FontAwesome CDN link in animations, and
  # a warning (so, with -W, a failed build) for any asset a page loads from the web.
  # book/_ext/figure_numbers.py: the paper's figures keep the paper's numbers ("Fig. 10"),
  # the book's own figures are numbered by chapter ("Fig. 6.2").
  # book/_ext/rendered_text.py: a warning for any role or directive left unrendered on a page.
  local_extensions:
    offline_assets: book/_ext
    figure_numbers: book/_ext
    rendered_text: book/_ext
    # book/_ext/notebook_downloads.py: each chapter as a downloadable .ipynb (no outputs),
    # with the library's wheel and the pins beside it.
    notebook_downloads: book/_ext
    # book/_ext/animation_stills.py: for the PDF, stills of each animation (LaTeX cannot play one).
    animation_stills: book/_ext
  config:
    numfig: true
    math_numfig: true
    # Markdown displayed from code cells (IPython.display.Markdown: the tables of
    # the chapters and of the report) is MyST, like the pages: tables and $math$
    # render (CommonMark, the default, leaves pipe tables and raw TeX on the page).
    nb_render_markdown_format: myst
    # "De Luca and Oriolo (2002)" / "(Isidori, 1995)", as the paper cites.
    bibtex_reference_style: author_year
    # The search page would fetch() each result page for a snippet, which
    # browsers refuse for a book opened from disk (file://): a JavaScript
    # error per result. Results are listed by title.
    html_show_search_summary: false
    # `make pdf`: the index by makeindex (xindy, Sphinx's default under XeLaTeX, is not needed).
    latex_use_xindy: false
