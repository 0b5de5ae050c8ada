# Why our beta is ~15 x smaller than the paper's (issue 25): `snakemake paper_readings`.
#
#   snakemake --profile workflow/profiles/local paper_readings
#
# Every reading of analysis/studies/readings/plan.py (each changed alone from today's default), its runs on the
# reference solver in batches (many scenes per process, one job per batch), then the paper's
# statements judged under each reading by the rules of analysis/studies/readings/rules.py (fixed before
# the runs).  Everything under results/<paper_readings.name>/:
#   paper_readings_batch   batch i: rows, position profiles, beta(phi) curves     batches/<i>.csv ...
#   paper_readings_table   all batches: rows.csv, profiles.csv, curves.csv, scores.csv,
#                          statements.csv, block.md (the generated block of docs/paper/readings.md)
#   paper_readings         the target (does no work itself)
# The page is refreshed (or checked, --check) from the tables by `python -m analysis.readings_doc`.
from analysis.studies.readings import plan as PR

PR_CFG = config.get("paper_readings")
try:  # an unknown reading, a phase outside [0, 2 pi) or a fit range of < 3 beads stops here, named
    PR_ST = PR.settings(PR_CFG, config["base"]) if PR_CFG else None
except SceneError as _exc:
    raise WorkflowError(str(_exc)) from None
pr_batches = study_plan(lambda: PR.plan(PR_ST) if PR_ST else [])  # only for a target of this study
PR_DIR = f"{RESULTS}/{PR_CFG['name']}" if PR_CFG else f"{RESULTS}/paper_readings"


wildcard_constraints:
    pr_batch=r"[0-9]{3}",


localrules:
    paper_readings,


rule paper_readings_batch:
    output:
        rows=f"{PR_DIR}/batches/{{pr_batch}}.csv",
        profiles=f"{PR_DIR}/batches/{{pr_batch}}_profiles.csv",
        curves=f"{PR_DIR}/batches/{{pr_batch}}_curves.csv",
    log:
        f"{PR_DIR}/logs/batch_{{pr_batch}}.log",
    benchmark:
        f"{PR_DIR}/logs/batch_{{pr_batch}}.benchmark.tsv"
    params:
        tasks=lambda w: PR.batch_of(pr_batches(), w.pr_batch),
        study=PR_CFG,
        base=config["base"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/paper_readings_batch.py"


rule paper_readings_table:
    input:
        rows=numbered_inputs(f"{PR_DIR}/batches", pr_batches, ""),
        profiles=numbered_inputs(f"{PR_DIR}/batches", pr_batches, "_profiles"),
        curves=numbered_inputs(f"{PR_DIR}/batches", pr_batches, "_curves"),
    output:
        rows=f"{PR_DIR}/rows.csv",
        profiles=f"{PR_DIR}/profiles.csv",
        curves=f"{PR_DIR}/curves.csv",
        scores=f"{PR_DIR}/scores.csv",
        statements=f"{PR_DIR}/statements.csv",
        block=f"{PR_DIR}/block.md",
    log:
        f"{PR_DIR}/logs/table.log",
    params:
        study=PR_CFG,
        base=config["base"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/paper_readings_table.py"


rule paper_readings:
    input:
        f"{PR_DIR}/scores.csv",
        f"{PR_DIR}/block.md",
