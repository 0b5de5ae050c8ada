r"""The quasi-2D vertical cell's command line and its names in one place.

The cell itself lives in :mod:`analysis.cells.quasi2d` (``cell``, ``layers``, ``runner``,
``surface``, ``experiment``), its studies in :mod:`analysis.studies` (``dispersion1``,
``dispersion2``, ``quasi2d_cost``), its figures in :mod:`analysis.plots.quasi2d`.  This package
keeps:

* ``python -m analysis.quasi2d`` (:mod:`.cli`: ``compare``, ``plan``, ``dispersion-report``,
  ``resummarize``);
* :mod:`.detector`, the second study's pattern detector;
* the kept command lines ``python -m analysis.quasi2d.study2``, ``.verdicts2_report``,
  ``.reclassify``, ``.cost`` and ``.cost_report`` (shims that run the moved modules);
* the names below, imported lazily from their modules (``from analysis.quasi2d import run``).

``analysis.run.lammps_backend`` uses :func:`run` and :func:`compose_input` of this package.
"""

# Lazy: a name is imported from its module on first use (PEP 562), so that `import
# analysis.quasi2d` (every Snakemake start parses the quasi-2D rules) does not load MDAnalysis,
# LAMMPS helpers or matplotlib.  `from analysis.quasi2d import X` works as before.
_LAZY = {
    **dict.fromkeys(('BASE', 'DEFAULT_EFFECTS', 'DUMP', 'FRAGMENTS', 'INPUTS', 'LAUNCHER_ENV', 'LAYER_COVERAGE', 'SETTLED', 'SUPPORTED_EFFECTS', 'SURFACE_RANK', 'Q2DTiming', 'check_supported', 'child_env', 'compose_input', 'default_scene', 'lammps_values', 'lmp_command', 'paper_lambda', 'timing'), 'analysis.cells.quasi2d.cell'),
    **dict.fromkeys(('COLUMNS', '_cached', 'column_scene', 'compare', 'comparison_row', 'comparison_rows', 'point_id', 'write_csv'), 'analysis.studies.dispersion1.compare'),
    **dict.fromkeys(('plot_comparison', 'plot_spacetime', 'plot_structure_factor'), 'analysis.plots.quasi2d'),
    **dict.fromkeys(('SliceLayerProfile', 'analyse_dcd', 'open_dcd', 'packing_overlaps', 'read_text_dump', 'rest_surfaces'), 'analysis.cells.quasi2d.layers'),
    **dict.fromkeys(('Quasi2DTrajectory', 'load_surface', 'quasi2d_result', 'reanalyse', 'ripple_measured', 'run', 'simulate'), 'analysis.cells.quasi2d.runner'),
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    mod = importlib.import_module(module)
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
