"""Snakemake script of the figure rules: dispatch on the rule name to analysis.plots."""
import pandas as pd

from analysis import plots
from analysis.campaign import redirect_output

sm = snakemake  # noqa: F821 -- injected by Snakemake
rule = sm.rule
out = sm.output
with redirect_output(sm.log[0]):
    if rule == "fig_trajectories":
        plots.trajectories(list(sm.input), sm.params.labels, out.png, out.csv, titles=sm.params.titles)
    elif rule == "fig_beta_map":
        o = sm.params.opts
        plots.beta_map(pd.read_csv(sm.input.scenes), sm.wildcards.slice, out.png, out.csv,
                       grids=sm.params.grids, size=o.get("size", 3), n_sigma=o.get("n_sigma", 1.0),
                       include_edge=o.get("include_edge", False))
    elif rule == "fig_maxima":
        tables = []
        for p in sm.input.maps:
            try:
                tables.append(pd.read_csv(p))
            except pd.errors.EmptyDataError:
                tables.append(pd.DataFrame())
        plots.maxima(tables, out.png, out.csv)
    elif rule == "fig_lambda":
        try:
            mx = pd.read_csv(sm.input.maxima)
        except pd.errors.EmptyDataError:
            mx = pd.DataFrame()
        cells = pd.concat([pd.read_csv(p) for p in sm.input.maps]) if len(sm.input.maps) else None
        plots.lambda_fits(mx, out.png_a, out.png_aw, out.csv,
                          min_points=sm.params.opts.get("min_points", 3), cells=cells)
    elif rule == "fig_atlas":
        o = sm.params.opts
        plots.atlas(pd.read_csv(sm.input.scenes), pd.read_csv(sm.input.profiles), sm.params.grids,
                    out.png, out.csv, **o)
    elif rule == "fig_crosscheck":
        plots.crosscheck(pd.read_csv(sm.input.scenes), pd.read_csv(sm.input.profiles),
                         sm.params.grids, out.png, out.csv)
    else:
        raise ValueError(f"no figure for rule {rule}")
