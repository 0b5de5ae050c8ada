"""Running scenes: one scene (:func:`execute_scene`), a batch of scenes in one process
(:func:`run_batch`), a short trajectory (:func:`execute_trajectory`).  No Snakemake in here.

Every scene's record is written atomically to ``<scene>/result.json`` as soon as that scene
ends (inside a batch not fsynced one by one: the batch syncs the file system every
:data:`SYNC_SECONDS` and before its manifest; see :mod:`analysis.io`, "Durability").  A run that
fails (any exception of the solver) is recorded as data: ``status: failed`` with the error, and a
copy in ``failures/<failure_id>.json``; the batch goes on.  A batch computes
only the scenes whose record is missing or not valid (see :mod:`.records`), plus the failed ones
when ``retry_failed``, so a batch that was killed, or rerun because one record was damaged,
recomputes nothing else.
"""

from __future__ import annotations

import contextlib
import functools
import os
import socket
import subprocess
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..codehash import scene_scope, stamp
from ..io import sync_to_disk, write_json_atomic, write_text_atomic
from ..scene import Scene
from .records import (classify, failure_history, file_stamp, make_record, quarantine, read_listing_checked,
                      record_text, write_listing, write_record)


@functools.lru_cache(maxsize=8)
def git_revision(where: str | Path = ".") -> tuple[str | None, bool | None]:
    """(commit, dirty) of the checkout at ``where``, or (None, None) outside git (once per
    process)."""
    try:
        rev = subprocess.run(["git", "-C", str(where), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        if rev.returncode != 0:
            return None, None
        dirty = subprocess.run(["git", "-C", str(where), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10)
        return rev.stdout.strip(), bool(dirty.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        return None, None


#: While :func:`redirect_output` holds a job's output in its log: a text stream onto the stderr it
#: replaced (the terminal Snakemake runs in), for progress lines the person waiting should see.
TERMINAL: list = []


def terminal_stream():
    """The stderr a job had before :func:`redirect_output` (None outside one)."""
    return TERMINAL[-1] if TERMINAL else None


@contextlib.contextmanager
def redirect_output(log_path: str | Path | None):
    """Send this process's stdout and stderr (file descriptors 1 and 2) to ``log_path``; the stderr
    they had stays reachable through :func:`terminal_stream`."""
    if log_path is None:
        yield
        return
    Path(log_path).parent.mkdir(parents=True, exist_ok=True)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(log_path, "a", buffering=1) as fh:
        os.dup2(fh.fileno(), 1)
        os.dup2(fh.fileno(), 2)
        TERMINAL.append(os.fdopen(os.dup(saved[1]), "w", buffering=1, encoding="utf-8", errors="replace"))
        try:
            yield
        finally:
            TERMINAL.pop().close()
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def _run_solver(scene: Scene, workdir, progress: bool):
    from ..run import run_scene

    return run_scene(scene, workdir=workdir, progress=progress)


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


def execute_scene(scene_dict: Mapping | Scene, out: str | Path, *, campaign: str = "", scene_id: str = "",
                  log: str | Path | None = None, workdir: str | Path | None = None,
                  repo: str | Path = ".", progress: bool = True, keep_workdir: bool = True,
                  durable: bool = True) -> dict:
    """Run one scene (a scene dict, or a :class:`Scene`) and write its record to ``out``
    (atomically; fsynced unless ``durable`` is false, for a caller that syncs itself).  Returns
    the record.

    Never raises for a failed simulation: the record then has ``status: failed``
    and the error.  Raises only for a bad scene (SceneError), which the workflow
    has ruled out before any job starts.
    """
    scene = scene_dict if isinstance(scene_dict, Scene) else Scene.from_dict(scene_dict)
    rev, dirty = git_revision(str(repo))
    prov: dict[str, Any] = {"attempt": len(failure_history(out)) + 1, "git_revision": rev,
                            "git_dirty": dirty, "host": socket.gethostname(), "pid": os.getpid(),
                            "started_at": _now(), "code": stamp(scene_scope(scene.solver, scene.geometry))}
    wd = None
    if scene.solver == "lammps":
        wd = Path(workdir) if workdir else Path(out).parent / "lammps"
        wd.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    c0 = os.times()
    res = err = None
    with redirect_output(log):
        print(f"[{prov['started_at']}] scene {scene_id or scene.label} ({scene.solver}) attempt {prov['attempt']}",
              file=sys.stderr, flush=True)
        try:
            res = _run_solver(scene, wd, progress)
            status = "ok"
        except Exception as exc:  # noqa: BLE001 -- recorded, never lost
            status = "failed"
            err = {"type": type(exc).__name__, "message": str(exc), "where": getattr(exc, "where", None),
                   "traceback": traceback.format_exc(limit=20)}
            print(f"scene FAILED: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
            traceback.print_exc(file=sys.stderr)
        c1 = os.times()
        prov["wall_seconds"] = time.perf_counter() - t0
        prov["cpu_seconds"] = (c1.user - c0.user) + (c1.system - c0.system) + \
            (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
        prov["finished_at"] = _now()
        if status == "failed":
            prov["failure_id"] = f"{time.time_ns():020d}-{os.getpid()}"  # sorts by time
        print(f"[{prov['finished_at']}] status {status} in {prov['wall_seconds']:.2f} s",
              file=sys.stderr, flush=True)
    if wd is not None and not keep_workdir and status == "ok":
        import shutil

        shutil.rmtree(wd, ignore_errors=True)
    rec = make_record(status=status, campaign=campaign, scene_id=scene_id, scene=scene, result=res,
                      error=err, provenance=prov)
    if status == "failed":
        # Every failure is also kept on its own: a retry replaces result.json.
        write_json_atomic(Path(out).parent / "failures" / f"{prov['failure_id']}.json", rec)
    write_record(out, rec, durable=durable)  # with its checksum file, which Snakemake never deletes
    return rec


# --------------------------------------------------------------------------- batches

#: A batch syncs its records to disk at least this often (and before its manifest), so an OS
#: crash loses at most the records of the last few seconds (they are recomputed).
SYNC_SECONDS = 5.0


def _process_started() -> float | None:
    """When this process started (seconds since the epoch, to 10 ms; from ``/proc``: its start in
    clock ticks since boot against the uptime), or None where there is no ``/proc``."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return time.time() - (uptime - int(fields[19]) / os.sysconf("SC_CLK_TCK"))  # field 22: starttime
    except (OSError, ValueError, IndexError):  # only a measurement
        return None


class _BatchTiming:
    """Where a batch's wall time goes (the ``timing`` of its manifest, and its log's last line):
    from the process start to :func:`run_batch` (Python, imports), the first computed scene (with
    numba's cache), the solver, writing the records, checking them, and the syncs."""

    def __init__(self):
        self.process_started = _process_started()
        self.started = time.time()
        self.seconds = {"check": 0.0, "first_scene": 0.0, "solver": 0.0, "record": 0.0, "sync": 0.0}
        self.computed = 0

    def add(self, key: str, dt: float) -> None:
        self.seconds[key] += dt

    def scene(self, dt: float, solver: float) -> None:
        self.computed += 1
        if self.computed == 1:
            self.seconds["first_scene"] += dt
        else:
            self.seconds["solver"] += solver
            self.seconds["record"] += dt - solver

    def sync(self, where) -> float:
        t = time.perf_counter()
        sync_to_disk(where)
        now = time.perf_counter()
        self.seconds["sync"] += now - t
        return now

    def summary(self) -> dict:
        startup = None if self.process_started is None else self.started - self.process_started
        return {"process_started": self.process_started, "started": self.started, "finished": time.time(),
                "startup_seconds": startup, **{f"{k}_seconds": v for k, v in self.seconds.items()}}

    def line(self) -> str:
        s = self.summary()
        start = "" if s["startup_seconds"] is None else f"start-up {s['startup_seconds']:.2f} s, "
        return (start + f"first scene {s['first_scene_seconds']:.2f} s, then solver {s['solver_seconds']:.2f} s, "
                f"records {s['record_seconds']:.2f} s, checks {s['check_seconds']:.2f} s, syncs {s['sync_seconds']:.2f} s")


def run_batch(scenes: Sequence[Mapping], results_dir: str | Path, manifest: str | Path, *,
              campaign: str, batch: str, retry_failed: bool = True, repo: str | Path = ".",
              keep_workdir: bool = True, progress: bool = False) -> dict:
    """Run the scenes of one batch in this process; write the manifest last.

    ``scenes``: mappings with ``scene_id`` and ``scene`` (a scene dict).  First every damaged
    record is moved aside (:func:`_first_step`); then a scene whose valid record is on disk is kept
    (a failed one too unless ``retry_failed``) and the others are computed.  The SHA-256 of every
    record goes to the batch's listing (``checksums.json``), written just before the manifest.  One line per finished scene goes to stderr with the count done / total.
    Raises RuntimeError at the end (after every scene was tried) if some scene has no valid
    record, so the batch is not taken as finished.  The records are synced to disk every
    :data:`SYNC_SECONDS` and before the manifest, not one by one.
    """
    results_dir = Path(results_dir)
    results_dir.mkdir(parents=True, exist_ok=True)
    total = len(scenes)
    timing = _BatchTiming()
    t0 = last_sync = time.perf_counter()
    entries, computed, kept, broken = [], 0, 0, []
    listing: dict[str, dict] = {}
    print(f"[{_now()}] batch {batch}: {total} scenes", file=sys.stderr, flush=True)
    plan = _first_step(scenes, results_dir, Path(manifest).parent, retry_failed, broken, timing)
    for k, item in enumerate(scenes, 1):
        sid = item["scene_id"]
        out = results_dir / sid / "result.json"
        if isinstance(plan[sid], str):  # its scene could not be read (the traceback is above)
            print(f"[{k}/{total}] {sid}: {plan[sid]}", file=sys.stderr, flush=True)
            continue
        scene, run, rec, digest = plan[sid]
        try:
            t2 = time.perf_counter()
            if run:
                rec = execute_scene(scene, out, campaign=campaign, scene_id=sid,
                                    log=out.parent / "scene.log", repo=repo, progress=progress,
                                    keep_workdir=keep_workdir, durable=False)
                digest = record_text(rec)[1]  # the bytes written
                computed += 1
                timing.scene(time.perf_counter() - t2, rec["provenance"]["wall_seconds"])
                if time.perf_counter() - last_sync >= SYNC_SECONDS:
                    last_sync = timing.sync(results_dir)
                what = f"{rec['status']} in {rec['provenance']['wall_seconds']:.3f} s"
                if rec["status"] == "failed":
                    what += f" ({rec['error']['type']}: {rec['error']['message'][:120]})"
            else:
                kept += 1
                what = f"kept ({rec['status']})"
            entries.append({"scene_id": sid, "status": rec["status"], "physics_sha256": rec["physics_sha256"]})
            listing[sid] = {"file_sha256": digest, "physics_sha256": rec["physics_sha256"]}
        except Exception as exc:  # noqa: BLE001 -- one scene never loses its batch-mates
            broken.append(sid)
            what = f"ERROR {type(exc).__name__}: {exc}"
            traceback.print_exc(file=sys.stderr)
        print(f"[{k}/{total}] {sid}: {what}", file=sys.stderr, flush=True)
    timing.sync(results_dir)  # every record on disk before the manifest says the batch is done
    wall = time.perf_counter() - t0
    summary = {"batch": batch, "campaign": campaign, "scenes": entries, "computed": computed, "kept": kept,
               "wall_seconds": wall, "finished_at": _now(), "timing": timing.summary()}
    print(f"[{_now()}] batch {batch}: {total} done ({computed} computed, {kept} kept"
          f"{', ' + str(len(broken)) + ' broken' if broken else ''}) in {wall:.2f} s; {timing.line()}",
          file=sys.stderr, flush=True)
    if broken:
        raise RuntimeError(f"batch {batch}: {len(broken)} scene(s) without a record: {', '.join(broken[:5])}")
    for sid, entry in listing.items():  # size and mtime of the listed bytes: what a parse compares
        entry.update(file_stamp(results_dir / sid / "result.json", entry["file_sha256"]))
    write_listing(Path(manifest).parent, listing)  # what the next check compares the records with
    write_json_atomic(manifest, summary)
    return summary


def _first_step(scenes: Sequence[Mapping], results_dir: Path, batch_dir: Path, retry_failed: bool,
                broken: list, timing: _BatchTiming) -> dict:
    """The first step of a batch: every record checked against the batch's listing, and every
    damaged one moved aside with its reason (a missing one its batch had written: the reason only)
    before anything is computed -- exactly what the parse-time check found pending, so the batch's
    token after this job is the one it ran with.  Returns scene id -> (scene, run?, record, digest),
    or the error of a scene that cannot be read."""
    t1 = time.perf_counter()
    listed, fault = read_listing_checked(batch_dir, [item["scene_id"] for item in scenes])
    if fault:
        print(f"  batch {batch_dir.name}: {fault}: its records are checked against their own checksum "
              "files, and one that nothing vouches for is recomputed", file=sys.stderr, flush=True)
    plan = {}
    for item in scenes:
        sid = item["scene_id"]
        out = results_dir / sid / "result.json"
        try:
            scene = Scene.from_dict(item["scene"])
            rec, problem, detail, digest = classify(out, scene, sid, listed, fault)
            if problem is not None:
                quarantine(out, problem, detail)
                print(f"  {sid}: record {'moved aside' if problem != 'missing' else 'missing'} "
                      f"({problem}: {detail})", file=sys.stderr, flush=True)
            run = rec is None or (rec["status"] == "failed" and retry_failed)
            plan[sid] = (scene, run, rec, digest)
        except Exception as exc:  # noqa: BLE001 -- one scene never loses its batch-mates
            broken.append(sid)
            plan[sid] = f"ERROR {type(exc).__name__}: {exc}"
            traceback.print_exc(file=sys.stderr)
    timing.add("check", time.perf_counter() - t1)
    return plan


def execute_trajectory(scene_dict: Mapping, out: str | Path, *, log: str | Path | None = None,
                       workdir: str | Path | None = None, progress: bool = True) -> bool:
    """Sample z_i(t) of a short run and write it as CSV (t, plate, z1..zN); a failed run writes a
    CSV with a ``# failed:`` comment line and no rows, and keeps the failure in
    ``failures/<id>.json`` (so the next start retries it).  Returns True on success."""
    import numpy as np

    scene = Scene.from_dict(scene_dict)
    with redirect_output(log):
        try:
            if scene.solver == "reference":
                from ..reference import simulate
                traj = simulate(scene, progress=progress)
            else:
                from ..lammps_driver import simulate
                wd = Path(workdir) if workdir else Path(out).parent / "lammps"
                wd.mkdir(parents=True, exist_ok=True)
                traj = simulate(scene, workdir=wd, progress=progress)
            t = np.asarray(traj.t, dtype=float)
            z = np.asarray(traj.z, dtype=float)
            zp, _ = scene.plate(t)
            head = "t,plate," + ",".join(f"z{i + 1}" for i in range(z.shape[1]))
            lines = [f"# scene {scene.label}; period T = {scene.period!r}; events {traj.events}", head]
            for k in range(t.size):
                lines.append(",".join(repr(float(x)) for x in (t[k], zp[k], *z[k])))
            write_text_atomic(out, "\n".join(lines) + "\n")
            return True
        except Exception as exc:  # noqa: BLE001
            traceback.print_exc(file=sys.stderr)
            fid = f"{time.time_ns():020d}-{os.getpid()}"
            write_json_atomic(Path(out).parent / "failures" / f"{fid}.json",
                              {"failure_id": fid, "type": type(exc).__name__, "message": str(exc),
                               "scene": scene.to_dict(), "at": _now()})
            head = "t,plate," + ",".join(f"z{i + 1}" for i in range(scene.N))
            write_text_atomic(out, f"# failed: {type(exc).__name__}: {exc}\n{head}\n")
            return False
