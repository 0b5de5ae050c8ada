"""analysis.campaign.execute in process, with stub solvers registered in ``run.SOLVERS`` (no
simulation runs): one scene's record and log, failures recorded as data, a batch's records,
progress lines and counts, resume (only missing / invalid / failed records are computed), a
scene that cannot even be read not losing its batch-mates, trajectories, output redirection."""
from __future__ import annotations

import hashlib

import contextlib
import json
import os
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis import run as RUN
from analysis.campaign import execute as E
from analysis.campaign import records as R
from analysis.io import write_json_atomic
from analysis.scene import Scene

BASE = {"N": 6, "transient": 1, "measure": 2, "samples_per_period": 10}


def scene_dict(**kw):
    return Scene.from_dict({**BASE, **kw}).to_dict()


def fake_result(scene, **extra):
    n = scene.N
    out = {"beta": scene.omega, "beta_err": 0.01, "beta_stat_err": 0.02, "beta_total_err": 0.03, "lambda": 12.5,
           "lambda_err": 0.4, "regime": "T", "events": 10, "method": "exact", "solver": scene.solver,
           "n_samples": 20, "zbar": [0.5 + i for i in range(n)], "sigma": [0.1] * n, "zbar_err": [0.01] * n,
           "sigma_err": [0.01] * n, "wall_seconds": 0.125, "versions": {"x": "1"}}
    out.update(extra)
    return out


class Stub:
    """A solver: records its calls, raises for the omegas in ``fail``."""

    def __init__(self, fail=(), exc=RuntimeError):
        self.calls, self.fail, self.exc = [], set(fail), exc

    def __call__(self, scene, workdir=None, progress=False):
        self.calls.append((scene.omega, workdir, progress))
        print(f"solver says hello {scene.omega}", file=sys.stderr, flush=True)
        if scene.omega in self.fail:
            err = self.exc(f"boom at omega {scene.omega}")
            err.where = "event 7"
            raise err
        return fake_result(scene)


@contextlib.contextmanager
def fd_streams():
    """sys.stdout / sys.stderr writing to file descriptors 1 and 2 themselves, as in a job: pytest's
    capture replaces them with objects that redirect_output's dup2 does not reach.  (Set inside a
    test's body: pytest resets sys.stdout / sys.stderr between a test's phases.)"""
    saved = sys.stdout, sys.stderr
    sys.stdout = open(1, "w", buffering=1, closefd=False)
    sys.stderr = open(2, "w", buffering=1, closefd=False)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        sys.stdout, sys.stderr = saved


@pytest.fixture
def stub(monkeypatch):
    s = Stub()
    monkeypatch.setitem(RUN.SOLVERS, "reference", s)
    monkeypatch.setitem(RUN.SOLVERS, "lammps", s)
    return s


# --------------------------------------------------------------------------- one scene


def test_execute_scene_writes_a_valid_record_with_provenance(tmp_path, stub):
    out = tmp_path / "reference" / "s" / "result.json"
    sd = scene_dict(omega=1.25)
    rec = E.execute_scene(sd, out, campaign="c", scene_id="reference/s", repo=tmp_path, progress=False)
    assert stub.calls == [(1.25, None, False)]
    assert json.loads(out.read_text()) == rec
    assert R.inspect_record(out, Scene.from_dict(sd), "reference/s") == (rec, None, "")
    assert rec["status"] == "ok" and rec["campaign"] == "c" and rec["scene_id"] == "reference/s"
    assert rec["result"]["beta"] == 1.25 and rec["error"] is None and "wall_seconds" not in rec["result"]
    prov = rec["provenance"]
    assert prov["attempt"] == 1 and prov["git_revision"] is None and prov["git_dirty"] is None  # not in git
    assert prov["pid"] == os.getpid() and prov["host"] == __import__("socket").gethostname()
    assert prov["timing"] == {"wall_seconds": 0.125, "versions": {"x": "1"}}
    assert prov["wall_seconds"] >= 0 and prov["cpu_seconds"] >= 0 and "failure_id" not in prov
    stamp = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d[+-]\d{4}"
    assert re.fullmatch(stamp, prov["started_at"]) and re.fullmatch(stamp, prov["finished_at"])
    assert not (out.parent / "failures").exists()
    assert E.execute_scene(sd, out, progress=True)["scene_id"] == "" and stub.calls[-1][2] is True


def test_the_log_names_the_scene_and_its_status(tmp_path, stub):
    out, log = tmp_path / "s" / "result.json", tmp_path / "logs" / "scene.log"
    with fd_streams():
        E.execute_scene(scene_dict(omega=1.25), out, scene_id="reference/s", log=log, progress=False, repo=tmp_path)
    text = log.read_text()
    lines = text.splitlines()
    assert re.fullmatch(r"\[.+\] scene reference/s \(reference\) attempt 1", lines[0])
    assert "solver says hello 1.25" in lines[1]
    assert re.fullmatch(r"\[.+\] status ok in \d+\.\d\d s", lines[-1])
    with fd_streams():
        E.execute_scene(scene_dict(omega=1.25), out, log=log, progress=False, repo=tmp_path)  # no id: the label
    assert f"scene {Scene.from_dict(scene_dict(omega=1.25)).label} (reference) attempt 1" in log.read_text()


def test_a_failed_scene_is_recorded_with_its_error_and_kept_on_its_own(tmp_path, monkeypatch):
    stub = Stub(fail={1.25}, exc=MemoryError)
    monkeypatch.setitem(RUN.SOLVERS, "reference", stub)
    out, log = tmp_path / "s" / "result.json", tmp_path / "s" / "scene.log"
    with fd_streams():
        rec = E.execute_scene(scene_dict(omega=1.25), out, scene_id="reference/s", log=log, progress=False,
                              repo=tmp_path)
    assert rec["status"] == "failed" and rec["result"] is None
    assert rec["error"] == {"type": "MemoryError", "message": "boom at omega 1.25", "where": "event 7"}
    prov = rec["provenance"]
    assert re.fullmatch(rf"\d{{20}}-{os.getpid()}", prov["failure_id"])
    assert "Traceback" in prov["traceback"] and "MemoryError: boom at omega 1.25" in prov["traceback"]
    assert json.loads(out.read_text()) == rec
    assert json.loads((out.parent / "failures" / f"{prov['failure_id']}.json").read_text()) == rec
    assert R.inspect_record(out)[1] is None  # a failure is a valid record
    text = log.read_text()
    assert "scene FAILED: MemoryError: boom at omega 1.25" in text and "Traceback" in text
    assert re.search(r"status failed in \d+\.\d\d s", text)
    # the next attempt counts the failures before it
    again = E.execute_scene(scene_dict(omega=1.25), out, scene_id="reference/s", progress=False, repo=tmp_path)
    assert again["provenance"]["attempt"] == 2
    assert R.failure_history(out) == sorted([prov["failure_id"], again["provenance"]["failure_id"]])
    assert prov["failure_id"] < again["provenance"]["failure_id"]  # ids sort by time


def test_an_exception_without_where_records_none(tmp_path, monkeypatch):
    def bad(scene, workdir=None, progress=False):
        raise ValueError("plain")

    monkeypatch.setitem(RUN.SOLVERS, "reference", bad)
    rec = E.execute_scene(scene_dict(), tmp_path / "r.json", progress=False, repo=tmp_path)
    assert rec["error"] == {"type": "ValueError", "message": "plain", "where": None}


def test_lammps_scenes_get_a_work_folder_removed_only_after_success_when_asked(tmp_path, monkeypatch):
    stub = Stub(fail={1.5})
    monkeypatch.setitem(RUN.SOLVERS, "lammps", stub)
    out = tmp_path / "lammps" / "s" / "result.json"
    E.execute_scene(scene_dict(solver="lammps"), out, progress=False, repo=tmp_path)
    assert stub.calls[-1][1] == out.parent / "lammps" and (out.parent / "lammps").is_dir()
    E.execute_scene(scene_dict(solver="lammps"), out, progress=False, repo=tmp_path, keep_workdir=False)
    assert not (out.parent / "lammps").exists()
    E.execute_scene(scene_dict(solver="lammps", omega=1.5), out, progress=False, repo=tmp_path, keep_workdir=False)
    assert (out.parent / "lammps").is_dir()  # a failed run keeps its files for a look
    wd = tmp_path / "elsewhere" / "wd"
    E.execute_scene(scene_dict(solver="lammps"), out, workdir=wd, progress=False, repo=tmp_path)
    assert stub.calls[-1][1] == wd and wd.is_dir()
    # a reference scene never gets one, and its workdir is None
    ref = Stub()
    monkeypatch.setitem(RUN.SOLVERS, "reference", ref)
    out2 = tmp_path / "reference" / "s" / "result.json"
    E.execute_scene(scene_dict(), out2, workdir=tmp_path / "unused", progress=False, repo=tmp_path,
                    keep_workdir=False)
    assert ref.calls[-1][1] is None and not (tmp_path / "unused").exists() and not (out2.parent / "lammps").exists()


def test_git_revision(tmp_path):
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    rev, dirty = E.git_revision(str(repo))
    if rev is not None:  # a checkout (an exported tree has none)
        assert re.fullmatch(r"[0-9a-f]{40}", rev) and isinstance(dirty, bool)
    assert E.git_revision(str(tmp_path)) == (None, None)


# --------------------------------------------------------------------------- batches


def items_of(omegas, **kw):
    return [{"scene_id": f"reference/w{w}", "scene": scene_dict(omega=w, **kw)} for w in omegas]


def test_a_batch_writes_every_record_and_the_manifest_last(tmp_path, stub, capfd):
    items = items_of([1.0, 1.1, 1.2])
    manifest = tmp_path / "batches" / "b" / "manifest.json"
    with fd_streams():
        summary = E.run_batch(items, tmp_path, manifest, campaign="c", batch="b", repo=tmp_path)
    assert [c[0] for c in stub.calls] == [1.0, 1.1, 1.2]
    assert all(c[2] is False for c in stub.calls)  # progress off by default in a batch
    for it in items:
        rec = R.read_result(tmp_path / it["scene_id"] / "result.json", Scene.from_dict(it["scene"]))
        assert rec["scene_id"] == it["scene_id"] and rec["campaign"] == "c"
        assert (tmp_path / it["scene_id"] / "scene.log").read_text().count("status ok") == 1
    assert json.loads(manifest.read_text()) == summary
    assert set(summary) == {"batch", "campaign", "scenes", "computed", "kept", "wall_seconds", "finished_at",
                            "timing"}
    timing = summary["timing"]
    parts = ("startup", "check", "first_scene", "solver", "record", "sync")
    assert set(timing) == {"process_started", "started", "finished"} | {f"{k}_seconds" for k in parts}
    assert timing["process_started"] <= timing["started"] <= timing["finished"]
    assert all(timing[f"{k}_seconds"] >= 0 for k in parts)
    assert sum(timing[f"{k}_seconds"] for k in parts[1:]) <= summary["wall_seconds"]
    assert (summary["batch"], summary["campaign"], summary["computed"], summary["kept"]) == ("b", "c", 3, 0)
    assert summary["scenes"] == [
        {"scene_id": it["scene_id"], "status": "ok",
         "physics_sha256": json.loads((tmp_path / it["scene_id"] / "result.json").read_text())["physics_sha256"]}
        for it in items]
    err = capfd.readouterr().err.splitlines()
    assert re.fullmatch(r"\[.+\] batch b: 3 scenes", err[0])
    assert [re.sub(r"in \d+\.\d{3} s", "in T s", line) for line in err[1:4]] == [
        "[1/3] reference/w1.0: ok in T s", "[2/3] reference/w1.1: ok in T s", "[3/3] reference/w1.2: ok in T s"]
    assert re.fullmatch(r"\[.+\] batch b: 3 done \(3 computed, 0 kept\) in \d+\.\d\d s; start-up \d+\.\d\d s, "
                        r"first scene \d+\.\d\d s, then solver \d+\.\d\d s, records \d+\.\d\d s, "
                        r"checks \d+\.\d\d s, syncs \d+\.\d\d s", err[4])
    assert len(err) == 5
    E.run_batch(items[:1], tmp_path, manifest, campaign="c", batch="b", repo=tmp_path, progress=True)
    assert len(stub.calls) == 3  # nothing to do


def test_a_raising_scene_is_a_failure_and_its_batch_mates_are_kept(tmp_path, monkeypatch, capfd):
    stub = Stub(fail={1.1})
    monkeypatch.setitem(RUN.SOLVERS, "reference", stub)
    items = items_of([1.0, 1.1, 1.2])
    manifest = tmp_path / "m.json"
    s = E.run_batch(items, tmp_path, manifest, campaign="c", batch="b", repo=tmp_path)
    assert [e["status"] for e in s["scenes"]] == ["ok", "failed", "ok"] and s["computed"] == 3
    err = capfd.readouterr().err
    assert re.search(r"\[2/3\] reference/w1\.1: failed in \d+\.\d{3} s \(RuntimeError: boom at omega 1\.1\)", err)
    # resume without retries: nothing computed, the failure kept
    s = E.run_batch(items, tmp_path, manifest, campaign="c", batch="b", repo=tmp_path, retry_failed=False)
    assert (s["computed"], s["kept"]) == (0, 3) and len(stub.calls) == 3
    assert [e["status"] for e in s["scenes"]] == ["ok", "failed", "ok"]
    err = capfd.readouterr().err
    assert "[2/3] reference/w1.1: kept (failed)" in err and "[1/3] reference/w1.0: kept (ok)" in err
    assert re.search(r"batch b: 3 done \(0 computed, 3 kept\)", err)
    # with retries (the default): only the failed one, which now works
    stub.fail = set()
    s = E.run_batch(items, tmp_path, manifest, campaign="c", batch="b", repo=tmp_path)
    assert (s["computed"], s["kept"]) == (1, 2) and [c[0] for c in stub.calls[3:]] == [1.1]
    assert [e["status"] for e in s["scenes"]] == ["ok"] * 3


def test_long_error_messages_are_cut_in_the_progress_line(tmp_path, monkeypatch, capfd):
    def bad(scene, workdir=None, progress=False):
        raise RuntimeError("x" * 300)

    monkeypatch.setitem(RUN.SOLVERS, "reference", bad)
    E.run_batch(items_of([1.0]), tmp_path, tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path)
    line = [x for x in capfd.readouterr().err.splitlines() if x.startswith("[1/1]")][0]
    assert line.endswith("(RuntimeError: " + "x" * 120 + ")")


def test_resume_computes_only_missing_and_invalid_records(tmp_path, stub, capfd):
    items = items_of([1.0, 1.1, 1.2, 1.3])
    manifest = tmp_path / "m.json"
    E.run_batch(items, tmp_path, manifest, campaign="c", batch="b", repo=tmp_path)
    good = (tmp_path / "reference/w1.0" / "result.json").read_bytes()
    (tmp_path / "reference/w1.1" / "result.json").write_text("{")  # garbled
    (tmp_path / "reference/w1.2" / "result.json").unlink()  # missing
    rec = json.loads((tmp_path / "reference/w1.3" / "result.json").read_text())
    rec["result"]["beta"] = 9.0
    write_json_atomic(tmp_path / "reference/w1.3" / "result.json", rec)  # tampered
    capfd.readouterr()
    stub.calls.clear()
    s = E.run_batch(items, tmp_path, manifest, campaign="c", batch="b", repo=tmp_path)
    assert [c[0] for c in stub.calls] == [1.1, 1.2, 1.3] and (s["computed"], s["kept"]) == (3, 1)
    assert (tmp_path / "reference/w1.0" / "result.json").read_bytes() == good
    err = capfd.readouterr().err
    assert "  reference/w1.1: record moved aside (garbled: not JSON" in err
    assert "  reference/w1.3: record moved aside (tampered: " in err
    assert "w1.2: record moved aside" not in err  # a missing record has nothing to move ...
    assert "  reference/w1.2: record missing (missing: no file " in err  # ... but its batch had listed it
    assert len(R.quarantine_history(tmp_path / "reference/w1.1" / "result.json")) == 1
    assert len(R.quarantine_history(tmp_path / "reference/w1.2" / "result.json")) == 1  # the reason only
    assert not list((tmp_path / "reference/w1.2" / "quarantine").glob("*-result.json"))
    for it in items:
        assert R.read_result(tmp_path / it["scene_id"] / "result.json", Scene.from_dict(it["scene"]))


def test_a_stale_record_is_moved_aside_and_recomputed(tmp_path, stub):
    items = items_of([1.0])
    E.run_batch(items, tmp_path, tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path)
    changed = [{"scene_id": "reference/w1.0", "scene": scene_dict(omega=1.0, seed=2)}]
    s = E.run_batch(changed, tmp_path, tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path)
    assert s["computed"] == 1 and len(stub.calls) == 2
    assert R.read_result(tmp_path / "reference/w1.0" / "result.json")["scene"]["seed"] == 2


def test_classify_against_the_batch_listing(tmp_path, stub, monkeypatch):
    """The one rule of the parse-time check and of a batch's first step (records.classify)."""
    s = Scene.from_dict(scene_dict())
    p = tmp_path / "r.json"
    assert R.classify(p, s, "x", {}) == (None, None, "", None)  # not computed yet
    assert R.classify(p, s, "x", {"x": {}})[:3] == (None, "missing", f"no file {p}")  # its batch had written it
    rec = E.execute_scene(s.to_dict(), p, scene_id="x", progress=False, repo=tmp_path)
    digest = hashlib.sha256(p.read_bytes()).hexdigest()
    assert R.classify(p, s, "x", {}) == (rec, None, "", digest)
    assert R.classify(p, s, "x", {"x": {"file_sha256": digest}}) == (rec, None, "", digest)
    assert R.classify(p, s, "y", {})[1] == "stale"
    other = {"x": {"file_sha256": "0" * 64}}
    assert R.classify(p, s, "x", other)[:2] == (None, "changed")
    old_manifest = {"x": {"physics_sha256": "0" * 64}}  # a listing from an older batch manifest
    assert R.classify(p, s, "x", old_manifest)[:2] == (None, "changed")
    assert R.classify(p, s, "x", {"x": {"physics_sha256": rec["physics_sha256"]}})[1] is None


def test_a_scene_that_cannot_be_read_does_not_lose_its_batch_mates(tmp_path, stub, capfd):
    items = items_of([1.0, 1.2])
    items.insert(1, {"scene_id": "reference/bad", "scene": {**scene_dict(), "omega": -1.0}})
    items.append({"scene_id": "reference/bad2", "scene": {"N": "many"}})
    manifest = tmp_path / "m.json"
    with pytest.raises(RuntimeError) as info:
        E.run_batch(items, tmp_path, manifest, campaign="c", batch="b", repo=tmp_path)
    assert str(info.value) == "batch b: 2 scene(s) without a record: reference/bad, reference/bad2"
    assert not manifest.exists()  # the batch is not taken as finished
    assert [c[0] for c in stub.calls] == [1.0, 1.2]
    assert R.read_result(tmp_path / "reference/w1.0" / "result.json") and R.read_result(
        tmp_path / "reference/w1.2" / "result.json")
    err = capfd.readouterr().err
    assert "[2/4] reference/bad: ERROR SceneError: omega: got -1.0" in err
    assert re.search(r"batch b: 4 done \(2 computed, 0 kept, 2 broken\)", err)


def test_many_broken_scenes_name_the_first_five(tmp_path, stub):
    items = [{"scene_id": f"reference/bad{k}", "scene": {"omega": -1.0}} for k in range(7)]
    with pytest.raises(RuntimeError) as info:
        E.run_batch(items, tmp_path, tmp_path / "m.json", campaign="c", batch="z", repo=tmp_path)
    assert str(info.value) == ("batch z: 7 scene(s) without a record: "
                               + ", ".join(f"reference/bad{k}" for k in range(5)))


# --------------------------------------------------------------------------- trajectories


class Traj:
    def __init__(self, t, z, events=42):
        self.t, self.z, self.events = t, z, events


def test_a_trajectory_csv(tmp_path, monkeypatch):
    import analysis.reference as REF

    calls = []

    def simulate(scene, progress=False):
        calls.append((scene.N, progress))  # the scene itself is simulated
        t = np.array([0.0, 0.5, 1.0])
        return Traj(t, np.array([[0.5 + k, 1.5 + k] for k in range(3)]) + np.zeros((3, 1)))

    monkeypatch.setattr(REF, "simulate", simulate)
    sd6 = sd = scene_dict(N=6)
    out = tmp_path / "trajectories" / "x" / "trajectory.csv"
    assert E.execute_trajectory(sd6, out, progress=False) is True
    s = Scene.from_dict(sd)
    lines = out.read_text().splitlines()
    assert lines[0] == f"# scene {s.label}; period T = {s.period!r}; events 42"
    assert lines[1] == "t,plate,z1,z2"
    zp, _ = s.plate(np.array([0.0, 0.5, 1.0]))
    assert lines[2:] == [f"0.0,{float(zp[0])!r},0.5,1.5", f"0.5,{float(zp[1])!r},1.5,2.5",
                         f"1.0,{float(zp[2])!r},2.5,3.5"]
    assert calls == [(6, False)]
    assert E.execute_trajectory(sd6, out) is True and calls[-1] == (6, True)


def test_a_failed_trajectory_keeps_its_failure(tmp_path, monkeypatch):
    import analysis.reference as REF

    def simulate(scene, progress=False):
        raise RuntimeError("no luck")

    monkeypatch.setattr(REF, "simulate", simulate)
    out = tmp_path / "t" / "trajectory.csv"
    log = tmp_path / "t" / "log.txt"
    with fd_streams():
        assert E.execute_trajectory(scene_dict(), out, log=log, progress=False) is False
    assert out.read_text() == "# failed: RuntimeError: no luck\nt,plate," + ",".join(f"z{i}" for i in range(1, 7)) + "\n"
    (fid,) = R.failure_history(out)
    assert re.fullmatch(rf"\d{{20}}-{os.getpid()}", fid)
    info = json.loads((out.parent / "failures" / f"{fid}.json").read_text())
    assert set(info) == {"failure_id", "type", "message", "scene", "at"}
    assert (info["failure_id"], info["type"], info["message"]) == (fid, "RuntimeError", "no luck")
    assert info["scene"] == json.loads(json.dumps(Scene.from_dict(scene_dict()).to_dict()))
    assert "Traceback" in log.read_text() and "no luck" in log.read_text()


def test_a_lammps_trajectory_runs_in_its_work_folder(tmp_path, monkeypatch):
    import analysis.lammps_driver as LD

    seen = []

    def simulate(scene, workdir=None, progress=False):
        seen.append((workdir, progress))
        return Traj(np.array([0.0]), np.zeros((1, scene.N)))

    monkeypatch.setattr(LD, "simulate", simulate)
    out = tmp_path / "t" / "trajectory.csv"
    assert E.execute_trajectory(scene_dict(solver="lammps"), out, progress=False) is True
    assert seen == [(out.parent / "lammps", False)] and (out.parent / "lammps").is_dir()
    assert E.execute_trajectory(scene_dict(solver="lammps"), out, progress=False) is True  # the folder exists
    wd = tmp_path / "w"
    assert E.execute_trajectory(scene_dict(solver="lammps"), out, workdir=wd) is True
    assert seen[-1] == (wd, True) and wd.is_dir()


# --------------------------------------------------------------------------- output redirection


def test_redirect_output_sends_both_descriptors_to_the_log_and_restores_them(tmp_path, capfd):
    log = tmp_path / "deep" / "x.log"
    with fd_streams():
        print("before", flush=True)
        with E.redirect_output(log):
            print("to stdout")
            print("to stderr", file=sys.stderr)
            os.write(1, b"fd one\n")
            os.write(2, b"fd two\n")
        print("after", flush=True)
        with E.redirect_output(log):
            print("second")
    assert log.read_text().splitlines() == ["to stdout", "to stderr", "fd one", "fd two", "second"]
    out, err = capfd.readouterr()
    assert "before" in out and "after" in out and "to stdout" not in out and "fd two" not in err
    with E.redirect_output(None):
        print("plain")
    assert "plain" in capfd.readouterr().out


def test_batch_timing_accounts_each_part(monkeypatch):
    synced = []
    monkeypatch.setattr(E, "sync_to_disk", lambda where: synced.append(where))
    t = E._BatchTiming()
    assert t.computed == 0 and set(t.seconds.values()) == {0.0}
    t.add("check", 0.5)
    t.add("check", 0.25)
    t.scene(2.0, 1.5)  # the first scene: all of it is the first scene's (numba's cache, imports)
    assert t.computed == 1 and t.seconds["first_scene"] == 2.0 and t.seconds["solver"] == 0.0
    t.scene(3.0, 1.0)
    t.scene(1.0, 0.5)
    assert t.computed == 3
    assert (t.seconds["check"], t.seconds["first_scene"], t.seconds["solver"], t.seconds["record"]) == (
        0.75, 2.0, 1.5, 2.5)
    now = t.sync("somewhere")
    assert synced == ["somewhere"] and t.seconds["sync"] >= 0.0 and now > 0
    s = t.summary()
    assert set(s) == {"process_started", "started", "finished", "startup_seconds", "check_seconds",
                      "first_scene_seconds", "solver_seconds", "record_seconds", "sync_seconds"}
    assert s["check_seconds"] == 0.75 and s["record_seconds"] == 2.5 and s["started"] <= s["finished"]
    t.process_started = t.started - 1.25
    assert t.summary()["startup_seconds"] == 1.25
    assert t.line() == (f"start-up 1.25 s, first scene 2.00 s, then solver 1.50 s, records 2.50 s, "
                        f"checks 0.75 s, syncs {t.seconds['sync']:.2f} s")
    t.process_started = None
    assert t.summary()["startup_seconds"] is None and t.line().startswith("first scene 2.00 s, ")


def test_syncs_add_up_and_the_process_start_is_between_boot_and_now(monkeypatch):
    ticks = iter(range(100))
    monkeypatch.setattr(E, "sync_to_disk", lambda where: None)
    t = E._BatchTiming()
    monkeypatch.setattr(E.time, "perf_counter", lambda: float(next(ticks)))
    assert t.sync("a") == 1.0 and t.sync("b") == 3.0
    assert t.seconds["sync"] == 2.0  # one tick per sync, summed
    monkeypatch.undo()
    import time as _time

    boot = _time.time() - float(open("/proc/uptime").read().split()[0])
    started = E._process_started()
    assert boot - 1 <= started <= _time.time()


def test_run_batch_defaults_keep_lammps_folders_and_name_the_checkout(tmp_path, stub, monkeypatch):
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(repo)
    results = tmp_path / "deep" / "results"  # made with its parents
    items = [{"scene_id": "lammps/x", "scene": scene_dict(solver="lammps")}]
    E.run_batch(items, results, tmp_path / "m.json", campaign="c", batch="b")
    rec = json.loads((results / "lammps/x" / "result.json").read_text())
    assert rec["provenance"]["git_revision"] == E.git_revision(".")[0]
    assert (results / "lammps/x" / "lammps").is_dir()  # keep_workdir defaults to True


def test_a_record_under_another_id_is_moved_aside_with_its_reason(tmp_path, stub):
    items = items_of([1.0])
    E.run_batch(items, tmp_path, tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path)
    src = tmp_path / "reference/w1.0" / "result.json"
    dst = tmp_path / "reference/w9" / "result.json"
    dst.parent.mkdir(parents=True)
    dst.write_bytes(src.read_bytes())  # the right scene, but recorded under another identifier
    moved = [{"scene_id": "reference/w9", "scene": items[0]["scene"]}]
    s = E.run_batch(moved, tmp_path, tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path)
    assert s["computed"] == 1 and len(stub.calls) == 2
    (reason,) = (dst.parent / "quarantine").glob("*-reason.json")
    info = json.loads(reason.read_text())
    assert (info["problem"], info["detail"]) == ("stale", "the record was made for a different scene")
    assert s["wall_seconds"] <= s["timing"]["finished"] - s["timing"]["started"] + 1.0


# --------------------------------------------------------------------------- what survived mutation


def test_cpu_seconds_is_the_sum_of_the_four_process_times(tmp_path, stub, monkeypatch):
    """user + system of this process and of its children, each measured as after − before (four
    distinct sizes, so that no sign or term can be swapped unnoticed)."""
    before = os.times_result((1.0, 10.0, 100.0, 1000.0, 5.0))
    after = os.times_result((1.5, 10.25, 100.125, 1000.0625, 6.0))
    ticks = iter([before, after])
    monkeypatch.setattr(E.os, "times", lambda: next(ticks))
    rec = E.execute_scene(scene_dict(), tmp_path / "r.json", progress=False, repo=tmp_path)
    assert rec["provenance"]["cpu_seconds"] == 0.5 + 0.25 + 0.125 + 0.0625


def test_a_single_scene_is_durable_and_a_batch_leaves_durability_to_its_syncs(tmp_path, stub, monkeypatch):
    calls = []
    real = E.write_json_atomic

    def spy(path, data, **kw):
        calls.append((os.path.basename(os.path.dirname(path)), kw.get("durable", True)))
        return real(path, data, **kw)

    real_record = E.write_record  # a record and its checksum file (issue 34)

    def spy_record(path, data, **kw):
        calls.append((os.path.basename(os.path.dirname(path)), kw.get("durable", True)))
        return real_record(path, data, **kw)

    monkeypatch.setattr(E, "write_json_atomic", spy)
    monkeypatch.setattr(E, "write_record", spy_record)
    E.execute_scene(scene_dict(), tmp_path / "one" / "result.json", progress=False, repo=tmp_path)
    assert calls == [("one", True)]  # the default: fsynced before it is renamed into place
    calls.clear()
    synced = []
    monkeypatch.setattr(E, "sync_to_disk", lambda where: synced.append(where))
    monkeypatch.setattr(E, "SYNC_SECONDS", 1e9)
    E.run_batch(items_of([1.0, 1.1]), tmp_path / "res", tmp_path / "m" / "manifest.json", campaign="c",
                batch="b", repo=tmp_path)
    # records without their own fsync, one sync of the results before the manifest (durable itself)
    assert calls == [("w1.0", False), ("w1.1", False), ("m", True)]
    assert synced == [tmp_path / "res"]


def test_a_long_batch_syncs_its_records_every_SYNC_SECONDS(tmp_path, stub, monkeypatch):
    synced = []
    monkeypatch.setattr(E, "sync_to_disk", lambda where: synced.append(where))
    clock = iter(float(k) for k in range(1000, 10_000))
    monkeypatch.setattr(E.time, "perf_counter", lambda: next(clock))  # one second per reading
    monkeypatch.setattr(E, "SYNC_SECONDS", 15.0)  # about two scenes' worth of clock readings
    E.run_batch(items_of([1.0, 1.1, 1.2, 1.3, 1.4, 1.5]), tmp_path, tmp_path / "m.json", campaign="c", batch="b",
                repo=tmp_path)
    periodic = len(synced) - 1  # the last one is before the manifest
    assert 1 <= periodic < 6  # some, not one per scene
    assert synced == [tmp_path] * len(synced)  # the results folder's file system
    monkeypatch.setattr(E, "SYNC_SECONDS", 1e9)
    synced.clear()
    E.run_batch(items_of([2.0, 2.1]), tmp_path, tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path)
    assert len(synced) == 1


def test_execute_scene_defaults(tmp_path, stub, monkeypatch):
    """No campaign name, the checkout of the current directory, progress shown, fsynced."""
    seen = []
    monkeypatch.setattr(E, "git_revision", lambda where: seen.append(where) or ("f" * 40, False))
    rec = E.execute_scene(scene_dict(), tmp_path / "r.json")
    assert seen == ["."] and rec["campaign"] == "" and rec["scene_id"] == ""
    assert rec["provenance"]["git_revision"] == "f" * 40 and rec["provenance"]["git_dirty"] is False
    assert stub.calls[-1][2] is True


def test_a_lammps_work_folder_that_is_already_gone_is_no_error(tmp_path, monkeypatch):
    import shutil

    def cleans_up(scene, workdir=None, progress=False):
        shutil.rmtree(workdir)  # a solver that removed its own folder
        return fake_result(scene)

    monkeypatch.setitem(RUN.SOLVERS, "lammps", cleans_up)
    out = tmp_path / "s" / "result.json"
    rec = E.execute_scene(scene_dict(solver="lammps"), out, progress=False, repo=tmp_path, keep_workdir=False)
    assert rec["status"] == "ok" and json.loads(out.read_text()) == rec


def test_log_lines_go_to_stderr_and_never_to_stdout(tmp_path, monkeypatch, capfd):
    monkeypatch.setitem(RUN.SOLVERS, "reference", Stub(fail={1.1}))
    with fd_streams():
        E.run_batch(items_of([1.0, 1.1]), tmp_path, tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path)
        E.execute_scene(scene_dict(omega=1.1), tmp_path / "x.json", progress=False, repo=tmp_path)
    out, err = capfd.readouterr()
    assert out == ""  # stdout is for a command's answer (a CSV, a table), never for the log
    assert "batch b: 2 scenes" in err and "[2/2] reference/w1.1: failed" in err
    assert "scene FAILED: RuntimeError: boom at omega 1.1" in err and "Traceback" in err
    assert re.search(r"status failed in \d+\.\d\d s", err)


def test_run_batch_hands_its_checkout_and_folder_choice_to_every_scene(tmp_path, monkeypatch):
    stub = Stub()
    monkeypatch.setitem(RUN.SOLVERS, "lammps", stub)
    seen = []
    monkeypatch.setattr(E, "git_revision", lambda where: seen.append(str(where)) or (None, None))
    items = [{"scene_id": f"lammps/k{k}", "scene": scene_dict(solver="lammps", omega=1.0 + 0.1 * k)}
             for k in range(2)]
    E.run_batch(items, tmp_path / "res", tmp_path / "m.json", campaign="c", batch="b", repo=tmp_path / "repo",
                keep_workdir=False)
    assert seen == [str(tmp_path / "repo")] * 2
    assert not any((tmp_path / "res" / it["scene_id"] / "lammps").exists() for it in items)  # removed
    seen.clear()
    monkeypatch.chdir(tmp_path)
    E.run_batch(items[:1], tmp_path / "res2", tmp_path / "m2.json", campaign="c", batch="b")
    assert seen == ["."] and (tmp_path / "res2" / "lammps/k0" / "lammps").is_dir()  # defaults: ".", kept


def test_a_parse_does_not_read_a_record_its_listing_stamps_and_the_batch_still_does(tmp_path, stub, monkeypatch):
    """The listing notes each record's size and mtime (of the bytes it hashed); check_campaign (every
    Snakemake parse) then reads no record that still has them (issue 37: no re-hash at every parse),
    and reads in full every other one: a touched, edited or re-checksummed record, or a listing
    written under other record rules.  The batch job's first step hashes every record regardless."""
    items = items_of([1.0, 1.1, 1.2, 1.3])
    ids = [it["scene_id"] for it in items]
    scenes = {it["scene_id"]: Scene.from_dict(it["scene"]) for it in items}
    key = "reference-000000000000"
    manifest = tmp_path / "batches" / key / "manifest.json"
    E.run_batch(items, tmp_path, manifest, campaign="c", batch=key, repo=tmp_path)
    listing = json.loads((manifest.parent / R.LISTING).read_text())
    assert listing["rules_sha256"] == hashlib.sha256(
        R.RECORD_FORMAT.encode() + b"\0" + R.RECORD_SCHEMA.read_bytes()).hexdigest()
    for sid in ids:
        p = tmp_path / sid / "result.json"
        st = os.stat(p)
        assert listing["scenes"][sid] == {"file_sha256": hashlib.sha256(p.read_bytes()).hexdigest(),
                                          "physics_sha256": json.loads(p.read_text())["physics_sha256"],
                                          "size": st.st_size, "mtime_ns": st.st_mtime_ns}
    read = []
    real = R.inspect_file

    def counting(path, *a, **kw):
        read.append(Path(path).parent.relative_to(tmp_path).as_posix())
        return real(path, *a, **kw)

    monkeypatch.setattr(R, "inspect_file", counting)
    batches = [(key, ids)]
    assert R.check_campaign(batches, scenes, tmp_path) == ({key: "new"}, []) and read == []  # nothing read
    p0, p1, p2, p3 = (tmp_path / sid / "result.json" for sid in ids)
    st0 = os.stat(p0)
    os.utime(p0, ns=(st0.st_atime_ns, st0.st_mtime_ns + 10**9))  # touched: same bytes, read again, valid
    text = p1.read_text()
    assert text.count('"attempt": 1,') == 1
    p1.write_text(text.replace('"attempt": 1,', '"attempt": 2,'))  # same size, new bytes (valid): changed
    assert len(p1.read_bytes()) == len(text.encode())
    R.sidecar_path(p2).write_text("0" * 64 + "\n")  # its checksum file no longer names the listed bytes
    t, damaged = R.check_campaign(batches, scenes, tmp_path)
    assert read == ids[:3] and [(d[0], d[1]) for d in damaged] == [(ids[1], "changed"), (ids[2], "changed")]
    # the same listing under other record rules: its stamps count for nothing, every record is read
    read.clear()
    (manifest.parent / R.LISTING).write_text(json.dumps({**listing, "rules_sha256": "0" * 64}))
    assert R.check_campaign(batches, scenes, tmp_path)[1] == damaged and read == ids
    # an edit that keeps size and mtime (a forgery, touch -r) passes the parse; the batch's first
    # step, which hashes every record, still moves it aside and recomputes it
    (manifest.parent / R.LISTING).write_text(json.dumps(listing))
    st3, text3 = os.stat(p3), p3.read_text()
    p3.write_text(text3.replace('"attempt": 1,', '"attempt": 2,'))
    os.utime(p3, ns=(st3.st_atime_ns, st3.st_mtime_ns))
    read.clear()
    assert (ids[3], "changed") not in [(d[0], d[1]) for d in R.check_campaign(batches, scenes, tmp_path)[1]]
    assert ids[3] not in read
    stub.calls.clear()
    s = E.run_batch(items, tmp_path, manifest, campaign="c", batch=key, repo=tmp_path)
    assert sorted(c[0] for c in stub.calls) == [1.1, 1.2, 1.3] and s["kept"] == 1
    assert len(R.quarantine_history(p3)) == 1 and json.loads(p3.read_text())["provenance"]["attempt"] == 1
    read.clear()
    assert R.check_campaign(batches, scenes, tmp_path)[1] == [] and read == []  # all stamped again


def test_file_stamp_stamps_only_the_bytes_it_is_given(tmp_path):
    p = tmp_path / "r.json"
    p.write_bytes(b'{"a": 1}')
    st = os.stat(p)
    digest = hashlib.sha256(b'{"a": 1}').hexdigest()
    assert R.file_stamp(p, digest) == {"size": 8, "mtime_ns": st.st_mtime_ns}
    assert R.file_stamp(p, "0" * 64) == {}  # other bytes than the listed ones: no stamp
    assert R.file_stamp(tmp_path / "none.json", digest) == {}
    assert R.file_stamp(tmp_path, digest) == {}  # not a regular file
    listed = {"file_sha256": digest, "size": 8, "mtime_ns": st.st_mtime_ns}
    assert R.unchanged_since_listing(p, listed)
    for bad in ({**listed, "size": 9}, {**listed, "mtime_ns": st.st_mtime_ns + 1}, {"file_sha256": digest},
                {**listed, "size": True}, {**listed, "size": "8"}, {k: listed[k] for k in ("size", "mtime_ns")}, None):
        assert not R.unchanged_since_listing(p, bad)
    assert not R.unchanged_since_listing(tmp_path / "none.json", listed)
    # a listing's stamps are kept only under the current rules, and only beside a file checksum
    R.write_listing(tmp_path / "b", {"x": listed, "y": {"physics_sha256": "1" * 64, "size": 8, "mtime_ns": 1}})
    assert R.read_listing(tmp_path / "b") == {"x": listed, "y": {"physics_sha256": "1" * 64}}
    raw = json.loads((tmp_path / "b" / R.LISTING).read_text())
    (tmp_path / "b" / R.LISTING).write_text(json.dumps({**raw, "rules_sha256": "0" * 64}))
    assert R.read_listing(tmp_path / "b") == {"x": {"file_sha256": digest}, "y": {"physics_sha256": "1" * 64}}
