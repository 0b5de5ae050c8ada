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
``<scene>/quarantine/<stamp>-result.json`` with ``<stamp>-<problem>-reason.json`` beside it, and
never deletes anything (a path on the way that is not a folder, such as a scene folder replaced
by a file or a ``quarantine`` that is a file, is renamed aside the same way).

Records are read with bounds (:func:`analysis.io.read_bytes_bounded`): a record that is a FIFO, a
symlink to ``/dev/zero`` or a file over :data:`MAX_RECORD_BYTES` (a sparse 3 GB file) is
``unreadable`` from its ``fstat``, never read.

Each batch lists the SHA-256 of the records it wrote in ``batches/<key>/checksums.json``
(:func:`write_listing`, beside its manifest): a valid record whose bytes are not the listed ones
was changed after its batch and is ``changed`` (:func:`compare_listing`), so that a table never
shows a record its batch did not write.  This catches edits, not forgeries: whoever can write
``results/`` can rewrite a listing too.

:func:`check_campaign` (at every Snakemake parse) only reads: it decides which records are
damaged and gives their batches a new token; the batch job then moves them aside first
(:func:`.execute.run_batch`).  A parse does not read and hash a record that is still the one its
batch listed: the listing notes each record's size and mtime (:func:`file_stamp`, taken from the
bytes the batch hashed), and a record with that size and mtime whose checksum file agrees is
taken as checked (:func:`unchanged_since_listing`), as long as the record format and schema are
those the listing was written under.  Every other reader (the batch job's first step, the
aggregate, the publisher, ``--check``) reads and hashes every record.  No Snakemake in here.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import stat
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..io import UnsafeFile, json_default, read_bytes_bounded, write_json_atomic
from ..scene import Scene

#: The format of a record (a record without it, or of another format, is invalid).
RECORD_FORMAT = "granular-ripples.result/2"
RECORD_SCHEMA = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "result.schema.yaml"
#: Keys of a solver's result dict that measure time or name the machine: provenance, not physics.
TIMING_KEYS = ("wall_seconds", "events_per_second", "versions", "lammps_version", "seconds_per_period",
               "run_seconds_per_period", "run_cpu_seconds_per_period", "workdir")
NOT_PHYSICS = ("provenance", "physics_sha256")
#: Why a record is not used (the reason written next to a record that was moved aside).
PROBLEMS = ("missing", "unreadable", "garbled", "invalid", "tampered", "incomplete", "stale", "changed",
            "unlisted")
#: Largest record read (one of 100 000 beads is ~8 MB); a bigger file is unreadable, never read.
MAX_RECORD_BYTES = 64 * 2**20
#: The file of a batch that lists its records' SHA-256 (written by the batch, beside its manifest).
LISTING = "checksums.json"
#: The listing's stamp of a record's bytes (:func:`file_stamp`): what a parse compares instead of reading.
STAMP_KEYS = ("size", "mtime_ns")
#: The second copy of a record's checksum, beside it (``result.json.sha256``): written by the job
#: just before the record, and like it never a declared output, so Snakemake never deletes it.
SIDECAR_SUFFIX = ".sha256"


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
    from ..yamlio import read_yaml

    return read_yaml(RECORD_SCHEMA)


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
    return inspect_file(path, scene, scene_id)[:3]


def inspect_file(path: str | Path, scene: Scene | None = None, scene_id: str | None = None):
    """:func:`inspect_record` and the SHA-256 of the file's bytes (None if it could not be read)."""
    path = Path(path)
    try:
        raw = read_bytes_bounded(path, MAX_RECORD_BYTES)
    except FileNotFoundError:
        return None, "missing", f"no file {path}", None
    except UnsafeFile as exc:
        return None, "unreadable", str(exc), None
    except OSError as exc:
        return None, "unreadable", f"{type(exc).__name__}: {exc}", None
    digest = hashlib.sha256(raw).hexdigest()
    return (*_inspect_bytes(raw, scene, scene_id), digest)


def _inspect_bytes(raw: bytes, scene: Scene | None, scene_id: str | None):
    try:
        rec = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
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


# --------------------------------------------------------------------------- batch listings


def read_listing(batch_dir: str | Path) -> dict[str, dict]:
    """scene id -> {"file_sha256", "physics_sha256"} of the records a batch wrote last
    (``checksums.json``; for a batch of an older version, the physics checksums of its manifest);
    {} if there is none or it cannot be read (see :func:`read_listing_checked` for why)."""
    return read_listing_checked(batch_dir)[0]


def _entry(v, stamped: bool = False) -> dict | None:
    if not isinstance(v, dict):
        return None
    out = {k: v[k] for k in ("file_sha256", "physics_sha256") if isinstance(v.get(k), str)}
    if out and stamped and "file_sha256" in out:
        out.update({k: v[k] for k in STAMP_KEYS if type(v.get(k)) is int})
    return out or None


@functools.lru_cache(maxsize=1)
def rules_sha256() -> str:
    """SHA-256 of what decides a record's validity beside its bytes: :data:`RECORD_FORMAT` and the
    record schema's file.  A listing's size-and-mtime stamps count only under the rules they were
    taken under (a listing of older rules sends each record through the full check again)."""
    return hashlib.sha256(RECORD_FORMAT.encode() + b"\0" + RECORD_SCHEMA.read_bytes()).hexdigest()


def file_stamp(path: str | Path, digest: str) -> dict:
    """{"size", "mtime_ns"} of the record at ``path`` if its bytes are those of SHA-256 ``digest``
    (read and hashed once more, with the stamp taken from the same open file), else {}: the
    listing stamps only the bytes it lists."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return {}
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_RECORD_BYTES:
            return {}
        h = hashlib.sha256()
        while chunk := os.read(fd, 1 << 20):
            h.update(chunk)
        after = os.fstat(fd)
    except OSError:
        return {}
    finally:
        os.close(fd)
    if h.hexdigest() != digest or (after.st_size, after.st_mtime_ns) != (st.st_size, st.st_mtime_ns):
        return {}
    return {"size": st.st_size, "mtime_ns": st.st_mtime_ns}


def unchanged_since_listing(path: str | Path, listed: Mapping | None) -> bool:
    """True when the record at ``path`` is, by the cheap check, the one its batch listed: a regular
    file of the listing's size and mtime (to the nanosecond), and its checksum file, if any,
    names the listed SHA-256.  False (read it in full) for anything else, a listing without
    stamps included.  Only an edit that keeps size and mtime (``touch -r``: a forgery) passes."""
    if not listed or "file_sha256" not in listed or any(type(listed.get(k)) is not int for k in STAMP_KEYS):
        return False
    try:
        st = os.stat(path)
    except OSError:
        return False
    if not stat.S_ISREG(st.st_mode) or st.st_size != listed["size"] or st.st_mtime_ns != listed["mtime_ns"]:
        return False
    side = read_sidecar(path)
    return side is None or side == listed["file_sha256"]


def read_listing_checked(batch_dir: str | Path, scene_ids: Sequence[str] = ()) -> tuple[dict[str, dict], str]:
    """(entries, fault) of a batch's listing (:func:`read_listing`).  ``fault`` is '' for a
    listing that lists every one of ``scene_ids`` that has a record on disk (or for no listing
    and no manifest: a batch that has not finished yet), else one line saying what is wrong with
    it: unreadable, garbled, or incomplete (``{"scenes": {}}``).  A record that a damaged listing
    does not list is vouched for only by its own checksum file (:func:`classify`)."""
    batch_dir = Path(batch_dir)
    for name in (LISTING, "manifest.json"):
        path = batch_dir / name
        try:
            data = json.loads(read_bytes_bounded(path, MAX_RECORD_BYTES).decode("utf-8"))
        except FileNotFoundError:
            continue
        except UnsafeFile as exc:
            return {}, f"its listing {path} is unreadable ({exc})"
        except OSError as exc:
            return {}, f"its listing {path} is unreadable ({type(exc).__name__}: {exc})"
        except (ValueError, RecursionError) as exc:
            return {}, f"its listing {path} is garbled (not JSON: {type(exc).__name__})"
        entries = data.get("scenes") if isinstance(data, dict) else None
        stamped = name == LISTING and data.get("rules_sha256") == rules_sha256()
        out: dict[str, dict] = {}
        if isinstance(entries, dict):
            out = {str(k): e for k, v in entries.items() if (e := _entry(v, stamped)) is not None}
        elif isinstance(entries, list):
            out = {str(v["scene_id"]): {"physics_sha256": e["physics_sha256"]} for v in entries
                   if isinstance(v, dict) and "scene_id" in v and (e := _entry(v)) and "physics_sha256" in e}
        else:
            return {}, f"its listing {path} is garbled (no mapping of scenes)"
        bad = len(entries) - len(out)
        unlisted = [sid for sid in scene_ids if sid not in out and os.path.lexists(batch_dir.parents[1] / sid / "result.json")]
        if bad or unlisted:
            n = len(scene_ids) or len(entries)
            return out, (f"its listing {path} is incomplete: it lists {len(out)} of {n} scenes"
                         + (f", {bad} garbled" if bad else "")
                         + (f" (not {', '.join(unlisted[:3])}{' …' if len(unlisted) > 3 else ''})" if unlisted else ""))
        return out, ""
    return {}, ""


def sidecar_path(path: str | Path) -> Path:
    """The checksum file of a record (``result.json.sha256``)."""
    path = Path(path)
    return path.with_name(path.name + SIDECAR_SUFFIX)


def read_sidecar(path: str | Path) -> str | None:
    """The SHA-256 that a record's checksum file gives (None: no such file); '' for a checksum
    file that is damaged (not one SHA-256 in hex, not a regular file, unreadable)."""
    try:
        text = read_bytes_bounded(sidecar_path(path), 256).decode("ascii").strip()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError):
        return ""
    return text if len(text) == 64 and all(c in "0123456789abcdef" for c in text) else ""


def record_text(rec: Mapping) -> tuple[str, str]:
    """(text, SHA-256 of its UTF-8 bytes) of a record as :func:`write_record` writes it."""
    from ..io import dumps_json

    text = dumps_json(rec)
    return text, hashlib.sha256(text.encode("utf-8")).hexdigest()


def write_record(path: str | Path, rec: Mapping, *, durable: bool = True) -> str:
    """Write a record and its checksum file; returns the SHA-256 of the record's bytes.  The
    checksum file goes first: a kill between the two leaves the old record (or none) beside a
    checksum that does not match it, so the record is recomputed, never trusted."""
    from ..io import write_text_atomic

    text, digest = record_text(rec)
    write_text_atomic(sidecar_path(path), digest + "\n", durable=durable)
    write_text_atomic(path, text, durable=durable)
    return digest


def write_listing(batch_dir: str | Path, entries: Mapping[str, Mapping]) -> None:
    """The batch's listing: scene id -> {"file_sha256", "physics_sha256"}, and "size" and
    "mtime_ns" where the entry has them (:func:`file_stamp`), under the current rules."""
    write_json_atomic(Path(batch_dir) / LISTING, {"rules_sha256": rules_sha256(),
                                                  "scenes": {k: dict(v) for k, v in entries.items()}})


def compare_listing(rec: Mapping, digest: str | None, listed: Mapping | None) -> str:
    """'' if the record is the one its batch listed (or it is not listed), else why not."""
    if not listed:
        return ""
    want = listed.get("file_sha256")
    if want is not None and digest != want:
        return (f"the file is not the one its batch wrote (SHA-256 {str(digest)[:12]}…, listed "
                f"{str(want)[:12]}…): changed after its batch")
    want = listed.get("physics_sha256")
    if want is not None and rec.get("physics_sha256") != want:
        return "its physics_sha256 is not the one its batch manifest lists: changed after its batch"
    return ""


def classify(path: str | Path, scene: Scene, scene_id: str, listed: Mapping[str, Mapping],
             listing_fault: str = ""):
    """(record, problem, detail, digest) of one scene's record against its batch's listing and
    its own checksum file (:func:`write_record`): a missing record of a listed scene (its batch had
    written it) is ``missing``; an unlisted missing one is not computed yet (problem None, record
    None); a valid record that is not the listed one, or not the one its checksum file names, is
    ``changed``; with ``listing_fault`` (the listing is damaged: :func:`read_listing_checked`), a
    valid record that neither the listing nor a checksum file vouches for is ``unlisted``.  The one
    rule of the parse-time check, the batch job and the aggregate."""
    rec, problem, detail, digest = inspect_file(path, scene, scene_id)
    if problem == "missing" and scene_id not in listed:
        return None, None, "", None
    if problem is None:
        why = compare_listing(rec, digest, listed.get(scene_id))
        side = read_sidecar(path)
        if not why and side is not None and side != digest:
            why = (f"the file is not the one its batch wrote (SHA-256 {str(digest)[:12]}…, its checksum file "
                   f"{sidecar_path(path).name} says {side[:12] or 'nothing readable'}…): changed after its batch")
        if why:
            return None, "changed", why, digest
        if listing_fault and scene_id not in listed and side is None:
            return None, "unlisted", f"nothing vouches for it: {listing_fault}, and it has no checksum file", digest
    return rec, problem, detail, digest


def read_result(path: str | Path, scene: Scene | None = None) -> dict | None:
    """A valid record, or None (missing, unreadable, garbled, invalid, tampered, incomplete or,
    with ``scene``, stale)."""
    return inspect_record(path, scene)[0]


def _stamp() -> str:
    return f"{time.strftime('%Y%m%dT%H%M%S')}-{time.time_ns() % 10**9:09d}-{os.getpid()}"


def _clear_way(folder: Path, stamp: str) -> list[str]:
    """Rename aside the first path on the way to ``folder`` that exists but is not a folder (a
    scene folder replaced by a file); returns what was renamed, as 'old -> new'."""
    for d in [folder, *folder.parents]:
        if d.is_dir():
            return []
        if os.path.lexists(d):
            aside = d.with_name(f"{d.name}.{stamp}.not-a-folder")
            os.replace(d, aside)
            return [f"{d} -> {aside}"]
    return []


def quarantine(path: str | Path, problem: str, detail: str) -> Path:
    """Move a damaged record aside (never delete it) and write why; for a missing record, only
    the reason.  A scene folder (or a folder above it) that is a file, and a ``quarantine`` that is
    not a folder, are renamed aside first (``<name>.<stamp>.not-a-folder``).  Returns the reason
    file, ``<stamp>-<problem>-reason.json``."""
    path = Path(path)
    qdir = path.parent / "quarantine"
    stamp = _stamp()
    renamed = _clear_way(path.parent, stamp)
    if os.path.lexists(qdir) and not qdir.is_dir():
        aside = qdir.with_name(f"quarantine.{stamp}.not-a-folder")
        os.replace(qdir, aside)
        renamed.append(f"{qdir} -> {aside}")
    moved = None
    if os.path.lexists(path):
        qdir.mkdir(parents=True, exist_ok=True)
        moved = qdir / f"{stamp}-{path.name}"
        os.replace(path, moved)
    reason = qdir / f"{stamp}-{problem}-reason.json"
    info = {"record": str(path), "problem": problem, "detail": detail,
            "moved_to": str(moved) if moved else None, "at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    if renamed:
        info["renamed"] = renamed
    write_json_atomic(reason, info)
    return reason


def _reasons(path: str | Path) -> list[tuple[str, str]]:
    """(stamp, token entry) of each reason file of a scene, oldest first: the entry is the problem
    for a reason named ``<stamp>-<problem>-reason.json``, the stamp for an older one."""
    d = Path(path).parent / "quarantine"
    if not d.is_dir():
        return []
    out = []
    for p in d.glob("*-reason.json"):
        base = p.name[: -len("-reason.json")]
        head, _, last = base.rpartition("-")
        out.append((head, last) if last in PROBLEMS and head else (base, base))
    return sorted(out)


def quarantine_history(path: str | Path) -> list[str]:
    """Stamps of the records of a scene that were moved aside (or found missing), oldest first."""
    return [stamp for stamp, _ in _reasons(path)]


def failure_history(path: str | Path) -> list[str]:
    """Ids of the failures recorded next to a scene's result, oldest first."""
    d = Path(path).parent / "failures"
    return sorted(p.stem for p in d.glob("*.json")) if d.is_dir() else []


def batch_token(paths: Sequence[str | Path], retry_failed: bool = True,
                pending: Mapping[str, str] | None = None) -> str:
    """The 'attempt' parameter of a batch job: Snakemake reruns a job whose parameters changed.

    A function of what reruns never delete: the scenes' quarantine reasons (one per record moved
    aside or found missing: its problem) and, with ``retry_failed``, their failure histories
    (``failures/*.json``), plus ``pending`` (path -> problem: the records found damaged now, which
    the batch job will move aside as its first step, writing exactly those reasons).  So the token
    is the same before that job (damage pending) and after it (reasons written): the job runs once.
    A finished batch keeps the token it was started with; each new failure or damaged record
    changes it.  With ``retry_failed`` off a failed scene keeps its token (its latest failure,
    the one in result.json, is left out).
    """
    parts = []
    for p in paths:
        hist = failure_history(p)
        if not retry_failed and hist:
            rec = inspect_record(p)[0]
            if rec is not None and rec["status"] == "failed":
                hist = [h for h in hist if h != rec["provenance"].get("failure_id")]
        q = [entry for _, entry in _reasons(p)]
        if pending and str(p) in pending:
            q = q + [pending[str(p)]]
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
                   cdir: str | Path, *, retry_failed: bool = True, faults: list | None = None):
    """Check every record of a campaign before any job; return (tokens, damaged).  Reads only.

    ``batches``: (key, scene ids) per batch; ``scenes``: scene id -> Scene; ``cdir``:
    ``results/<campaign>``.  Every record is inspected (with bounds) and compared with its batch's
    listing (:func:`classify`; a record its listing stamps with its present size and mtime is not
    read: :func:`unchanged_since_listing`): a damaged, stale or changed record, or the absence of one its batch
    had written, is pending; its batch gets the token it will have once its job has moved the
    record aside (:func:`batch_token`), so Snakemake reruns that batch, which moves it and
    recomputes only what is missing or invalid.  ``tokens``: batch key -> token; ``damaged``:
    (scene id, problem, detail) of every record found wanting.  ``faults``, if given, gets
    (batch key, one line) for each damaged listing.
    """
    cdir = Path(cdir)
    tokens, damaged = {}, []
    for key, ids in batches:
        listed, fault = read_listing_checked(cdir / "batches" / key, ids)
        if fault and faults is not None:
            faults.append((key, fault))
        paths, pending = [], {}
        for sid in ids:
            path = cdir / sid / "result.json"
            paths.append(path)
            if not fault and unchanged_since_listing(path, listed.get(sid)):
                continue  # the bytes its batch listed, checked then under these rules
            _, problem, detail, _ = classify(path, scenes[sid], sid, listed, fault)
            if problem is not None:
                damaged.append((sid, problem, detail))
                pending[str(path)] = problem
        tokens[key] = batch_token(paths, retry_failed, pending)
    return tokens, damaged
