"""Snakemake script of the scene rules: run one scene, write its record (see analysis.campaign)."""
from analysis.campaign import execute_scene

sm = snakemake  # noqa: F821 -- injected by Snakemake
execute_scene(
    sm.params.scene,
    sm.output.result,
    campaign=sm.wildcards.campaign,
    scene_id=sm.params.scene_id,
    log=sm.log[0],
    repo=sm.params.repo,
    keep_workdir=sm.params.keep_lammps_files,
)
