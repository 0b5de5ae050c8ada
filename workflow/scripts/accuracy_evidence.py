"""Snakemake script of rule accuracy_evidence: the column-drop experiment for one scene."""
from analysis.studies import accuracy as A
from analysis.campaign import redirect_output
from analysis.io import write_json_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cfg = A.load_config(sm.config.get("accuracy"))
    name = sm.wildcards.acc_scene
    ev = A.drop_evidence(cfg.scenes[name], **sm.params.evidence)
    write_json_atomic(sm.output[0], {"scene": name, "mode": cfg.mode, "evidence": ev})
