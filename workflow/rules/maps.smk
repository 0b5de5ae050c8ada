# The maps stage: the tables behind every figure and every verdict, from the aggregated campaign
# (campaign.csv, profiles.csv).  Each table is a declared output of a rule of its own; the figure
# rules (figures.smk) and the comparison (report.smk) only read them.  Numerics: analysis/maps.py;
# tables: analysis/map_tables.py.


localrules:
    maps,
    table_trajectories,
    table_beta_map,
    table_maxima,
    table_lambda,
    table_fit_quality,
    table_atlas,
    table_crosscheck,


rule table_trajectories:
    input:
        trajectory_files(),
    output:
        csv=f"{RESULTS}/{{campaign}}/figures/trajectories.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/table_trajectories.log",
    params:
        labels=[label for _, _, label in CAMPAIGN.trajectories],
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/map_tables.py"


rule table_beta_map:
    input:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
        profiles=f"{RESULTS}/{{campaign}}/profiles.csv",
    output:
        csv=f"{RESULTS}/{{campaign}}/figures/beta_map_{{slice}}.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/table_beta_map_{{slice}}.log",
    params:
        grids=CAMPAIGN.grids_using("maps"),
        opts=fig_opts("maxima"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/map_tables.py"


rule table_maxima:
    input:
        maps=map_tables,
    output:
        csv=f"{RESULTS}/{{campaign}}/figures/beta_maxima.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/table_maxima.log",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/map_tables.py"


rule table_lambda:
    input:
        maxima=f"{RESULTS}/{{campaign}}/figures/beta_maxima.csv",
        maps=map_tables,
    output:
        csv=f"{RESULTS}/{{campaign}}/figures/lambda_fit.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/table_lambda.log",
    params:
        opts=fig_opts("lambda"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/map_tables.py"


rule table_fit_quality:
    input:
        maps=map_tables,
    output:
        csv=f"{RESULTS}/{{campaign}}/figures/fit_quality.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/table_fit_quality.log",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/map_tables.py"


rule table_atlas:
    input:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
        profiles=f"{RESULTS}/{{campaign}}/profiles.csv",
    output:
        csv=f"{RESULTS}/{{campaign}}/figures/regime_atlas.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/table_atlas.log",
    params:
        grids=CAMPAIGN.grids_using("atlas"),
        opts=fig_opts("atlas"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/map_tables.py"


rule table_crosscheck:
    input:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
        profiles=f"{RESULTS}/{{campaign}}/profiles.csv",
    output:
        csv=f"{RESULTS}/{{campaign}}/figures/crosscheck.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/table_crosscheck.log",
    params:
        grids=CAMPAIGN.grids_using("crosscheck"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/map_tables.py"


rule maps:
    """The (ω, a) maps alone: each map slice's table and figure, nothing else (`make quick`)."""
    input:
        [f"{FIGDIR}/beta_map_{s}.{x}" for s in CAMPAIGN.map_slices() for x in ("csv", "png")],
