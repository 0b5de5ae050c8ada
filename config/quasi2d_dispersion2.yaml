# config/quasi2d_dispersion2.yaml: the quasi2d_dispersion2 study's section (not part of the default campaign).  The
# workflow reads it when the campaign config has no `quasi2d_dispersion2:` of its own (a campaign's own
# section is laid over this one, key by key); see config/README.md.
#
# quasi2d_dispersion2: the second quasi-2D dispersion study (issue 24): the detector of
# analysis/quasi2d/detector.py, fixed before these cells ran (docs/quasi2d/second_study.md), on
# the half-density surface of heights.npz (6 highest beads per slice, 4 phases per period).  Not
# part of the default target.  Rows in the order of value (docs/quasi2d/second_study.md, "Plan"):
# first the cells that add points with lambda +- error at mode >= 5, then lambda(N) saturation
# and the f/4 onset, then more seeds, then the rest of the pattern diagram.  Run point by point:
#   studies/quasi2d_dispersion2/run.sh /work/main
# (python -m analysis.quasi2d.study2 plan | table | run ID).
quasi2d_dispersion2:
  name: quasi2d_dispersion2
  committed: studies/quasi2d_dispersion2/points
  physics:                   # the first study's physics at the cost issue's new default dt = t_c/15
    N: 10
    e: 0.7
    e_wall: 0.7
    mu: 0.5
    kn: 1.0e+4
    dt_fraction: 15           # the cost issue's new default (issue 23, commit 07fa4b6)
    transient: 50
    measure: 100
    samples_per_period: 20
  wavelengths: 10            # N <= 10: W >= 10 experimental wavelengths; rows with N >= 15 give 5
  width_step: 10
  nprocs: 1
  runtime: 480
  mem_mb: 4000
  rows:
    # 1. new points with lambda +- error at mode >= 5 (seed 1), cheapest first
    - {row: N, omega: 1.0, gamma: 3.0, N: 7, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 15, wavelengths: 5, seeds: [1]}
    - {row: f, omega: 1.4, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 1.2, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.9, gamma: 3.0, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 20, wavelengths: 5, transient: 100, seeds: [1]}
    - {row: f, omega: 1.0, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.8, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.7, gamma: 3.0, seeds: [1]}
    - {row: f, omega: 0.6, gamma: 3.0, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 5, seeds: [1]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 30, wavelengths: 5, transient: 100, seeds: [1]}
    # 2. lambda(N) saturation: 2W at N = 15 and 20 (an undulation follows W, a ripple keeps lambda)
    - {row: robust, omega: 1.0, gamma: 3.0, N: 15, width: 480, seeds: [1]}
    - {row: robust, omega: 1.0, gamma: 3.0, N: 20, width: 560, transient: 100, seeds: [1]}
    # 3. the f/4 onset (experiment: Gamma ~ 5.7-6) with a contact 10x stiffer, one convergence check
    - {row: pattern, omega: 1.0, gamma: [5.5, 6.0, 6.5, 7.0], kn: 1.0e+5, wavelengths: 5, seeds: [1]}
    - {row: robust, omega: 1.0, gamma: 6.0, kn: 3.0e+5, wavelengths: 5, seeds: [1]}
    - {row: pattern, omega: 1.2, gamma: [5.5, 6.0, 6.5, 7.0], kn: 1.0e+5, wavelengths: 5, seeds: [1]}
    # 4. seeds 2 and 3 of lambda(f) and lambda(N)
    - {row: N, omega: 1.0, gamma: 3.0, N: [7], seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 15, wavelengths: 5, seeds: [2, 3]}
    - {row: f, omega: [1.4, 1.2, 0.9, 1.0, 0.8], gamma: 3.0, seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 20, wavelengths: 5, transient: 100, seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 5, seeds: [2, 3]}
    - {row: f, omega: [0.7, 0.6], gamma: 3.0, seeds: [2, 3]}
    - {row: N, omega: 1.0, gamma: 3.0, N: 30, wavelengths: 5, transient: 100, seeds: [2, 3]}
    # 5. the rest of the pattern diagram (5 wavelengths; 2 seeds next to the f/2 onset)
    - {row: pattern, omega: [1.0, 1.2], gamma: [2.0, 3.5, 4.0, 4.5, 5.0], wavelengths: 5, seeds: [1]}
    - {row: pattern, omega: [1.0, 1.2], gamma: [2.5, 3.0], wavelengths: 5, seeds: [1, 2]}
    # 6. one-knob checks where experiment has waves and the first study's cells had none (omega = 1.4)
    #   (a transient of 200 periods at omega = 1.4 is not a row: its point id would be the
    #   base point's, which the plan refuses; the id does not carry the transient yet)
    - {row: robust, omega: 1.4, gamma: 3.0, width: 560, seeds: [1]}
    # 7. one-knob checks at omega = 1.2, Gamma = 3, where the cell shows no wave (N10_w1.2_G3_W320_s1):
    #    the restitution between beads (and with the side walls) e = 0.8 and 0.9 instead of 0.7
    - {row: robust, omega: 1.2, gamma: 3.0, e: 0.8, seeds: [1]}
    - {row: robust, omega: 1.2, gamma: 3.0, e: 0.9, seeds: [1]}
    # 8. the hysteresis of the f/2 onset (experiment: ~2.6 up, ~2.2 down): Gamma 2.0 -> 3.2 -> 2.0 in
    #    steps of 0.1, 24 periods each, in one run (docs/quasi2d/hysteresis.md; 5 wavelengths)
    - {row: hysteresis, omega: 1.0, gamma_ramp: [2.0, 3.2, 0.1], periods_per_step: 24, wavelengths: 5, seeds: [1]}
