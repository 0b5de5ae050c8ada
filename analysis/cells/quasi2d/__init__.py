"""The quasi-2D vertical cell: the direct test of Sano's prediction lambda = 2 pi d / beta.

One stage per module:

* :mod:`.cell`       -- the default scene, checks, step timing, the composed LAMMPS input and
  the MPI command line (``lammps_inputs/quasi2d.lmp``);
* :mod:`.layers`     -- the dump's per-layer statistics (``SliceLayerProfile``, the quasi-2D
  beta) and the packing checks;
* :mod:`.runner`     -- running a cell under MPI and its result dict (``run``), with the free
  surface analysed by :mod:`.surface`;
* :mod:`.surface`    -- the free surface h(x, t): slices, spectrum, pattern rules, saturation;
* :mod:`.experiment` -- the experimental dispersion relation and onsets the studies compare with.

Its studies are in :mod:`analysis.studies` (``dispersion1``, ``dispersion2``, ``quasi2d_cost``),
its figures in :mod:`analysis.plots.quasi2d`; ``python -m analysis.quasi2d`` is its command line
and ``from analysis.quasi2d import run`` (lazy) its short names.
"""
