# One scene = one job.  Each job writes results/<campaign>/<solver>/<scene>/result.json
# atomically: status ok with the full result, or status failed with the error.


rule reference_scene:
    output:
        result=f"{RESULTS}/{{campaign}}/reference/{{scene}}/result.json",
    log:
        f"{RESULTS}/{{campaign}}/reference/{{scene}}/scene.log",
    benchmark:
        f"{RESULTS}/{{campaign}}/reference/{{scene}}/benchmark.tsv"
    params:
        scene=scene_dict("reference"),
        scene_id=scene_id("reference"),
        attempt=attempt("reference"),
        repo=REPO,
        keep_lammps_files=False,
    threads: 1
    resources:
        mem_mb=rule_resource("reference", "mem_mb", 1000),
        runtime=rule_resource("reference", "runtime", 30),
        disk_mb=1000,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/run_scene.py"


rule lammps_scene:
    output:
        result=f"{RESULTS}/{{campaign}}/lammps/{{scene}}/result.json",
    log:
        f"{RESULTS}/{{campaign}}/lammps/{{scene}}/scene.log",
    benchmark:
        f"{RESULTS}/{{campaign}}/lammps/{{scene}}/benchmark.tsv"
    params:
        scene=scene_dict("lammps"),
        scene_id=scene_id("lammps"),
        attempt=attempt("lammps"),
        repo=REPO,
        keep_lammps_files=bool(config.get("keep_lammps_files", False)),
    # Locally, one core per MPI rank; on SLURM: --ntasks=tasks, --cpus-per-task=1.
    threads: lammps_nprocs
    resources:
        mem_mb=rule_resource("lammps", "mem_mb", 2000),
        runtime=rule_resource("lammps", "runtime", 120),
        disk_mb=5000,
        tasks=lammps_nprocs,
        cpus_per_task=1,
        mpi=lammps_mpi,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/run_scene.py"


rule trajectory:
    output:
        csv=f"{RESULTS}/{{campaign}}/trajectories/{{traj}}/trajectory.csv",
    log:
        f"{RESULTS}/{{campaign}}/trajectories/{{traj}}/trajectory.log",
    benchmark:
        f"{RESULTS}/{{campaign}}/trajectories/{{traj}}/benchmark.tsv"
    params:
        scene=traj_scene,
    threads: 1
    resources:
        mem_mb=rule_resource("reference", "mem_mb", 1000),
        runtime=rule_resource("reference", "runtime", 30),
        disk_mb=1000,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/trajectory.py"
