"""The readings of the paper (issue 25): why our beta is ~15 x smaller than the paper's.

* :mod:`.combos` -- the readings in combination (issue 35): plan, runs, score and diagnosis rule;
* :mod:`.plan`   -- every reading (each changed alone from today's default), its runs on the
  reference solver in batches, the per-run rows;
* :mod:`.rules`  -- the paper's statements judged under each reading (fixed before the runs);
* :mod:`.report` -- the generated block of docs/paper/readings.md (``python -m
  analysis.readings_doc``).
"""

#: the modules other studies may import
FACES = ()
