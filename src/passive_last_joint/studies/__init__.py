"""Layer 5, the studies of the book: one module per chapter, everything a chapter computes.

What is not reusable library code lives here: the paper's cases run, measured and cached
(``functools.lru_cache``, and :func:`util.disk_cached` for the expensive ones), so that a
chapter and the claims that glue the same numbers pay once per process.

- :mod:`.regularity` (chapter 3), :mod:`.zero_gravity` (chapters 4-5), :mod:`.gravity`
  (chapters 6-7), :mod:`.flatness` (chapter 8), :mod:`.free_parameters` (chapter 9),
  :mod:`.robustness` (chapter 10), :mod:`.other_robots` and :mod:`.payload` (chapter 11), :mod:`.engine` (chapter 12),
  :mod:`.conclusions` (chapter 13), :mod:`.gravity_planning` (chapters 6-7, section 5.2), :mod:`.figure_checks`
  (Figs. 3, 10, 14 and the tracking start, chapters 2, 5-7).
"""
