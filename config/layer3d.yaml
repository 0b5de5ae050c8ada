# layer3d: the 3D vibrated layer (a box L_x × L_y with a vibrating plate; Bizon et al. 1998).
# Not part of the default target (a 60 000-bead cell is about a CPU minute per period); run with
#   snakemake --profile workflow/profiles/local --cores 2 layer3d
# Results: results/<name>/cells/<id>/ (summary.json, surface.npz, surface.png, spectrum.png).
# Every cell starts from the benchmark's layer (analysis/cells/layer3d/cell.py default_scene:
# 100 d × 100 d, 6 beads per d², 1 % polydispersity, e(v) with e = 0.7 at √(g d), μ = 0.5),
# then `defaults`, then its own keys (analysis.cells.layer3d.cell.scene_from_entry).  The cell
# below is a short look at case a (16 periods: not settled, not a benchmark cell) (those are the study's plan:
# analysis/studies/bizon3d/plan.py, `snakemake bizon3d`).
layer3d:
  name: layer3d
  runtime: 600               # minutes per cell job (scheduler)
  mem_mb: 4000
  segment_periods: 5         # a restart file every 5 periods: a stopped cell resumes from it
  # study_nprocs: 1          # MPI ranks of each cell of `snakemake bizon3d` here (default: the plan's 2)
  defaults: {nprocs: 2}
  cells:
    - {id: bizon_a_look, omega: 0.7287, a: 5.65, measure: 16}   # 16: the detector needs 2 windows of 8 periods
