# Quasi-2D vertical cell (issue 8): the direct test of lambda = 2 pi d / beta.  Not part of the
# default target; run it with
#
#   snakemake --profile workflow/profiles/local quasi2d                 # the points in config.yaml
#   snakemake --executor slurm --profile workflow/profiles/slurm quasi2d  # on a cluster, K ranks each
#
# One job per (omega, a) point runs the quasi-2D cell under MPI (resources: tasks, mpi); then one
# local job runs the 1D partners (reference solver and LAMMPS at the same contact law) and writes
# comparison.csv, lambda_measured_vs_predicted.png and the space-time images of h(x, t).
# The physics and the bookkeeping are in analysis/cells/quasi2d/ (analysis/studies/dispersion1/compare.py
# for this campaign).
from analysis import quasi2d as Q2D

Q2D_CFG = config.get("quasi2d") or {}
Q2D_DIR = f"{RESULTS}/{Q2D_CFG.get('name', 'quasi2d')}"
Q2D_POINTS = [(float(p["omega"]), float(p["a"])) for p in Q2D_CFG.get("points", [])]
Q2D_OPTS = {k: v for k, v in Q2D_CFG.items() if k not in ("name", "points", "runtime", "mem_mb")}
Q2D_N = int(Q2D_OPTS.get("N", 10))
Q2D_W = float(Q2D_OPTS.get("width", 160.0))
Q2D_NP = int(Q2D_OPTS.get("nprocs", 1))
Q2D_IDS = {Q2D.point_id(w, a, Q2D_N, Q2D_W): (w, a) for w, a in Q2D_POINTS}


wildcard_constraints:
    q2d_point=r"N~[^/]+_W~[^/]+/omega~[^/]+_a~[^/]+",


localrules:
    quasi2d,


rule quasi2d_cell:
    output:
        f"{Q2D_DIR}/q2d/{{q2d_point}}/result.json",
    log:
        f"{Q2D_DIR}/logs/cell_{{q2d_point}}.log",
    benchmark:
        f"{Q2D_DIR}/benchmarks/cell_{{q2d_point}}.tsv"
    params:
        point=lambda w: Q2D_IDS[w.q2d_point],
        opts=Q2D_OPTS,
    threads: Q2D_NP
    resources:
        mem_mb=Q2D_CFG.get("mem_mb", 4000),
        runtime=Q2D_CFG.get("runtime", 600),
        tasks=Q2D_NP,
        cpus_per_task=1,
        mpi="mpiexec" if Q2D_NP > 1 else "",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d.py"


rule quasi2d_compare:
    input:
        cells=[f"{Q2D_DIR}/q2d/{pid}/result.json" for pid in Q2D_IDS],
    output:
        csv=f"{Q2D_DIR}/comparison.csv",
        reference=[f"{Q2D_DIR}/reference/{pid}.json" for pid in Q2D_IDS],
        lammps1d=[f"{Q2D_DIR}/lammps1d/{pid}.json" for pid in Q2D_IDS],
        figures=directory(f"{Q2D_DIR}/figures"),
        plot=report(
            f"{Q2D_DIR}/lambda_measured_vs_predicted.png",
            caption="../report/quasi2d.rst",
            category="8. Quasi-2D cell",
        ),
    log:
        f"{Q2D_DIR}/logs/compare.log",
    params:
        points=Q2D_POINTS,
        opts=Q2D_OPTS,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/quasi2d.py"


rule quasi2d:
    input:
        rules.quasi2d_compare.output,
