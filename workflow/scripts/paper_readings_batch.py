"""Snakemake script of rule paper_readings_batch: one batch of the readings study's runs, in one process."""
import sys

from analysis.studies.readings import plan as PR
from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    st = PR.settings(sm.params.study, sm.params.base)
    tasks = list(sm.params.tasks)

    def progress(k, n):
        print(f"batch {sm.wildcards.pr_batch}: {k}/{n} runs", file=sys.stderr, flush=True)

    rows, profiles, curves = PR.run_tasks(tasks, st, progress=progress)
    write_csv_atomic(sm.output.profiles, profiles)
    write_csv_atomic(sm.output.curves, curves)
    write_csv_atomic(sm.output.rows, rows)
    print(f"{len(tasks)} runs, {int((rows['status'] != 'ok').sum())} rows not ok", file=sys.stderr)
