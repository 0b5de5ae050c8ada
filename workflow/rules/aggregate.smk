# One CSV per campaign: every scene with its status (ok / failed / missing / stale),
# beta and its errors, lambda, regime, cost and provenance; and the per-bead profiles.


rule aggregate:
    input:
        results=result_files(),
    output:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
        profiles=f"{RESULTS}/{{campaign}}/profiles.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/aggregate.log",
    params:
        schema=str(Path(workflow.basedir) / "workflow/schemas/config.schema.yaml"),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/aggregate.py"
