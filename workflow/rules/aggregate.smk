# One CSV per campaign: every scene with its status (ok / failed / missing / stale / invalid),
# beta and its errors, lambda, regime, cost and provenance; and the per-bead profiles.  Its
# inputs are the batch manifests; it reads every record through the record schema.


rule aggregate:
    input:
        batches=batch_files(),
    output:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
        profiles=f"{RESULTS}/{{campaign}}/profiles.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/aggregate.log",
    benchmark:
        f"{RESULTS}/{{campaign}}/logs/aggregate.benchmark.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/aggregate.py"
