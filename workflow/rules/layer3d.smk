# The 3D vibrated layer (a box L_x × L_y on a vibrating plate; Bizon et al. 1998).  Not part of
# the default target; run it with
#
#   snakemake --profile workflow/profiles/local --cores 2 layer3d               # config's layer3d.cells
#   snakemake --executor slurm --profile workflow/profiles/slurm layer3d         # on a cluster, K ranks each
#
# One job per cell runs LAMMPS under MPI (resources: tasks, mpi) in restartable segments: a job
# that is stopped (a time limit, a kill) and started again continues from the last restart file
# in the cell's folder and keeps the surfaces already taken.  The physics is in
# analysis/cells/layer3d/; the pattern analysis in analysis/patterns/.
#
# `snakemake bizon3d` runs the 3D study's plan (analysis/studies/bizon3d/plan.py: Bizon et al.'s
# cases, seeds, the friction control and the dispersion, in order of value) the same way, into
# results/bizon3d/cells/<id>/; on a cluster: snakemake --executor slurm --profile
# workflow/profiles/slurm bizon3d (one job per cell, plan.NPROCS ranks each).
from analysis.cells.layer3d import cell as L3D
from analysis.studies.bizon3d import plan as BIZON3D_PLAN

L3D_CFG = config.get("layer3d") or {}
L3D_NAME = L3D_CFG.get("name", "layer3d")
L3D_DIR = f"{RESULTS}/{L3D_NAME}"
L3D_DEFAULTS = L3D_CFG.get("defaults") or {}
# cell sets: the config's cells, and the study's plan (a fixed table of a dozen cells); the plan's
# MPI ranks can be set for this machine (layer3d.study_nprocs: a resource, recorded, not physics)
L3D_STUDY_NPROCS = L3D_CFG.get("study_nprocs")
L3D_SETS = {L3D_NAME: ({c["id"]: c for c in (L3D_CFG.get("cells") or [])}, L3D_DEFAULTS),
            "bizon3d": ({c["id"]: L3D.with_nprocs(c, L3D_STUDY_NPROCS) for c in BIZON3D_PLAN.layer_cells()}, {})}
if len(L3D_SETS[L3D_NAME][0]) != len(L3D_CFG.get("cells") or []):
    raise WorkflowError("layer3d.cells: each id at most once")
if L3D_NAME == "bizon3d":
    raise WorkflowError("layer3d.name: bizon3d is the study's own folder; choose another name")


wildcard_constraints:
    l3d_cell=r"[A-Za-z0-9][A-Za-z0-9_.-]*",
    l3d_set="|".join(re.escape(k) for k in L3D_SETS),


localrules:
    layer3d,
    bizon3d,


rule layer3d_cell:
    output:
        summary=f"{RESULTS}/{{l3d_set}}/cells/{{l3d_cell}}/summary.json",
        surface=f"{RESULTS}/{{l3d_set}}/cells/{{l3d_cell}}/surface.npz",
        pictures=multiext(f"{RESULTS}/{{l3d_set}}/cells/{{l3d_cell}}/", "surface.png", "spectrum.png"),
    log:
        f"{RESULTS}/{{l3d_set}}/logs/{{l3d_cell}}.log",
    benchmark:
        f"{RESULTS}/{{l3d_set}}/benchmarks/{{l3d_cell}}.tsv"
    params:
        entry=lambda w: L3D.set_entry(L3D_SETS, w.l3d_set, w.l3d_cell),
        defaults={},
        segment_periods=int(L3D_CFG.get("segment_periods", 10)),
    threads: lambda w: L3D.entry_nprocs(L3D.set_entry(L3D_SETS, w.l3d_set, w.l3d_cell))
    resources:
        mem_mb=L3D_CFG.get("mem_mb", 4000),
        runtime=L3D_CFG.get("runtime", 600),
        tasks=lambda w: L3D.entry_nprocs(L3D.set_entry(L3D_SETS, w.l3d_set, w.l3d_cell)),
        cpus_per_task=1,
        mpi=lambda w: "mpiexec" if L3D.entry_nprocs(L3D.set_entry(L3D_SETS, w.l3d_set, w.l3d_cell)) > 1 else "",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/layer3d.py"


rule layer3d:
    input:
        [f"{L3D_DIR}/cells/{cid}/summary.json" for cid in L3D_SETS[L3D_NAME][0]],


rule bizon3d:
    input:
        [f"{RESULTS}/bizon3d/cells/{cid}/summary.json" for cid in L3D_SETS["bizon3d"][0]],
