"""What runs one cell of each geometry, and its surface: one package per geometry.

* :mod:`analysis.cells.quasi2d` -- the quasi-2D vertical cell (LAMMPS under MPI);
* :mod:`analysis.cells.layer3d` -- the 3D layer.

The 1D column is :mod:`analysis.lammps_driver` and :mod:`analysis.reference`.  A cell never
imports a study (:mod:`analysis.studies`); ``tests/test_architecture.py`` checks it.
"""
