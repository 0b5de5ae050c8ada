"""The second quasi-2D dispersion study (issue 24): cells analysed by the detector fixed before
the runs (:mod:`analysis.quasi2d.detector`), storing heights so a later detector needs no rerun.

* :mod:`.plan`       -- the cells in the order of value, running one, its stored heights
  (``python -m analysis.quasi2d.study2``);
* :mod:`.rules`      -- the verdict rules V1-V10, fixed before the cells ran;
* :mod:`.report`     -- the study's verdicts, table, figures and README block from the committed
  cells (``python -m analysis.quasi2d.verdicts2_report``);
* :mod:`.hysteresis` -- the Gamma ramps: segments, branches, the hysteresis verdict;
* :mod:`.reclassify` -- the committed cells re-read by the detector (``python -m
  analysis.quasi2d.reclassify``).
"""

#: the modules other studies may import
FACES = ("plan", "rules", "sensitivity")
