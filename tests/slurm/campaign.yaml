# The tiny campaign of the SLURM integration test (tests/test_slurm.py): run once through
# `snakemake --executor slurm --profile workflow/profiles/slurm` on the test cluster and once
# locally; the aggregated campaign.csv of both must agree.  Short windows: seconds per scene.
campaign: slurm_tiny
description: SLURM integration test -- reference scenes and a LAMMPS scene, on a real cluster.
base:
  geometry: column1d
  plate_law: sin
  transient: 5
  measure: 10
  samples_per_period: 10
  seed: 1
  solver: reference
  reference: {method: exact, regularization: tc, tc: 1.0e-4}
  lammps: {normal: hooke, kn: 1.0e+5, dt_fraction: 50, nprocs: 1}
grids:
  - name: maps
    use: [maps]
    N: 6
    e: 0.95
    e_wall: e
    omega: [0.9, 1.1]
    a: 2.0
  - name: crosscheck
    use: [crosscheck]
    solver: [reference, lammps]
    N: 6
    e: 0.95
    e_wall: e
    omega: 1.0
    a: 2.25
trajectories:
  - {label: "(t)", N: 6, omega: 1.0, a: 2.25}
retry_failed: true
keep_lammps_files: false
resources:
  reference: {mem_mb: 500, runtime: 5}
  lammps: {mem_mb: 1000, runtime: 10}
