# The paper's figures, regenerated from the campaign (PNG + the CSV behind each).


rule fig_trajectories:
    input:
        trajectory_files(),
    output:
        png=report(
            f"{RESULTS}/{{campaign}}/figures/trajectories.png",
            caption="../report/trajectories.rst",
            category="1. Trajectories (Fig. 3)",
        ),
        csv=f"{RESULTS}/{{campaign}}/figures/trajectories.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/fig_trajectories.log",
    params:
        labels=[label for _, _, label in CAMPAIGN.trajectories],
        titles=[
            f"N={s.N}, omega={s.omega:g}, a={s.a:g}, e={s.e:g} ({s.solver})"
            for _, s, _ in CAMPAIGN.trajectories
        ],
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/figures.py"


rule fig_beta_map:
    input:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
    output:
        png=report(
            f"{RESULTS}/{{campaign}}/figures/beta_map_{{slice}}.png",
            caption="../report/beta_map.rst",
            category="2. Beta maps (Figs. 4, 6, 8)",
            subcategory="{slice}",
        ),
        csv=f"{RESULTS}/{{campaign}}/figures/beta_map_{{slice}}.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/fig_beta_map_{{slice}}.log",
    params:
        grids=CAMPAIGN.grids_using("maps"),
        opts=fig_opts("maxima"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/figures.py"


rule fig_maxima:
    input:
        maps=map_tables,
    output:
        png=report(
            f"{RESULTS}/{{campaign}}/figures/beta_maxima.png",
            caption="../report/beta_maxima.rst",
            category="3. Maxima of beta (Fig. 9)",
        ),
        csv=f"{RESULTS}/{{campaign}}/figures/beta_maxima.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/fig_maxima.log",
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/figures.py"


rule fig_lambda:
    input:
        maxima=f"{RESULTS}/{{campaign}}/figures/beta_maxima.csv",
        maps=map_tables,
    output:
        png_a=report(
            f"{RESULTS}/{{campaign}}/figures/lambda_vs_a.png",
            caption="../report/lambda.rst",
            category="4. Wavelength (Figs. 11, 12)",
        ),
        png_aw=report(
            f"{RESULTS}/{{campaign}}/figures/lambda_vs_aomega.png",
            caption="../report/lambda.rst",
            category="4. Wavelength (Figs. 11, 12)",
        ),
        csv=f"{RESULTS}/{{campaign}}/figures/lambda_fit.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/fig_lambda.log",
    params:
        opts=fig_opts("lambda"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/figures.py"


rule fig_atlas:
    input:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
        profiles=f"{RESULTS}/{{campaign}}/profiles.csv",
    output:
        png=report(
            f"{RESULTS}/{{campaign}}/figures/regime_atlas.png",
            caption="../report/regime_atlas.rst",
            category="5. Regime atlas over e and N",
        ),
        csv=f"{RESULTS}/{{campaign}}/figures/regime_atlas.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/fig_atlas.log",
    params:
        grids=CAMPAIGN.grids_using("atlas"),
        opts=fig_opts("atlas"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/figures.py"


rule fig_crosscheck:
    input:
        scenes=f"{RESULTS}/{{campaign}}/campaign.csv",
        profiles=f"{RESULTS}/{{campaign}}/profiles.csv",
    output:
        png=report(
            f"{RESULTS}/{{campaign}}/figures/crosscheck.png",
            caption="../report/crosscheck.rst",
            category="6. LAMMPS vs reference",
        ),
        csv=f"{RESULTS}/{{campaign}}/figures/crosscheck.csv",
    log:
        f"{RESULTS}/{{campaign}}/logs/fig_crosscheck.log",
    params:
        grids=CAMPAIGN.grids_using("crosscheck"),
    conda:
        "../envs/analysis.yaml"
    script:
        "../scripts/figures.py"
