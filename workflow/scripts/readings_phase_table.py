"""Snakemake script of rule readings_phase_table: the phase-resolved tables, figures and the page's block (issue 35)."""
import sys

import pandas as pd

from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic, write_text_atomic
from analysis.map_tables import read_table
from analysis.plots import readings_phase as PL
from analysis.studies.readings import phase_report as DOC
from analysis.studies.readings import phase_resolved as PH
from analysis.studies.readings import plan as PR

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    st = PR.settings(sm.params.study, sm.params.base)
    rows = pd.concat([read_table(p) for p in sm.input.rows], ignore_index=True)
    curves = pd.concat([read_table(p) for p in sm.input.curves], ignore_index=True)
    tp = read_table(sm.input.two_part)
    write_csv_atomic(sm.output.rows, rows)
    write_csv_atomic(sm.output.curves, curves)
    PL.beta_phi(curves, rows, st.fig3, PH.E_VALUES, sm.output.beta_phi)
    PL.max_map(rows, PH.BEST_E, st.fig3, sm.output.max_map)
    write_text_atomic(sm.output.block, DOC.block(rows, curves, tp, st) + "\n")
    print(f"{len(rows)} rows, {len(tp)} two-part runs", file=sys.stderr)
