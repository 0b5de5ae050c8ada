"""Running a quasi-2D study point by point and publishing each point into a git checkout
(``studies/*/run.sh`` calls this; no Snakemake in here: it runs ``snakemake`` as a program).

    python -m analysis.publish --study quasi2d_dispersion2 [--publish CHECKOUT] [--lock FILE]
        [--land CHECKOUT] [--stop-at HH:MM] [--only "ID ..."] [--config config.yaml]

A point's files (``summary.json``, and ``strobe.npz`` / ``heights.npz`` where the cell wrote
them) go from ``results/<study>/points/<id>/`` to ``CHECKOUT/studies/<study>/points/<id>/``,
committed there alone.  The 3D study's cells (``--study bizon3d [--ranks K]``) go the same way
from ``results/bizon3d/cells/<id>/`` (``summary.json``, ``surface.npz``, ``surface.png``).

**Published** means committed and intact: every file of the point is in the checkout's ``HEAD``
with the blob of the source's bytes (``git hash-object``, so the checkout's own filters apply), the
working copy equals ``HEAD`` there, ``summary.json`` is a JSON object and each ``.npz`` a zip whose
members pass their CRC.  A file on disk is never taken as published because it exists.

**Interrupted** publishes are finished or undone on the next run, before anything else is done
with the point: a point folder that differs from ``HEAD`` (files copied and not committed, a
partial temporary of a killed copy, a commit of a damaged file) is published again from its
source when the source is intact, or restored to ``HEAD`` (files not in ``HEAD`` removed) when it
is not.

**Failures** end the run with a non-zero exit and one line: an unknown study, a run outside the
repository root, a checkout that is not a git work tree, a lock that cannot be taken within
:data:`LOCK_WAIT` seconds, a copy that fails (a full disk: nothing is left half written), a
commit that fails :data:`COMMIT_TRIES` times, a committed blob that is not the source's.  A cell
whose Snakemake run fails leaves no summary to publish; the others go on and the run ends with
exit 1 naming them.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import io as _io
import json
import os
import subprocess
import sys
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from .io import UnsafeFile, read_bytes_bounded, write_bytes_atomic

#: The files of a point, in the order they are copied (summary.json last: it marks a whole point).
FILES = ("strobe.npz", "heights.npz", "summary.json")


@dataclass(frozen=True)
class Study:
    """How a study is run point by point: ``plan`` is the module whose ``plan --config`` lists its
    point ids in the order of value; a point's files live in ``results/<study>/<folder>/<id>/``
    and are published to ``studies/<study>/<folder>/<id>/``; ``ranks`` says whether ``--ranks``
    (MPI ranks per cell, a resource) applies."""

    plan: str
    folder: str = "points"
    files: tuple = FILES
    ranks: bool = False


#: The studies run this way, by their config section / results folder.
STUDIES = {"quasi2d_dispersion": Study("analysis.quasi2d"),
           "quasi2d_dispersion2": Study("analysis.quasi2d.study2"),
           # the 3D study's cells (issue 33): its surface, the picture of it, the summary
           "bizon3d": Study("analysis.studies.bizon3d", folder="cells",
                            files=("surface.npz", "surface.png", "summary.json"), ranks=True)}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: Largest file of a point read (a cell's heights.npz is a few MB).
MAX_FILE_BYTES = 512 * 2**20
#: Largest total that a point's .npz may decompress to (a zip bomb is not intact).
MAX_UNZIPPED_BYTES = 2 * 2**30
LOCK_WAIT = 600.0
COMMIT_TRIES = 60
COMMIT_PAUSE = 5.0


class PublishError(Exception):
    """A failure of the runner or the publisher, in one line."""


@dataclass
class Runner:
    study: str
    publish: Path | None = None
    lock: Path | None = None
    land: Path | None = None
    stop_at: str | None = None
    only: list[str] | None = None
    config: str = "config.yaml"
    python: str = sys.executable
    snakemake: str | None = None
    ranks: int | None = None
    failed: list[str] = field(default_factory=list)
    unlanded: str | None = None

    @property
    def spec(self) -> Study:
        return STUDIES[self.study]

    @property
    def dest(self) -> str:
        return f"studies/{self.study}/{self.spec.folder}"

    def source(self, pid: str) -> Path:
        return Path("results") / self.study / self.spec.folder / pid


def say(text: str) -> None:
    print(f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())} {text}", flush=True)


# --------------------------------------------------------------------------- git


def git(checkout: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    p = subprocess.run(["git", "-C", str(checkout), *args], capture_output=True, text=True, timeout=300)
    if check and p.returncode != 0:
        msg = (p.stderr.strip() or p.stdout.strip()).splitlines()
        raise PublishError(f"git {' '.join(args[:2])} in {checkout} failed: {msg[-1] if msg else p.returncode}")
    return p


def committed(checkout: Path, folder: str) -> dict[str, str]:
    """name -> blob id of the files of ``folder`` in HEAD ({} if none, or no commit yet)."""
    p = git(checkout, "ls-tree", "-z", "HEAD", "--", folder + "/", check=False)
    out = {}
    for entry in p.stdout.split("\0"):
        if "\t" in entry:
            meta, path = entry.split("\t", 1)
            out[path.rsplit("/", 1)[-1]] = meta.split()[2]
    return out


def blob_id(checkout: Path, rel: str, data: bytes) -> str:
    """The blob git would store for ``data`` at ``rel`` in ``checkout`` (its filters applied)."""
    p = subprocess.run(["git", "-C", str(checkout), "hash-object", f"--path={rel}", "--stdin"], input=data,
                       capture_output=True, timeout=300)
    if p.returncode != 0:
        raise PublishError(f"git hash-object in {checkout} failed: {p.stderr.decode(errors='replace').strip()}")
    return p.stdout.decode().strip()


def dirty(checkout: Path, folder: str) -> list[str]:
    """Paths under ``folder`` that differ from HEAD (changed, staged, untracked, deleted)."""
    p = git(checkout, "status", "--porcelain", "-z", "--untracked-files=all", "--", folder)
    return [e[3:] for e in p.stdout.split("\0") if len(e) > 3]


# --------------------------------------------------------------------------- a point's files


def intact(name: str, data: bytes) -> str:
    """'' if the bytes of a point file are whole, else why not (one phrase)."""
    if name.endswith(".png"):
        return "" if data.startswith(PNG_SIGNATURE) and data.endswith(b"IEND\xaeB`\x82") else "not a whole PNG file"
    if name.endswith(".json"):
        try:
            value = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError) as exc:
            return f"not JSON ({type(exc).__name__})"
        return "" if isinstance(value, dict) else f"a JSON {type(value).__name__}, not an object"
    try:
        with zipfile.ZipFile(_io.BytesIO(data)) as z:
            if sum(i.file_size for i in z.infolist()) > MAX_UNZIPPED_BYTES:
                return f"it would decompress to more than {MAX_UNZIPPED_BYTES} bytes"
            bad = z.testzip()
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, NotImplementedError) as exc:
        return f"not a whole npz file ({type(exc).__name__}: {exc})"
    return f"member {bad} fails its CRC" if bad else ""


def read_point(folder: Path, names=FILES) -> tuple[dict[str, bytes], str]:
    """(name -> bytes of the point's files present, '' or why the point is not whole)."""
    files = {}
    for name in names:
        path = folder / name
        try:
            files[name] = read_bytes_bounded(path, MAX_FILE_BYTES)
        except FileNotFoundError:
            continue
        except (UnsafeFile, OSError) as exc:
            return files, f"{path}: {exc}"
        why = intact(name, files[name])
        if why:
            return files, f"{path}: {why}"
    if "summary.json" not in files:
        return files, f"{folder}: no summary.json"
    return files, ""


def published(checkout: Path, folder: str, files: dict[str, bytes] | None) -> str:
    """'' if the point is published (see the module docstring), else why not.  ``files``: the
    source's bytes, or None when there is no intact source (then HEAD's own files are checked)."""
    blobs = committed(checkout, folder)
    if "summary.json" not in blobs:
        return "not committed"
    if files is not None:
        for name, data in files.items():
            if blobs.get(name) != blob_id(checkout, f"{folder}/{name}", data):
                return f"{name} is not committed as the source's bytes"
    if dirty(checkout, folder):
        return "the working copy differs from the commit"
    _, why = read_point(checkout / folder, tuple(blobs))
    return why


# --------------------------------------------------------------------------- publishing


@contextlib.contextmanager
def locked(path: Path | None, wait: float | None = None):
    """``flock`` on ``path`` (None: no lock); PublishError if it cannot be opened or taken within
    ``wait`` seconds (:data:`LOCK_WAIT`)."""
    wait = LOCK_WAIT if wait is None else wait
    if path is None:
        yield
        return
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise PublishError(f"cannot open the lock {path}: {exc.strerror or exc}") from None
    try:
        deadline = time.monotonic() + wait
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    raise PublishError(f"could not take the lock {path} within {wait:g} s") from None
                time.sleep(min(1.0, max(wait / 10, 0.01)))
            except OSError as exc:
                raise PublishError(f"cannot take the lock {path}: {exc.strerror or exc}") from None
        yield
    finally:
        os.close(fd)


def undo(checkout: Path, folder: str) -> None:
    """Restore ``folder`` to HEAD: files not in HEAD removed, the others checked out."""
    blobs = committed(checkout, folder)
    git(checkout, "reset", "-q", "--", folder, check=False)
    d = checkout / folder
    if d.is_dir():
        for p in d.iterdir():
            if p.name not in blobs and (p.is_file() or p.is_symlink()):
                p.unlink()
    if blobs:
        git(checkout, "checkout", "HEAD", "--", folder)
    elif d.is_dir() and not any(d.iterdir()):
        d.rmdir()


def commit(checkout: Path, folder: str, message: str, tries: int | None = None, pause: float | None = None) -> None:
    """``git add`` and ``git commit`` of ``folder`` alone, retried while another git process holds
    the index (a lock); PublishError after ``tries`` (:data:`COMMIT_TRIES`, :data:`COMMIT_PAUSE` s apart)."""
    tries = COMMIT_TRIES if tries is None else tries
    pause = COMMIT_PAUSE if pause is None else pause
    last = ""
    for attempt in range(tries):
        add = git(checkout, "add", "-A", "--", folder, check=False)
        if add.returncode == 0:
            c = git(checkout, "commit", "-q", "-m", message, "--", folder, check=False)
            if c.returncode == 0:
                return
            last = (c.stderr.strip() or c.stdout.strip()).splitlines()
        else:
            last = add.stderr.strip().splitlines()
        last = last[-1] if last else "no message"
        if attempt + 1 < tries:
            time.sleep(pause)
    raise PublishError(f"could not commit {folder} into {checkout} after {tries} tries: {last}")


def publish_point(r: Runner, pid: str) -> str:
    """Publish one point (call it under the lock): 'published', 'already published', or 'nothing
    to publish (why)'.  An interrupted publish of it is finished (from an intact source) or undone
    (without one) first."""
    assert r.publish is not None
    folder = f"{r.dest}/{pid}"
    files, why = read_point(r.source(pid), r.spec.files)
    source = None if why else files
    state = published(r.publish, folder, source)
    if not state:
        return "already published"
    if source is None:
        if dirty(r.publish, folder):
            undo(r.publish, folder)
            say(f"{pid}: an interrupted publish undone ({state}; no whole source: {why})")
        if not published(r.publish, folder, None):
            return "already published"
        return f"nothing to publish ({why})"
    if dirty(r.publish, folder) or committed(r.publish, folder):
        say(f"{pid}: publishing it again ({state})")
    out = r.publish / folder
    try:
        for name in r.spec.files:
            if name in source:
                write_bytes_atomic(out / name, source[name])
            elif (out / name).exists():
                (out / name).unlink()  # a file of an older run of the point that this one did not write
    except OSError as exc:
        with contextlib.suppress(PublishError, OSError):
            undo(r.publish, folder)
        raise PublishError(f"{pid}: cannot copy its files into {out}: {exc.strerror or exc} (undone)") from None
    commit(r.publish, folder, f"{r.study.replace('_', ' ')}: point {pid}")
    state = published(r.publish, folder, source)
    if state:
        raise PublishError(f"{pid}: committed, but not published: {state}")
    return "published"


def land(r: Runner, pid: str) -> None:
    """Merge the branch of ``r.land`` into the checkout's, then fast-forward ``r.land`` to it."""
    if r.land is None:
        return
    mine = git(r.publish, "rev-parse", "--abbrev-ref", "HEAD").stdout.strip()
    theirs = git(r.land, "rev-parse", "--abbrev-ref", "HEAD").stdout.strip()
    if (git(r.publish, "merge", "-q", "--no-edit", theirs, check=False).returncode == 0
            and git(r.land, "merge", "-q", "--ff-only", mine, check=False).returncode == 0):
        say(f"landed {pid} on {r.land}")
        r.unlanded = None
        return
    git(r.publish, "merge", "--abort", check=False)
    r.unlanded = pid
    say(f"could not land {pid} on {r.land} (retried after the next cell)")


def _before_stop(stop_at: str | None) -> bool:
    return not stop_at or time.strftime("%H%M", time.gmtime()) < stop_at.replace(":", "")


def _publish_locked(r: Runner, pid: str) -> str:
    with locked(r.lock):
        result = publish_point(r, pid)
        if result == "published" or (result == "already published" and r.unlanded):
            land(r, pid)
    return result


def run_point(r: Runner, pid: str) -> None:
    """One point: published already (or publishable from an intact source) -> nothing run; else
    its cell through Snakemake, then published."""
    if r.publish is not None:
        result = _publish_locked(r, pid)
        if result in ("published", "already published"):
            say(f"{pid} {result}")
            return
    say(f"running {pid}")
    log = Path("results") / f"{r.study}_point_{pid}.log"
    smk = r.snakemake or str(Path(r.python).parent / "snakemake")
    with open(log, "w") as fh:
        extra = [] if r.ranks is None else ["--config", f"layer3d={{study_nprocs: {r.ranks}}}"]
        code = subprocess.run([smk, "--profile", "workflow/profiles/local", "--cores", str(r.ranks or 1), *extra,
                               "--", str(r.source(pid) / "summary.json")], stdout=fh,
                              stderr=subprocess.STDOUT).returncode
    say(f"{pid}: snakemake exit {code}")
    if r.publish is None:
        if code != 0:
            r.failed.append(pid)
        return
    result = _publish_locked(r, pid)
    say(f"{pid} {result}")
    if result not in ("published", "already published"):
        r.failed.append(pid)


def plan(r: Runner) -> list[str]:
    p = subprocess.run([r.python, "-m", r.spec.plan, "plan", "--config", r.config], capture_output=True,
                       text=True, timeout=600, env={**os.environ, "PYTHONPATH": os.getcwd()})
    if p.returncode != 0:
        lines = (p.stderr.strip() or p.stdout.strip()).splitlines()
        raise PublishError(f"the plan of {r.study} failed: {lines[-1] if lines else p.returncode}")
    return p.stdout.split()


def check(r: Runner) -> None:
    """Everything before any work: the study, the repository root, the checkouts, the lock, the
    stop time (PublishError, one line)."""
    if r.study not in STUDIES:
        raise PublishError(f"unknown study {r.study!r} (STUDY): one of {', '.join(STUDIES)}")
    if not (Path("Snakefile").is_file() and Path(r.config).is_file() and Path("analysis").is_dir()):
        raise PublishError(f"run from the root of a worktree of this repository (no Snakefile, analysis/ or "
                           f"{r.config} in {os.getcwd()})")
    for what, d in (("the checkout to publish into", r.publish), ("LAND", r.land)):
        if d is not None and git(d, "rev-parse", "--is-inside-work-tree", check=False).stdout.strip() != "true":
            raise PublishError(f"{what}, {d}, is not a git work tree")
    if r.ranks is not None and not r.spec.ranks:
        raise PublishError(f"--ranks: the cells of {r.study} run on one rank (only {', '.join(k for k, v in STUDIES.items() if v.ranks)} take ranks)")
    if r.ranks is not None and not 1 <= r.ranks <= 4096:
        raise PublishError(f"--ranks must be a whole number of MPI ranks from 1 to 4096, got {r.ranks}")
    if r.land is not None and r.publish is None:
        raise PublishError("LAND needs a checkout to publish into (the first argument)")
    if r.lock is not None and r.publish is None:
        raise PublishError("LOCK needs a checkout to publish into (the first argument)")
    if r.stop_at is not None:
        hh, _, mm = r.stop_at.partition(":")
        if not (hh.isdigit() and mm.isdigit() and len(mm) == 2 and int(hh) < 24 and int(mm) < 60):
            raise PublishError(f"STOP_AT must be HH:MM (UTC), got {r.stop_at!r}")
        r.stop_at = f"{int(hh):02d}:{mm}"
    with locked(r.lock):
        pass


def run(r: Runner) -> int:
    check(r)
    ids = r.only if r.only is not None else plan(r)
    Path("results").mkdir(exist_ok=True)
    for pid in ids:
        if not _before_stop(r.stop_at):
            say(f"{r.stop_at} UTC passed: no new cell started")
            break
        run_point(r, pid)
    if r.unlanded:
        raise PublishError(f"could not land {r.unlanded} on {r.land}")
    if r.failed:
        print(f"{len(r.failed)} point(s) not published: {' '.join(r.failed)}", file=sys.stderr)
        return 1
    say("all points done")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m analysis.publish", allow_abbrev=False,
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--study", required=True, help=f"the config section of the study: {', '.join(STUDIES)}")
    p.add_argument("--publish", type=Path, help="a git checkout to commit each point into")
    p.add_argument("--lock", type=Path, help="a file to flock around each publication")
    p.add_argument("--land", type=Path, help="a checkout to merge and fast-forward after each publication")
    p.add_argument("--stop-at", help="HH:MM (UTC): start no cell after then")
    p.add_argument("--only", help="just these point ids (space-separated), in this order")
    p.add_argument("--config", default="config.yaml", help="the config holding the study's section")
    p.add_argument("--snakemake", help="the snakemake program (default: beside this Python)")
    p.add_argument("--ranks", type=int, help="MPI ranks per cell (bizon3d: default the plan's)")
    return p


def main(argv=None) -> int:
    a = build_parser().parse_args(argv)
    r = Runner(study=a.study, publish=a.publish, lock=a.lock, land=a.land, stop_at=a.stop_at,
               only=a.only.split() if a.only is not None else None, config=a.config, snakemake=a.snakemake, ranks=a.ranks)
    try:
        return run(r)
    except PublishError as exc:
        print(f"publish: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"publish: {getattr(exc, 'filename', '') or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("publish: interrupted (rerun to continue: an interrupted publish is finished or undone)",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
