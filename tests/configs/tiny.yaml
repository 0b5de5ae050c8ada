# A tiny campaign for the end-to-end test: a few scenes, short windows, both solvers.
campaign: tiny
description: Tiny end-to-end campaign of the test suite.
base:
  geometry: column1d
  plate_law: sin
  transient: 10
  measure: 20
  samples_per_period: 10
  seed: 1
  solver: reference
  reference: {method: exact, regularization: tc, tc: 1.0e-4}
  lammps: {normal: hooke, kn: 1.0e+5, dt_fraction: 50, nprocs: 1}
grids:
  - name: maps
    use: [maps]
    N: 8
    e: 0.95
    e_wall: e
    omega: [0.9, 1.0, 1.1]
    a: [1.5, 2.25, 3.0]
  - name: atlas
    use: [atlas]
    N: [6, 8]
    e: [0.7, 0.95]
    e_wall: e
    omega: 1.0
    a: 2.25
  - name: crosscheck
    use: [crosscheck]
    solver: [reference, lammps]
    N: 8
    e: 0.95
    e_wall: e
    omega: 1.0
    a: 2.25
trajectories:
  - {label: "(t)", N: 8, omega: 1.0, a: 2.25}
figures:
  trajectories: {periods: 2, samples_per_period: 40}
retry_failed: true
keep_lammps_files: false
resources:
  reference: {mem_mb: 500, runtime: 5}
  lammps: {mem_mb: 1000, runtime: 10}
