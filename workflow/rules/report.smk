# The comparison with the paper, point by point (words and a table), for the Snakemake report.


rule comparison:
    input:
        unpack(comparison_inputs),
    output:
        html=report(
            f"{RESULTS}/{{campaign}}/comparison.html",
            caption="../report/comparison.rst",
            category="0. Comparison with the paper",
        ),
        csv=f"{RESULTS}/{{campaign}}/comparison.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/comparison.log",
    params:
        slices=CAMPAIGN.map_slices(),
        description=config.get("description", ""),
        atlas_opts=(config.get("figures") or {}).get("atlas") or {},
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/comparison.py"
