"""Snakemake script of rule readings_phase_batch: one batch of the beta(phi) runs (issue 35), in one process."""
import sys

import pandas as pd

from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic
from analysis.studies.readings import phase_resolved as PH
from analysis.studies.readings import plan as PR

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    st = PR.settings(sm.params.study, sm.params.base)
    i, n = int(sm.wildcards.rp_batch), int(sm.params.batches)
    tasks = PH.tasks(st)[i::n]
    rows, curves = [], []
    for k, task in enumerate(tasks):
        r, c = PH.run_one(task, st)
        rows.append(r)
        curves += c
        if (k + 1) % 100 == 0:
            print(f"batch {i:03d}: {k + 1}/{len(tasks)} runs", file=sys.stderr, flush=True)
    write_csv_atomic(sm.output.curves, pd.DataFrame(curves, columns=list(PH.CURVE_KEYS)))
    write_csv_atomic(sm.output.rows, pd.DataFrame(rows, columns=list(PH.ROW_KEYS)))
    print(f"{len(tasks)} runs, {sum(r['status'] != 'ok' for r in rows)} not ok", file=sys.stderr)
