r"""The quasi-2D vertical cell: the direct test of Sano's prediction lambda = 2 pi d / beta.

The ripple wavelength measured on a simulated quasi-2D layer, beside 2 pi d / beta
of the 1D column (reference solver and LAMMPS) and of the quasi-2D layers themselves.
One stage per module:

* :mod:`.cell`     -- the default scene, checks, step timing, the composed LAMMPS input
  and the MPI command line (``lammps_inputs/quasi2d.lmp``);
* :mod:`.layers`   -- the dump's per-layer statistics (:class:`SliceLayerProfile`, the
  quasi-2D beta) and the packing checks;
* :mod:`.runner`   -- running a cell under MPI and its result dict (:func:`run`), with the
  free surface analysed by :mod:`analysis.surface`;
* :mod:`.figures`  -- lambda measured vs predicted, h(x, t), S(q);
* :mod:`.compare`  -- the comparison mini-campaign (``python -m analysis.quasi2d compare``);
* :mod:`.experiment` -- the experimental dispersion relation and onsets;
* :mod:`.dispersion`, :mod:`.collect`, :mod:`.robustness`, :mod:`.dispersion_figures`,
  :mod:`.study_report` -- the dispersion study (issue 14): one point, the table of all points
  with verdicts, the checks read from each stored stroboscope (second pattern rule, saturation)
  and the robustness verdicts, its figures, and writing them from the per-point summaries;
* :mod:`.cli`      -- the command line.

``analysis.run.lammps_backend`` uses :func:`run` and :func:`compose_input` of this package.
"""

from .cell import (BASE, DEFAULT_EFFECTS, DUMP, FRAGMENTS, INPUTS, LAUNCHER_ENV, LAYER_COVERAGE,
                   SETTLED, SUPPORTED_EFFECTS, SURFACE_RANK, Q2DTiming, check_supported, child_env,
                   compose_input, default_scene, lammps_values, lmp_command, paper_lambda, timing)
from .compare import (COLUMNS, _cached, column_scene, compare, comparison_row, comparison_rows,
                      point_id, write_csv)
from .figures import plot_comparison, plot_spacetime, plot_structure_factor
from .layers import (SliceLayerProfile, analyse_dcd, open_dcd, packing_overlaps, read_text_dump,
                     rest_surfaces)
from .runner import (Quasi2DTrajectory, load_surface, quasi2d_result, reanalyse, ripple_measured,
                     run, simulate)

__all__ = [
    "BASE", "DEFAULT_EFFECTS", "DUMP", "FRAGMENTS", "INPUTS", "LAUNCHER_ENV", "LAYER_COVERAGE",
    "SETTLED", "SUPPORTED_EFFECTS", "SURFACE_RANK", "Q2DTiming", "check_supported", "child_env",
    "compose_input", "default_scene", "lammps_values", "lmp_command", "paper_lambda", "timing",
    "COLUMNS", "_cached", "column_scene", "compare", "comparison_row", "comparison_rows",
    "point_id", "write_csv", "plot_comparison", "plot_spacetime", "plot_structure_factor",
    "SliceLayerProfile", "analyse_dcd", "open_dcd", "packing_overlaps", "read_text_dump",
    "rest_surfaces", "Quasi2DTrajectory", "load_surface", "quasi2d_result", "reanalyse",
    "ripple_measured", "run", "simulate",
]
