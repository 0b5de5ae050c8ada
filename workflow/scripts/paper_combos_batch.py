"""Snakemake script of rule paper_combos_batch: one batch of the combinations' runs, in one process."""
import sys

from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic
from analysis.studies.readings import combos as PC

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cs = PC.settings(sm.params.study, sm.params.base)
    tasks = list(sm.params.tasks)

    def progress(k, n):
        print(f"batch {sm.wildcards.pc_batch}: {k}/{n} runs", file=sys.stderr, flush=True)

    rows, profiles = PC.run_tasks(tasks, cs, progress=progress)
    write_csv_atomic(sm.output.profiles, profiles)
    write_csv_atomic(sm.output.rows, rows)
    print(f"{len(tasks)} runs, {int((rows['status'] != 'ok').sum())} rows not ok", file=sys.stderr)
