"""Snakemake script of rule readings_phase_two_part: the two-part grid at Fig. 3(b, c) (issue 35)."""
import sys

import pandas as pd

from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic
from analysis.studies.readings import plan as PR
from analysis.studies.readings import two_part as TP

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    st = PR.settings(sm.params.study, sm.params.base)
    crit = TP.check_criterion(dict(sm.params.atlas))
    rows = [TP.run_column(t, st, crit) for t in TP.tasks()]
    df = pd.DataFrame(rows, columns=list(TP.ROW_KEYS))
    write_csv_atomic(sm.output[0], df)
    print(f"{len(df)} runs, {int(df['two_part'].fillna(False).astype(bool).sum())} two-part", file=sys.stderr)
