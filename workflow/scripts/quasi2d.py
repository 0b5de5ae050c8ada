"""Snakemake script of the quasi-2D rules (workflow/rules/quasi2d.smk): dispatch on the rule name.

All the work is in analysis.quasi2d; this only maps Snakemake's inputs and outputs onto it.
"""
from pathlib import Path

from analysis import quasi2d as Q
from analysis.campaign import redirect_output

sm = snakemake  # noqa: F821 -- injected by Snakemake
opts = dict(sm.params.opts)

with redirect_output(sm.log[0]):
    if sm.rule == "quasi2d_cell":
        # The cell alone (the MPI part), built exactly as compare() builds it; compare() in the
        # next rule finds this result.json at the same path and reuses it.
        omega, a = sm.params.point
        lmp = {k: opts.pop(k) for k in ("kn", "dt_fraction", "nprocs") if k in opts}
        spp = opts.pop("samples_per_period", 20)
        scene = Q.default_scene(omega=omega, a=a, samples_per_period=spp, lammps=lmp, **opts)
        Q.check_supported(scene)
        out = Path(sm.output[0])
        Q.run(scene, workdir=out.parent, progress=True)
        assert out.exists(), f"{out} was not written"
    else:
        outdir = Path(sm.output.csv).parent
        Q.compare([tuple(p) for p in sm.params.points], outdir, one_d=True, progress=True, **opts)
