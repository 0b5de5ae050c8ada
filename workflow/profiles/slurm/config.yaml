# SLURM profile:  snakemake --executor slurm --profile workflow/profiles/slurm
#
# Needs the SLURM executor plugin (pinned in pyproject.toml's optional group `slurm`):
#     .venv/bin/pip install 'snakemake-executor-plugin-slurm==2.8.0'
# Run Snakemake itself on the login node (not inside a job); it submits one SLURM job per
# batch of scenes (reference scenes: many per job, sized to batching.cluster_target_seconds of
# estimated wall time; LAMMPS: one per job) and runs the cheap bookkeeping rules (aggregation,
# figures, report) locally.
# Keys are Snakemake's long command-line options; a command-line option overrides its key.
#
# ---------------------------------------------------------------- site-specific keys
# Two values depend on your site.  Either export them before running Snakemake,
#     export GRANULAR_SLURM_ACCOUNT=myproject      # sbatch -A: your project / allocation
#     export GRANULAR_SLURM_PARTITION=standard     # sbatch -p: the queue for serial jobs
#     export GRANULAR_SLURM_MPI_PARTITION=parallel # optional: queue for multi-rank LAMMPS jobs
# or write them into the `site` table right below, as the second argument of each
# os.environ.get (a copy of this directory per site is fine).  Left empty, sbatch uses your
# default account and the partition `sinfo` marks as default (*).  What you may use:
#     sacctmgr show assoc user=$USER format=account,partition      sinfo -s  Modules (`module load ...`) are not needed: the jobs run the
# project's .venv (the LAMMPS wheel brings its own MPICH); the venv must be on a file system
# that the compute nodes see (your home or project directory usually is).
#
# The expressions (`?...`) are evaluated by yte when Snakemake reads this profile.
__use_yte__: true
__definitions__:
  - import os
  - |
    site = {
        "account": os.environ.get("GRANULAR_SLURM_ACCOUNT", ""),
        "partition": os.environ.get("GRANULAR_SLURM_PARTITION", ""),
        "mpi_partition": os.environ.get("GRANULAR_SLURM_MPI_PARTITION", ""),
    }

executor: slurm
# Bigger batches on a cluster (batching.cluster_target_seconds, default 240 s): 10^4 reference
# scenes become tens of jobs, not 10^4.  A --config on the command line replaces this line: add
# batching={cluster: true} to it then.
config:
  - "batching={cluster: true}"

# ---------------------------------------------------------------- scheduling
jobs: 200                        # at most this many scene jobs queued or running at once
max-jobs-per-timespan: 20/1s     # submission rate (be kind to slurmctld)
max-status-checks-per-second: 1   # sacct queries (one query covers all jobs)
local-cores: 1                   # the local (bookkeeping) rules on the login node
latency-wait: 60                 # shared file systems may show a finished job's output late
retries: 1                       # resubmit a failed job once (node failure, preemption)
keep-going: true                 # one broken scene does not stop the campaign
rerun-incomplete: true           # outputs of a killed job are recomputed, never trusted
show-failed-logs: true
printshellcmds: false

# ---------------------------------------------------------------- executor plugin settings
slurm-init-seconds-before-status-checks: 40   # the first sacct query after a submission
slurm-status-attempts: 5
slurm-keep-successful-logs: false             # SLURM logs: .snakemake/slurm_logs/rule_<rule>/<wildcards>/<jobid>.log
slurm-delete-logfiles-older-than: 10          # days

# ---------------------------------------------------------------- resources
# Every job: account and partition from `site`, and, for a rule that declares none, a
# runtime (minutes) and memory (MB).  The batch rules declare their own runtime and mem_mb:
# at least config.yaml `resources:` (one place for local runs and SLURM), more when the batch's
# cost estimate (calibrated on earlier batches' benchmark files) asks for it.  To override them for one site only, add them to
# set-resources below, e.g.   reference_batch: {runtime: 120, mem_mb: 2000}
default-resources:
  slurm_account: ?repr(site["account"])
  slurm_partition: ?repr(site["partition"])
  runtime: 30
  mem_mb: 1000

# Per rule (rule names from workflow/rules/*.smk).  A LAMMPS scene is an MPI job: the rule
# asks for tasks = lammps.nprocs (sbatch --ntasks) with cpus_per_task = 1 and declares an `mpi`
# resource, so the plugin runs it in the batch step itself (not inside `srun -n1`), where
# MPICH's own mpirun (hydra, from the venv) starts the ranks -- on the job's first node, hence
# nodes = 1: all ranks of a scene on one node.  (srun --mpi=pmi2 with the PyPI MPICH is not
# reliable under Slurm 22.05: see the README.)
set-resources:
  reference_batch:
    slurm_partition: ?repr(site["partition"])
  trajectory:
    slurm_partition: ?repr(site["partition"])
  lammps_batch:
    slurm_partition: ?repr(site["mpi_partition"] or site["partition"])
    cpus_per_task: 1
    nodes: 1
  quasi2d_cell:
    slurm_partition: ?repr(site["mpi_partition"] or site["partition"])
    cpus_per_task: 1
    nodes: 1
  layer3d_cell:                  # the 3D layer (snakemake layer3d, bizon3d): hours per cell,
    slurm_partition: ?repr(site["mpi_partition"] or site["partition"])
    cpus_per_task: 1             # restartable: a job stopped by its time limit resumes
    nodes: 1
