"""Snakemake script of the trajectory rule: z_i(t) of a short run as CSV (see analysis.campaign)."""
from analysis.campaign import execute_trajectory

sm = snakemake  # noqa: F821 -- injected by Snakemake
execute_trajectory(sm.params.scene, sm.output.csv, log=sm.log[0])
