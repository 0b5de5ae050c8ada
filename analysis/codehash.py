"""Which code made a record: a short hash of the source that computes it, and the check of kept
records against this checkout (it reads source files, imports only :mod:`analysis.io` of the
package, and writes nothing).

Snakemake reruns a job when its rule's code changes, not when a module that the job imports
does, so a kept ``results/`` can hold records of older code without a sign.  Every record
written since carries ``code = {"scope": ..., "hash": ...}`` (:func:`stamp`; a 1D campaign record
in its provenance, a quasi-2D or 3D summary at its top level):

* a **scope** names what made the record (:data:`SCOPES`): its root modules, and whether LAMMPS
  inputs (``lammps_inputs/``) enter it;
* its **hash** is the first 12 hex digits of the SHA-256 over the scope's files: every module of
  ``analysis/`` that the roots import (module level and inside functions, read from the source
  with :mod:`ast`, the parent packages included), each as its syntax tree without docstrings
  (a comment, a docstring or a reformatting changes no hash), then the LAMMPS inputs' bytes.
  It is computed once per process and scope, from at most :data:`MAX_FILES` files of at most
  :data:`MAX_FILE_BYTES` each.

:func:`judge` says whether a record's code is this checkout's (``current``), another's
(``other``: its numbers may be stale) or ``unknown`` (a record from before records carried a
hash: every committed study summary of before, which stays byte-identical until it is rerun).
``python -m analysis.codehash check PATH ...`` reads every ``result.json`` and ``summary.json``
under the paths (bounded) and prints one line per path; it exits 1 when a record is from other
code (``make checks`` runs it on ``results/default`` and ``studies/``).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping

from .io import UnsafeFile, read_bytes_bounded

#: The checkout whose code is hashed (the folder that holds ``analysis/``).
REPO = Path(__file__).resolve().parent.parent
#: Hex digits of a code hash kept in a record.
HASH_DIGITS = 12
#: Most source files in one scope, and the largest one read (a hash past them is refused).
MAX_FILES, MAX_FILE_BYTES = 400, 2 * 2**20
#: Most records one ``check`` reads under one path, and the largest record read.
MAX_RECORDS, MAX_RECORD_BYTES = 200_000, 64 * 2**20
#: The files a check reads: a 1D campaign record, a cell's result, a study point's summary.
RECORD_NAMES = ("result.json", "summary.json")
#: Folders a check never enters: records moved aside, and kept failures.
SKIPPED_FOLDERS = ("quarantine", "failures")


@dataclass(frozen=True)
class Scope:
    """What makes one kind of record: the modules it runs (with what they import), whether the
    LAMMPS inputs enter it, and what to run to remake such a record."""

    roots: tuple[str, ...]
    lammps_inputs: bool
    rerun: str


#: Every kind of record that carries a code hash.
SCOPES: dict[str, Scope] = {
    "column-reference": Scope(("analysis.reference", "analysis.trajectory"), False,
                              "move results/<campaign> aside and run the workflow again (`make run` for the "
                              "default campaign); a kept record is never recomputed"),
    "column-lammps": Scope(("analysis.lammps_driver", "analysis.trajectory"), True,
                           "move results/<campaign> aside and run the workflow again (`make run` for the "
                           "default campaign); a kept record is never recomputed"),
    "quasi2d-cell": Scope(("analysis.cells.quasi2d.runner",), True,
                          "rerun the cell (`python -m analysis.quasi2d run`, or its study's workflow target)"),
    "quasi2d-point": Scope(("analysis.studies.dispersion1.plan", "analysis.studies.dispersion2.plan"), True,
                           "rerun the point (`snakemake --forcerun quasi2d_dispersion_point <its summary.json>`, or "
                           "quasi2d_dispersion2_point), then publish it"),
    "quasi2d-cost": Scope(("analysis.studies.quasi2d_cost.plan",), True,
                          "rerun the rung (`python -m analysis.studies.quasi2d_cost.plan ... --force`)"),
    "layer3d": Scope(("analysis.cells.layer3d.runner",), True,
                     "rerun the cell (`snakemake layer3d`, or `python -m analysis.cells.layer3d run`)"),
}


class CodeHashError(ValueError):
    """A scope that cannot be hashed (unknown, or past the bounds)."""


def scene_scope(solver: str, geometry: str = "column") -> str:
    """The scope of a campaign record of a scene with this solver and geometry."""
    if geometry == "quasi2d":
        return "quasi2d-cell"
    return "column-lammps" if solver == "lammps" else "column-reference"


# --------------------------------------------------------------------------- the import closure


def module_file(name: str, root: Path) -> Path | None:
    """The source file of module ``name`` under ``root`` (``a.b`` -> a/b.py or a/b/__init__.py)."""
    base = root.joinpath(*name.split("."))
    for f in (base.with_suffix(".py"), base / "__init__.py"):
        if f.is_file():
            return f
    return None


def _read_source(path: Path) -> bytes:
    try:
        return read_bytes_bounded(path, MAX_FILE_BYTES)
    except UnsafeFile as exc:
        raise CodeHashError(f"cannot hash {path}: {exc}") from None


def _imports(tree: ast.AST, name: str, is_package: bool, package: str) -> set[str]:
    """Modules of ``package`` named by the imports of ``tree`` (module ``name``), and for
    ``from x import y`` also ``x.y`` (a submodule or not: :func:`closure` keeps those with a file)."""
    here = name if is_package else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = here.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names if a.name != "*")
    return {m for m in out if m == package or m.startswith(package + ".")}


def closure(roots: Iterable[str], root: Path = REPO) -> dict[str, Path]:
    """Every module of the package that ``roots`` import, directly or not, with their parent
    packages: module name -> source file.  CodeHashError past :data:`MAX_FILES`."""
    roots = list(roots)
    package = roots[0].split(".")[0] if roots else "analysis"
    found: dict[str, Path] = {}
    todo = list(roots)
    while todo:
        name = todo.pop()
        parts = name.split(".")
        todo.extend(".".join(parts[:k]) for k in range(1, len(parts)) if ".".join(parts[:k]) not in found)
        if name in found:
            continue
        f = module_file(name, root)
        if f is None:
            continue
        found[name] = f
        if len(found) > MAX_FILES:
            raise CodeHashError(f"more than {MAX_FILES} modules in the closure of {', '.join(roots)}")
        tree = ast.parse(_read_source(f), filename=str(f))
        todo.extend(m for m in _imports(tree, name, f.name == "__init__.py", package) if m not in found)
    return found


def _without_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def source_digest(path: Path) -> str:
    """SHA-256 of a module's syntax tree without its docstrings (comments and layout are not in it)."""
    st = path.stat()
    return _digest(str(path), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=1024)
def _digest(path: str, mtime_ns: int, size: int) -> str:  # once per file version and process
    tree = _without_docstrings(ast.parse(_read_source(Path(path)), filename=path))
    return hashlib.sha256(ast.dump(tree, annotate_fields=False).encode()).hexdigest()


@functools.lru_cache(maxsize=32)
def code_hash(scope: str, root: str | Path = REPO) -> str:
    """The hash of the code of ``scope`` in the checkout ``root`` (once per process and scope)."""
    if scope not in SCOPES:
        raise CodeHashError(f"unknown code scope {scope!r} (known: {', '.join(SCOPES)})")
    root = Path(root)
    spec = SCOPES[scope]
    h = hashlib.sha256(f"granular-ripples code hash 1\n{scope}\n".encode())
    for name, f in sorted(closure(spec.roots, root).items()):
        h.update(f"{name} {source_digest(f)}\n".encode())
    if spec.lammps_inputs:
        inputs = sorted(p for p in (root / "lammps_inputs").rglob("*.lmp") if p.is_file())
        if len(inputs) > MAX_FILES:
            raise CodeHashError(f"more than {MAX_FILES} LAMMPS inputs under {root / 'lammps_inputs'}")
        for p in inputs:
            h.update(f"{p.relative_to(root).as_posix()} {hashlib.sha256(_read_source(p)).hexdigest()}\n".encode())
    return h.hexdigest()[:HASH_DIGITS]


def stamp(scope: str) -> dict:
    """The ``code`` entry of a record made now by the code of ``scope``.  Never raises: code that
    cannot be hashed gives ``hash: None`` and the reason (a record of unknown code)."""
    try:
        return {"scope": scope, "hash": code_hash(scope)}
    except (CodeHashError, OSError, SyntaxError) as exc:
        return {"scope": scope, "hash": None, "error": str(exc)}


def stamped(record: Mapping, scope: str) -> dict:
    """``record`` with its ``code`` entry (a new dict; the record itself is left alone)."""
    return {**record, "code": stamp(scope)}


# --------------------------------------------------------------------------- judging records


def record_code(record) -> dict | None:
    """The ``code`` entry of a record (top level, or in a campaign record's provenance)."""
    if not isinstance(record, Mapping):
        return None
    code = record.get("code")
    if code is None and isinstance(record.get("provenance"), Mapping):
        code = record["provenance"].get("code")
    return code if isinstance(code, Mapping) else None


def judge(code: Mapping | None) -> str:
    """``current`` (this checkout's code), ``other`` or ``unknown`` (no hash, or an unknown scope)."""
    if not code or code.get("scope") not in SCOPES or not isinstance(code.get("hash"), str):
        return "unknown"
    return "current" if code["hash"] == code_hash(code["scope"]) else "other"


def record_files(where: Path) -> Iterable[Path]:
    """The records under ``where`` (itself if it is one), in name order, skipping the folders of
    records moved aside; CodeHashError past :data:`MAX_RECORDS`."""
    if where.is_file():
        yield where
        return
    n = 0
    for dirpath, dirnames, filenames in os.walk(where):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIPPED_FOLDERS and not d.startswith("."))
        for f in sorted(filenames):
            if f in RECORD_NAMES:
                n += 1
                if n > MAX_RECORDS:
                    raise CodeHashError(f"{where}: more than {MAX_RECORDS} records; check a smaller folder")
                yield Path(dirpath) / f


def survey(where: str | Path) -> dict:
    """Counts of the records under ``where`` by :func:`judge` (and ``unreadable``), with one example
    of other code: {"current": n, "other": n, "unknown": n, "unreadable": n, "example": (path, code)}."""
    out: dict = {"current": 0, "other": 0, "unknown": 0, "unreadable": 0, "example": None, "scopes": set()}
    for f in record_files(Path(where)):
        try:
            rec = json.loads(read_bytes_bounded(f, MAX_RECORD_BYTES))
        except (UnsafeFile, OSError, ValueError):
            out["unreadable"] += 1
            continue
        code = record_code(rec)
        verdict = judge(code)
        out[verdict] += 1
        if verdict == "other":
            out["scopes"].add(code["scope"])
            if out["example"] is None:
                out["example"] = (f, dict(code))
    return out


def survey_line(where: str | Path, s: Mapping) -> str:
    """One line on :func:`survey`'s counts, with what to run when some records are from other code."""
    total = s["current"] + s["other"] + s["unknown"] + s["unreadable"]
    if not total:
        return f"{where}: no records"
    parts = [f"{s['current']} from this checkout's code"] if s["current"] else []
    if s["unknown"]:
        parts.append(f"{s['unknown']} of unknown code (written before records carried a code hash)")
    if s["unreadable"]:
        parts.append(f"{s['unreadable']} unreadable")
    if not s["other"]:
        return f"{where}: {total} records: " + ", ".join(parts)
    path, code = s["example"]
    hints = "; ".join(sorted({SCOPES[sc].rerun for sc in s["scopes"]}))
    return (f"{where}: STALE: {s['other']} of {total} records are from other code (e.g. {path}: "
            f"{code['scope']} {code['hash']}, this checkout's {code_hash(code['scope'])}), their numbers "
            f"may not be this code's; to remake them: {hints}" + (f" ({', '.join(parts)})" if parts else ""))


def main(argv=None) -> int:
    """``python -m analysis.codehash check PATH ...``: one line per path on the code of its
    records, exit 1 if some are from other code; ``python -m analysis.codehash show``: the hash
    of every scope."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m analysis.codehash", description=main.__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    ck = sub.add_parser("check", help="say which records under each path are from this checkout's code")
    ck.add_argument("paths", nargs="+", help="folders (or records) to read, e.g. results/default studies")
    sub.add_parser("show", help="print the code hash of every scope")
    args = ap.parse_args(argv)
    try:
        if args.command == "show":
            for sc in SCOPES:
                print(f"{sc}: {code_hash(sc)}")
            return 0
        stale = False
        for p in args.paths:
            if not Path(p).exists():
                print(f"{p}: no such file or folder", file=sys.stderr)
                return 2
            s = survey(p)
            stale |= bool(s["other"])
            print(survey_line(p, s))
        return 1 if stale else 0
    except CodeHashError as exc:
        print(exc, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
