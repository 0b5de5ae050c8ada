"""Reliability, fourth round (issue 34): each mechanism that a hostile probe found failing, as a
test that reproduces it (docs/reliability/round4.md has the inventory)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PY = sys.executable


def _env():
    return {**os.environ, "PYTHONPATH": str(REPO)}


def one_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in text, text
    return lines[0]


# --------------------------------------------------------------------------- the YAML 1.1 forms


@pytest.mark.parametrize("text, says", [
    ("N: 010", "YAML 1.1 octal"),
    ("N: 0o10", "YAML 1.2 octal"),
    ("retry_failed: no", "YAML 1.1 boolean (false"),
    ("retry_failed: On", "YAML 1.1 boolean (true"),
    ("yes: 3", "YAML 1.1 boolean (true"),
    ("N: 1_000", "digit separator"),
    ("a: 1_0.5", "digit separator"),
])
def test_yaml_forms_that_1_1_and_1_2_read_differently_are_refused_by_name(text, says):
    from analysis.yamlio import YamlError, load_yaml

    with pytest.raises(YamlError) as exc:
        load_yaml(text, "c.yaml")
    assert says in str(exc.value) and str(exc.value).startswith("c.yaml: ") and "line 1" in str(exc.value)


def test_yaml_reads_1_2_floats_and_keeps_what_both_agree_on():
    from analysis.yamlio import load_yaml

    assert load_yaml("a: 1e5\nb: 1.0e5\nc: -.5E-3\nd: 1.0e+5\ne: '1e5'\nf: true\ng: 'no'\nh: 0x10\ni: 010.5") == {
        "a": 1e5, "b": 1e5, "c": -5e-4, "d": 1e5, "e": "1e5", "f": True, "g": "no", "h": 16, "i": 10.5}


def test_bad_yaml_1_1_boolean_in_a_configfile_is_refused_by_snakemake_in_one_line(tmp_path):
    """Snakemake reads a --configfile leniently (`no` is False); the workflow reads it again strictly."""
    cfg = (REPO / "tests" / "configs" / "tiny.yaml").read_text().replace("retry_failed: true", "retry_failed: no")
    (tmp_path / "c.yaml").write_text(cfg)
    smk = Path(PY).parent / "snakemake"
    p = subprocess.run([str(smk), "-s", str(REPO / "Snakefile"), "--configfile", "c.yaml", "-n", "--cores", "1"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300, env=_env())
    assert p.returncode != 0 and "YAML 1.1 boolean" in p.stdout + p.stderr, p.stderr[-2000:]
    assert "Traceback" not in p.stdout + p.stderr


# --------------------------------------------------------------------------- 2: batch listings


def _batch(tmp_path, n=3):
    from analysis.scene import Scene

    scenes = [{"scene_id": f"reference/w{w}", "scene": Scene.from_dict(
        {"N": 8, "omega": w, "a": 2.0, "transient": 1, "measure": 2, "samples_per_period": 10}).to_dict()}
        for w in (0.9, 1.0, 1.1)[:n]]
    root = tmp_path / "results" / "c"
    return scenes, root, root / "batches" / "reference-000000000000" / "manifest.json"


def _edit(path: Path) -> None:
    from analysis.campaign import physics_checksum
    from analysis.io import write_json_atomic

    rec = json.loads(path.read_text())
    rec["result"]["beta"] = 0.123456  # valid, with its checksum recomputed
    rec["physics_sha256"] = physics_checksum(rec)
    write_json_atomic(path, rec)


def _listing_deleted(batch_dir: Path) -> None:
    (batch_dir / "checksums.json").unlink()
    (batch_dir / "manifest.json").unlink()  # what Snakemake does before the rerun


def _listing_emptied(batch_dir: Path) -> None:
    (batch_dir / "checksums.json").write_text('{"scenes": {}}')


def _listing_garbled(batch_dir: Path) -> None:
    (batch_dir / "checksums.json").write_text('{"scenes": {"reference/w1.0": ')


@pytest.mark.parametrize("damage", [_listing_deleted, _listing_emptied, _listing_garbled])
def test_damaged_listing_never_vouches_for_an_edited_record(tmp_path, damage, capfd):
    """An edited record whose batch listing is deleted (Snakemake then deletes the manifest too),
    emptied or garbled is caught by its own checksum file, moved aside and recomputed; the listing's
    fault is said in one line, at parse time and in the batch log."""
    from analysis.campaign import check_campaign, read_result, run_batch
    from analysis.scene import Scene

    scenes, root, manifest = _batch(tmp_path)
    run_batch(scenes, root, manifest, campaign="c", batch="b", repo=REPO)
    target = root / scenes[1]["scene_id"] / "result.json"
    _edit(target)
    damage(manifest.parent)
    objs = {s["scene_id"]: Scene.from_dict(s["scene"]) for s in scenes}
    faults: list = []
    _, damaged = check_campaign([("reference-000000000000", list(objs))], objs, root, faults=faults)
    assert [(d[0], d[1]) for d in damaged] == [(scenes[1]["scene_id"], "changed")]
    if damage is not _listing_deleted:
        assert len(faults) == 1 and "checksums.json" in faults[0][1] and "\n" not in faults[0][1]
    capfd.readouterr()
    summary = run_batch(scenes, root, manifest, campaign="c", batch="b", repo=REPO)
    assert (summary["computed"], summary["kept"]) == (1, 2)
    assert read_result(target)["result"]["beta"] != 0.123456
    assert list((target.parent / "quarantine").glob("*-changed-reason.json"))
    if damage is not _listing_deleted:
        assert "checksums.json is" in capfd.readouterr().err


def test_damaged_listing_and_no_checksum_file_means_recomputed(tmp_path):
    """A record that neither a (damaged) listing nor a checksum file vouches for is unlisted:
    moved aside and recomputed; its batch-mates with checksum files are kept."""
    from analysis.campaign import check_campaign, run_batch
    from analysis.campaign.records import sidecar_path
    from analysis.scene import Scene

    scenes, root, manifest = _batch(tmp_path)
    run_batch(scenes, root, manifest, campaign="c", batch="b", repo=REPO)
    target = root / scenes[0]["scene_id"] / "result.json"
    _edit(target)
    sidecar_path(target).unlink()
    _listing_emptied(manifest.parent)
    objs = {s["scene_id"]: Scene.from_dict(s["scene"]) for s in scenes}
    _, damaged = check_campaign([("reference-000000000000", list(objs))], objs, root)
    assert [(d[0], d[1]) for d in damaged] == [(scenes[0]["scene_id"], "unlisted")]
    summary = run_batch(scenes, root, manifest, campaign="c", batch="b", repo=REPO)
    assert (summary["computed"], summary["kept"]) == (1, 2)
    assert check_campaign([("reference-000000000000", list(objs))], objs, root)[1] == []


def test_damaged_checksum_file_alone_reruns_its_record(tmp_path):
    from analysis.campaign import check_campaign, run_batch
    from analysis.campaign.records import sidecar_path
    from analysis.scene import Scene

    scenes, root, manifest = _batch(tmp_path, 2)
    run_batch(scenes, root, manifest, campaign="c", batch="b", repo=REPO)
    target = root / scenes[0]["scene_id"] / "result.json"
    sidecar_path(target).write_text("garbage\n")
    objs = {s["scene_id"]: Scene.from_dict(s["scene"]) for s in scenes}
    _, damaged = check_campaign([("reference-000000000000", list(objs))], objs, root)
    assert [(d[0], d[1]) for d in damaged] == [(scenes[0]["scene_id"], "changed")]
    assert "nothing readable" in damaged[0][2]


# --------------------------------------------------------------------------- 8: the CPU budget


def test_campaign_over_its_confirmed_cpu_hours_is_refused_before_any_job(tmp_path):
    """A real run of a campaign estimated above confirm_cpu_hours stops before its first job, in
    one line with the estimate and the key to raise; a dry run says the estimate and runs."""
    cfg = (REPO / "tests" / "configs" / "tiny.yaml").read_text() + "confirm_cpu_hours: 1.0e-5\n"
    (tmp_path / "c.yaml").write_text(cfg)
    smk = [str(Path(PY).parent / "snakemake"), "-s", str(REPO / "Snakefile"), "--configfile", "c.yaml",
           "--cores", "1"]
    dry = subprocess.run(smk + ["-n"], cwd=tmp_path, capture_output=True, text=True, timeout=300, env=_env())
    assert dry.returncode == 0 and "13 to compute, estimated at" in dry.stderr, dry.stderr[-2000:]
    p = subprocess.run(smk, cwd=tmp_path, capture_output=True, text=True, timeout=300, env=_env())
    out = p.stdout + p.stderr
    assert p.returncode != 0 and "above confirm_cpu_hours = 1e-05" in out and "--config confirm_cpu_hours=" in out
    assert "Traceback" not in out and not (tmp_path / "results").exists()  # nothing ran
    (tmp_path / "c.yaml").write_text(cfg.replace("confirm_cpu_hours: 1.0e-5", "confirm_cpu_hours: 1"))
    cli = subprocess.run([PY, "-m", "analysis.campaign", "c.yaml"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=120, env=_env())
    assert cli.returncode == 0 and "estimated CPU time of all its scenes" in cli.stdout
    assert "would be refused" not in cli.stdout


def test_budget_refuses_a_campaign_of_years_naming_the_key():
    from analysis.campaign import BudgetError, check_budget

    check_budget("c", 23 * 3600.0, 24, 10)  # below: nothing said
    with pytest.raises(BudgetError) as exc:
        check_budget("c", 3 * 365.25 * 86400, 24, 10**6)
    need = -(-3 * 365.25 * 24 * 11 // 10)  # the estimate in hours with a 10 % margin, rounded up
    assert "3 years of CPU time" in str(exc.value) and f"confirm_cpu_hours={need:.0f}" in str(exc.value)


def test_status_says_done_cpu_spent_and_an_estimated_end():
    import pandas as pd

    from analysis.campaign import cpu_estimate, load_campaign, resolve_config, status_line

    camp = load_campaign(resolve_config([REPO / "tests" / "configs" / "tiny.yaml"]))
    ids = [r.scene_id for r in camp.rows]
    t0 = pd.Timestamp("2026-01-01T00:00:00Z")
    scenes = pd.DataFrame({"scene_id": ids, "status": ["ok", "failed"] + ["missing"] * (len(ids) - 2),
                           "cpu_seconds": [2.0, 3.0] + [None] * (len(ids) - 2),
                           "finished_at": [str(t0), str(t0 + pd.Timedelta(seconds=10))] + [None] * (len(ids) - 2)})
    now = (t0 + pd.Timedelta(seconds=10)).timestamp()
    line = status_line("tiny", scenes, camp.rows, {}, now=now)
    assert line.startswith(f"campaign tiny: 2/{len(ids)} scenes done; 5 s of CPU time spent")
    left = cpu_estimate(camp.rows, {}, ids[:2])
    rate = cpu_estimate(camp.rows[:2], {}) / 10.0
    import time
    assert time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(now + left / rate)) in line


# --------------------------------------------------------------------------- 7: command lines


@pytest.mark.parametrize("opts", [["--aggregate", "--status", "--csv"], ["--status", "--csv"], ["--csv", "--aggregate"]])
def test_campaign_cli_refuses_conflicting_options(opts, tmp_path):
    p = subprocess.run([PY, "-m", "analysis.campaign", str(REPO / "tests" / "configs" / "tiny.yaml"), *opts],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120, env=_env())
    assert p.returncode == 2 and "conflict" in p.stderr.splitlines()[-1] and p.stdout == ""
    assert not (tmp_path / "results").exists()


# --------------------------------------------------------------------------- 1: publishing a study cell

STUB = '''import io, json, sys, zipfile
from pathlib import Path
target = Path(sys.argv[-1])
runs = Path(__file__).with_name("runs.txt")
runs.write_text(runs.read_text() + target.parent.name + "\\n" if runs.exists() else target.parent.name + "\\n")
if "fail" in target.parent.name:
    sys.exit(1)
target.parent.mkdir(parents=True, exist_ok=True)
buf = io.BytesIO()
with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
    z.writestr("z.npy", bytes(range(256)) * 400)
(target.parent / "heights.npz").write_bytes(buf.getvalue())
target.write_text(json.dumps({"id": target.parent.name, "status": "ok"}))
'''


@pytest.fixture
def study(tmp_path, monkeypatch):
    """A worktree root (results/, a snakemake stub) and a checkout to publish into."""
    root, checkout = tmp_path / "wt", tmp_path / "checkout"
    for d in (root / "analysis", checkout):
        d.mkdir(parents=True)
    (root / "Snakefile").write_text("")
    (root / "config.yaml").write_text("{}\n")
    (root / "stub.py").write_text(STUB)
    smk = root / "snakemake"
    smk.write_text(f"#!/bin/sh\nexec {PY} {root / 'stub.py'} \"$@\"\n")
    smk.chmod(0o755)
    for args in (["init", "-q"], ["config", "user.email", "t@t"], ["config", "user.name", "t"],
                 ["commit", "-q", "--allow-empty", "-m", "start"]):
        subprocess.run(["git", "-C", str(checkout), *args], check=True, capture_output=True)
    monkeypatch.chdir(root)
    return root, checkout


def _publish(study, *ids, **kw):
    from analysis import publish

    root, checkout = study
    argv = ["--study", "quasi2d_dispersion2", "--publish", str(checkout), "--only", " ".join(ids),
            "--snakemake", str(root / "snakemake")]
    for k, v in kw.items():
        argv += [f"--{k}", str(v)]
    return publish.main(argv)


def _runs(study) -> list[str]:
    p = study[0] / "runs.txt"
    return p.read_text().split() if p.exists() else []


def _head(study, pid) -> dict:
    from analysis.publish import committed

    return committed(study[1], f"studies/quasi2d_dispersion2/points/{pid}")


def test_publish_commits_a_point_and_a_rerun_runs_and_commits_nothing(study, capsys):
    from analysis.publish import dirty

    assert _publish(study, "p1") == 0
    assert set(_head(study, "p1")) == {"summary.json", "heights.npz"} and _runs(study) == ["p1"]
    n = subprocess.run(["git", "-C", str(study[1]), "rev-list", "--count", "HEAD"], capture_output=True, text=True).stdout
    assert _publish(study, "p1") == 0 and _runs(study) == ["p1"]
    assert subprocess.run(["git", "-C", str(study[1]), "rev-list", "--count", "HEAD"],
                          capture_output=True, text=True).stdout == n
    assert "p1 already published" in capsys.readouterr().out
    assert dirty(study[1], "studies") == []


STUB_3D = STUB.replace('(target.parent / "heights.npz")', '(target.parent / "surface.npz")') + '''
(target.parent / "surface.png").write_bytes(b"\\x89PNG\\r\\n\\x1a\\n" + b"x" * 50 + b"IEND\\xaeB`\\x82")
(target.parent / "argv.txt").write_text(" ".join(sys.argv[1:]))
'''


def test_publish_of_3d_cells_commits_their_surface_and_picture_with_the_ranks_asked(study):
    """The 3D study's cells (bizon3d): results/bizon3d/cells/<id>/ -> studies/bizon3d/cells/<id>/,
    the surface, its picture and the summary; --ranks reaches Snakemake as the plan's ranks."""
    from analysis import publish
    from analysis.publish import committed

    root, checkout = study
    (root / "stub.py").write_text(STUB_3D)
    argv = ["--study", "bizon3d", "--publish", str(checkout), "--only", "g_s1", "--snakemake",
            str(root / "snakemake"), "--ranks", "1"]
    assert publish.main(argv) == 0
    assert set(committed(checkout, "studies/bizon3d/cells/g_s1")) == {"summary.json", "surface.npz", "surface.png"}
    called = (root / "results" / "bizon3d" / "cells" / "g_s1" / "argv.txt").read_text()
    assert "--config layer3d={study_nprocs: 1}" in called and called.endswith("results/bizon3d/cells/g_s1/summary.json")
    # a truncated picture is not intact: nothing new is committed, the run fails in one line
    png = root / "results" / "bizon3d" / "cells" / "g_s1" / "surface.png"
    png.write_bytes(png.read_bytes()[:20])
    (root / "results" / "bizon3d" / "cells" / "g_s1" / "summary.json").write_text('{"id": "g_s1", "v": 2}')
    assert publish.main(argv) == 0  # already published: the committed files are intact
    assert committed(checkout, "studies/bizon3d/cells/g_s1")["surface.png"]


@pytest.mark.parametrize("study_name, ranks, why", [("quasi2d_dispersion2", "2", "run on one rank"),
                                                      ("bizon3d", "0", "from 1 to 4096")])
def test_publish_refuses_ranks_it_cannot_use(study, capsys, study_name, ranks, why):
    from analysis import publish

    root, checkout = study
    assert publish.main(["--study", study_name, "--publish", str(checkout), "--only", "x",
                         "--ranks", ranks]) == 2
    assert why in capsys.readouterr().err.splitlines()[-1]


def test_publish_on_a_full_disk_fails_in_one_line_and_commits_nothing(study, capsys, monkeypatch):
    import errno

    from analysis import io as aio
    from analysis import publish
    from analysis.publish import dirty

    real = aio.write_bytes_atomic

    def full(path, data, **kw):
        if Path(path).name == "heights.npz":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, data, **kw)

    monkeypatch.setattr(publish, "write_bytes_atomic", full)
    assert _publish(study, "p1") == 2
    err = one_line(capsys.readouterr().err)
    assert "No space left on device" in err and "p1" in err
    assert _head(study, "p1") == {} and dirty(study[1], "studies") == []  # nothing committed, nothing left
    monkeypatch.setattr(publish, "write_bytes_atomic", real)
    assert _publish(study, "p1") == 0 and set(_head(study, "p1")) == {"summary.json", "heights.npz"}
    assert _runs(study) == ["p1"]  # the cell ran once: its intact source was published the second time


def test_publish_interrupted_between_copy_and_commit_is_finished_or_undone(study, capsys):
    from analysis.publish import dirty

    root, checkout = study
    assert _publish(study, "p1") == 0
    dest = checkout / "studies" / "quasi2d_dispersion2" / "points"
    # killed after its copy, before its commit: the files are there, not committed
    src = root / "results" / "quasi2d_dispersion2" / "points" / "p1"
    (root / "results" / "quasi2d_dispersion2" / "points" / "p2").mkdir()
    for f in src.iterdir():
        (src.parent / "p2" / f.name).write_bytes(f.read_bytes())
    (dest / "p2").mkdir()
    (dest / "p2" / "summary.json").write_bytes((src / "summary.json").read_bytes())
    assert _publish(study, "p2") == 0  # finished from its intact source, nothing run
    assert set(_head(study, "p2")) == {"summary.json", "heights.npz"} and _runs(study) == ["p1"]
    # a kill mid-copy of a point whose source is gone: undone
    (dest / "fail3").mkdir()
    (dest / "fail3" / ".heights.npz.1.ab.partial").write_bytes(b"PK\x03\x04")
    (dest / "fail3" / "summary.json").write_text('{"id": "fail3"}')
    assert _publish(study, "fail3") == 1  # its cell fails (the stub): nothing to publish
    assert not (dest / "fail3").exists() and dirty(checkout, "studies") == []
    assert "fail3: an interrupted publish undone" in capsys.readouterr().out


def test_publish_of_a_damaged_commit_is_redone_from_its_intact_source(study):
    root, checkout = study
    assert _publish(study, "p1") == 0
    heights = checkout / "studies" / "quasi2d_dispersion2" / "points" / "p1" / "heights.npz"
    good = heights.read_bytes()
    heights.write_bytes(good[: len(good) // 2])  # what `cp` left on a full disk, committed as published
    subprocess.run(["git", "-C", str(checkout), "commit", "-qam", "partial"], check=True)
    assert _publish(study, "p1") == 0 and heights.read_bytes() == good
    assert _runs(study) == ["p1"]
    heights.write_bytes(b"")  # a damaged working copy, source gone: restored from the commit
    import shutil

    shutil.rmtree(root / "results")
    assert _publish(study, "p1") == 0 and heights.read_bytes() == good and _runs(study) == ["p1"]


def test_publish_refuses_a_lock_it_cannot_take_and_a_commit_that_fails(study, capsys, monkeypatch):
    import fcntl

    from analysis import publish

    lock = study[0] / "lock"
    with open(lock, "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        monkeypatch.setattr(publish, "LOCK_WAIT", 0.2)
        assert _publish(study, "p1", lock=lock) == 2
    assert "could not take the lock" in one_line(capsys.readouterr().err) and _runs(study) == []
    assert _publish(study, "p1", lock=study[0] / "no" / "lock") == 2
    assert "cannot open the lock" in one_line(capsys.readouterr().err)
    index_lock = study[1] / ".git" / "index.lock"
    index_lock.write_text("")  # another git process, forever
    monkeypatch.setattr(publish, "COMMIT_TRIES", 2)
    monkeypatch.setattr(publish, "COMMIT_PAUSE", 0.0)
    assert _publish(study, "p1") == 2
    assert "could not commit" in one_line(capsys.readouterr().err) and _head(study, "p1") == {}
    index_lock.unlink()
    assert _publish(study, "p1") == 0 and set(_head(study, "p1")) == {"summary.json", "heights.npz"}


@pytest.mark.parametrize("env, args, says", [
    ({"STUDY": "quasi2d_dispersoin2"}, [], "unknown study 'quasi2d_dispersoin2'"),
    ({}, ["a", "b"], "usage:"),
    ({"STOP_AT": "25:00"}, [], "STOP_AT must be HH:MM"),
    ({"LOCK": "/nonexistent/lock"}, ["."], "cannot open the lock"),
    ({}, ["/"], "is not a git work tree"),
])
def test_run_sh_refuses_bad_settings_in_one_line_before_any_work(env, args, says, tmp_path):
    p = subprocess.run([str(REPO / "studies" / "quasi2d_dispersion" / "run.sh"), *args], cwd=REPO,
                       capture_output=True, text=True, timeout=120, env={**os.environ, "ONLY": "", **env})
    assert p.returncode == 2 and says in one_line(p.stderr), p.stderr


def test_run_sh_outside_the_repository_root_is_refused_in_one_line(tmp_path):
    p = subprocess.run([str(REPO / "studies" / "quasi2d_dispersion2" / "run.sh")], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120, env={**os.environ, "ONLY": ""})
    assert p.returncode == 2 and "run from the root of a worktree" in one_line(p.stderr)


# --------------------------------------------------------------------------- 4, 5: stored study files

CELL = REPO / "studies" / "quasi2d_dispersion2" / "points" / "N10_w0.8_G3_W470_s1"


@pytest.fixture
def cell(tmp_path):
    import shutil

    d = tmp_path / "points" / CELL.name
    shutil.copytree(CELL, d)
    return d


def _zip_bomb(p: Path):
    import zipfile

    with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("h_centi_d.npy", b"\0" * (1_500_000_000 // 1000))  # 1.5 MB of zeros
    # declare 1.5 GB: the zip's directory, not the data, says how much it unpacks to
    raw = bytearray(p.read_bytes())
    import struct
    cd = raw.rfind(b"PK\x01\x02")
    struct.pack_into("<I", raw, cd + 24, 1_500_000_000)
    p.write_bytes(bytes(raw))


def _npz(p: Path, **arrays):
    import numpy as np

    np.savez(p, **arrays)


def _mutate_summary(d: Path, fn):
    s = json.loads((d / "summary.json").read_text())
    s = fn(s)
    (d / "summary.json").write_text(json.dumps(s))


def _set(path, value):
    def fn(s):
        node = s
        for k in path[:-1]:
            node = node[k]
        if value is KeyError:
            del node[path[-1]]
        else:
            node[path[-1]] = value
        return s
    return fn


DAMAGED_CELLS = {
    "summary truncated": (lambda d: (d / "summary.json").write_bytes((d / "summary.json").read_bytes()[:100]), "not JSON"),
    "summary empty": (lambda d: (d / "summary.json").write_bytes(b""), "empty"),
    "summary a FIFO": (lambda d: ((d / "summary.json").unlink(), os.mkfifo(d / "summary.json")), "FIFO"),
    "summary a list": (lambda d: (d / "summary.json").write_text("[1, 2]"), "JSON list, not a cell summary"),
    "summary without params": (lambda d: _mutate_summary(d, _set(["params"], KeyError)), "no params"),
    "string lambda": (lambda d: _mutate_summary(d, _set(["lambda_measured"], "46.5")), "lambda_measured = '46.5'"),
    "negative width": (lambda d: _mutate_summary(d, _set(["params", "width"], -470.0)), "params.width = -470.0"),
    "huge width": (lambda d: _mutate_summary(d, _set(["params", "width"], 1e300)), "params.width = 1e+300"),
    "copied folder (id is not the folder)": (lambda d: _mutate_summary(d, _set(["id"], "N10_w0.8_G3_W470_s2")),
                                             "is not its folder's name"),
    "strobe truncated": (lambda d: (d / "strobe.npz").write_bytes((d / "strobe.npz").read_bytes()[:5000]),
                         "not a whole npz"),
    "strobe empty": (lambda d: (d / "strobe.npz").write_bytes(b""), "empty"),
    "strobe a FIFO": (lambda d: ((d / "strobe.npz").unlink(), os.mkfifo(d / "strobe.npz")), "FIFO"),
    "strobe a zip bomb": (lambda d: _zip_bomb(d / "strobe.npz"), "would unpack to 1.5 GB"),
    "strobe a pickle": (lambda d: _npz(d / "strobe.npz", h_centi_d=__import__("numpy").array([{}], dtype=object)),
                        "Python objects"),
    "strobe of another width": (lambda d: _npz(d / "strobe.npz", h_centi_d=__import__("numpy").zeros((100, 200), "i2"),
                                               scale=1.0, spp=20, t=__import__("numpy").zeros(100)),
                                "200 columns, its summary's width is 470"),
    "strobe of float heights": (lambda d: _npz(d / "strobe.npz", h_centi_d=__import__("numpy").zeros((100, 470)),
                                               scale=1.0, spp=20, t=__import__("numpy").zeros(100)), "dtype float64"),
    "heights with frames that disagree": (lambda d: _npz(d / "heights.npz",
                                                         z_centi_d=__import__("numpy").zeros((4, 100, 470, 6), "i2"),
                                                         scale=1.0, phases=__import__("numpy").arange(4), spp=20,
                                                         t=__import__("numpy").zeros(99), width=470.0), "frames"),
}


@pytest.mark.parametrize("what", list(DAMAGED_CELLS))
def test_damaged_cell_is_left_out_in_one_line_naming_it(what, cell):
    from analysis.studyfiles import load_cells

    damage, says = DAMAGED_CELLS[what]
    cells, refused = load_cells([cell.parent], files=("strobe.npz", "heights.npz"))
    assert len(cells) == 1 and refused == []  # the intact cell reads
    damage(cell)
    cells, refused = load_cells([cell.parent], files=("strobe.npz", "heights.npz"))
    assert cells == [] and len(refused) == 1, refused
    assert refused[0].startswith(f"cell {cell.name} left out: {cell}") and says in refused[0], refused[0]
    assert "\n" not in refused[0]


def test_duplicate_cell_ids_are_refused_and_the_readers_check_the_arrays(cell):
    import shutil

    from analysis.studyfiles import StudyFileError, load_cells, read_heights, read_strobe, read_summary

    other = cell.parent.parent / "more" / cell.name
    shutil.copytree(cell, other)
    cells, refused = load_cells([cell.parent, other.parent])
    assert [d for d, _ in cells] == [cell] and "given twice" in refused[0]
    s = read_summary(cell / "summary.json", cell.name)
    assert read_strobe(cell / "strobe.npz", s)["h_centi_d"].shape == (100, 470)
    assert read_heights(cell / "heights.npz", s)["z_centi_d"].shape == (4, 100, 470, 6)
    with pytest.raises(StudyFileError, match="no such file"):
        read_summary(cell / "nothing.json")


# --------------------------------------------------------------------------- 3: parse-time bounds


def test_campaign_of_too_many_scenes_or_trajectories_is_refused_naming_the_key(monkeypatch):
    from analysis.campaign import ConfigError, grid, load_campaign, resolve_config

    cfg = resolve_config([REPO / "tests" / "configs" / "tiny.yaml"])
    built = []
    real = grid.expand_grid
    monkeypatch.setattr(grid, "expand_grid", lambda i, *a: built.append(i) or real(i, *a))
    monkeypatch.setattr(grid, "MAX_SCENES", 10)  # grids of 9, 4 and 2 scenes
    with pytest.raises(ConfigError, match=r"grids: .*a campaign of at most 10 scenes"):
        load_campaign(cfg)
    assert built == [0, 1]  # the grid after the one that went over is never built
    monkeypatch.setattr(grid, "MAX_SCENES", 10**6)
    monkeypatch.setattr(grid, "MAX_TRAJECTORIES", 0)
    with pytest.raises(ConfigError, match=r"trajectories: got '1 trajectories'; allowed: at most 0"):
        load_campaign(cfg)


def test_study_section_is_not_planned_for_a_target_that_does_not_need_it(tmp_path):
    """A study row that its plan refuses (or would take hours to expand) does not stop or slow
    `snakemake -n` of a 1D campaign; asked for, it is refused naming its key."""
    cfg = (REPO / "tests" / "configs" / "tiny.yaml").read_text() + (
        "quasi2d_dispersion2:\n  rows:\n"
        "    - {row: hysteresis, omega: 1.0, N: 10, width: 190, gamma_ramp: [2.0, 3.0, 9.313225746154785e-10],"
        " periods_per_step: 24}\n")
    (tmp_path / "c.yaml").write_text(cfg)
    smk = [str(Path(PY).parent / "snakemake"), "-s", str(REPO / "Snakefile"), "--configfile", "c.yaml",
           "--cores", "1", "-n"]
    p = subprocess.run(smk, cwd=tmp_path, capture_output=True, text=True, timeout=300, env=_env())
    assert p.returncode == 0 and "gamma_ramp" not in p.stdout + p.stderr, p.stderr[-2000:]
    target = "results/quasi2d_dispersion2/points/N10_w1_G2to3by9.313225746154785e-10_W190_s1_ramp24/summary.json"
    p = subprocess.run(smk + [target], cwd=tmp_path, capture_output=True, text=True, timeout=300, env=_env())
    assert p.returncode != 0
    assert "quasi2d_dispersion2: rows[0]: gamma_ramp: (top - start)/step = 1.07e+09 steps, at most 1000" in p.stdout + p.stderr


@pytest.mark.parametrize("row, says", [
    ({"row": "h", "omega": 1.0, "N": 10, "width": 190, "gamma_ramp": [2.0, 3.0, 2.0**-30], "periods_per_step": 24},
     "rows[0]: gamma_ramp: (top - start)/step = 1.07e+09 steps, at most 1000"),
    ({"row": "h", "omega": 1.0, "N": 10, "width": 190, "gamma_ramp": [2.0, 3.2, 0.1], "periods_per_step": 10**11},
     "rows[0]: periods_per_step must be a whole number in [24, 1000000]"),
    ({"row": "f", "omega": list(range(1, 200)), "gamma": list(range(1, 200)), "seeds": [1, 2, 3]},
     "rows[0]: seeds x N x omega x gamma = 118803 points"),
    ({"row": "f", "omega": 1.0, "gamma": 3.0, "measure": 1e11}, "transient + measure must be at most 1000000"),
    ({"row": "f", "omega": 1.0, "gamma": 3.0, "width": 1e30}, "width must be at most 100000"),
    ({"row": "f", "omega": 1.0, "gamma": 3.0, "N": 10**9}, "N must be at most 10000"),
])
def test_study_plan_refuses_unbounded_counts_naming_the_key(row, says):
    from analysis.studies.dispersion1.plan import StudyError
    from analysis.studies.dispersion2 import plan as P
    from analysis.study_config import section

    with pytest.raises(StudyError) as exc:  # refused before a value is built (else: 1e9 values)
        P.plan(dict(section("quasi2d_dispersion2"), rows=[row]))
    assert says in str(exc.value) and str(exc.value).startswith("quasi2d_dispersion2: rows[0]: ")


# --------------------------------------------------------------------------- 6, 7: study command lines


def _module(args, cwd, module):
    return subprocess.run([PY, "-m", module, *args], cwd=cwd, capture_output=True, text=True, timeout=300,
                          env=_env())


def test_verdicts2_check_that_loaded_nothing_fails(tmp_path):
    (tmp_path / "points").mkdir()
    (tmp_path / "first").mkdir()
    (tmp_path / "reclassify.json").write_text("[]")
    page = tmp_path / "README.md"
    page.write_text((REPO / "README.md").read_text())
    p = _module(["--points", "points", "--first", "first", "--reclassify", "reclassify.json", "--readme", "README.md",
                 "--check"], tmp_path, "analysis.quasi2d.verdicts2_report")
    assert p.returncode == 1 and "no cell of points or first was loaded" in one_line(p.stderr), p.stderr
    assert page.read_text() == (REPO / "README.md").read_text()


@pytest.mark.parametrize("args, says", [
    (["--out", "README.md"], "--out: README.md exists and is not a folder"),
    (["--reclassify", "nothing.json"], "--reclassify: nothing.json is not a file"),
    (["--config", "nothing.yaml"], "--config: nothing.yaml is not a file"),
    (["--check"], "--check needs --readme"),
])
def test_verdicts2_report_refuses_bad_arguments_before_any_work(args, says):
    p = _module(args, REPO, "analysis.quasi2d.verdicts2_report")
    assert p.returncode == 2 and says in one_line(p.stderr), p.stderr


def test_verdicts2_report_refuses_a_damaged_reclassification_in_one_line(tmp_path):
    (tmp_path / "r.json").write_text('{"rows": 3}')
    p = _module(["--reclassify", str(tmp_path / "r.json"), "--out", str(tmp_path / "out")], REPO,
                "analysis.quasi2d.verdicts2_report")
    assert p.returncode == 2 and "not a list of rows" in one_line(p.stderr), p.stderr
    assert not (tmp_path / "out" / "verdicts.md").exists()


def test_dispersion_report_check_of_no_cells_fails(tmp_path):
    (tmp_path / "points").mkdir()
    p = _module(["dispersion-report", "--points", str(tmp_path / "points"), "--out", str(tmp_path / "out"),
                 "--readme", "README.md", "docs/quasi2d/first_study.md", "--check"], REPO, "analysis.quasi2d")
    assert p.returncode == 1 and "--check: no cell" in one_line(p.stderr), p.stderr


@pytest.mark.parametrize("args, says", [
    (["plan", "--config", "nothing.yaml"], "--config: nothing.yaml is not a file"),
    (["run", "N0_nothing", "--config", "config.yaml"], "id: 'N0_nothing' is not a point"),
    (["collect", "--points", "nothing"], "--points: nothing is not a folder"),
])
def test_study2_refuses_bad_arguments_in_one_line(args, says):
    p = _module(args, REPO, "analysis.quasi2d.study2")
    assert p.returncode == 2 and says in one_line(p.stderr), p.stderr


def test_study2_plan_refuses_what_a_later_stage_would_refuse(tmp_path):
    (tmp_path / "c.yaml").write_text(
        "quasi2d_dispersion2:\n  rows:\n    - {row: h, omega: 1.0, N: 10, width: 190, gamma_ramp: [2.0, 3.2, 0.1],"
        " periods_per_step: 1e11}\n")
    p = _module(["plan", "--config", str(tmp_path / "c.yaml")], REPO, "analysis.quasi2d.study2")
    assert p.returncode == 2 and "rows[0]: periods_per_step must be a whole number in [24, 1000000]" in one_line(p.stderr)
    p = _module(["plan"], tmp_path, "analysis.quasi2d.study2")  # outside the repository root
    assert p.returncode == 2 and "run from the repository root" in one_line(p.stderr)


@pytest.mark.parametrize("args, says", [
    (["--doc", "nothing.md"], "--doc: nothing.md is not a file"),
    (["--config", "nothing.yaml"], "--config: nothing.yaml is not a file"),
    (["--results", "nothing"], "--results: nothing is not a folder"),
])
def test_readings_doc_refuses_bad_arguments_in_one_line(args, says):
    p = _module(args, REPO, "analysis.readings_doc")
    assert p.returncode == 2 and says in one_line(p.stderr), p.stderr


def test_readings_doc_refuses_an_unknown_reading_and_a_check_of_nothing(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text((REPO / "config.yaml").read_text() + "paper_readings:\n  readings: [no_such_reading]\n")
    p = _module(["--config", str(cfg)], REPO, "analysis.readings_doc")
    assert p.returncode == 2 and "no_such_reading" in one_line(p.stderr), p.stderr
    res = tmp_path / "res"
    res.mkdir()
    for name in ("rows", "scores", "curves"):
        (res / f"{name}.csv").write_text("scene_id,status\n")
    p = _module(["--results", str(res), "--check"], REPO, "analysis.readings_doc")
    assert p.returncode == 1 and "no rows or no scores were loaded" in one_line(p.stderr), p.stderr
