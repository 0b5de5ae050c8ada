"""Snakemake script of the aggregate rule (see analysis.campaign.aggregate)."""
import gc
import sys
from pathlib import Path

from analysis.campaign import aggregate, load_campaign, redirect_output, summary_line
from analysis.io import write_csv_atomic

sm = snakemake  # noqa: F821 -- injected by Snakemake
with redirect_output(sm.log[0]):
    camp = load_campaign(sm.config)
    results = Path(sm.output.scenes).parent.parent  # results/<campaign>/campaign.csv
    scenes, profiles = aggregate(camp, results)
    write_csv_atomic(sm.output.profiles, profiles)
    write_csv_atomic(sm.output.scenes, scenes)
    print(f"campaign {camp.name}: {summary_line(scenes)}", file=sys.stderr)
    for r in scenes[scenes["status"] != "ok"].itertuples():
        print(f"  {r.status}: {r.scene_id}: {r.error}", file=sys.stderr)
gc.freeze()  # everything is written: skip Python's collection of every object at exit (~0.2 s)
