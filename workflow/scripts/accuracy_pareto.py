"""Snakemake script of rule accuracy_pareto: the Pareto plot of one scene."""
import sys

import pandas as pd

from analysis.studies import accuracy as A
from analysis.campaign import redirect_output

sm = snakemake  # noqa: F821 -- injected by Snakemake

with redirect_output(sm.log[0]):
    cfg = A.load_config(sm.config.get("accuracy"))
    df = pd.read_csv(sm.input.csv)
    name = sm.wildcards.acc_scene
    sc = cfg.scenes[name]
    title = (f"{name}: {cfg.descriptions.get(name, '')} -- N={sc.N}, omega={sc.omega:g}, a={sc.a:g}, "
             f"e={sc.e:g}, e'={sc.e_wall:g} (mode {cfg.mode})")
    fronts = A.pareto_plot(df[df["scene"] == name], sm.output.png, title, cfg.criteria)
    print(f"Pareto fronts: {fronts}", file=sys.stderr)
