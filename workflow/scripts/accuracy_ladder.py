"""Snakemake script of rule accuracy_ladder: the measurements of one (scene, method) ladder."""
import sys

from analysis.studies import accuracy as A
from analysis.campaign import redirect_output
from analysis.io import write_json_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake


def log(msg):
    print(msg, file=sys.stderr, flush=True)


with redirect_output(sm.log[0]):
    cfg = A.load_config(sm.config.get("accuracy"))
    doc = A.run_ladder_step(cfg, sm.wildcards.acc_scene, sm.wildcards.acc_method, log=log)
    write_json_atomic(sm.output[0], doc)
