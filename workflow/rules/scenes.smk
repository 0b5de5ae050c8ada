# Scenes run in batches: one job runs one batch of scenes in one process (analysis.campaign:
# batches.py cuts them, execute.run_batch runs them).  Each scene's record is written atomically
# to results/<campaign>/<solver>/<scene>/result.json as soon as it ends (status ok with the full
# result, or failed with the error).  The job's declared output is the batch manifest, written
# last: the records are not declared outputs, because Snakemake deletes a job's outputs before
# rerunning it, and a batch rerun for one damaged record must not delete its valid batch-mates.
# The records are checked (read only) at every parse (common.smk) against the batch's listing
# (checksums.json, written by the batch just before its manifest, and like the records not a
# declared output: it must survive the rerun it decides); a batch with a damaged record gets a new
# attempt token, and its job moves the record aside first.  One rule per solver;
# batching.<solver>.max_scenes: 1 gives one job per scene.


# The note that a batch runs again (a new attempt token: a failure to retry, a damaged record), as
# an input of its job: an empty file that a real run creates (touch), and that `--touch` or a dry
# run never creates (no job runs, so no log: nothing is written under results/).
rule batch_attempt:
    output:
        touch(f"{RESULTS}/{{campaign}}/batches/{{batch}}/attempts/{{token}}"),


rule reference_batch:
    input:
        attempt=batch_attempt_file,
    output:
        manifest=f"{RESULTS}/{{campaign}}/batches/{{batch}}/manifest.json",
    log:
        f"{RESULTS}/{{campaign}}/batches/{{batch}}/batch.log",
    benchmark:
        f"{RESULTS}/{{campaign}}/batches/{{batch}}/benchmark.tsv"
    wildcard_constraints:
        batch=r"reference-[0-9a-f]{12}",
    params:
        scenes=batch_scenes,
        attempt=batch_attempt,
        repo=REPO,
        keep_lammps_files=False,
    threads: 1
    resources:
        mem_mb=batch_resource("mem_mb"),
        runtime=batch_resource("runtime"),
        disk_mb=1000,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/run_batch.py"


rule lammps_batch:
    input:
        attempt=batch_attempt_file,
    output:
        manifest=f"{RESULTS}/{{campaign}}/batches/{{batch}}/manifest.json",
    log:
        f"{RESULTS}/{{campaign}}/batches/{{batch}}/batch.log",
    benchmark:
        f"{RESULTS}/{{campaign}}/batches/{{batch}}/benchmark.tsv"
    wildcard_constraints:
        batch=r"lammps-[0-9a-f]{12}",
    params:
        scenes=batch_scenes,
        attempt=batch_attempt,
        repo=REPO,
        keep_lammps_files=bool(config["keep_lammps_files"]),
    # Locally, one core per MPI rank; on SLURM: --ntasks=tasks, --cpus-per-task=1.
    threads: batch_nprocs
    resources:
        mem_mb=batch_resource("mem_mb"),
        runtime=batch_resource("runtime"),
        disk_mb=5000,
        tasks=batch_nprocs,
        cpus_per_task=1,
        mpi=batch_mpi,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/run_batch.py"


rule trajectory:
    output:
        csv=f"{RESULTS}/{{campaign}}/trajectories/{{traj}}/trajectory.csv",
    log:
        f"{RESULTS}/{{campaign}}/trajectories/{{traj}}/trajectory.log",
    benchmark:
        f"{RESULTS}/{{campaign}}/trajectories/{{traj}}/benchmark.tsv"
    params:
        scene=traj_scene,
        attempt=traj_attempt,
    threads: 1
    resources:
        mem_mb=rule_resource("reference", "mem_mb"),
        runtime=rule_resource("reference", "runtime"),
        disk_mb=1000,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/trajectory.py"
