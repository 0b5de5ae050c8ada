"""Failures and recovery, with the real reference solver, through Snakemake.

* Under --keep-going a failing scene (an impossible event budget) is marked
  ``failed`` in the CSV -- not missing, not zero -- while its batch-mates finish;
  the next start reruns its batch, which recomputes the failed scene and nothing else.
* A campaign killed in the middle of a batch (SIGKILL to Snakemake and its jobs) and
  started again computes only the scenes without a valid record: every record on
  disk is complete, none is recomputed (same mtime, one attempt in its log).
* Damaged records (truncated, deleted, a deleted scene folder, hand-edited) are moved
  aside with the reason and recomputed, alone, on the next start.
* Snakemake commands that run no job (--unlock, --summary, --list-rules, --touch, -n and an
  abbreviation of --dry-run) leave the results tree as it was, byte for byte, even with damaged
  records in it; the next real run moves those aside and recomputes them (issue 26): a record that
  is a FIFO, a symlink to /dev/zero or a sparse 3 GB file, one edited with its checksum recomputed
  (the table must not show it), a scene folder replaced by a file, a quarantine that is a file.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
from wfhelpers import CONFIGS, job_counts, kill_like_a_power_cut, run_snakemake, snakemake_cmd  # noqa: E402

from analysis.campaign import read_result  # noqa: E402
from analysis.campaign.records import quarantine_history  # noqa: E402


def _results(root: Path) -> dict[Path, int]:
    return {p: p.stat().st_mtime_ns for p in root.rglob("result.json")}


def _batch_lines(root: Path) -> list[str]:
    return [line for log in sorted(root.glob("batches/*/batch.log")) for line in log.read_text().splitlines()]


def _last_run_counts(root: Path) -> tuple[int, int]:
    """(computed, kept) of the latest run of every batch, from the manifests."""
    c = k = 0
    for m in root.glob("batches/*/manifest.json"):
        d = json.loads(m.read_text())
        c += d["computed"]
        k += d["kept"]
    return c, k


def _attempts(result: Path) -> int:
    log = result.parent / "scene.log"
    return sum(" attempt " in line for line in log.read_text().splitlines()) if log.exists() else 0


def test_failed_scene_is_marked_failed_and_retried_alone(tmp_path):
    proc = run_snakemake(tmp_path, CONFIGS / "fail.yaml", "--cores", "2", "--keep-going", timeout=600)
    assert proc.returncode == 0, proc.stderr[-4000:]
    root = tmp_path / "results" / "fail"
    df = pd.read_csv(root / "campaign.csv")
    assert len(df) == 3
    bad = df[df["reference_max_events_per_period"] == 1]
    good = df[df["reference_max_events_per_period"] != 1]
    assert list(bad["status"]) == ["failed"]
    assert "SimulationError" in bad["error"].iloc[0] and "budget" in bad["error"].iloc[0]
    for col in ("beta", "beta_total_err", "lambda", "regime"):
        assert pd.isna(bad[col].iloc[0]), col  # marked failed: no number, never 0
    assert (good["status"] == "ok").all() and good["beta"].notna().all()
    # the failure is recorded with the scene, the error and the provenance
    rec = json.loads((root / bad["scene_id"].iloc[0] / "result.json").read_text())
    assert rec["status"] == "failed" and rec["error"]["type"] == "SimulationError"
    assert rec["scene"]["reference"]["max_events_per_period"] == 1 and rec["provenance"]["git_revision"]
    html = (root / "comparison.html").read_text()
    assert bad["scene_id"].iloc[0] in html  # the report lists it

    before = _results(root)
    proc2 = run_snakemake(tmp_path, CONFIGS / "fail.yaml", "--cores", "2", "--keep-going", timeout=600)
    assert proc2.returncode == 0, proc2.stderr[-4000:]
    assert job_counts(proc2.stdout + proc2.stderr).get("reference_batch") == 1
    assert _last_run_counts(root) == (1, 2)  # the batch recomputed the failed scene only
    after = _results(root)
    failed_path = root / bad["scene_id"].iloc[0] / "result.json"
    for p, m in before.items():
        if p == failed_path:
            assert after[p] != m  # re-run
        else:
            assert after[p] == m and _attempts(p) == 1  # untouched
    rec2 = read_result(failed_path)
    assert rec2["provenance"]["failure_id"] != rec["provenance"]["failure_id"]
    assert rec["provenance"]["attempt"] == 1 and rec2["provenance"]["attempt"] == 2
    history = sorted((failed_path.parent / "failures").glob("*.json"))
    assert len(history) == 2  # both failures kept
    assert {read_result(h)["provenance"]["failure_id"] for h in history} == {
        rec["provenance"]["failure_id"], rec2["provenance"]["failure_id"]}
    df2 = pd.read_csv(root / "campaign.csv")
    assert list(df2.loc[df2["reference_max_events_per_period"] == 1, "status"]) == ["failed"]

    # with retry_failed: false the failed scene is left alone
    proc3 = run_snakemake(tmp_path, CONFIGS / "fail.yaml", "--cores", "2", "--dry-run",
                          "--config", "retry_failed=False", timeout=300)
    assert proc3.returncode == 0 and "Nothing to be done" in proc3.stdout + proc3.stderr, proc3.stdout[-3000:]


def test_killed_batch_restarts_with_only_unfinished_scenes(tmp_path):
    root = tmp_path / "results" / "kill"
    cmd = snakemake_cmd(tmp_path, CONFIGS / "kill.yaml", "--cores", "1")
    log = open(tmp_path / "first_run.log", "w")
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline:
            if len(list(root.rglob("result.json"))) >= 3:
                break
            if proc.poll() is not None:
                pytest.fail("the campaign finished before it could be killed:\n"
                            + (tmp_path / "first_run.log").read_text()[-3000:])
            time.sleep(0.02)
        else:
            pytest.fail("no result appeared within 300 s")
        # Snakemake and every job it started (jobs may run in sessions of their own), like a power cut
        import psutil

        psutil.wait_procs(kill_like_a_power_cut(proc), timeout=30)
    finally:
        proc.wait(timeout=60)
        log.close()
    present = _results(root)
    assert 3 <= len(present) < 8, "killed too late to test anything"
    assert not list(root.glob("batches/*/manifest.json"))  # the batch did not finish
    for p in present:  # whatever is on disk under the final name is a complete, valid record
        assert read_result(p) is not None, p
    # leave a partial file where a killed write could have left one; it must not count
    scene_dirs = {p.parent for p in root.rglob("scene.log")}
    for d in scene_dirs - {p.parent for p in present}:
        (d / ".result.json.killed.partial").write_text('{"status": "ok", "result": {"beta": 0.')

    # what exists can be aggregated right now: finished records count, nothing else does
    agg = subprocess.run([sys.executable, "-m", "analysis.campaign", str(CONFIGS / "kill.yaml"), "--aggregate",
                          "results"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert agg.returncode == 0, agg.stderr
    partial_csv = pd.read_csv(root / "campaign.csv")
    st = {(tmp_path / r.result_file).resolve(): r.status for r in partial_csv.itertuples()}
    assert len(st) == 8
    for p, s in st.items():
        assert s == ("ok" if p in {q.resolve() for q in present} else "missing"), (p, s)

    unlock = run_snakemake(tmp_path, CONFIGS / "kill.yaml", "--unlock", timeout=120)
    assert unlock.returncode == 0, unlock.stderr[-2000:]
    proc2 = run_snakemake(tmp_path, CONFIGS / "kill.yaml", "--cores", "2", timeout=600)
    assert proc2.returncode == 0, proc2.stdout[-3000:] + proc2.stderr[-3000:]
    assert job_counts(proc2.stdout + proc2.stderr).get("reference_batch") == 1
    assert _last_run_counts(root) == (8 - len(present), len(present))  # only the unfinished scenes

    after = _results(root)
    assert len(after) == 8
    for p, m in present.items():
        assert after[p] == m, f"finished result recomputed: {p}"
        assert _attempts(p) == 1
    df = pd.read_csv(root / "campaign.csv")
    assert len(df) == 8 and (df["status"] == "ok").all()
    assert df["beta"].notna().all() and all(math.isfinite(b) for b in df["beta"])


def _damage_run(tmp_path, config, dry_expect):
    """A dry run names what it would recompute (and moves nothing); the run recomputes it."""
    off = ("--config", "retry_failed=False")
    dry = run_snakemake(tmp_path, config, "--cores", "2", "--dry-run", *off, timeout=300)
    assert dry.returncode == 0, dry.stderr[-3000:]
    out = dry.stdout + dry.stderr
    assert f"{dry_expect} record(s) to be moved aside" in out, out[-3000:]
    return run_snakemake(tmp_path, config, "--cores", "2", *off, timeout=600)


def test_damaged_records_are_moved_aside_and_recomputed_alone(tmp_path):
    cfg = CONFIGS / "fail.yaml"
    first = run_snakemake(tmp_path, cfg, "--cores", "2", "--config", "retry_failed=False", timeout=600)
    assert first.returncode == 0, first.stderr[-3000:]
    root = tmp_path / "results" / "fail"
    df = pd.read_csv(root / "campaign.csv")
    ok = [root / s / "result.json" for s in df.loc[df["status"] == "ok", "scene_id"]]
    assert len(ok) == 2
    truncated, deleted = ok
    before = _results(root)
    truncated.write_text(truncated.read_text()[:100])
    deleted.unlink()
    proc = _damage_run(tmp_path, cfg, 2)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    assert "2 record(s) to be moved aside and recomputed" in out and "garbled" in out and "missing" in out
    assert _last_run_counts(root) == (2, 1)  # the two damaged ones; the failed one kept (retry off)
    after = _results(root)
    for p, m in before.items():
        if p not in ok:
            assert after[p] == m
    df = pd.read_csv(root / "campaign.csv")
    assert list(df["status"]).count("ok") == 2 and list(df["status"]).count("failed") == 1
    assert len(list(truncated.parent.glob("quarantine/*-result.json"))) == 1  # kept, not deleted
    assert len(quarantine_history(deleted)) == 1
    # a hand edit of the physics, a whole deleted scene folder, a replaced result
    rec = json.loads(truncated.read_text())
    rec["result"]["beta"] = 0.5
    truncated.write_text(json.dumps(rec))
    import shutil

    shutil.rmtree(deleted.parent)
    failed = root / df.loc[df["status"] == "failed", "scene_id"].iloc[0] / "result.json"
    bad = json.loads(failed.read_text())
    bad["status"] = "ok"
    bad["result"] = {"beta": 0.5}
    failed.write_text(json.dumps(bad))
    proc = _damage_run(tmp_path, cfg, 3)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    assert "tampered" in out and "missing" in out and "invalid" in out
    assert _last_run_counts(root) == (3, 0)
    df = pd.read_csv(root / "campaign.csv")
    assert sorted(df["status"]) == ["failed", "ok", "ok"]
    assert df.loc[df["status"] == "ok", "beta"].ne(0.5).all()
    again = run_snakemake(tmp_path, cfg, "--cores", "2", "--dry-run", "--config", "retry_failed=False", timeout=300)
    assert "Nothing to be done" in again.stdout + again.stderr, again.stdout[-3000:]


def _tree(root: Path) -> dict:
    """Every path under ``root`` with its type, mode and size, and the content of the small
    regular files (symlinks not followed, FIFOs not opened, big files not read)."""
    import hashlib
    import os
    import stat

    out = {}
    for dirpath, dirs, files in os.walk(root):
        for name in dirs + files:
            p = Path(dirpath) / name
            st = p.lstat()
            what = (stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode), st.st_size)
            if stat.S_ISLNK(st.st_mode):
                what += (os.readlink(p),)
            elif stat.S_ISREG(st.st_mode) and st.st_size < 2**20:
                what += (hashlib.sha256(p.read_bytes()).hexdigest(),)
            out[str(p.relative_to(root))] = what
    return out


def test_commands_that_run_no_job_move_nothing_and_a_run_recomputes_damaged_records(tmp_path):
    import os

    import yaml

    from analysis.campaign import cli as campaign_cli
    from analysis.campaign.records import physics_checksum

    cfg = yaml.safe_load((CONFIGS / "fail.yaml").read_text())
    cfg["campaign"] = "ro"
    cfg["grids"] = [{"name": "fine", "omega": [0.9, 1.0, 1.1, 1.2, 1.3], "a": 2.0}]
    config = tmp_path / "ro.yaml"
    config.write_text(yaml.safe_dump(cfg))
    off = ("--config", "retry_failed=False")
    first = run_snakemake(tmp_path, config, "--cores", "2", *off, timeout=600)
    assert first.returncode == 0, first.stderr[-3000:]
    root = tmp_path / "results" / "ro"
    df = pd.read_csv(root / "campaign.csv")
    ids = list(df["scene_id"])
    assert len(ids) == 5 and (df["status"] == "ok").all()
    fifo, zero, sparse, edited, folder = (root / sid / "result.json" for sid in ids)
    fifo.unlink()
    os.mkfifo(fifo)
    zero.unlink()
    zero.symlink_to("/dev/zero")
    with open(sparse, "r+b") as fh:
        fh.truncate(3 * 10**9)
    rec = json.loads(edited.read_text())
    rec["result"]["beta"], rec["result"]["regime"] = 0.123456, "T"
    rec["physics_sha256"] = physics_checksum(rec)  # a careful edit: valid, but not what its batch wrote
    edited.write_text(json.dumps(rec))
    (edited.parent / "quarantine").write_text("not a folder")
    import shutil

    shutil.rmtree(folder.parent)
    folder.parent.write_text("a file where the scene folder was")

    before = _tree(tmp_path / "results")
    for args in (["--unlock"], ["--summary"], ["--list-rules"], ["--touch", "--cores", "1"], ["--dryr"], ["-n"]):
        proc = run_snakemake(tmp_path, config, *args, *off, timeout=300)
        assert proc.returncode == 0, (args, proc.stderr[-3000:])
        assert _tree(tmp_path / "results") == before, args  # nothing moved, written or deleted
    out = proc.stdout + proc.stderr  # what -n says
    assert "5 record(s) to be moved aside" in out and "a FIFO (named pipe), not a regular file" in out
    assert "a character device, not a regular file" in out and "3 GB, over the limit" in out
    assert "changed: the file is not the one its batch wrote" in out and "NotADirectoryError" in out

    # the table made from whatever is there says which record is not its batch's, never its value
    assert campaign_cli.main([str(config), "--aggregate", str(tmp_path / "results")]) == 0
    crash = pd.read_csv(root / "campaign.csv").set_index("scene_id")
    assert crash.loc[ids[3], "status"] == "invalid" and crash.loc[ids[3], "error"].startswith("changed: ")
    assert pd.isna(crash.loc[ids[3], "beta"])

    run = run_snakemake(tmp_path, config, "--cores", "2", *off, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    df = pd.read_csv(root / "campaign.csv").set_index("scene_id")
    assert (df["status"] == "ok").all() and df["beta"].notna().all()
    for sid, problem in zip(ids, ["unreadable", "unreadable", "unreadable", "changed", "unreadable"]):
        p = root / sid / "result.json"
        got = read_result(p)
        assert got is not None and got["result"]["beta"] == df.loc[sid, "beta"], sid  # the table is the record
        reasons = list((p.parent / "quarantine").glob(f"*-{problem}-reason.json"))
        assert len(reasons) == 1, (sid, sorted(x.name for x in p.parent.rglob("*")))
    assert df.loc[ids[3], "beta"] != 0.123456
    moved = list((edited.parent / "quarantine").glob("*-result.json"))
    assert len(moved) == 1 and json.loads(moved[0].read_text())["result"]["beta"] == 0.123456  # kept
    assert [x.read_text() for x in edited.parent.glob("quarantine.*.not-a-folder")] == ["not a folder"]
    assert [x.read_text() for x in folder.parent.parent.glob(folder.parent.name + ".*.not-a-folder")] == [
        "a file where the scene folder was"]
    assert stat_is_fifo(next((fifo.parent / "quarantine").glob("*-result.json")))
    again = run_snakemake(tmp_path, config, "-n", *off, timeout=300)
    assert "Nothing to be done" in again.stdout + again.stderr, again.stdout[-3000:]


def stat_is_fifo(p: Path) -> bool:
    import stat

    return stat.S_ISFIFO(p.lstat().st_mode)
