"""Snakemake script of rule accuracy_best: the scene's reference, its best answer and window ladder."""
import sys

from analysis.studies import accuracy as A
from analysis.campaign import redirect_output
from analysis.io import write_json_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake


def log(msg):
    print(msg, file=sys.stderr, flush=True)


with redirect_output(sm.log[0]):
    cfg = A.load_config(sm.config.get("accuracy"))
    docs = {}
    for p in sm.input.ladders:
        d = A.read_json(p)
        docs[d["method"]] = d
    doc = A.run_best_step(cfg, sm.wildcards.acc_scene, docs, log=log)
    write_json_atomic(sm.output[0], doc)
