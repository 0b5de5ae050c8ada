"""Snakemake script of workflow/rules/quasi2d_dispersion.smk: dispatch on the rule name.

All the work is in analysis.quasi2d (dispersion, collect); this maps Snakemake's files onto it.
"""
import json
from pathlib import Path

from analysis.campaign import redirect_output
from analysis.io import write_json_atomic
from analysis.studies.dispersion1 import plan as DISP

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    if sm.rule == "quasi2d_dispersion_prediction":
        p = DISP.points_by_id(dict(sm.params.section))[sm.params.point]
        write_json_atomic(sm.output[0], DISP.predict(p, progress=True))
    elif sm.rule == "quasi2d_dispersion_point":
        p = DISP.points_by_id(dict(sm.params.section))[sm.params.point]
        out = Path(sm.output[0]).parent
        if not DISP.copy_committed(sm.params.committed, p, out):
            pred = json.loads(Path(sm.input[0]).read_text()) if len(sm.input) else None
            s = DISP.run_point(p, out, sm.params.cell, predictions=pred, progress=True)
            print(f"point {p.id}: {s['status']} {s.get('reason') or ''}")
    else:
        from analysis.studies.dispersion1.report import write_all

        write_all([Path(f).parent for f in sm.input.summaries], Path(sm.output.csv).parent,
                  planned=DISP.plan(dict(sm.config.get("quasi2d_dispersion") or {})))
