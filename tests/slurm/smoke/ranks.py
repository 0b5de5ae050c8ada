"""MPI probe run by tests/slurm/smoke/Snakefile: LAMMPS (the PyPI wheel, through
analysis.lammps_env) reports its world size; rank 0 writes what it saw as JSON."""
import json
import os
import socket
import sys

from analysis.lammps_env import lammps

out = sys.argv[1]
lmp = lammps()
lmp.commands_string("""
units lj
atom_style atomic
lattice fcc 0.8442
region box block 0 4 0 4 0 4
create_box 1 box
create_atoms 1 box
mass 1 1.0
pair_style lj/cut 2.5
pair_coeff 1 1 1.0 1.0 2.5
velocity all create 1.0 87287
fix 1 all nve
run 20
""")
rank, size = lmp.extract_setting("world_rank"), lmp.extract_setting("world_size")
natoms = lmp.get_natoms()
lmp.close()
if rank == 0:
    with open(out, "w") as fh:
        json.dump({"world_size": size, "natoms": natoms, "host": socket.gethostname(),
                   "slurm_job_id": os.environ.get("SLURM_JOB_ID"),
                   "slurm_step_id": os.environ.get("SLURM_STEP_ID")}, fh)
