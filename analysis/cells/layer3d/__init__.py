"""The 3D vibrated layer (issue "A 3D vibrated layer"): cell, contact law, runner.

``cell``     the scene's defaults, checks, timing and the LAMMPS input (lammps_inputs/layer3d.lmp);
``contact``  the speed-dependent restitution that stands in for Bizon et al.'s law, and its e(v);
``runner``   a run in restartable segments, the surface of every sampled frame, the record.
"""

from .cell import compose_input, default_scene  # noqa: F401
