# Table of contents (Jupyter Book 1). Only these pages are built.
format: jb-book
root: book/intro
chapters:
  - file: book/01_model
  - file: book/02_linearization
  - file: book/03_planning
  - file: book/errata
  - file: book/bibliography
