"""Snakemake script of workflow/rules/quasi2d_dispersion2.smk: dispatch on the rule name.

All the work is in analysis.quasi2d.study2 (the cells) and analysis.quasi2d.verdicts2_report (the
study's report); this maps Snakemake's files onto them.
"""
import json
from pathlib import Path

from analysis.campaign import redirect_output
from analysis.io import write_json_atomic
from analysis.studies.dispersion1 import plan as DISP
from analysis.studies.dispersion2 import plan as STUDY2

sm = snakemake  # noqa: F821 -- injected by Snakemake


def run_cell():
    p = {q.id: q for q in STUDY2.plan(dict(sm.params.section))}[sm.params.point]
    if sm.rule == "quasi2d_dispersion2_prediction":
        write_json_atomic(sm.output[0], DISP.predict(p, progress=True))
    else:
        pred = json.loads(Path(sm.input[0]).read_text())
        s = STUDY2.run_point(p, Path(sm.output[0]).parent, sm.params.cell, predictions=pred,
                             progress=True)
        d = s.get("detector") or {}
        print(f"point {p.id}: {s['status']} {s.get('reason') or ''}; detector {d.get('verdict')}")


def report():
    from analysis.studies.dispersion2 import report as REPORT

    pts = REPORT.write_report(Path(sm.output.md).parent, sm.params.points, sm.input.reclassify,
                              sm.params.first)
    print(f"{sum(g['lambda_'] is not None for g in pts)} points with a row")


with redirect_output(sm.log[0]):
    report() if sm.rule == "quasi2d_dispersion2_report" else run_cell()
