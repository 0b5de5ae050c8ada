"""Snakemake script of the batch rules: run the scenes of one batch in this process, one record
per scene, the manifest last (see analysis.campaign.execute.run_batch)."""
import gc
from pathlib import Path

from analysis.campaign import redirect_output, run_batch

sm = snakemake  # noqa: F821 -- injected by Snakemake
with redirect_output(sm.log[0]):
    run_batch(
        sm.params.scenes,
        Path(sm.output.manifest).parents[2],  # results/<campaign>/batches/<key>/manifest.json
        sm.output.manifest,
        campaign=sm.wildcards.campaign,
        batch=sm.wildcards.batch,
        retry_failed=bool(sm.config["retry_failed"]),  # not a param: changing it reruns nothing
        repo=sm.params.repo,
        keep_workdir=sm.params.keep_lammps_files,
    )
# Everything is written (the manifest last).  Python's own clean-up of numba's objects at exit
# took ~0.8 s, while Snakemake waits for the process to end: frozen objects are not collected.
gc.freeze()
