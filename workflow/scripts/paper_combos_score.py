"""Snakemake script of rule paper_combos_score: the score of one physics reading's combinations."""
import sys

import pandas as pd

from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic
from analysis.map_tables import read_table
from analysis.studies.readings import combos as PC

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cs = PC.settings(sm.params.study, sm.params.base)
    rows = pd.concat([read_table(p) for p in sm.input.rows], ignore_index=True)
    profiles = pd.concat([read_table(p) for p in sm.input.profiles], ignore_index=True)
    rows, profiles, names = PC.of_physics(rows, profiles, cs, sm.wildcards.pc_physics)
    scores, statements = PC.score_table(rows, profiles, names)
    write_csv_atomic(sm.output.statements, statements)
    write_csv_atomic(sm.output.scores, scores)
    print(f"{len(names)} combinations of {sm.wildcards.pc_physics} scored from {len(rows)} rows", file=sys.stderr)
