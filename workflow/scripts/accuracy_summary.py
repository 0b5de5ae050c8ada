"""Snakemake script of rule accuracy_summary: summary.md (the README table, one line per scene)."""
import pandas as pd

from analysis.studies import accuracy as A
from analysis.campaign import redirect_output
from analysis.io import write_text_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cfg = A.load_config(sm.config.get("accuracy"))
    df = pd.read_csv(sm.input.csv)
    heads = {}
    for p in sm.input.best:
        d = A.read_json(p)
        heads[d["scene"]] = A.verdict_headline(d["scene"], df, d)
    write_text_atomic(sm.output.summary, A.summary_markdown(cfg, df, heads))
