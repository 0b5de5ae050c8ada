"""Snakemake script of rule accuracy_table: accuracy.csv and profiles.csv over all scenes."""
import sys

from analysis.studies import accuracy as A
from analysis.campaign import redirect_output
from analysis.io import write_csv_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cfg = A.load_config(sm.config.get("accuracy"))
    ladders, bests = {}, {}
    for p in sm.input.ladders:
        d = A.read_json(p)
        ladders.setdefault(d["scene"], {})[d["method"]] = d
    for p in sm.input.best:
        d = A.read_json(p)
        bests[d["scene"]] = d
    df, prof = A.build_tables(cfg, ladders, bests)
    write_csv_atomic(sm.output.profiles, prof)
    write_csv_atomic(sm.output.csv, df)
    print(f"{len(df)} rows, {int((df['status'] != 'ok').sum())} not ok", file=sys.stderr)
