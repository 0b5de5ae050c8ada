"""The first quasi-2D dispersion study (issue 14): lambda(f), lambda(N), the pattern diagram and
robustness, against the experimental relation and every 2 pi d / beta prediction.

* :mod:`.plan`       -- the points (``Point``), their ids, the 1D predictions, running a point
  and its summary (the stored stroboscope);
* :mod:`.rules`      -- the table of all points with their verdicts (agreement, seed pooling,
  scaling claims, onsets);
* :mod:`.robustness` -- the checks read from each stored stroboscope (second pattern rule,
  saturation) and the robustness verdicts;
* :mod:`.figures`    -- its figures, from the table;
* :mod:`.report`     -- writing them all from the per-point summaries, and the generated blocks;
* :mod:`.compare`    -- the first comparison mini-campaign (``python -m analysis.quasi2d compare``)
  and the 1D partner column of a quasi-2D scene.
"""

#: the modules other studies may import (the second study's points are this study's points; the
#: cost ladder judges its rungs by this study's rules and robustness checks)
FACES = ("plan", "rules", "robustness")
