# The phase-resolved beta and the two-part column of Fig. 3(b, c) (issue 35): `snakemake readings_phase`.
#
#   snakemake --profile workflow/profiles/local readings_phase
#
# On the readings study's grid, window and sampling (the paper_readings section): beta(phi) with
# block-bootstrap errors and the maximum over phi with its bias, for e = e' of
# analysis/studies/readings/phase_resolved.py (E_VALUES), at every map cell and the Fig. 3 points;
# and the two-part column over (e, e', N) at Fig. 3(b, c) (analysis/studies/readings/two_part.py,
# its test committed before the grid).  Everything under results/readings_phase/:
#   readings_phase_batch      batch i of the beta(phi) runs                   batches/<i>.csv, <i>_curves.csv
#   readings_phase_two_part   the two-part grid (cluster and TC models)       two_part.csv
#   readings_phase_table      rows.csv, curves.csv, block.md, beta_phi.png, max_beta_map.png
#   readings_phase            the target (does no work itself)
# The page's block is refreshed (or checked, --check) by `python -m analysis.studies.readings.phase_report`.
RP_DIR = f"{RESULTS}/readings_phase"
RP_BATCHES = 2


wildcard_constraints:
    rp_batch=r"[0-9]{3}",


localrules:
    readings_phase,


rule readings_phase_batch:
    output:
        rows=f"{RP_DIR}/batches/{{rp_batch}}.csv",
        curves=f"{RP_DIR}/batches/{{rp_batch}}_curves.csv",
    log:
        f"{RP_DIR}/logs/batch_{{rp_batch}}.log",
    benchmark:
        f"{RP_DIR}/logs/batch_{{rp_batch}}.benchmark.tsv"
    params:
        study=config.get("paper_readings"),
        base=config["base"],
        batches=RP_BATCHES,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/readings_phase_batch.py"


rule readings_phase_two_part:
    output:
        f"{RP_DIR}/two_part.csv",
    log:
        f"{RP_DIR}/logs/two_part.log",
    benchmark:
        f"{RP_DIR}/logs/two_part.benchmark.tsv"
    params:
        study=config.get("paper_readings"),
        base=config["base"],
        atlas=(config.get("figures") or {}).get("atlas") or {},
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/readings_phase_two_part.py"


rule readings_phase_table:
    input:
        rows=[f"{RP_DIR}/batches/{i:03d}.csv" for i in range(RP_BATCHES)],
        curves=[f"{RP_DIR}/batches/{i:03d}_curves.csv" for i in range(RP_BATCHES)],
        two_part=f"{RP_DIR}/two_part.csv",
    output:
        rows=f"{RP_DIR}/rows.csv",
        curves=f"{RP_DIR}/curves.csv",
        block=f"{RP_DIR}/block.md",
        beta_phi=f"{RP_DIR}/beta_phi.png",
        max_map=f"{RP_DIR}/max_beta_map.png",
    log:
        f"{RP_DIR}/logs/table.log",
    benchmark:
        f"{RP_DIR}/logs/table.benchmark.tsv"
    params:
        study=config.get("paper_readings"),
        base=config["base"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/readings_phase_table.py"


rule readings_phase:
    input:
        f"{RP_DIR}/rows.csv",
        f"{RP_DIR}/block.md",
        f"{RP_DIR}/max_beta_map.png",
