# What accuracy costs in time (issue 5): `snakemake accuracy_cost`.
#
#   snakemake --profile workflow/profiles/local accuracy_cost                            # mode from config.yaml
#   snakemake --profile workflow/profiles/local accuracy_cost --config 'accuracy={mode: quick}'
#
# One rule per step, each calling one script workflow/scripts/accuracy_<step>.py; everything under
# results/accuracy/<mode>/:
#   accuracy_ladder    scene x method: the method's ladder of settings (ensembles of seeds)  runs/<scene>/<method>.json
#   accuracy_best      scene: the reference from the reference ladders, re-run long, and the
#                      window ladder                                                        runs/<scene>/best.json
#   accuracy_evidence  scene: the column-drop experiment with every model                   runs/<scene>/evidence.json
#   accuracy_table     all scenes: one row per rung, errors against the best, costs         accuracy.csv, profiles.csv
#   accuracy_pareto    scene: error against CPU time                                        pareto_<scene>.png
#   accuracy_verdict   scene: the verdict, from the table and the evidence                  verdict_<scene>.md
#   accuracy_summary   all scenes: the README table and one line per scene                  summary.md
#   accuracy_cost      the target: all of the above (does no work itself)
# The physics and the bookkeeping are in analysis/studies/accuracy/.
from analysis.studies import accuracy as ACCURACY

ACC_CFG = ACCURACY.load_config(config.get("accuracy"))
ACC_DIR = f"{RESULTS}/accuracy/{ACC_CFG.mode}"
ACC_SCENES = ACC_CFG.scene_names
ACC_METHODS = ACC_CFG.methods()
ACC_REF = [m for m in ACCURACY.REFERENCE_LADDERS if m in ACC_METHODS]
ACC_CATEGORY = "7. Accuracy and cost"
ACC_EVIDENCE = {"kns": [1e4, 1e5, 1e6, 1e7], "tcs": [1e-3, 1e-4, 1e-5], "v_sticks": [1e-3, 1e-6]}


wildcard_constraints:
    acc_scene="|".join(re.escape(s) for s in ACC_SCENES),
    acc_method="|".join(ACC_METHODS),


localrules:
    accuracy_cost,


rule accuracy_ladder:
    output:
        f"{ACC_DIR}/runs/{{acc_scene}}/{{acc_method}}.json",
    log:
        f"{ACC_DIR}/logs/ladder_{{acc_scene}}_{{acc_method}}.log",
    params:
        runs=lambda w: [
            s.fingerprint(ACC_CFG.scenes[w.acc_scene])
            for s in ACC_CFG.settings(w.acc_scene, w.acc_method)
        ],
        caps=lambda w: [ACC_CFG.spec["max_events_per_period"], ACC_CFG.spec["max_cpu_seconds"]],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=240,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy_ladder.py"


rule accuracy_best:
    input:
        ladders=lambda w: [f"{ACC_DIR}/runs/{w.acc_scene}/{m}.json" for m in ACC_REF],
    output:
        f"{ACC_DIR}/runs/{{acc_scene}}/best.json",
    log:
        f"{ACC_DIR}/logs/best_{{acc_scene}}.log",
    params:
        best=ACC_CFG.spec["best"],
        windows=ACC_CFG.spec["windows"],
        order=ACC_CFG.reference_order,
        criteria=ACC_CFG.criteria,
    threads: 1
    resources:
        mem_mb=3000,
        runtime=240,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy_best.py"


rule accuracy_evidence:
    output:
        f"{ACC_DIR}/runs/{{acc_scene}}/evidence.json",
    log:
        f"{ACC_DIR}/logs/evidence_{{acc_scene}}.log",
    params:
        evidence=ACC_EVIDENCE,
        scene=lambda w: ACC_CFG.scenes[w.acc_scene].to_dict(),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy_evidence.py"


rule accuracy_table:
    input:
        ladders=[f"{ACC_DIR}/runs/{s}/{m}.json" for s in ACC_SCENES for m in ACC_METHODS],
        best=[f"{ACC_DIR}/runs/{s}/best.json" for s in ACC_SCENES],
    output:
        csv=report(
            f"{ACC_DIR}/accuracy.csv",
            caption="../report/accuracy_table.rst",
            category=ACC_CATEGORY,
        ),
        profiles=f"{ACC_DIR}/profiles.csv",
    log:
        f"{ACC_DIR}/logs/table.log",
    params:
        criteria=ACC_CFG.criteria,
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy_table.py"


rule accuracy_pareto:
    input:
        csv=f"{ACC_DIR}/accuracy.csv",
    output:
        png=report(
            f"{ACC_DIR}/pareto_{{acc_scene}}.png",
            caption="../report/accuracy_pareto.rst",
            category=ACC_CATEGORY,
            subcategory="{acc_scene}",
        ),
    log:
        f"{ACC_DIR}/logs/pareto_{{acc_scene}}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy_pareto.py"


rule accuracy_verdict:
    input:
        csv=f"{ACC_DIR}/accuracy.csv",
        profiles=f"{ACC_DIR}/profiles.csv",
        best=f"{ACC_DIR}/runs/{{acc_scene}}/best.json",
        evidence=f"{ACC_DIR}/runs/{{acc_scene}}/evidence.json",
    output:
        md=report(
            f"{ACC_DIR}/verdict_{{acc_scene}}.md",
            caption="../report/accuracy_verdict.rst",
            category=ACC_CATEGORY,
            subcategory="{acc_scene}",
        ),
    log:
        f"{ACC_DIR}/logs/verdict_{{acc_scene}}.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy_verdict.py"


rule accuracy_summary:
    input:
        csv=f"{ACC_DIR}/accuracy.csv",
        best=[f"{ACC_DIR}/runs/{s}/best.json" for s in ACC_SCENES],
    output:
        summary=report(
            f"{ACC_DIR}/summary.md",
            caption="../report/accuracy_summary.rst",
            category=ACC_CATEGORY,
        ),
    log:
        f"{ACC_DIR}/logs/summary.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy_summary.py"


# The target of `snakemake accuracy_cost`: no output, no work (a local rule for that reason).
rule accuracy_cost:
    input:
        summary=f"{ACC_DIR}/summary.md",
        csv=f"{ACC_DIR}/accuracy.csv",
        pareto=[f"{ACC_DIR}/pareto_{s}.png" for s in ACC_SCENES],
        verdicts=[f"{ACC_DIR}/verdict_{s}.md" for s in ACC_SCENES],
