"""MPI probe of tests/slurm/smoke/Snakefile: the command line analysis.quasi2d runs LAMMPS with
(``lmp_command``: MPICH's mpirun -np K lmp ..., or $ANALYSIS_MPI_LAUNCHER) for a 2-rank scene,
on a small input; writes the number of procs LAMMPS reports as JSON."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

from analysis.quasi2d import child_env, default_scene, lmp_command

out = Path(sys.argv[1])
scene = default_scene(lammps={"nprocs": 2})
log = out.with_suffix(".lammps.log")
cmd = lmp_command(scene, Path(__file__).with_name("in.lj"), log)
proc = subprocess.run(cmd, env=child_env(), capture_output=True, text=True, timeout=120)
sys.stderr.write(proc.stdout + proc.stderr)
if proc.returncode != 0:
    sys.exit(f"{' '.join(cmd)} failed with rc {proc.returncode}")
m = re.search(r"Loop time of \S+ on (\d+) procs", log.read_text())
out.write_text(json.dumps({"procs": int(m.group(1)) if m else None, "command": cmd,
                           "slurm_job_id": os.environ.get("SLURM_JOB_ID")}))
