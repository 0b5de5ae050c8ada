# A small campaign: β maps for N = 10 and 12 on a 6 × 6 grid of (ω, a), the trajectory of one
# point (trajectories are opt-in: only the points listed here), on the reference solver.
# About a minute of CPU.  Run it with
#   .venv/bin/ripples campaign check examples/small_campaign.yaml     # its scenes, checked
#   .venv/bin/ripples campaign run examples/small_campaign.yaml       # figures, comparison.html
# Results: results/small/.  Every key left out takes its default (config/README.md, docs/campaigns.md).
campaign: small
description: β maps for N = 10 and 12 on a 6 × 6 grid, e = e′ = 0.95 (reference solver).
base: {measure: 200}
grids:
  - name: maps
    use: [maps]
    N: [10, 12]
    e_wall: e
    omega: {start: 0.9, stop: 1.15, step: 0.05}
    a: {start: 1.5, stop: 3.0, step: 0.3}
trajectories:
  - {label: "(c)", N: 10, omega: 1.15, a: 2.0}
