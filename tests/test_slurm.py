"""Campaigns on a real SLURM cluster (issue 9).

A module fixture starts a throw-away single-node cluster (tests/slurm/slurmcluster.py:
slurmctld + slurmd, slurmdbd with a private MariaDB, munge; Debian packages installed
with apt-get when missing and we are root) and stops its daemons by process id at the end.
Then:

* a plain ``sbatch`` job runs and is accounted in ``sacct``; an unknown account is refused
  (the cluster enforces associations, so the account the profile passes really matters);
  a job that cannot start is reported with squeue's reason, never waited for forever;
* a tiny standalone workflow (tests/slurm/smoke/Snakefile) runs through
  ``snakemake --executor slurm --profile workflow/profiles/slurm``: one-core jobs and
  2-rank MPI jobs (MPICH's hydra ``mpirun``: LAMMPS's Python module, and the ``lmp`` command
  line of analysis.quasi2d);
* the project's own workflow runs a tiny campaign (tests/slurm/campaign.yaml: reference
  scenes, batched, and a LAMMPS scene) the same way; every batch job appears in ``sacct`` as
  COMPLETED under the test account, and the aggregated campaign.csv equals that of the
  same campaign run locally (workflow/profiles/local), cost columns aside.

Skipped, with the reason, when SLURM cannot be provided (not root and not installed, no
apt-get, apt-get failing) or when the executor plugin is not installed; set
GRANULAR_SKIP_SLURM=1 to skip on purpose.  A cluster that is installed but does not start
is a failure, with the daemon logs in the message.
"""
from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

# one cluster for the module's tests: under --dist loadgroup they share one worker
pytestmark = [pytest.mark.slurm, pytest.mark.xdist_group("test_slurm")]

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
SLURM_DIR = HERE / "slurm"
PROFILE = REPO / "workflow" / "profiles" / "slurm"
LOCAL_PROFILE = REPO / "workflow" / "profiles" / "local"
SMOKE = SLURM_DIR / "smoke" / "Snakefile"
CAMPAIGN = SLURM_DIR / "campaign.yaml"

_spec = importlib.util.spec_from_file_location("granular_slurmcluster", SLURM_DIR / "slurmcluster.py")
sc = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = sc
_spec.loader.exec_module(sc)

#: Columns of campaign.csv that measure cost or time, not physics: allowed to differ.
COST_COLUMNS = {"wall_seconds", "cpu_seconds", "events_per_second", "finished_at"}
#: Provenance that may change between the two runs when someone commits meanwhile.
GIT_COLUMNS = {"git_revision", "git_dirty"}


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    if os.environ.get("GRANULAR_SKIP_SLURM", "").strip().lower() not in ("", "0", "no", "false"):
        pytest.skip("GRANULAR_SKIP_SLURM is set")
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        pytest.skip("snakemake-executor-plugin-slurm is not installed "
                    "(pip install 'snakemake-executor-plugin-slurm==2.8.0', optional group `slurm`)")
    try:
        sc.ensure_installed(log=_log)
    except sc.ClusterUnavailable as exc:
        pytest.skip(f"no SLURM test cluster on this machine: {exc}")
    root = tmp_path_factory.mktemp("slurm")
    made = None
    if len(str(root)) > 60:  # unix sockets (munge, mysqld) must stay below 108 characters
        root = made = Path(tempfile.mkdtemp(prefix="slurm-", dir="/tmp"))
    c = sc.SlurmCluster(root, log=_log)
    c.start()  # a ClusterError (with the daemon logs) errors every test of this module
    try:
        yield c
    finally:
        c.stop()
        if made is not None:
            shutil.rmtree(made, ignore_errors=True)


# --------------------------------------------------------------------------- helpers


def cluster_env(cluster) -> dict:
    """The environment of a user on the cluster, with the profile's site keys set."""
    env = cluster.env
    for k in ("SBATCH_ACCOUNT", "SBATCH_PARTITION", "SLURM_ACCOUNT", "SLURM_PARTITION"):
        env.pop(k, None)
    env["GRANULAR_SLURM_ACCOUNT"] = cluster.account
    env["GRANULAR_SLURM_PARTITION"] = cluster.partition
    env.setdefault("MPLBACKEND", "Agg")
    return env


def run_on_cluster(cluster, snakefile, workdir, *args, timeout=420.0, max_pending=150.0):
    """`snakemake --executor slurm --profile workflow/profiles/slurm ...`, watched.

    Fails (instead of hanging) when Snakemake exceeds ``timeout`` or a job stays PENDING
    longer than ``max_pending`` seconds; the message has squeue's reasons and the logs.
    Returns (returncode, output, run_uuid, slurm job ids named in the output).
    """
    cmd = [sys.executable, "-m", "snakemake", "--executor", "slurm", "--profile", str(PROFILE),
           "-s", str(snakefile), "--directory", str(workdir),
           # seconds, not the profile's 40: the test jobs take seconds
           "--slurm-init-seconds-before-status-checks", "2", "--latency-wait", "10",
           *map(str, args)]
    out_path = Path(workdir) / "snakemake-slurm.out"
    Path(workdir).mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    pending_since: dict[str, float] = {}
    with open(out_path, "w") as out:
        proc = subprocess.Popen(cmd, cwd=workdir, env=cluster_env(cluster), stdout=out,
                                stderr=subprocess.STDOUT, text=True)
        problem = None
        while proc.poll() is None:
            time.sleep(2.0)
            now = time.monotonic()
            for jid, q in cluster.queue().items():
                if q["state"] == "PENDING":
                    pending_since.setdefault(jid, now)
                    if now - pending_since[jid] > max_pending:
                        problem = f"SLURM job {jid} PENDING for {now - pending_since[jid]:.0f} s ({q['reason']})"
                else:
                    pending_since.pop(jid, None)
            if now - t0 > timeout:
                problem = f"snakemake did not finish within {timeout:.0f} s"
            if problem:
                proc.kill()  # the Snakemake process we started; its jobs are cancelled below
                proc.wait(timeout=30)
                break
    text = out_path.read_text()
    if problem:
        detail = cluster.explain_jobs()
        cluster.cancel_all()
        pytest.fail(f"{problem}\n--- snakemake output (tail):\n{sc._tail_text(text, 60)}\n"
                    f"--- cluster:\n{detail}\n{cluster.diagnostics()}")
    uuid = None
    for line in text.splitlines():
        if "SLURM run ID:" in line:
            uuid = line.split("SLURM run ID:", 1)[1].strip()
    ids = []
    for line in text.splitlines():
        if "has been submitted with SLURM jobid" in line:
            ids.append(line.split("SLURM jobid", 1)[1].split()[0])
    return proc.returncode, text, uuid, ids


def _fail_text(text, cluster):
    return f"--- snakemake output (tail):\n{sc._tail_text(text, 80)}\n--- cluster:\n{cluster.diagnostics()}"


# --------------------------------------------------------------------------- the cluster itself


def test_sbatch_job_runs_and_is_accounted(cluster, tmp_path):
    out = tmp_path / "job.out"
    r = cluster.run("sbatch", "--parsable", "-A", cluster.account, "-p", cluster.partition, "-n", "1",
                    "-t", "2", "--mem", "100", "-o", out, "--wrap",
                    'echo "job=$SLURM_JOB_ID host=$(hostname) ntasks=$SLURM_NTASKS"')
    job = r.stdout.strip().split(";")[0]
    assert job.isdigit(), r.stdout
    rec = cluster.wait_job(job, timeout=90)
    assert rec["State"] == "COMPLETED", rec
    assert rec["ExitCode"] == "0:0", rec
    assert rec["Account"] == cluster.account and rec["Partition"] == cluster.partition, rec
    assert out.read_text().split() == [f"job={job}", f"host={cluster.node}", "ntasks=1"]


def test_unknown_account_is_refused(cluster):
    r = cluster.run("sbatch", "--parsable", "-A", "no_such_account", "--wrap", "true", check=False)
    assert r.returncode != 0
    assert "account" in r.stderr.lower(), r.stderr


def test_a_job_that_cannot_start_is_reported_not_awaited(cluster):
    r = cluster.run("sbatch", "--parsable", "-A", cluster.account, "--begin=now+1hour", "-t", "1",
                    "--mem", "100", "--wrap", "true")
    job = r.stdout.strip().split(";")[0]
    try:
        with pytest.raises(sc.ClusterError) as err:
            cluster.wait_job(job, timeout=30, max_pending=2)
        msg = str(err.value)
        assert f"job {job} still PENDING" in msg and "BeginTime" in msg
        assert "slurmctld.log" in msg  # the daemon logs come with it
    finally:
        cluster.run("scancel", job, check=False)


# --------------------------------------------------------------------------- the executor plugin


def test_standalone_workflow_runs_through_the_executor(cluster, tmp_path):
    """Ordinary and 2-rank MPI jobs through the SLURM profile, each one accounted."""
    wd = tmp_path / "smoke"
    rc, text, uuid, ids = run_on_cluster(cluster, SMOKE, wd, timeout=300)
    assert rc == 0, _fail_text(text, cluster)
    assert uuid and len(ids) == 4, text[-3000:]
    summary = json.loads((wd / "results" / "summary.json").read_text())

    recs = {r["JobIDRaw"]: r for r in cluster.sacct(name=uuid)}
    assert set(recs) == set(ids), (recs, ids)  # every submission, and only those, under this run
    for rec in recs.values():
        assert rec["State"] == "COMPLETED", rec
        assert rec["Account"] == cluster.account, rec  # from the profile (root's default is 'root')
        assert rec["Partition"] == cluster.partition, rec
    by_rule = {}
    for rec in recs.values():
        by_rule.setdefault(rec["Comment"].split("_wildcards_")[0], []).append(rec)
    assert sorted((k, len(v)) for k, v in by_rule.items()) == [
        ("rule_hello", 2), ("rule_mpi_lmp", 1), ("rule_mpi_python", 1)]

    # one-core jobs ran inside a job step (the plugin's `srun -n1`), in the job that sacct knows
    for h in summary["hello"]:
        assert h["slurm_job_id"] in ids and h["slurm_step_id"] == "0", h
        assert recs[h["slurm_job_id"]]["AllocCPUS"] == "1"
    # MPI jobs: 2 ranks in a 2-CPU allocation, started by MPICH's hydra mpirun
    m = summary["mpi"]["python"]
    assert m["world_size"] == 2 and m["natoms"] == 256, m
    assert m["slurm_job_id"] in ids and recs[m["slurm_job_id"]]["AllocCPUS"] == "2", m
    q = summary["mpi"]["lmp"]  # the command line analysis.quasi2d uses for a 2-rank scene
    assert q["procs"] == 2, q
    assert q["slurm_job_id"] in ids and recs[q["slurm_job_id"]]["AllocCPUS"] == "2", q


# --------------------------------------------------------------------------- the project's workflow


def _campaign_rows(path):
    import pandas as pd

    df = pd.read_csv(path)
    return df.sort_values("scene_id").reset_index(drop=True)


def test_campaign_on_slurm_equals_local(cluster, tmp_path):
    import pandas as pd
    import yaml

    cfg = yaml.safe_load(CAMPAIGN.read_text())
    name = cfg["campaign"]
    target = f"results/{name}/campaign.csv"

    wd_slurm = tmp_path / "on_slurm"
    rc, text, uuid, ids = run_on_cluster(cluster, REPO / "Snakefile", wd_slurm, target,
                                         "--configfile", CAMPAIGN, timeout=420)
    assert rc == 0, _fail_text(text, cluster)

    wd_local = tmp_path / "local"
    wd_local.mkdir()
    env = dict(os.environ, MPLBACKEND="Agg")
    loc = subprocess.run([sys.executable, "-m", "snakemake", "--profile", str(LOCAL_PROFILE), "--cores", "2",
                          "-s", str(REPO / "Snakefile"), "--directory", str(wd_local),
                          target, "--configfile", str(CAMPAIGN)],
                         cwd=wd_local, env=env, capture_output=True, text=True, timeout=600)
    assert loc.returncode == 0, loc.stdout[-3000:] + loc.stderr[-5000:]

    on_slurm = _campaign_rows(wd_slurm / target)
    local = _campaign_rows(wd_local / target)
    assert len(on_slurm) == len(local) >= 4
    assert set(on_slurm["solver"]) == {"reference", "lammps"}
    assert (on_slurm["status"] == "ok").all(), on_slurm[["scene_id", "status", "error"]].to_string()

    # every batch was one SLURM job of this run: COMPLETED, under the profile's account; the
    # reference scenes ran batched (several per job), the LAMMPS scene in a job of its own
    recs = cluster.wait_accounted(ids, timeout=60)
    assert {r["JobIDRaw"] for r in cluster.sacct(name=uuid)} == set(ids)
    comments = {r["Comment"]: r for r in recs.values()}
    manifests = sorted((wd_slurm / f"results/{name}/batches").glob("*/manifest.json"))
    in_batches = []
    for m in manifests:
        key = m.parent.name
        solver = key.split("-")[0]
        hits = [r for c, r in comments.items() if c.startswith(f"rule_{solver}_batch_wildcards_") and c.endswith(key)]
        assert len(hits) == 1, (key, sorted(comments))
        assert hits[0]["State"] == "COMPLETED" and hits[0]["Account"] == cluster.account, hits[0]
        in_batches += [e["scene_id"] for e in json.loads(m.read_text())["scenes"]]
    assert sorted(in_batches) == sorted(on_slurm["scene_id"])
    n_ref = int((on_slurm["solver"] == "reference").sum())
    assert sum(m.parent.name.startswith("reference-") for m in manifests) < n_ref  # batched
    assert len(ids) == len(manifests)  # the aggregation is a local rule: no other job was submitted

    # the same physics, to the last bit: only the cost columns may differ
    assert on_slurm["git_revision"].notna().all() and on_slurm["versions"].notna().all()
    cols = [c for c in local.columns if c not in COST_COLUMNS | GIT_COLUMNS]
    pd.testing.assert_frame_equal(on_slurm[cols], local[cols], check_exact=True)
    prof_slurm = pd.read_csv(wd_slurm / f"results/{name}/profiles.csv")
    prof_local = pd.read_csv(wd_local / f"results/{name}/profiles.csv")
    pd.testing.assert_frame_equal(prof_slurm, prof_local, check_exact=True)


def test_quasi2d_cell_with_two_mpi_ranks_on_slurm(cluster, tmp_path):
    """The quasi-2D target on the cluster: the cell is one SLURM job of 2 tasks (MPI), the
    comparison a job of its own (no work in local rules); the result matches the same cell run
    locally."""
    import pandas as pd

    tiny = REPO / "tests/overlays/quasi2d_tiny.yaml"
    target = "results/quasi2d_tiny/comparison.csv"
    wd = tmp_path / "q2d_slurm"
    rc, text, uuid, ids = run_on_cluster(cluster, REPO / "Snakefile", wd, "quasi2d",
                                         "--configfile", REPO / "config.yaml", tiny, timeout=420)
    assert rc == 0, _fail_text(text, cluster)
    recs = cluster.wait_accounted(ids, timeout=60)
    cells = [r for r in recs.values() if r["Comment"].startswith("rule_quasi2d_cell_")]
    compare = [r for r in recs.values() if r["Comment"] == "rule_quasi2d_compare"]
    assert len(cells) == 1 and len(compare) == 1 and len(ids) == 2, sorted(r["Comment"] for r in recs.values())
    assert compare[0]["State"] == "COMPLETED" and int(compare[0]["AllocCPUS"]) == 1, compare[0]
    assert cells[0]["State"] == "COMPLETED" and cells[0]["Account"] == cluster.account, cells[0]
    assert int(cells[0]["AllocCPUS"]) == 2, cells[0]
    log = next((wd / "results/quasi2d_tiny/q2d").rglob("log.lammps")).read_text()
    assert "2 by 1 by 1 MPI processor grid" in log or "on 2 procs" in log

    wd_local = tmp_path / "q2d_local"
    wd_local.mkdir()
    loc = subprocess.run([sys.executable, "-m", "snakemake", "quasi2d", "--profile", str(LOCAL_PROFILE),
                          "--cores", "2", "-s", str(REPO / "Snakefile"), "--directory", str(wd_local),
                          "--configfile", str(REPO / "config.yaml"), str(tiny)],
                         cwd=wd_local, env=dict(os.environ, MPLBACKEND="Agg"), capture_output=True,
                         text=True, timeout=600)
    assert loc.returncode == 0, loc.stdout[-3000:] + loc.stderr[-5000:]
    a = pd.read_csv(wd / target)
    b = pd.read_csv(wd_local / target)
    cols = [c for c in a.columns if not c.startswith("wall_seconds")]
    pd.testing.assert_frame_equal(a[cols], b[cols], check_exact=True)
