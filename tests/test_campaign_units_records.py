"""analysis.campaign.records in process: the record's two parts and its checksum, every problem
inspect_record can find (with its detail), quarantine and its reason file, and the attempt
tokens.  Expectations come from the rules in the module's docstrings (and independent hashlib /
json computations), not from numbers the code printed."""
from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from analysis.campaign import records as R
from analysis.io import write_json_atomic
from analysis.scene import Scene

PROV = {"attempt": 1, "git_revision": "abc", "git_dirty": False, "host": "h", "pid": 1,
        "started_at": "then", "finished_at": "now", "wall_seconds": 0.6, "cpu_seconds": 0.5}


def scene(**kw) -> Scene:
    return Scene.from_dict({"N": 6, "transient": 1, "measure": 2, "samples_per_period": 10, **kw})


def result(n=6, **extra) -> dict:
    out = {"beta": 0.5, "beta_err": 0.01, "beta_stat_err": 0.02, "beta_total_err": 0.03, "lambda": 12.5,
           "lambda_err": 0.5, "regime": "irregular", "events": 100, "method": "exact", "solver": "reference",
           "n_samples": 20, "zbar": [0.5] * n, "sigma": [0.1] * n, "zbar_err": [0.01] * n,
           "sigma_err": [0.02] * n}
    out.update(extra)
    return out


def ok_record(s=None, sid="reference/x", **res):
    s = s or scene()
    return R.make_record(status="ok", campaign="c", scene_id=sid, scene=s, result=result(s.N, **res),
                         error=None, provenance=PROV)


def failed_record(s=None, sid="reference/x"):
    s = s or scene()
    return R.make_record(status="failed", campaign="c", scene_id=sid, scene=s, result=None,
                         error={"type": "SimulationError", "message": "budget", "where": "event 3",
                                "traceback": "tb", "extra": 1},
                         provenance={**PROV, "failure_id": "0001"})


# --------------------------------------------------------------------------- the two parts


def test_canonical_bytes_sorted_keys_no_spaces_exact_floats_numpy_scalars():
    assert R.canonical_bytes({"b": 1, "a": [0.1, 2]}) == b'{"a":[0.1,2],"b":1}'
    assert R.canonical_bytes({"x": np.float64(0.1), "n": np.int64(3), "t": (1, 2)}) == b'{"n":3,"t":[1,2],"x":0.1}'
    assert R.canonical_bytes({"x": 1 / 3}) == ('{"x":' + repr(1 / 3) + "}").encode()


def test_physics_part_is_everything_but_provenance_and_checksum():
    rec = {"record": 1, "status": "ok", "provenance": {"host": "h"}, "physics_sha256": "x", "result": {"b": 2}}
    assert R.physics_of(rec) == {"record": 1, "status": "ok", "result": {"b": 2}}
    expected = hashlib.sha256(json.dumps({"record": 1, "result": {"b": 2}, "status": "ok"}, sort_keys=True,
                                         separators=(",", ":")).encode()).hexdigest()
    assert R.physics_checksum(rec) == expected


def test_make_record_ok_moves_timing_keys_to_provenance():
    s = scene()
    res = result(s.N, wall_seconds=0.4, versions={"numpy": "x"}, events_per_second=9.0, workdir="/w",
                 seconds_per_period=1.0, run_seconds_per_period=2.0, run_cpu_seconds_per_period=3.0,
                 lammps_version="v", steps=np.int64(7), t=(1, 2))
    prov = dict(PROV)
    rec = R.make_record(status="ok", campaign="c", scene_id="reference/x", scene=s, result=res, error=None,
                        provenance=prov)
    assert set(rec) == {"record", "status", "campaign", "scene_id", "label", "scene", "result", "error",
                        "physics_sha256", "provenance"}
    assert rec["record"] == R.RECORD_FORMAT == "granular-ripples.result/2"
    assert (rec["status"], rec["campaign"], rec["scene_id"], rec["label"]) == ("ok", "c", "reference/x", s.label)
    assert rec["scene"] == json.loads(json.dumps(s.to_dict()))
    assert rec["error"] is None
    for k in R.TIMING_KEYS:
        assert k not in rec["result"]
    assert rec["provenance"]["timing"] == {"wall_seconds": 0.4, "versions": {"numpy": "x"},
                                           "events_per_second": 9.0, "workdir": "/w", "seconds_per_period": 1.0,
                                           "run_seconds_per_period": 2.0, "run_cpu_seconds_per_period": 3.0,
                                           "lammps_version": "v"}
    assert rec["result"]["steps"] == 7 and type(rec["result"]["steps"]) is int  # numpy scalar -> number
    assert rec["result"]["t"] == [1, 2]  # tuples as the file holds them
    assert "traceback" not in rec["provenance"]
    assert {k: rec["provenance"][k] for k in PROV} == PROV
    assert prov == PROV  # the caller's provenance is not changed
    assert rec["physics_sha256"] == R.physics_checksum(rec)
    assert re.fullmatch(r"[0-9a-f]{64}", rec["physics_sha256"])


def test_make_record_failed_keeps_type_message_where_and_the_traceback_as_provenance():
    rec = failed_record()
    assert rec["status"] == "failed" and rec["result"] is None
    assert rec["error"] == {"type": "SimulationError", "message": "budget", "where": "event 3"}
    assert rec["provenance"]["traceback"] == "tb" and rec["provenance"]["timing"] == {}
    assert rec["provenance"]["failure_id"] == "0001"
    # an error without 'where' still has the key (None)
    r2 = R.make_record(status="failed", campaign="c", scene_id="x", scene=scene(), result=None,
                       error={"type": "E", "message": "m"}, provenance=PROV)
    assert r2["error"] == {"type": "E", "message": "m", "where": None} and r2["provenance"]["traceback"] is None


def test_the_checksum_covers_the_physics_and_not_the_provenance():
    a, b = ok_record(), ok_record()
    b["provenance"]["host"] = "elsewhere"
    assert a["physics_sha256"] == b["physics_sha256"]
    for change in ({"campaign": "d"}, {"scene_id": "reference/y"}, {"status": "failed"}):
        other = {**a, **change}
        assert R.physics_checksum(other) != a["physics_sha256"], change
    assert ok_record(beta=0.6)["physics_sha256"] != a["physics_sha256"]


# --------------------------------------------------------------------------- inspect_record


def written(tmp_path, rec, name="result.json") -> Path:
    p = tmp_path / "s" / name
    write_json_atomic(p, rec)
    return p


def test_a_valid_record_reads_back_equal(tmp_path):
    s = scene()
    rec = ok_record(s)
    p = written(tmp_path, rec)
    assert R.inspect_record(p) == (rec, None, "")
    assert R.inspect_record(p, s, "reference/x") == (rec, None, "")
    assert R.inspect_record(str(p), s) == (rec, None, "")  # a str path; no scene id: not compared
    assert R.read_result(p) == rec and R.read_result(p, s) == rec
    f = failed_record(s)
    assert R.inspect_record(written(tmp_path, f, "f.json"), s, "reference/x")[0] == f


def test_missing_and_unreadable(tmp_path):
    p = tmp_path / "nope" / "result.json"
    assert R.inspect_record(p) == (None, "missing", f"no file {p}")
    d = tmp_path / "dir" / "result.json"
    d.mkdir(parents=True)  # a directory where the file should be: an OSError other than "not found"
    rec, problem, detail = R.inspect_record(d)
    assert (rec, problem, detail) == (None, "unreadable", "a folder, not a regular file")


@pytest.mark.parametrize("raw, kind", [(b"\xff\xfe\x00", "UnicodeDecodeError"), (b'{"a": ', "JSONDecodeError")])
def test_garbled(tmp_path, raw, kind):
    p = tmp_path / "result.json"
    p.write_bytes(raw)
    rec, problem, detail = R.inspect_record(p)
    assert (rec, problem) == (None, "garbled")
    assert detail.startswith(f"not JSON ({kind}: ") and detail.endswith(f"; {len(raw)} bytes)")


def test_invalid_names_where_the_schema_fails(tmp_path):
    rec = ok_record()
    p = written(tmp_path, [1, 2])
    assert R.inspect_record(p)[:2] == (None, "invalid")
    assert "at (top level):" in R.inspect_record(p)[2]
    bad = json.loads(json.dumps(rec))
    bad["provenance"]["attempt"] = 0
    rec2, problem, detail = R.inspect_record(written(tmp_path, bad))
    assert (rec2, problem) == (None, "invalid")
    assert detail.startswith("does not match the record schema at provenance/attempt: ")
    # two errors: the one first in path order is named
    bad["scene"]["N"] = 0
    assert "at provenance/attempt:" in R.inspect_record(written(tmp_path, bad))[2]
    bad["provenance"]["attempt"] = 1
    assert "at scene/N:" in R.inspect_record(written(tmp_path, bad))[2]
    long = json.loads(json.dumps(rec))
    long["status"] = "x" * 1000
    detail = R.inspect_record(written(tmp_path, long))[2]
    assert len(detail) <= len("does not match the record schema at status: ") + 200


def test_tampered_when_the_physics_changes_without_its_checksum(tmp_path):
    rec = ok_record()
    rec["result"]["beta"] = 0.7
    assert R.inspect_record(written(tmp_path, rec)) == (
        None, "tampered", "physics_sha256 does not match the physics part (edited by hand?)")


@pytest.mark.parametrize("key", ["zbar", "sigma", "zbar_err", "sigma_err"])
def test_incomplete_when_a_profile_has_the_wrong_number_of_beads(tmp_path, key):
    rec = ok_record()
    rec["result"][key] = [0.5, 0.5]
    rec["physics_sha256"] = R.physics_checksum(rec)
    assert R.inspect_record(written(tmp_path, rec)) == (
        None, "incomplete", f"result.{key} has 2 values for N = 6")


def test_a_failed_record_has_no_profile_to_count(tmp_path):
    rec = failed_record()
    assert R.inspect_record(written(tmp_path, rec))[1] is None


def test_stale_for_another_scene_another_id_or_a_scene_that_no_longer_parses(tmp_path):
    s = scene()
    p = written(tmp_path, ok_record(s))
    stale = (None, "stale", "the record was made for a different scene")
    assert R.inspect_record(p, s.replace(measure=3), "reference/x") == stale
    assert R.inspect_record(p, s.replace(measure=3)) == stale
    assert R.inspect_record(p, s, "reference/y") == stale
    assert R.read_result(p, s.replace(seed=2)) is None
    rec = ok_record(s)
    rec["scene"]["omega"] = -1.0  # passes the record schema, no longer a valid scene
    rec["physics_sha256"] = R.physics_checksum(rec)
    q = written(tmp_path, rec, "q.json")
    assert R.inspect_record(q)[1] is None  # without a scene it is not compared
    assert R.inspect_record(q, s, "reference/x") == stale


# --------------------------------------------------------------------------- quarantine


STAMP = r"\d{8}T\d{6}-\d{9}-" + str(os.getpid())


def test_quarantine_moves_the_record_and_writes_why(tmp_path):
    p = written(tmp_path, ok_record())
    before = p.read_bytes()
    reason = R.quarantine(p, "garbled", "not JSON")
    m = re.fullmatch(f"({STAMP})-garbled-reason.json", reason.name)
    assert m and reason.parent == p.parent / "quarantine"
    moved = p.parent / "quarantine" / f"{m.group(1)}-result.json"
    assert not p.exists() and moved.read_bytes() == before
    info = json.loads(reason.read_text())
    assert set(info) == {"record", "problem", "detail", "moved_to", "at"}
    assert (info["record"], info["problem"], info["detail"], info["moved_to"]) == (
        str(p), "garbled", "not JSON", str(moved))
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d[+-]\d{4}", info["at"])
    assert R.quarantine_history(p) == [m.group(1)]


def test_quarantine_of_a_missing_record_writes_only_the_reason(tmp_path):
    p = tmp_path / "s" / "result.json"
    reason = R.quarantine(p, "missing", "no file")
    info = json.loads(reason.read_text())
    assert info["moved_to"] is None and info["problem"] == "missing"
    assert sorted(x.name for x in reason.parent.iterdir()) == [reason.name]
    assert not p.exists()


def test_histories_are_sorted_oldest_first_and_empty_without_their_folders(tmp_path):
    p = tmp_path / "s" / "result.json"
    assert R.quarantine_history(p) == [] and R.failure_history(p) == []
    (p.parent / "failures").mkdir(parents=True)
    (p.parent / "quarantine").mkdir()
    for name in ("0003-9", "0001-9", "0002-9"):
        (p.parent / "failures" / f"{name}.json").write_text("{}")
        (p.parent / "quarantine" / f"{name}-reason.json").write_text("{}")
        (p.parent / "quarantine" / f"{name}-result.json").write_text("{}")
    (p.parent / "failures" / "notes.txt").write_text("")
    assert R.failure_history(p) == ["0001-9", "0002-9", "0003-9"]
    assert R.quarantine_history(p) == ["0001-9", "0002-9", "0003-9"]


# --------------------------------------------------------------------------- tokens


def fail_at(p: Path, fid: str, s=None):
    rec = failed_record(s)
    rec["provenance"]["failure_id"] = fid
    write_json_atomic(p.parent / "failures" / f"{fid}.json", rec)
    write_json_atomic(p, rec)


def test_batch_token_is_new_until_something_is_rerun_and_then_a_hash_of_the_histories(tmp_path):
    p, q = tmp_path / "a" / "result.json", tmp_path / "b" / "result.json"
    assert R.batch_token([]) == "new" and R.batch_token([p, q]) == "new"
    write_json_atomic(p, ok_record())
    assert R.batch_token([p, q]) == "new"
    fail_at(q, "0001")
    tok = R.batch_token([p, q])
    parts = [f"{q}|0001|"]
    assert tok == "rerun-" + hashlib.sha1("\n".join(parts).encode()).hexdigest()[:16]
    assert R.batch_token([q, p]) == tok  # the order of the scenes does not matter
    R.quarantine(p, "garbled", "x")  # a reason counts by its problem, so a pending one counts the same
    both = sorted([f"{q}|0001|", f"{p}||garbled"])
    assert R.batch_token([q, p]) == "rerun-" + hashlib.sha1("\n".join(both).encode()).hexdigest()[:16]
    assert R.batch_token([p, q], pending={str(q): "stale"}) == "rerun-" + hashlib.sha1(
        "\n".join(sorted([f"{q}|0001|stale", f"{p}||garbled"])).encode()).hexdigest()[:16]
    assert R.batch_token([p], pending={str(q): "stale"}) == "rerun-" + hashlib.sha1(
        f"{p}||garbled".encode()).hexdigest()[:16]  # pending of a path not in the batch: ignored
    ahead = R.batch_token([p], pending={str(p): "missing"})
    R.quarantine(p, "missing", "y")
    assert R.batch_token([p]) == ahead == "rerun-" + hashlib.sha1(f"{p}||garbled,missing".encode()).hexdigest()[:16]
    (p.parent / "quarantine" / "20200101T000000-000000001-1-reason.json").write_text("{}")  # of an older version
    assert R.batch_token([p]) == "rerun-" + hashlib.sha1(
        f"{p}||20200101T000000-000000001-1,garbled,missing".encode()).hexdigest()[:16]  # by its stamp, oldest first


def test_without_retries_the_latest_failure_does_not_count(tmp_path):
    p = tmp_path / "a" / "result.json"
    fail_at(p, "0001")
    assert R.batch_token([p], retry_failed=False) == "new"
    fail_at(p, "0002")
    assert R.batch_token([p], retry_failed=False) == "rerun-" + hashlib.sha1(f"{p}|0001|".encode()).hexdigest()[:16]
    assert R.batch_token([p]) == "rerun-" + hashlib.sha1(f"{p}|0001,0002|".encode()).hexdigest()[:16]
    write_json_atomic(p, ok_record())  # the retry worked: every failure counts again
    assert R.batch_token([p], retry_failed=False) == R.batch_token([p])
    p.write_text("{")  # a damaged record: its failures all count
    assert R.batch_token([p], retry_failed=False) == R.batch_token([p])


def test_attempt_token_of_a_trajectory(tmp_path):
    p = tmp_path / "t" / "trajectory.csv"
    assert R.attempt_token(p) == "new"
    for fid in ("0002-1", "0001-1"):
        write_json_atomic(p.parent / "failures" / f"{fid}.json", {})
    assert R.attempt_token(p) == "retry-after-0002-1"
    assert R.attempt_token(p, retry_failed=False) == "new"


# --------------------------------------------------------------------------- check_campaign


def test_check_campaign_inspects_reads_only_and_tokens(tmp_path):
    s1, s2, s3 = scene(), scene(omega=1.0), scene(omega=1.1)
    scenes = {"r/1": s1, "r/2": s2, "r/3": s3, "r/4": s1.replace(seed=4)}
    cdir = tmp_path / "c"
    write_json_atomic(cdir / "r/1" / "result.json", ok_record(s1, "r/1"))
    write_json_atomic(cdir / "r/2" / "result.json", ok_record(s1, "r/2"))  # stale: another scene
    (cdir / "r/3").mkdir(parents=True)
    (cdir / "r/3" / "result.json").write_text("{")  # garbled
    batches = [("reference-a", ["r/1", "r/2"]), ("reference-b", ["r/3", "r/4"])]
    tokens, damaged = R.check_campaign(batches, scenes, cdir)
    assert [(d[0], d[1]) for d in damaged] == [("r/2", "stale"), ("r/3", "garbled")]
    assert (cdir / "r/2" / "result.json").exists() and not (cdir / "r/2" / "quarantine").exists()
    assert tokens["reference-a"] == "rerun-" + hashlib.sha1(
        f"{cdir / 'r/2' / 'result.json'}||stale".encode()).hexdigest()[:16]
    assert set(tokens) == {"reference-a", "reference-b"} and all(t.startswith("rerun-") for t in tokens.values())
    # a record of the right scene under another scene's identifier is stale too
    write_json_atomic(cdir / "r/5" / "result.json", ok_record(s1, "r/1"))
    scenes["r/5"] = s1
    _, d5 = R.check_campaign([("reference-d", ["r/5"])], scenes, cdir)
    assert [(x[0], x[1]) for x in d5] == [("r/5", "stale")]
    # r/4 has no record and its batch no listing: not computed yet, nothing to report
    assert R.check_campaign([("reference-c", ["r/4"])], scenes, cdir) == ({"reference-c": "new"}, [])
    write_json_atomic(cdir / "batches" / "reference-c" / "manifest.json",  # a manifest of an older version
                      {"scenes": [{"scene_id": "r/4", "status": "ok", "physics_sha256": "0" * 64}]})
    t, d = R.check_campaign([("reference-c", ["r/4"])], scenes, cdir)
    assert [(x[0], x[1]) for x in d] == [("r/4", "missing")]
    assert not R.quarantine_history(cdir / "r/4" / "result.json") and t["reference-c"].startswith("rerun-")


def test_attempt_token_names_the_latest_of_many_failures(tmp_path):
    p = tmp_path / "t" / "trajectory.csv"
    for fid in ("0003-1", "0001-1", "0002-1"):
        write_json_atomic(p.parent / "failures" / f"{fid}.json", {})
    assert R.attempt_token(p) == "retry-after-0003-1"  # the newest; ids sort by time


def test_check_campaign_looks_past_a_scene_not_yet_computed(tmp_path):
    s1, s2 = scene(), scene(omega=1.0)
    scenes = {"r/1": s1, "r/2": s2}
    cdir = tmp_path / "c"
    (cdir / "r/2").mkdir(parents=True)
    (cdir / "r/2" / "result.json").write_text("{")  # r/1 not computed yet, r/2 garbled
    _, damaged = R.check_campaign([("reference-a", ["r/1", "r/2"])], scenes, cdir)
    assert [(d[0], d[1]) for d in damaged] == [("r/2", "garbled")]


def test_check_campaign_retries_failed_scenes_by_default(tmp_path):
    s = scene()
    cdir = tmp_path / "c"
    p = cdir / "r/1" / "result.json"
    rec = failed_record(s, "r/1")
    write_json_atomic(p, rec)
    write_json_atomic(p.parent / "failures" / "0001.json", rec)
    batches, scenes = [("reference-a", ["r/1"])], {"r/1": s}
    tokens, damaged = R.check_campaign(batches, scenes, cdir)
    assert damaged == [] and tokens["reference-a"] == R.batch_token([p], True) != "new"  # the failure reruns it
    tokens, _ = R.check_campaign(batches, scenes, cdir, retry_failed=False)
    assert tokens["reference-a"] == "new"  # its latest failure is left out: it stays done
