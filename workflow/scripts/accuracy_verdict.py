"""Snakemake script of rule accuracy_verdict: the verdict of one scene (markdown)."""
import pandas as pd

from analysis.studies import accuracy as A
from analysis.campaign import redirect_output
from analysis.io import write_text_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cfg = A.load_config(sm.config.get("accuracy"))
    df = pd.read_csv(sm.input.csv)
    prof = pd.read_csv(sm.input.profiles)
    name = sm.wildcards.acc_scene
    best = A.read_json(sm.input.best)
    ev = A.read_json(sm.input.evidence)["evidence"]
    text = A.verdict(name, cfg.scenes[name], cfg.descriptions.get(name, name), cfg.dense.get(name, False),
                     df, prof, best, ev, cfg.criteria)
    write_text_atomic(sm.output.md, text)
