"""Snakemake script of rule paper_combos_table: the combinations' tables and the page's second block."""
import sys

import pandas as pd

from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic, write_text_atomic
from analysis.map_tables import read_table
from analysis.studies.readings import combos as PC
from analysis.studies.readings import combos_report as DOC

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cs = PC.settings(sm.params.study, sm.params.base)
    rows = pd.concat([read_table(p) for p in sm.input.rows], ignore_index=True)
    profiles = pd.concat([read_table(p) for p in sm.input.profiles], ignore_index=True)
    scores = pd.concat([read_table(p) for p in sm.input.scores], ignore_index=True)  # in the plan's order
    statements = pd.concat([read_table(p) for p in sm.input.statements], ignore_index=True)
    runs = DOC.runs_table(rows)
    write_csv_atomic(sm.output.rows, rows)
    write_csv_atomic(sm.output.profiles, profiles)
    write_csv_atomic(sm.output.statements, statements)
    write_csv_atomic(sm.output.scores, scores)
    write_csv_atomic(sm.output.runs, runs)
    write_text_atomic(sm.output.block, DOC.block(runs, scores, cs) + "\n")
    print(f"{len(rows)} rows; closest combination: {DOC.closest(scores)}", file=sys.stderr)
