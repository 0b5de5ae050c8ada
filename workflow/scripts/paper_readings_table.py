"""Snakemake script of rule paper_readings_table: the readings study's tables and the page's block."""
import sys

import pandas as pd

from analysis.studies.readings import plan as PR
from analysis.studies.readings import report as DOC
from analysis.studies.readings import rules as RS
from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic, write_text_atomic
from analysis.map_tables import read_table

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    st = PR.settings(sm.params.study, sm.params.base)
    rows = pd.concat([read_table(p) for p in sm.input.rows], ignore_index=True)
    profiles = pd.concat([read_table(p) for p in sm.input.profiles], ignore_index=True)
    curves = pd.concat([read_table(p) for p in sm.input.curves], ignore_index=True)
    scores, statements = RS.score_table(rows, profiles, st.readings)
    write_csv_atomic(sm.output.rows, rows)
    write_csv_atomic(sm.output.profiles, profiles)
    write_csv_atomic(sm.output.curves, curves)
    write_csv_atomic(sm.output.statements, statements)
    write_csv_atomic(sm.output.scores, scores)
    write_text_atomic(sm.output.block, DOC.block(rows, scores, curves, st) + "\n")
    print(f"{len(rows)} rows; closest reading: {RS.closest(scores)}", file=sys.stderr)
