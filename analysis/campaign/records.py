"""Per-scene records (``result.json``): built, checksummed, read back with validation, and
moved aside when damaged.

A record has two parts:

* the **physics part**: every top-level key except ``provenance`` and ``physics_sha256``
  (``record``, ``status``, ``campaign``, ``scene_id``, ``label``, ``scene``, ``result`` and
  ``error``).  It depends only on the scene, so a rerun of the same scene gives it
  byte for byte (:func:`canonical_bytes`); ``physics_sha256`` is its SHA-256.
* the **provenance** (``provenance``): where, when and how long (git revision, host, pid,
  times, wall and CPU seconds, attempt, failure id, versions, the solver's timing fields, the
  traceback of a failure).

Every read goes through :func:`inspect_record`: the JSON schema of a record
(``workflow/schemas/result.schema.yaml``; a quick check, :mod:`.quickschema`, answers for the
valid ones and jsonschema for the rest), the checksum (a hand edit changes it), the number of
beads (an incomplete record), and, when the campaign's scene is given, that the record is for that
scene.  A record that fails is never used; :func:`quarantine` moves it to
``<scene>/quarantine/<stamp>-result.json`` with ``<stamp>-reason.json`` beside it, and never
deletes anything.  No Snakemake in here.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..io import json_default, write_json_atomic
from ..scene import Scene

#: The format of a record (a record without it, or of another format, is invalid).
RECORD_FORMAT = "granular-ripples.result/2"
RECORD_SCHEMA = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "result.schema.yaml"
#: Keys of a solver's result dict that measure time or name the machine: provenance, not physics.
TIMING_KEYS = ("wall_seconds", "events_per_second", "versions", "lammps_version", "seconds_per_period",
               "run_seconds_per_period", "run_cpu_seconds_per_period", "workdir")
NOT_PHYSICS = ("provenance", "physics_sha256")
#: Why a record is not used (the reason written next to a record that was moved aside).
PROBLEMS = ("missing", "unreadable", "garbled", "invalid", "tampered", "incomplete", "stale")


def canonical_bytes(obj) -> bytes:
    """The one byte form of a physics part: sorted keys, no spaces, exact float repr."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=json_default).encode()


def physics_of(rec: Mapping) -> dict:
    return {k: v for k, v in rec.items() if k not in NOT_PHYSICS}


def physics_checksum(rec: Mapping) -> str:
    return hashlib.sha256(canonical_bytes(physics_of(rec))).hexdigest()


def make_record(*, status: str, campaign: str, scene_id: str, scene: Scene, result: Mapping | None,
                error: Mapping | None, provenance: Mapping) -> dict:
    """A complete record: the physics part, its checksum and the provenance.  The solver's timing
    keys move from ``result`` into ``provenance['timing']``."""
    res = None
    timing: dict[str, Any] = {}
    if result is not None:
        res = {k: v for k, v in result.items() if k not in TIMING_KEYS}
        timing = {k: result[k] for k in TIMING_KEYS if k in result}
    err = None
    prov = dict(provenance)
    if error is not None:
        err = {k: error.get(k) for k in ("type", "message", "where")}
        prov["traceback"] = error.get("traceback")
    prov["timing"] = timing
    rec = {"record": RECORD_FORMAT, "status": status, "campaign": campaign, "scene_id": scene_id,
           "label": scene.label, "scene": scene.to_dict(), "result": res, "error": err}
    # the physics part as the file will hold it (tuples become lists, numpy scalars numbers);
    # its canonical bytes are those of what was read back (sorted keys, exact float repr)
    raw = canonical_bytes(rec)
    rec = json.loads(raw)
    rec["physics_sha256"] = hashlib.sha256(raw).hexdigest()
    rec["provenance"] = prov
    return rec


@functools.lru_cache(maxsize=1)
def _record_schema() -> dict:
    import yaml

    return yaml.load(RECORD_SCHEMA.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


@functools.lru_cache(maxsize=1)
def _validator():
    import jsonschema

    schema = _record_schema()
    cls = jsonschema.validators.validator_for(schema)
    return cls(schema)


@functools.lru_cache(maxsize=1)
def _quick():
    """The quick check of the record schema (:mod:`.quickschema`): True only where jsonschema
    would agree; None if the schema uses what it does not decide."""
    from .quickschema import compile_schema

    return compile_schema(_record_schema())


def schema_errors(rec) -> list:
    """jsonschema's errors of a record against the record schema, sorted by where they are; [] for
    a valid record (jsonschema is asked only when the quick check is not sure)."""
    quick = _quick()
    if quick is not None and quick(rec):
        return []
    return sorted(_validator().iter_errors(rec), key=lambda e: list(map(str, e.absolute_path)))


def inspect_record(path: str | Path, scene: Scene | None = None,
                   scene_id: str | None = None) -> tuple[dict | None, str | None, str]:
    """(record, None, '') for a valid record, else (None, problem, detail).

    ``problem`` is one of :data:`PROBLEMS`.  With ``scene`` (and ``scene_id``) given, a valid
    record made for another scene is ``stale``."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, "missing", f"no file {path}"
    except OSError as exc:
        return None, "unreadable", f"{type(exc).__name__}: {exc}"
    try:
        rec = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        return None, "garbled", f"not JSON ({type(exc).__name__}: {exc}; {len(raw)} bytes)"
    errors = schema_errors(rec)
    if errors:
        e = errors[0]
        where = "/".join(map(str, e.absolute_path)) or "(top level)"
        return None, "invalid", f"does not match the record schema at {where}: {e.message[:200]}"
    if rec["physics_sha256"] != physics_checksum(rec):
        return None, "tampered", "physics_sha256 does not match the physics part (edited by hand?)"
    if rec["status"] == "ok":
        n = rec["scene"].get("N")
        for k in ("zbar", "sigma", "zbar_err", "sigma_err"):
            if len(rec["result"][k]) != n:
                return None, "incomplete", f"result.{k} has {len(rec['result'][k])} values for N = {n}"
    if scene is not None:
        try:
            same = Scene.from_dict(rec["scene"]) == scene
        except Exception:  # noqa: BLE001 -- a record whose scene no longer parses is stale
            same = False
        if not same or (scene_id is not None and rec["scene_id"] != scene_id):
            return None, "stale", "the record was made for a different scene"
    return rec, None, ""


def read_result(path: str | Path, scene: Scene | None = None) -> dict | None:
    """A valid record, or None (missing, unreadable, garbled, invalid, tampered, incomplete or,
    with ``scene``, stale)."""
    return inspect_record(path, scene)[0]


def _stamp() -> str:
    return f"{time.strftime('%Y%m%dT%H%M%S')}-{time.time_ns() % 10**9:09d}-{os.getpid()}"


def quarantine(path: str | Path, problem: str, detail: str) -> Path:
    """Move a damaged record aside (never delete it) and write why; for a missing record, only
    the reason.  Returns the reason file."""
    path = Path(path)
    qdir = path.parent / "quarantine"
    stamp = _stamp()
    moved = None
    if path.exists():
        qdir.mkdir(parents=True, exist_ok=True)
        moved = qdir / f"{stamp}-{path.name}"
        os.replace(path, moved)
    reason = qdir / f"{stamp}-reason.json"
    write_json_atomic(reason, {"record": str(path), "problem": problem, "detail": detail,
                               "moved_to": str(moved) if moved else None,
                               "at": time.strftime("%Y-%m-%dT%H:%M:%S%z")})
    return reason


def quarantine_history(path: str | Path) -> list[str]:
    """Stamps of the records of a scene that were moved aside (or found missing), oldest first."""
    d = Path(path).parent / "quarantine"
    return sorted(p.name[: -len("-reason.json")] for p in d.glob("*-reason.json")) if d.is_dir() else []


def failure_history(path: str | Path) -> list[str]:
    """Ids of the failures recorded next to a scene's result, oldest first."""
    d = Path(path).parent / "failures"
    return sorted(p.stem for p in d.glob("*.json")) if d.is_dir() else []


def batch_token(paths: Sequence[str | Path], retry_failed: bool = True,
                pending: Mapping[str, str] | None = None) -> str:
    """The 'attempt' parameter of a batch job: Snakemake reruns a job whose parameters changed.

    A function of what reruns never delete: the scenes' quarantined records (moved aside when
    damaged or found missing) and, with ``retry_failed``, their failure histories
    (``failures/*.json``).  A finished batch keeps the token it was started with; each new
    failure or damaged record changes it, and the next start reruns that batch, which
    recomputes only what is missing or invalid.  With ``retry_failed`` off a failed scene keeps
    its token (its latest failure, the one in result.json, is left out).
    """
    parts = []
    for p in paths:
        hist = failure_history(p)
        if not retry_failed and hist:
            rec = inspect_record(p)[0]
            if rec is not None and rec["status"] == "failed":
                hist = [h for h in hist if h != rec["provenance"].get("failure_id")]
        q = quarantine_history(p)
        if pending and str(p) in pending:  # a dry run: what the real run would move aside
            q = q + [f"pending-{pending[str(p)]}"]
        if hist or q:
            parts.append(f"{p}|{','.join(hist)}|{','.join(q)}")
    if not parts:
        return "new"
    return "rerun-" + hashlib.sha1("\n".join(sorted(parts)).encode()).hexdigest()[:16]


def attempt_token(path: str | Path, retry_failed: bool = True) -> str:
    """The attempt token of a one-file job (a trajectory): see :func:`batch_token`."""
    hist = failure_history(path)
    return f"retry-after-{hist[-1]}" if (hist and retry_failed) else "new"


def check_campaign(batches: Sequence[tuple[str, Sequence[str]]], scenes: Mapping[str, Scene],
                   cdir: str | Path, *, retry_failed: bool = True, move: bool = True):
    """Check every record of a campaign before any job; return (tokens, damaged).

    ``batches``: (key, scene ids) per batch; ``scenes``: scene id -> Scene; ``cdir``:
    ``results/<campaign>``.  Every record on disk is inspected; a damaged or stale one is moved
    aside (``move``; a dry run only reports it), and so is the absence of a record whose batch
    has a manifest (the batch said it was done).  ``tokens``: batch key -> :func:`batch_token`;
    ``damaged``: (scene id, problem, detail) of every record found wanting.
    """
    cdir = Path(cdir)
    tokens, damaged = {}, []
    for key, ids in batches:
        done = (cdir / "batches" / key / "manifest.json").exists()
        paths, pending = [], {}
        for sid in ids:
            path = cdir / sid / "result.json"
            paths.append(path)
            if not done and not path.exists():
                continue  # not computed yet: its batch will run anyway
            rec, problem, detail = inspect_record(path, scenes[sid], sid)
            if problem is None:
                continue
            damaged.append((sid, problem, detail))
            if move:
                quarantine(path, problem, detail)
            else:
                pending[str(path)] = problem
        tokens[key] = batch_token(paths, retry_failed, pending)
    return tokens, damaged
