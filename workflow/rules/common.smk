# Helpers shared by the rules: the resolved config, the campaign table and its batches, the
# record check before any job, resources, and the list of final targets.
# No physics here: everything is in analysis/.
import os
import re
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError

from analysis import campaign as C
from analysis.errors import SceneError

# ------------------------------------------------------------------ one meaning of the config
# --configfile X [Y ...] (already merged by Snakemake with --config) or, without one, the
# project's config.yaml with --config on top; then the schema's defaults.  The same resolution as
# `python -m analysis.campaign X`, wherever Snakemake runs (--directory included).
try:
    if workflow.overwrite_configfiles:
        # Snakemake has read them already, leniently (a key given twice keeps the last, 010 is 8,
        # 1e5 is text): each is read again by the project's strict loader, which refuses those in
        # one line, and its values (YAML 1.2: 1e5 is a number) are the ones used, --config on top.
        _strict = {}
        for _f in workflow.overwrite_configfiles:
            C.merge_config(_strict, C.read_config_file(_f))
        _resolved = C.resolve_data(C.merge_config(_strict, dict(workflow.config_settings.config)))
    else:
        _resolved = C.resolve_data(
            C.merge_config(C.read_config_file(Path(workflow.basedir) / "config.yaml"), config)
        )
    # Schema validation, grid expansion, one Scene.from_dict and the solvers' own checks per row,
    # before any job: a bad key or value, or an impossible scene, stops here naming it.
    CAMPAIGN = C.load_campaign(_resolved)
except SceneError as _exc:
    raise WorkflowError(str(_exc)) from None
# The resolved config is a new dict, not the one Snakemake read: `config` is rebound (Snakemake's
# workflow.config and the scripts' snakemake.config read this global), nothing is mutated in place.
config = _resolved

RESULTS = "results"
CNAME = CAMPAIGN.name
CDIR = f"{RESULTS}/{CNAME}"
FIGDIR = f"{CDIR}/figures"
BY_ID = CAMPAIGN.by_id
TRAJ_BY_ID = {tid: (scene, label) for tid, scene, label in CAMPAIGN.trajectories}
REPO = workflow.basedir
SOLVERS = ("reference", "lammps")
RETRY = bool(config["retry_failed"])

# ------------------------------------------------------------------ batches
# The SLURM profile sets batching.cluster (bigger batches).  A batch key is a hash of its scenes,
# so a job finds its batch under either plan (a cluster job may not see the profile's --config).
# A local run on few cores cuts small campaigns finer, so that every core gets work.
_BATCHING = config["batching"]
try:  # --cores N; none given (a dry run, --list-rules): batches as on a machine of unknown size
    _CORES = None if _BATCHING["cluster"] else workflow.cores
except WorkflowError:
    _CORES = None
BATCHES = C.plan_batches(CAMPAIGN.rows, _BATCHING, cluster=bool(_BATCHING["cluster"]), cores=_CORES)
_BY_KEY = {b.key: b for b in C.plan_batches(CAMPAIGN.rows, _BATCHING, cluster=not _BATCHING["cluster"])}
_BY_KEY.update({b.key: b for b in BATCHES})
_CALIBRATION = C.calibration(f"{CDIR}/batches", {b.key: b.estimate for b in BATCHES})

# Every record is checked before the DAG is built, and only read (this code runs at every parse:
# `--unlock`, `--summary`, `--list-rules`, `--touch`, `-n`, any abbreviation of any of them, and
# each cluster job): a damaged, stale or changed record, or a missing one its batch had written,
# gives its batch the token it will have once the batch's job has moved the record aside, so
# Snakemake reruns that batch; the job moves it aside as its first step and recomputes only what
# is missing or invalid (analysis.campaign.records.check_campaign, execute.run_batch).
_LISTING_FAULTS = []
BATCH_TOKENS, _DAMAGED = C.check_campaign(
    [(b.key, b.scene_ids) for b in BATCHES], {r.scene_id: r.scene for r in CAMPAIGN.rows},
    CDIR, retry_failed=RETRY, faults=_LISTING_FAULTS,
)
# What remains to compute (no valid record yet), in CPU time from the batch model calibrated by
# this campaign's finished batches: said at every start, and a real run above confirm_cpu_hours is
# refused before its first job (onstart, below; a dry run only says it).
_BAD = {sid for sid, _, _ in _DAMAGED}
_TODO = [r for r in CAMPAIGN.rows if r.scene_id in _BAD or not os.path.exists(f"{CDIR}/{r.scene_id}/result.json")]
CPU_TO_GO = C.cpu_estimate(_TODO, _CALIBRATION)
if workflow.is_main_process:
    print(f"campaign {CNAME}: {len(CAMPAIGN.rows)} scenes in {len(BATCHES)} batch "
          f"job{'' if len(BATCHES) == 1 else 's'}; {len(_TODO)} to "
          f"compute, estimated at {C.duration_text(CPU_TO_GO)} of CPU time"
          + (" (the solvers' own; each batch job adds its start-up, and a first run compiles the "
             "reference solver: about half a minute)"
             if CPU_TO_GO < 600 and any(r.scene.solver == "reference" for r in _TODO) else "")
          + (f"; {len(_DAMAGED)} record(s) to be moved aside and recomputed by their batch jobs:"
             if _DAMAGED else ""), file=sys.stderr)
    for _sid, _problem, _detail in _DAMAGED:
        print(f"  {_sid}: {_problem}: {_detail}", file=sys.stderr)
    for _key, _fault in _LISTING_FAULTS:  # its records are checked against their checksum files
        print(f"  batch {_key}: {_fault}", file=sys.stderr)


wildcard_constraints:
    campaign=re.escape(CNAME),
    batch=r"(reference|lammps)-[0-9a-f]{12}",
    token=r"rerun-[0-9a-f]{16}",
    traj=r"(reference|lammps)/N~[^/]+/omega~[^/]+",
    slice=r"N~[^/_]+_e~[^/_]+_e_wall~[^/_]+",


def _batch(wildcards):
    try:
        return _BY_KEY[wildcards.batch]
    except KeyError:
        raise WorkflowError(
            f"batch {wildcards.batch!r} is not part of campaign {CNAME!r} "
            "(its batches are listed by `python -m analysis.campaign CONFIG`)"
        ) from None


def batch_scenes(wildcards):
    """params: the batch's scenes (id and full scene dict; a changed scene changes the key)."""
    return [{"scene_id": sid, "scene": BY_ID[sid].scene.to_dict()} for sid in _batch(wildcards).scene_ids]


def batch_attempt(wildcards):
    """params: the batch's token; it changes only after a failure (retry_failed) or a damaged record."""
    return BATCH_TOKENS.get(wildcards.batch, "new")


def batch_attempt_file(wildcards):
    """input: the attempt note of a batch whose token is not 'new' (rule batch_attempt makes it).
    A params change alone would be consumed by `--touch` (it records the new token as done without
    running anything); a note that `--touch` cannot create is missing at the next real run, so the
    batch runs then."""
    token = batch_attempt(wildcards)
    return [] if token == "new" else [f"{CDIR}/batches/{wildcards.batch}/attempts/{token}"]


def batch_resource(key):
    def get(wildcards):
        b = _batch(wildcards)
        floor = config["resources"][b.solver]
        return C.batch_resources(b, floor, _CALIBRATION.get(b.solver, 1.0))[key]

    return get


def batch_nprocs(wildcards):
    return int(_batch(wildcards).nprocs)


def batch_mpi(wildcards):
    """The MPI launcher the SLURM executor expects for multi-rank jobs ('' for one rank)."""
    return "mpiexec" if batch_nprocs(wildcards) > 1 else ""


def traj_scene(wildcards):
    try:
        return TRAJ_BY_ID[wildcards.traj][0].to_dict()
    except KeyError:
        raise WorkflowError(f"trajectory {wildcards.traj!r} is not part of campaign {CNAME!r}") from None


def traj_attempt(wildcards):
    return C.attempt_token(f"{CDIR}/trajectories/{wildcards.traj}/trajectory.csv", RETRY)


def numbered_inputs(folder, plan, suffix):
    """An input function: folder/000<suffix>.csv .. for each item of the lazy ``plan()``."""
    return lambda w: [f"{folder}/{i:03d}{suffix}.csv" for i in range(len(plan()))]


def study_plan(fn):
    """A study's plan, made the first time a job of that study needs it: a target that does not
    need the study never plans it (so a bad or huge study section never slows or stops an
    unrelated command, such as `snakemake -n` of a 1D campaign).  A refusal names its key."""
    import functools

    @functools.cache
    def plan():
        try:
            return fn()
        except (SceneError, ValueError) as exc:
            raise WorkflowError(str(exc)) from None

    return plan


def rule_resource(solver, key):
    return int(config["resources"][solver][key])


# ------------------------------------------------------------------ file lists


def batch_files(solver=None):
    return [f"{CDIR}/batches/{b.key}/manifest.json" for b in BATCHES if solver in (None, b.solver)]


def attempt_files():
    """The attempt notes of the batches that run again (a target of their own: Snakemake does not
    remake a missing input of a job whose output is up to date, and `--touch` leaves it missing)."""
    return [f"{CDIR}/batches/{b.key}/attempts/{BATCH_TOKENS[b.key]}" for b in BATCHES
            if BATCH_TOKENS.get(b.key, "new") != "new"]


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
    """The final targets (asked for by the all rule): the campaign table, the comparison, every
    figure, and every batch manifest and trajectory themselves, so that a missing one is rebuilt
    even when a table made from it exists (Snakemake skips missing intermediate files), and the
    attempt notes of the batches that run again."""
    return ([f"{CDIR}/campaign.csv", f"{CDIR}/comparison.html"] + figure_targets() + batch_files()
            + attempt_files() + trajectory_files())


# Cheap bookkeeping rules run where Snakemake runs, never as cluster jobs.
localrules:
    all,
    batch_attempt,
    aggregate,
    fig_trajectories,
    fig_beta_map,
    fig_maxima,
    fig_lambda,
    fig_atlas,
    fig_crosscheck,
    comparison,


# A real run (not a dry run, not --touch) of more than confirm_cpu_hours is refused before any job.
onstart:
    if not workflow.touch:
        try:
            C.check_budget(CNAME, CPU_TO_GO, float(config["confirm_cpu_hours"]), len(_TODO))
        except C.BudgetError as _exc:
            raise WorkflowError(str(_exc)) from None
