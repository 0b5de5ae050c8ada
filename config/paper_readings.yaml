# config/paper_readings.yaml: the paper_readings study's section (not part of the default campaign).  The
# workflow reads it when the campaign config has no `paper_readings:` of its own (a campaign's own
# section is laid over this one, key by key); see config/README.md.
#
# paper_readings: why our beta is ~15 x smaller than the paper's (issue 25): the paper's statements
# under each reading of it, changed alone from today's default (analysis/readings.py; scored by the
# rules of analysis/readings_score.py, fixed before the runs).  Not part of the default target:
#   snakemake --profile workflow/profiles/local paper_readings
# Results: results/<name>/ (rows.csv, scores.csv, statements.csv, block.md); the section
# "Why our beta differs from the paper's" in docs/paper/readings.md is generated from them by
#   python -m analysis.readings_doc            (--check: exit 1 when the page differs)
paper_readings:
  name: paper_readings       # results folder under results/
  readings: [default, e_0.9, e_0.85, e_0.8, e_0.7, stepped_approaching, stepped_every_pair,
             phase_fixed, phase_impact, phase_max, gaps, top_half, bead_index, log10]
  N: [10, 12, 14]
  omega: {start: 0.8, stop: 1.31, step: 0.06}   # 9 frequencies (the campaign's maps: step 0.03)
  a: {start: 0.99, stop: 5.07, step: 0.34}      # 13 amplitudes (the campaign's: step 0.17)
  transient: 100             # periods discarded
  measure: 150               # periods measured (the paper: "about 100 T")
  samples_per_period: 20
  dt: 1.0e-3                 # the stepped readings' time step (the paper's)
  phase: 0.0                 # plate phase (radians, [0, 2 pi)) of the reading phase_fixed
  fit: {first: 3, last_from_top: 2}   # today's fit range, beads 3 .. N-2
  points:                    # the two named points of the table (beta and lambda of every reading)
    - {name: "Fig. 3(b)", N: 10, omega: 0.925, a: 2.5}
    - {name: "Fig. 3(c)", N: 10, omega: 1.15, a: 2.0}
  batches: 8                 # jobs (one process each, ~300 scenes per process)
  combos:                    # the readings in combination (issue 35, analysis/studies/readings/combos.py):
    #   snakemake --profile workflow/profiles/local paper_combos      (make combos)
    # results: results/<name>/<combos.name>/; the second table of docs/paper/readings.md
    name: combos             # results folder under results/<paper_readings.name>/
    physics:                 # e, e_wall (default e), model: cluster (today's), tc (base.reference.tc), stepped
      - {e: 0.95}
      - {e: 0.9}
      - {e: 0.85}
      - {e: 0.8}
      - {e: 0.95, e_wall: 0.8}
      - {e: 0.95, e_wall: 0.7}
      - {e: 0.85, model: tc}
      - {e: 0.85, model: stepped}
      - {e: 0.8, model: stepped}
    phase: [all, fixed, impact, max]
    z: [height, index]
    fit: [paper, top, lower]   # beads 3..N-2, N/2+1..N, 1..N/2
    omega: {start: 0.8, stop: 1.29, step: 0.12}   # 5 frequencies: every other one of the study's
    a: {start: 0.99, stop: 5.07, step: 0.68}      # 7 amplitudes: every other one of the study's
    batches: 6
