# config/quasi2d.yaml: the quasi2d study's section (not part of the default campaign).  The
# workflow reads it when the campaign config has no `quasi2d:` of its own (a campaign's own
# section is laid over this one, key by key); see config/README.md.
#
# quasi2d: the quasi-2D vertical cell (issue 8), the direct test of lambda = 2 pi d / beta.
# Not part of the default target (each point is ~5-20 CPU minutes); run it with
#   snakemake --profile workflow/profiles/local quasi2d
# Results: results/<name>/ (comparison.csv, lambda_measured_vs_predicted.png, figures/ with the
# space-time images of h(x, t) and the structure factors; q2d/<point>/ the LAMMPS runs).
# The cell: periodic in x, width W, N layers, thin 3D cell between frictionless walls (gap 1.1 d),
# friction mu = 0.5 with rotation, the same plate law and e, e' as the 1D column (analysis/quasi2d/).
quasi2d:
  name: quasi2d              # results folder under results/
  N: 10                      # layers of beads
  width: 160                 # cell width W (units d): >= 5 predicted wavelengths where measured
  seed: 1                    # seed of the packing's jitter (an integer; recorded in each result)
  transient: 50              # periods
  measure: 100               # periods (stroboscopic surface once per period and per 2 periods)
  samples_per_period: 20
  kn: 1.0e+4                 # normal stiffness of the soft contacts
  dt_fraction: 50            # dt = t_c / dt_fraction
  nprocs: 2                  # MPI ranks per cell (SLURM: --ntasks)
  e: 0.95
  e_wall: 0.95
  runtime: 600               # minutes per cell job (scheduler)
  mem_mb: 4000
  points:                    # (omega, a); the first is below the paper's onset (a omega)_c ~ 1.75 + ...
    - {omega: 0.9, a: 2.0}   # a omega = 1.8: the paper's line gives lambda ~ 0.9 d: a flat surface expected
    - {omega: 0.9, a: 2.8}   # a omega = 2.52, paper lambda ~ 13 d
    - {omega: 1.0, a: 3.0}   # a omega = 3.0,  paper lambda ~ 22 d
    - {omega: 1.1, a: 3.2}   # a omega = 3.52, paper lambda ~ 31 d
