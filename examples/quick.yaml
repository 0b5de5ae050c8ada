# The quick start, `make quick` (under a minute on 2 cores): a 3 × 3 map of β in the (ω, a)
# plane for a column of N = 10 beads on the reference solver.  Every key left out takes its
# default (workflow/schemas/config.schema.yaml; the scene's: analysis.scene.Scene).
campaign: quick
grids:
  - name: maps
    use: [maps]
    N: 10
    omega: [0.9, 1.0, 1.1]
    a: [2.0, 2.5, 3.0]
