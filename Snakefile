# Vibrated granular column (after Sano 2014): parameter campaigns, the paper's figures, a report.
#
#   snakemake --profile workflow/profiles/local            # the default campaign (config.yaml)
#   snakemake --profile workflow/profiles/local --report results/report.html
#   snakemake --profile workflow/profiles/local --configfile my_campaign.yaml
#
# Configuration flows one way: the config (--configfile, else config.yaml; --config on top)
# -> workflow/schemas/config.schema.yaml (defaults, validation) -> analysis.campaign (scene
# table, batches) -> analysis.scene.Scene -> the solvers.  common.smk does this before any job.
from snakemake.utils import min_version

min_version("9.0")


report: "workflow/report/workflow.rst"


# The table of contents, in stage order.
include: "workflow/rules/common.smk"  # config, scene table, batches, record check, targets
include: "workflow/rules/scenes.smk"  # batches of scenes -> per-scene result.json; trajectories
include: "workflow/rules/aggregate.smk"  # records -> campaign.csv, profiles.csv
include: "workflow/rules/maps.smk"  # campaign.csv, profiles.csv -> the tables behind figures and verdicts
include: "workflow/rules/figures.smk"  # tables -> the paper's figures
include: "workflow/rules/report.smk"  # tables -> verdicts (comparison.csv); + figures -> comparison.html
include: "workflow/rules/accuracy.smk"  # the accuracy-cost study (not in the default target)
include: "workflow/rules/quasi2d.smk"  # the quasi-2D cell (not in the default target)
include: "workflow/rules/quasi2d_dispersion.smk"  # quasi-2D dispersion (not in the default target)
include: "workflow/rules/quasi2d_dispersion2.smk"  # its second study, issue 24 (not in the default target)
include: "workflow/rules/layer3d.smk"  # the 3D vibrated layer (not in the default target)
include: "workflow/rules/paper_readings.smk"  # why our beta differs from the paper's: the readings study (not in the default target)
include: "workflow/rules/readings_phase.smk"  # the phase-resolved beta and the two-part column, issue 35 (not in the default target)


rule all:
    input:
        all_targets(),
    default_target: True


# At the end of a successful run: Python's own collection of every object at exit (the DAG, the
# campaign table, numpy, pandas, ...) kept Snakemake alive ~1.3 s after its last job on 2 busy
# cores (benchmarks/campaign_throughput.py); frozen objects are not collected.
onsuccess:
    import gc

    gc.freeze()
