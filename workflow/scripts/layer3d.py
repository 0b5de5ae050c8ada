"""Snakemake script of workflow/rules/layer3d.smk: one 3D layer cell (all the work is in analysis)."""
from pathlib import Path

from analysis.campaign import redirect_output
from analysis.cells.layer3d import cell, runner
from analysis.plots import layer3d as figures

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    scene = cell.scene_from_entry(sm.params.entry, sm.params.defaults)
    wd = Path(sm.output.summary).parent
    runner.run_cell(scene, wd, progress=True, segment_periods=sm.params.segment_periods)
    figures.cell_pictures(wd)
