"""Durability of a batch's records (analysis.io "Durability", analysis.campaign.execute.run_batch).

Inside a batch the per-scene records are written atomically (temporary file, rename) but not
fsynced one by one; the batch syncs the file system every SYNC_SECONDS and before its manifest.
What that must keep:

* a record is never fsynced alone inside a batch, and the sync comes after the last record and
  before the manifest (a manifest on disk means its records are on disk);
* what an OS crash can leave of records written since the last sync (an empty file, or one cut
  short, under the final name; no manifest) is detected and recomputed, alone, by the rerun;
* a sync that fails (a disk error) is an error, never a silently finished batch.
"""
from __future__ import annotations

import errno
import json
import os

import pytest

import analysis.campaign.execute as E
import analysis.io as aio
from analysis import campaign as C
from analysis.campaign.records import quarantine_history


def _items(n=4):
    out = []
    for k in range(n):
        scene = {"N": 8, "transient": 1, "measure": 2, "samples_per_period": 10, "omega": 1.0 + 0.05 * k,
                 "a": 2.5}
        out.append({"scene_id": f"reference/s{k}", "scene": scene})
    return out


def test_write_without_durable_skips_the_fsync_and_stays_atomic(tmp_path, monkeypatch):
    calls = []
    real = os.fsync
    monkeypatch.setattr(aio.os, "fsync", lambda fd: (calls.append(fd), real(fd)))
    aio.write_json_atomic(tmp_path / "a.json", {"x": 1})
    assert len(calls) == 1  # the default: fsynced before the rename
    aio.write_json_atomic(tmp_path / "b.json", {"x": 2}, durable=False)
    aio.write_text_atomic(tmp_path / "c.txt", "y", durable=False)
    assert len(calls) == 1 and json.loads((tmp_path / "b.json").read_text()) == {"x": 2}

    # a write that fails half way leaves the old file and no temporary, with or without fsync
    real_fdopen = os.fdopen

    class Half:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()
            return False

        def write(self, data):
            self.fh.write(data[: len(data) // 2])
            self.fh.flush()
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(aio.os, "fdopen", lambda fd, *a, **k: Half(real_fdopen(fd, *a, **k)))
    with pytest.raises(OSError):
        aio.write_json_atomic(tmp_path / "b.json", {"x": 3, "pad": "z" * 1000}, durable=False)
    assert json.loads((tmp_path / "b.json").read_text()) == {"x": 2}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.json", "c.txt"]


def test_a_batch_syncs_after_its_records_and_before_its_manifest(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace, real_sync = os.fsync, os.replace, aio.sync_to_disk

    def fsync(fd):
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}").split(".")[1]))
        real_fsync(fd)

    def replace(src, dst):
        events.append(("rename", os.path.basename(dst)))
        real_replace(src, dst)

    def sync(path):
        events.append(("sync", str(path)))
        real_sync(path)

    monkeypatch.setattr(aio.os, "fsync", fsync)
    monkeypatch.setattr(aio.os, "replace", replace)
    monkeypatch.setattr(E, "sync_to_disk", sync)
    results = tmp_path / "results" / "t"
    manifest = tmp_path / "results" / "t" / "batches" / "b" / "manifest.json"
    summary = C.run_batch(_items(), results, manifest, campaign="t", batch="b")
    assert summary["computed"] == 4
    names = [e for e in events if e[0] != "sync"]
    # each record goes with its checksum file, written just before it (issue 34)
    assert names == [("rename", "result.json.sha256"), ("rename", "result.json")] * 4 + [
                                                        ("fsync", "checksums"), ("rename", "checksums.json"),
                                                        ("fsync", "manifest"), ("rename", "manifest.json")]
    last_record = max(i for i, e in enumerate(events) if e == ("rename", "result.json"))
    syncs = [i for i, e in enumerate(events) if e[0] == "sync"]
    assert syncs and last_record < syncs[-1] < events.index(("fsync", "manifest"))
    assert events[syncs[-1]][1] == str(results)

    # every SYNC_SECONDS: with 0, a sync after each computed record, and the one before the manifest
    events.clear()
    monkeypatch.setattr(E, "SYNC_SECONDS", 0.0)
    C.run_batch(_items(6)[4:], results, manifest, campaign="t", batch="b")
    assert [e[0] for e in events if e[0] != "fsync"] == ["rename", "rename", "sync", "rename", "rename", "sync",
                                                         "sync", "rename", "rename"]  # the listing, the manifest


def test_records_torn_by_an_os_crash_are_moved_aside_and_recomputed_alone(tmp_path):
    results = tmp_path / "results" / "t"
    manifest = results / "batches" / "b" / "manifest.json"
    items = _items()
    first = C.run_batch(items, results, manifest, campaign="t", batch="b")
    assert first["computed"] == 4
    paths = [results / it["scene_id"] / "result.json" for it in items]
    # An OS crash before the batch's sync: the renames reached the disk, not all the data.  What
    # ext4 can leave: an empty file and a file cut short under the final name, and no manifest.
    paths[1].write_bytes(b"")
    paths[2].write_bytes(paths[2].read_bytes()[:300])
    manifest.unlink()
    untouched = {p: p.stat().st_mtime_ns for p in (paths[0], paths[3])}
    again = C.run_batch(items, results, manifest, campaign="t", batch="b")
    assert again["computed"] == 2 and again["kept"] == 2
    for p in (paths[1], paths[2]):
        assert C.read_result(p) is not None and len(quarantine_history(p)) == 1
        reason = json.loads(sorted((p.parent / "quarantine").glob("*-reason.json"))[0].read_text())
        assert reason["problem"] == "garbled"
    assert {p: p.stat().st_mtime_ns for p in untouched} == untouched
    assert manifest.exists()


def test_a_failed_sync_fails_the_batch_and_writes_no_manifest(tmp_path, monkeypatch):
    def broken(path):
        raise OSError(errno.EIO, "Input/output error", str(path))

    monkeypatch.setattr(E, "sync_to_disk", broken)
    manifest = tmp_path / "batches" / "b" / "manifest.json"
    with pytest.raises(OSError):
        C.run_batch(_items(2), tmp_path, manifest, campaign="t", batch="b")
    assert not manifest.exists()
