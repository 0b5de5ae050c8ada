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
from analysis.studies.readings import combos as PC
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


# The readings in combination (issue 35): `snakemake paper_combos` (make combos).  Every combination of
# analysis/studies/readings/combos.py (physics x phase x z x fit range), its runs in batches (one run per physics
# reading and cell; its analysis readings read that run in the process that ran it), then the score of
# analysis/studies/readings/rules.py, unchanged.  Under results/<paper_readings.name>/<combos.name>/:
#   paper_combos_batch   batch i: rows (one per combination a run feeds), position profiles
#   paper_combos_score   the score of one physics reading's combinations: scores/<physics>.csv (one job each)
#   paper_combos_table   rows.csv, profiles.csv, scores.csv, statements.csv, runs.csv, block.md (scores.csv and
#                        runs.csv are what the page's block is made of; their committed copies: studies/paper_combos/)
#   paper_combos         the target (does no work itself)
try:
    PC_CS = PC.settings(PR_CFG, config["base"]) if PR_CFG and PR_CFG.get("combos") else None
except SceneError as _exc:
    raise WorkflowError(str(_exc)) from None
pc_batches = study_plan(lambda: PC.plan(PC_CS) if PC_CS else [])
PC_DIR = f"{PR_DIR}/{PC_CS.name if PC_CS else 'combos'}"


wildcard_constraints:
    pc_batch=r"[0-9]{3}",
    pc_physics=r"[A-Za-z0-9_.]+",


localrules:
    paper_combos,


rule paper_combos_batch:
    output:
        rows=f"{PC_DIR}/batches/{{pc_batch}}.csv",
        profiles=f"{PC_DIR}/batches/{{pc_batch}}_profiles.csv",
    log:
        f"{PC_DIR}/logs/batch_{{pc_batch}}.log",
    benchmark:
        f"{PC_DIR}/logs/batch_{{pc_batch}}.benchmark.tsv"
    params:
        tasks=lambda w: PR.batch_of(pc_batches(), w.pc_batch),
        study=PR_CFG,
        base=config["base"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/paper_combos_batch.py"


rule paper_combos_score:
    input:
        rows=numbered_inputs(f"{PC_DIR}/batches", pc_batches, ""),
        profiles=numbered_inputs(f"{PC_DIR}/batches", pc_batches, "_profiles"),
    output:
        scores=f"{PC_DIR}/scores/{{pc_physics}}.csv",
        statements=f"{PC_DIR}/scores/{{pc_physics}}_statements.csv",
    log:
        f"{PC_DIR}/logs/score_{{pc_physics}}.log",
    benchmark:
        f"{PC_DIR}/logs/score_{{pc_physics}}.benchmark.tsv"
    params:
        study=PR_CFG,
        base=config["base"],
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/paper_combos_score.py"


rule paper_combos_table:
    input:
        rows=numbered_inputs(f"{PC_DIR}/batches", pc_batches, ""),
        profiles=numbered_inputs(f"{PC_DIR}/batches", pc_batches, "_profiles"),
        scores=[f"{PC_DIR}/scores/{p.name}.csv" for p in (PC_CS.physics if PC_CS else ())],
        statements=[f"{PC_DIR}/scores/{p.name}_statements.csv" for p in (PC_CS.physics if PC_CS else ())],
    output:
        rows=f"{PC_DIR}/rows.csv",
        profiles=f"{PC_DIR}/profiles.csv",
        scores=f"{PC_DIR}/scores.csv",
        statements=f"{PC_DIR}/statements.csv",
        runs=f"{PC_DIR}/runs.csv",
        block=f"{PC_DIR}/block.md",
    log:
        f"{PC_DIR}/logs/table.log",
    benchmark:
        f"{PC_DIR}/logs/table.benchmark.tsv"
    params:
        study=PR_CFG,
        base=config["base"],
    threads: 1
    resources:
        mem_mb=3000,
        runtime=60,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/paper_combos_table.py"


rule paper_combos:
    input:
        f"{PC_DIR}/scores.csv",
        f"{PC_DIR}/block.md",
