# Vibrated granular column (after Sano 2014): parameter campaigns, the paper's figures, a report.
#
#   snakemake --profile workflow/profiles/local            # the default campaign (config.yaml)
#   snakemake --profile workflow/profiles/local --report results/report.html
#   snakemake --profile workflow/profiles/local --configfile my_campaign.yaml
#
# Configuration flows one way: config.yaml -> workflow/schemas/config.schema.yaml
# -> analysis.campaign (scene table) -> analysis.scene.Scene -> the solvers.
from pathlib import Path

from snakemake.utils import min_version

min_version("9.0")


configfile: "config.yaml"


# Schema validation, grid expansion and one Scene.from_dict per row, before any job:
# a bad key or value stops here with a message naming the key.
from analysis.campaign import load_campaign

CAMPAIGN = load_campaign(config, schema=Path(workflow.basedir) / "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"


rule all:
    input:
        all_targets(),
    default_target: True


for _smk in sorted(Path(workflow.basedir, "workflow", "rules").glob("*.smk")):
    if _smk.name != "common.smk":

        include: str(_smk)
