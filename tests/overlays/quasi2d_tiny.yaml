# A tiny quasi-2D campaign, an overlay merged over config.yaml (not a campaign of its own):
# one MPI cell of 2 ranks, a few periods.
quasi2d:
  name: quasi2d_tiny
  N: 6
  width: 24
  transient: 1
  measure: 3
  samples_per_period: 10
  kn: 1.0e+4
  dt_fraction: 20
  nprocs: 2
  runtime: 20
  mem_mb: 2000
  points:
    - {omega: 1.0, a: 1.5}   # gentle (Gamma = 1.5): the 1D LAMMPS partner at kn = 1e4 stays within max_overlap
