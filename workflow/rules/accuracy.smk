# What accuracy costs in time (issue 5): `snakemake accuracy_cost`.
#
#   snakemake --profile workflow/profiles/local accuracy_cost                            # mode from config.yaml
#   snakemake --profile workflow/profiles/local accuracy_cost --config 'accuracy={mode: quick}'
#
# For every scene of config.yaml's `accuracy` section and every method (tc, cluster, stepped,
# lammps_hooke, lammps_hertz) one job measures the method's ladder of settings (ensembles of
# seeds); then per scene the best converged answer is chosen from the reference ladders and
# re-run long (plus the window ladder); then one CSV, a Pareto plot and a verdict per scene, and
# a summary with the README table.  Everything under results/accuracy/<mode>/.
# The physics and the bookkeeping are in analysis/accuracy.py.
from analysis import accuracy as ACCURACY

ACC_CFG = ACCURACY.load_config(config.get("accuracy"))
ACC_DIR = f"{RESULTS}/accuracy/{ACC_CFG.mode}"
ACC_SCENES = ACC_CFG.scene_names
ACC_METHODS = ACC_CFG.methods()
ACC_REF = [m for m in ACCURACY.REFERENCE_LADDERS if m in ACC_METHODS]
ACC_CATEGORY = "7. Accuracy and cost"


wildcard_constraints:
    acc_scene="|".join(re.escape(s) for s in ACC_SCENES),
    acc_method="|".join(ACC_METHODS),


localrules:
    accuracy_table,
    accuracy_pareto,
    accuracy_verdict,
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
        "../scripts/accuracy.py"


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
        "../scripts/accuracy.py"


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
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy.py"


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
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy.py"


rule accuracy_verdict:
    input:
        csv=f"{ACC_DIR}/accuracy.csv",
        profiles=f"{ACC_DIR}/profiles.csv",
        best=f"{ACC_DIR}/runs/{{acc_scene}}/best.json",
    output:
        md=report(
            f"{ACC_DIR}/verdict_{{acc_scene}}.md",
            caption="../report/accuracy_verdict.rst",
            category=ACC_CATEGORY,
            subcategory="{acc_scene}",
        ),
    log:
        f"{ACC_DIR}/logs/verdict_{{acc_scene}}.log",
    params:
        evidence={"kns": [1e4, 1e5, 1e6, 1e7], "tcs": [1e-3, 1e-4, 1e-5], "v_sticks": [1e-3, 1e-6]},
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy.py"


rule accuracy_cost:
    input:
        csv=f"{ACC_DIR}/accuracy.csv",
        best=[f"{ACC_DIR}/runs/{s}/best.json" for s in ACC_SCENES],
        pareto=[f"{ACC_DIR}/pareto_{s}.png" for s in ACC_SCENES],
        verdicts=[f"{ACC_DIR}/verdict_{s}.md" for s in ACC_SCENES],
    output:
        summary=report(
            f"{ACC_DIR}/summary.md",
            caption="../report/accuracy_summary.rst",
            category=ACC_CATEGORY,
        ),
    log:
        f"{ACC_DIR}/logs/summary.log",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/accuracy.py"
