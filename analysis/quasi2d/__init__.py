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

# Lazy: a name is imported from its module on first use (PEP 562), so that `import
# analysis.quasi2d` (every Snakemake start parses the quasi-2D rules) does not load MDAnalysis,
# LAMMPS helpers or matplotlib.  `from analysis.quasi2d import X` works as before.
_LAZY = {
    **dict.fromkeys(('BASE', 'DEFAULT_EFFECTS', 'DUMP', 'FRAGMENTS', 'INPUTS', 'LAUNCHER_ENV', 'LAYER_COVERAGE', 'SETTLED', 'SUPPORTED_EFFECTS', 'SURFACE_RANK', 'Q2DTiming', 'check_supported', 'child_env', 'compose_input', 'default_scene', 'lammps_values', 'lmp_command', 'paper_lambda', 'timing'), 'cell'),
    **dict.fromkeys(('COLUMNS', '_cached', 'column_scene', 'compare', 'comparison_row', 'comparison_rows', 'point_id', 'write_csv'), 'compare'),
    **dict.fromkeys(('plot_comparison', 'plot_spacetime', 'plot_structure_factor'), 'figures'),
    **dict.fromkeys(('SliceLayerProfile', 'analyse_dcd', 'open_dcd', 'packing_overlaps', 'read_text_dump', 'rest_surfaces'), 'layers'),
    **dict.fromkeys(('Quasi2DTrajectory', 'load_surface', 'quasi2d_result', 'reanalyse', 'ripple_measured', 'run', 'simulate'), 'runner'),
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    mod = importlib.import_module(f".{module}", __name__)
    # bind every lazy name of that module now: importing a submodule sets the package attribute
    # of its own name, and `compare` (the function) must win over `compare` (the module)
    globals().update({n: getattr(mod, n) for n, m in _LAZY.items() if m == module})
    return globals()[name]


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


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
