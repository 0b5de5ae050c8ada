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
L3D_CFG = config.get("layer3d") or {}
L3D_DIR = f"{RESULTS}/{L3D_CFG.get('name', 'layer3d')}"
L3D_DEFAULTS = L3D_CFG.get("defaults") or {}
L3D_CELLS = {c["id"]: c for c in (L3D_CFG.get("cells") or [])}
if len(L3D_CELLS) != len(L3D_CFG.get("cells") or []):
    raise WorkflowError("layer3d.cells: each id at most once")


def _l3d_nprocs(wildcards):
    return int({**L3D_DEFAULTS, **L3D_CELLS[wildcards.l3d_cell]}.get("nprocs", 1))


wildcard_constraints:
    l3d_cell=r"[A-Za-z0-9][A-Za-z0-9_.-]*",


localrules:
    layer3d,


rule layer3d_cell:
    output:
        summary=f"{L3D_DIR}/cells/{{l3d_cell}}/summary.json",
        surface=f"{L3D_DIR}/cells/{{l3d_cell}}/surface.npz",
        pictures=multiext(f"{L3D_DIR}/cells/{{l3d_cell}}/", "surface.png", "spectrum.png"),
    log:
        f"{L3D_DIR}/logs/{{l3d_cell}}.log",
    benchmark:
        f"{L3D_DIR}/benchmarks/{{l3d_cell}}.tsv"
    params:
        entry=lambda w: L3D_CELLS[w.l3d_cell],
        defaults=L3D_DEFAULTS,
        segment_periods=int(L3D_CFG.get("segment_periods", 10)),
    threads: lambda w: _l3d_nprocs(w)
    resources:
        mem_mb=L3D_CFG.get("mem_mb", 4000),
        runtime=L3D_CFG.get("runtime", 600),
        tasks=lambda w: _l3d_nprocs(w),
        cpus_per_task=1,
        mpi=lambda w: "mpiexec" if _l3d_nprocs(w) > 1 else "",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/layer3d.py"


rule layer3d:
    input:
        [f"{L3D_DIR}/cells/{cid}/summary.json" for cid in L3D_CELLS],
