"""MPI probe of tests/slurm/smoke/Snakefile, run under `mpirun -np 2`: LAMMPS's Python module
(through analysis.lammps_env) reports its world size; rank 0 writes what it saw as JSON."""
import json
import os
import socket
import sys
from pathlib import Path

from analysis.lammps_env import lammps

out = sys.argv[1]
lmp = lammps()
lmp.file(str(Path(__file__).with_name("in.lj")))
rank, size = lmp.extract_setting("world_rank"), lmp.extract_setting("world_size")
natoms = lmp.get_natoms()
lmp.close()
if rank == 0:
    with open(out, "w") as fh:
        json.dump({"world_size": size, "natoms": natoms, "host": socket.gethostname(),
                   "slurm_job_id": os.environ.get("SLURM_JOB_ID"),
                   "slurm_step_id": os.environ.get("SLURM_STEP_ID")}, fh)
