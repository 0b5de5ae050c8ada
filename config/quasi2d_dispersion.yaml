# config/quasi2d_dispersion.yaml: the quasi2d_dispersion study's section (not part of the default campaign).  The
# workflow reads it when the campaign config has no `quasi2d_dispersion:` of its own (a campaign's own
# section is laid over this one, key by key); see config/README.md.
#
# quasi2d_dispersion: the quasi-2D dispersion study (issue 14): lambda(f), lambda(N), the pattern
# diagram and robustness, against the experimental relation and every 2 pi d/beta prediction.
# Not part of the default target (each point is 5-30 CPU minutes on one rank); run or collect it with
#   snakemake --profile workflow/profiles/local --cores 1 quasi2d_dispersion
# One job per point (results/<name>/points/<id>/summary.json); a point already committed under
# `committed` with the same parameters is copied, not rerun.  Then dispersion.csv, the figures and
# table.md.  The physics below is fixed for the whole study (never tuned toward a wavelength);
# a robustness row changes one knob (kn, dt_fraction, mu) and says so in the point id.
quasi2d_dispersion:
  name: quasi2d_dispersion   # results folder under results/
  committed: studies/quasi2d_dispersion/points   # committed per-point summaries
  physics:
    N: 10                    # layers (H = N d in the experimental relation)
    e: 0.7                   # bead-bead restitution
    e_wall: 0.7              # bead-plate restitution
    mu: 0.5                  # friction (with rotation); 0 = no friction and no rotation
    # kn and dt_fraction: the FIRST study's settings, which its committed cells ran at (kept so
    # that they stay committed, not rerun).  The quasi-2D default since issue 23 is dt_fraction 15
    # (kn 1e4): analysis.quasi2d.cell.DEFAULT_CONTACT, docs/quasi2d/cost.md; a new study leaves
    # these two keys out (or sets them) to run at the default.
    kn: 1.0e+4               # normal stiffness
    dt_fraction: 50          # dt = t_c / dt_fraction
    transient: 50            # periods before the measuring window
    measure: 100             # periods measured
    samples_per_period: 20
  wavelengths: 5             # W >= 5 experimental wavelengths unless a row gives width
  width_step: 10             # widths are rounded up to multiples of 10 d
  nprocs: 1                  # MPI ranks per cell
  runtime: 240               # minutes per cell job (scheduler)
  mem_mb: 4000
  rows:                      # in the order of value; inside a row, all points of seed 1 first
    - {row: f, omega: [0.8, 1.0, 1.2, 1.4], gamma: 3.0, seeds: [1, 2]}                # lambda(f)
    - {row: N, omega: 1.0, gamma: 3.0, N: [5, 10, 15, 20], seeds: [1, 2], min_width: 190}  # lambda(N)
    - {row: pattern, omega: 1.0, gamma: [2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0], seeds: [1]}
    - {row: pattern, omega: 1.2, gamma: [2.0, 3.0, 4.0, 5.0, 6.0], seeds: [1]}
    - {row: robust, omega: 1.0, gamma: 3.0, width: 380, seeds: [1]}                  # 2W
    - {row: robust, omega: 1.0, gamma: 3.0, N: 5, width: 380, seeds: [1]}            # 2W of N = 5 (omega = 1.2 has no ripple)
    - {row: robust, omega: 1.0, gamma: 3.0, kn: 1.0e+5, seeds: [1]}                  # kn x 10
    - {row: robust, omega: 1.0, gamma: 3.0, dt_fraction: 100, seeds: [1]}            # dt / 2
    - {row: robust, omega: 1.0, gamma: 3.0, mu: 0, seeds: [1]}                       # no friction
