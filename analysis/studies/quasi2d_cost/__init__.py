"""The quasi-2D cell's accuracy–cost ladder: how cheap a cell can be and still give the first
study's answer.

* :mod:`.profile` -- timer profiles, the floor, short runs;
* :mod:`.plan`    -- the rungs, running one, the accuracy rule (``python -m analysis.quasi2d.cost``);
* :mod:`.report`  -- the ladder table, the Pareto figure and the generated blocks of
  docs/quasi2d/cost.md (``python -m analysis.quasi2d.cost_report``).
"""

#: the modules other studies may import
FACES = ()
