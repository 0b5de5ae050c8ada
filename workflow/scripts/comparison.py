"""Snakemake script of the comparison rule (see analysis.report)."""
import pandas as pd

from analysis import report
from analysis.campaign import redirect_output

sm = snakemake  # noqa: F821 -- injected by Snakemake


def _read(key):
    if key not in sm.input.keys():
        return None
    try:
        return pd.read_csv(sm.input[key])
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


with redirect_output(sm.log[0]):
    scenes = _read("scenes")
    maps = {}
    if "maps" in sm.input.keys():
        for sl, p in zip(sm.params.slices, sm.input.maps):
            try:
                maps[sl] = pd.read_csv(p)
            except pd.errors.EmptyDataError:
                maps[sl] = pd.DataFrame()
    atlas, cross = _read("atlas"), _read("crosscheck")
    rows = report.compare(scenes, _read("maxima"), _read("fits"), atlas, cross, maps)
    report.write(rows, sm.output.csv, sm.output.html, scenes=scenes, crosscheck=cross, atlas=atlas,
                 campaign=sm.wildcards.campaign, description=sm.params.description,
                 crit=sm.params.atlas_opts)
