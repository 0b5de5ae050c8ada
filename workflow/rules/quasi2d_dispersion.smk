# The quasi-2D dispersion study (issue 14): lambda(f), lambda(N), the pattern diagram and
# robustness, against the experimental relation and every 2 pi d/beta prediction.  Not part of the
# default target; run or collect it with
#
#   snakemake --profile workflow/profiles/local --cores 1 quasi2d_dispersion
#
# One job per point (a killed run loses only the cell in progress); a point committed under
# quasi2d_dispersion.committed with the same parameters is copied instead of rerun.  A cell that
# blows up is a summary with status failed and its reason: the other points go on.  One job per
# (N, omega, Gamma) runs the 1D predictions.  The collect rule writes dispersion.csv, table.md and
# the figures.  `quasi2d_dispersion_committed` rebuilds the same from the committed summaries
# alone, without running anything.  Physics and bookkeeping: analysis/studies/dispersion1/plan.py,
# collect.py, dispersion_figures.py.
from analysis.studies.dispersion1 import plan as DISP

DISP_CFG = config.get("quasi2d_dispersion") or {}
DISP_DIR = f"{RESULTS}/{DISP_CFG.get('name', 'quasi2d_dispersion')}"
DISP_COMMITTED = DISP_CFG.get("committed", "studies/quasi2d_dispersion/points")
# planned only for a target of this study (common.smk, study_plan)
disp_points = study_plan(lambda: DISP.points_by_id(DISP_CFG) if DISP_CFG.get("rows") else {})
disp_pred = study_plan(lambda: {p.prediction_id: p.id for p in reversed(list(disp_points().values()))})
DISP_NP = int(DISP_CFG.get("nprocs", 1))


wildcard_constraints:
    dpoint=r"N[0-9]+_w[^/]+_G[^/]+_W[^/]+_s[0-9]+[^/]*",
    dpred=r"N[0-9]+_w[^/]+_G[^/]+_e[^/]+_ew[^/]+_kn[^/]+_dtf[^/]+",


rule quasi2d_dispersion_prediction:
    output:
        f"{DISP_DIR}/predictions/{{dpred}}.json",
    log:
        f"{DISP_DIR}/logs/prediction_{{dpred}}.log",
    params:
        section=DISP_CFG,
        point=lambda w: disp_pred()[w.dpred],
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d_dispersion.py"


rule quasi2d_dispersion_point:
    input:
        lambda w: DISP.point_inputs(disp_points()[w.dpoint], DISP_COMMITTED, DISP_DIR),
    output:
        f"{DISP_DIR}/points/{{dpoint}}/summary.json",
    log:
        f"{DISP_DIR}/logs/point_{{dpoint}}.log",
    benchmark:
        f"{DISP_DIR}/benchmarks/point_{{dpoint}}.tsv"
    params:
        section=DISP_CFG,
        point=lambda w: w.dpoint,
        committed=DISP_COMMITTED,
        cell=lambda w: f"{DISP_DIR}/cells/{w.dpoint}",
    threads: DISP_NP
    resources:
        mem_mb=DISP_CFG.get("mem_mb", 4000),
        runtime=DISP_CFG.get("runtime", 240),
        tasks=DISP_NP,
        cpus_per_task=1,
        mpi="mpiexec" if DISP_NP > 1 else "",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d_dispersion.py"


rule quasi2d_dispersion_collect:
    input:
        summaries=lambda w: [f"{DISP_DIR}/points/{pid}/summary.json" for pid in disp_points()],
    output:
        csv=f"{DISP_DIR}/dispersion.csv",
        table=f"{DISP_DIR}/table.md",
        verdicts=f"{DISP_DIR}/verdicts.md",
        lam_f=report(f"{DISP_DIR}/lambda_over_H_vs_f.png", caption="../report/quasi2d_dispersion.rst",
                     category="8. Quasi-2D cell"),
        lam_N=f"{DISP_DIR}/lambda_vs_N.png",
        diagram=f"{DISP_DIR}/pattern_diagram.png",
        per_point=directory(f"{DISP_DIR}/figures"),
    log:
        f"{DISP_DIR}/logs/collect.log",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d_dispersion.py"


rule quasi2d_dispersion:
    input:
        rules.quasi2d_dispersion_collect.output,


rule quasi2d_dispersion_committed:
    input:
        summaries=sorted(str(p) for p in Path(DISP_COMMITTED).glob("*/summary.json")),
    output:
        csv=f"{RESULTS}/quasi2d_dispersion_committed/dispersion.csv",
        table=f"{RESULTS}/quasi2d_dispersion_committed/table.md",
        verdicts=f"{RESULTS}/quasi2d_dispersion_committed/verdicts.md",
        lam_f=f"{RESULTS}/quasi2d_dispersion_committed/lambda_over_H_vs_f.png",
        lam_N=f"{RESULTS}/quasi2d_dispersion_committed/lambda_vs_N.png",
        diagram=f"{RESULTS}/quasi2d_dispersion_committed/pattern_diagram.png",
        per_point=directory(f"{RESULTS}/quasi2d_dispersion_committed/figures"),
    log:
        f"{RESULTS}/quasi2d_dispersion_committed/logs/collect.log",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d_dispersion.py"
