# Table of contents (Jupyter Book 1). Only these pages are built.
format: jb-book
root: book/intro
chapters:
  - file: book/01_model
  - file: book/02_linearization
  - file: book/03_planning
  - file: book/04_zero_gravity
  - file: book/05_tracking
  - file: book/06_inverted
  - file: book/07_swing_up
  - file: book/08_flatness
  - file: book/09_free_parameters
  - file: book/09b_minimum_time
  - file: book/10_robustness
  - file: book/10b_scorecard
  - file: book/11_other_robots
  - file: book/12_engine
  - file: book/13_conclusions
  - file: book/errata
  - file: book/report
  - file: book/performance
  - file: book/verification
  - file: book/environment
  - file: book/bibliography
