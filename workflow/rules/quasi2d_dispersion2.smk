# The second quasi-2D dispersion study (issue 24): the cells of config section quasi2d_dispersion2
# in the order of value, each analysed by the detector fixed before the runs
# (analysis/quasi2d/detector.py, docs/quasi2d/second_study.md) and storing heights.npz (the 6
# highest beads per slice at 4 phases per period) so that a later detector needs no rerun.  Not
# part of the default target; run point by point with
#
#   STUDY=quasi2d_dispersion2 studies/quasi2d_dispersion/run.sh [CHECKOUT]
#
# One job per (N, omega, Gamma, e, e', kn, dt_fraction) runs the 1D predictions; one job per point
# runs its cell (a failed cell is a summary with its reason).  Code: analysis/studies/dispersion2/plan.py.
import glob

from analysis.studies.dispersion2 import plan as STUDY2

DISP2_CFG = config.get("quasi2d_dispersion2") or {}
DISP2_DIR = f"{RESULTS}/{DISP2_CFG.get('name', 'quasi2d_dispersion2')}"
# planned only for a target of this study (common.smk, study_plan)
disp2_points = study_plan(lambda: {p.id: p for p in STUDY2.plan(DISP2_CFG)} if DISP2_CFG.get("rows") else {})
disp2_pred = study_plan(lambda: {p.prediction_id: p.id for p in reversed(list(disp2_points().values()))})


rule quasi2d_dispersion2_prediction:
    output:
        f"{DISP2_DIR}/predictions/{{dpred}}.json",
    log:
        f"{DISP2_DIR}/logs/prediction_{{dpred}}.log",
    params:
        section=DISP2_CFG,
        point=lambda w: disp2_pred()[w.dpred],
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d_dispersion2.py"


rule quasi2d_dispersion2_point:
    input:
        lambda w: f"{DISP2_DIR}/predictions/{disp2_points()[w.dpoint].prediction_id}.json",
    output:
        f"{DISP2_DIR}/points/{{dpoint}}/summary.json",
    log:
        f"{DISP2_DIR}/logs/point_{{dpoint}}.log",
    benchmark:
        f"{DISP2_DIR}/benchmarks/point_{{dpoint}}.tsv"
    params:
        section=DISP2_CFG,
        point=lambda w: w.dpoint,
        cell=lambda w: f"{DISP2_DIR}/cells/{w.dpoint}",
    threads: 1
    resources:
        mem_mb=DISP2_CFG.get("mem_mb", 4000),
        runtime=DISP2_CFG.get("runtime", 480),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d_dispersion2.py"


# The study's dispersion section from the committed cells of both studies, by the verdict rules
# V1-V10 fixed before this session's cells ran (analysis/studies/dispersion2/rules.py): runs nothing.
#   snakemake --profile workflow/profiles/local quasi2d_dispersion2_report
DISP2_COMMITTED = DISP2_CFG.get("committed", "studies/quasi2d_dispersion2/points")


rule quasi2d_dispersion2_report:
    input:
        summaries=sorted(glob.glob(f"{DISP2_COMMITTED}/*/summary.json")),
        reclassify="studies/quasi2d_dispersion2/reclassify/reclassify.json",
    output:
        md=f"{DISP2_DIR}/report/verdicts.md",
        csv=f"{DISP2_DIR}/report/dispersion.csv",
        figures=[f"{DISP2_DIR}/report/{f}.png" for f in ("lambda_over_H", "lambda_vs_N", "onsets", "spectra",
                                                          "hysteresis")],
    log:
        f"{DISP2_DIR}/logs/report.log",
    params:
        points=DISP2_COMMITTED,
        first="studies/quasi2d_dispersion/points",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d_dispersion2.py"
