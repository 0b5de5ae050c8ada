"""Failures and recovery, with the real reference solver.

* Under --keep-going a failing scene (an impossible event budget) is marked
  ``failed`` in the CSV -- not missing, not zero -- while the others finish; the
  next start re-runs the failed scene and nothing else.
* A campaign killed in the middle (SIGKILL to Snakemake and its jobs) and started
  again recomputes only the unfinished scenes: no finished result is recomputed
  (same mtime, one attempt in its log) and no partial file is taken as finished.
"""
from __future__ import annotations

import base64
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
from wfhelpers import CONFIGS, job_counts, run_snakemake, snakemake_cmd  # noqa: E402

from analysis.campaign import read_result  # noqa: E402


def _results(root: Path) -> dict[Path, int]:
    return {p: p.stat().st_mtime_ns for p in root.rglob("result.json")}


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
    assert rec["scene"]["reference"]["max_events_per_period"] == 1 and rec["git_revision"]
    html = (root / "comparison.html").read_text()
    assert bad["scene_id"].iloc[0] in html  # the report lists it

    before = _results(root)
    proc2 = run_snakemake(tmp_path, CONFIGS / "fail.yaml", "--cores", "2", "--keep-going", timeout=600)
    assert proc2.returncode == 0, proc2.stderr[-4000:]
    assert job_counts(proc2.stdout + proc2.stderr).get("reference_scene") == 1
    after = _results(root)
    failed_path = root / bad["scene_id"].iloc[0] / "result.json"
    for p, m in before.items():
        if p == failed_path:
            assert after[p] != m  # re-run
        else:
            assert after[p] == m and _attempts(p) == 1  # untouched
    rec2 = read_result(failed_path)
    assert rec2["failure_id"] != rec["failure_id"]
    assert rec["attempt"] == 1 and rec2["attempt"] == 2
    history = sorted((failed_path.parent / "failures").glob("*.json"))
    assert len(history) == 2  # both failures kept
    assert {read_result(h)["failure_id"] for h in history} == {rec["failure_id"], rec2["failure_id"]}
    df2 = pd.read_csv(root / "campaign.csv")
    assert list(df2.loc[df2["reference_max_events_per_period"] == 1, "status"]) == ["failed"]

    # with retry_failed: false the failed scene is left alone
    proc3 = run_snakemake(tmp_path, CONFIGS / "fail.yaml", "--cores", "2", "--dry-run",
                          "--config", "retry_failed=False", timeout=300)
    assert proc3.returncode == 0 and "Nothing to be done" in proc3.stdout + proc3.stderr, proc3.stdout[-3000:]


def _incomplete_outputs(workdir: Path) -> set[Path]:
    """Outputs Snakemake had marked as incomplete (jobs started, not finished) when it died."""
    inc = workdir / ".snakemake" / "incomplete"
    out = set()
    if not inc.exists():
        return out
    for f in inc.rglob("*"):
        if not f.is_file() or f.name == "migration_underway":
            continue
        parts = [p.lstrip("@") for p in f.relative_to(inc).parts]
        try:
            out.add((workdir / base64.urlsafe_b64decode("".join(parts)).decode()).resolve())
        except (ValueError, UnicodeDecodeError):
            continue
    return out


def test_killed_campaign_restarts_with_only_unfinished_scenes(tmp_path):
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
            time.sleep(0.05)
        else:
            pytest.fail("no result appeared within 300 s")
        # Snakemake and every job it started (jobs may run in sessions of their own), like a power cut
        import psutil

        victims = psutil.Process(proc.pid).children(recursive=True)
        os.killpg(proc.pid, signal.SIGKILL)
        for v in victims:
            try:
                v.kill()
            except psutil.NoSuchProcess:
                pass
        psutil.wait_procs(victims, timeout=30)
    finally:
        proc.wait(timeout=60)
        log.close()
    assert len(list(root.rglob("result.json"))) < 8, "killed too late to test anything"

    present = _results(root)
    incomplete = _incomplete_outputs(tmp_path)
    finished = {p: m for p, m in present.items() if p.resolve() not in incomplete}
    assert len(finished) >= 2
    for p in present:  # whatever is on disk under the final name is a complete record
        assert read_result(p) is not None, p
    # leave a partial file where a killed write could have left one; it must not count
    scene_dirs = {p.parent for p in root.rglob("scene.log")}
    unfinished_dirs = [d for d in scene_dirs if d / "result.json" not in finished]
    for d in unfinished_dirs:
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
    assert job_counts(proc2.stdout + proc2.stderr).get("reference_scene") == 8 - len(finished)

    after = _results(root)
    assert len(after) == 8
    for p, m in finished.items():
        assert after[p] == m, f"finished result recomputed: {p}"
        assert _attempts(p) == 1
    for p in after:
        if p not in finished:
            assert read_result(p)["status"] == "ok"
    df = pd.read_csv(root / "campaign.csv")
    assert len(df) == 8 and (df["status"] == "ok").all()
    assert df["beta"].notna().all() and all(math.isfinite(b) for b in df["beta"])
