"""One package per study, each with the same faces where they fit:

* ``plan``   -- what runs (cells or scenes), with costs;
* ``rules``  -- the verdict rules, committed before the runs;
* ``report`` -- tables, figures from tables, generated blocks;

plus the study's own modules.  The studies: :mod:`.accuracy` (accuracy–cost ladders of the 1D
solvers), :mod:`.readings` (the paper's readings, issue 25), :mod:`.dispersion1` and
:mod:`.dispersion2` (the first and second quasi-2D dispersion studies, issues 14 and 24),
:mod:`.quasi2d_cost` (the quasi-2D cell's accuracy–cost ladder).

A study imports cells (:mod:`analysis.cells`), the pattern detector, :mod:`analysis.stats`,
:mod:`analysis.blocks` and :mod:`analysis.plots`; of another study only the modules that study
lists in its ``FACES`` (its published interface), never the rest, and never a private name.
``tests/test_architecture.py`` checks both rules.
"""
