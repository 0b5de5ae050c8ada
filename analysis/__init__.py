"""Wavelength selection of ripples in a vibrated granular column (after Sano 2014).

Pure, Snakemake-free physics and analysis:

* :mod:`analysis.scene`         the validated, immutable scene every solver reads
* :mod:`analysis.effects`       the physical effects a scene may ask for
* :mod:`analysis.reference`     the event-driven hard-sphere reference solver
* :mod:`analysis.lammps_driver` LAMMPS runs from ``lammps_inputs/`` templates
* :mod:`analysis.lammps_env`    the one place that makes ``import lammps`` work
* :mod:`analysis.stats`, :mod:`analysis.beta`  per-layer statistics, beta, regimes
"""

from .errors import AnalysisError, FitError, SceneError, SimulationError  # noqa: F401
from .scene import Scene  # noqa: F401

__all__ = ["Scene", "AnalysisError", "SceneError", "SimulationError", "FitError"]
