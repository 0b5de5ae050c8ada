# Helpers shared by the rules: the campaign table (CAMPAIGN, built in the Snakefile),
# scene lookups for wildcards, resources, and the list of final targets.
# No physics here: everything is in analysis/.
import re

from snakemake.exceptions import WorkflowError

from analysis import campaign as C

RESULTS = "results"
CNAME = CAMPAIGN.name
CDIR = f"{RESULTS}/{CNAME}"
FIGDIR = f"{CDIR}/figures"
BY_ID = CAMPAIGN.by_id
TRAJ_BY_ID = {tid: (scene, label) for tid, scene, label in CAMPAIGN.trajectories}
REPO = workflow.basedir
SOLVERS = ("reference", "lammps")


wildcard_constraints:
    campaign=re.escape(CNAME),
    scene=r"N~[^/]+/omega~[^/]+",
    traj=r"(reference|lammps)/N~[^/]+/omega~[^/]+",
    slice=r"N~[^/_]+_e~[^/_]+_e_wall~[^/_]+",


def _row(solver, wildcards):
    sid = f"{solver}/{wildcards.scene}"
    try:
        return BY_ID[sid]
    except KeyError:
        raise WorkflowError(
            f"scene {sid!r} is not part of campaign {CNAME!r} (its scenes are listed by `python -m analysis.campaign config.yaml`)"
        ) from None


def scene_dict(solver):
    """params: the full scene of a wildcard, as a plain dict (a change re-runs the job)."""
    return lambda wildcards: _row(solver, wildcards).scene.to_dict()


def scene_id(solver):
    return lambda wildcards: f"{solver}/{wildcards.scene}"


def attempt(solver):
    """params: the attempt token; it changes only for a failed scene (see analysis.campaign.attempt_token)."""
    retry = bool(config.get("retry_failed", True))
    return lambda wildcards: C.attempt_token(
        C.result_path(RESULTS, CNAME, f"{solver}/{wildcards.scene}"), retry
    )


def rule_resource(solver, key, default):
    return int(((config.get("resources") or {}).get(solver) or {}).get(key, default))


def lammps_nprocs(wildcards):
    return int(_row("lammps", wildcards).scene.lammps.nprocs)


def lammps_mpi(wildcards):
    """The MPI launcher the SLURM executor expects for multi-rank jobs ('' for one rank)."""
    return "mpiexec" if lammps_nprocs(wildcards) > 1 else ""


def traj_scene(wildcards):
    try:
        return TRAJ_BY_ID[wildcards.traj][0].to_dict()
    except KeyError:
        raise WorkflowError(f"trajectory {wildcards.traj!r} is not part of campaign {CNAME!r}") from None


# ------------------------------------------------------------------ file lists


def result_files(solver=None):
    return [f"{CDIR}/{sid}/result.json" for sid in CAMPAIGN.ids(solver)]


def trajectory_files():
    return [f"{CDIR}/trajectories/{tid}/trajectory.csv" for tid in TRAJ_BY_ID]


def has_use(use):
    return bool(CAMPAIGN.grids_using(use))


def figure_targets():
    out = []
    if TRAJ_BY_ID:
        out += [f"{FIGDIR}/trajectories.png"]
    if CAMPAIGN.map_slices():
        out += [f"{FIGDIR}/beta_map_{s}.png" for s in CAMPAIGN.map_slices()]
        out += [f"{FIGDIR}/beta_maxima.png", f"{FIGDIR}/lambda_vs_a.png", f"{FIGDIR}/lambda_vs_aomega.png"]
    if has_use("atlas"):
        out += [f"{FIGDIR}/regime_atlas.png"]
    if has_use("crosscheck"):
        out += [f"{FIGDIR}/crosscheck.png"]
    return out


def comparison_inputs(wildcards):
    ins = {"scenes": f"{CDIR}/campaign.csv"}
    if CAMPAIGN.map_slices():
        ins["maxima"] = f"{FIGDIR}/beta_maxima.csv"
        ins["fits"] = f"{FIGDIR}/lambda_fit.csv"
        ins["maps"] = [f"{FIGDIR}/beta_map_{s}.csv" for s in CAMPAIGN.map_slices()]
    if has_use("atlas"):
        ins["atlas"] = f"{FIGDIR}/regime_atlas.csv"
    if has_use("crosscheck"):
        ins["crosscheck"] = f"{FIGDIR}/crosscheck.csv"
    return ins


def fig_opts(name):
    return dict((config.get("figures") or {}).get(name) or {})


def map_tables(wildcards):
    return [f"{FIGDIR}/beta_map_{s}.csv" for s in CAMPAIGN.map_slices()]


def all_targets():
    return [f"{CDIR}/campaign.csv", f"{CDIR}/comparison.html"] + figure_targets()


# Cheap bookkeeping rules run where Snakemake runs, never as cluster jobs.
localrules:
    all,
    aggregate,
    fig_trajectories,
    fig_beta_map,
    fig_maxima,
    fig_lambda,
    fig_atlas,
    fig_crosscheck,
    comparison,
