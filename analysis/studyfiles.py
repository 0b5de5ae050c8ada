"""The one reader of the studies' stored files: a cell's ``summary.json``, ``strobe.npz`` and
``heights.npz``, and the JSON files beside them (``reclassify.json``, predictions).  A leaf (it
imports only :mod:`analysis.io` and numpy), so every study, the 3D one too, reads through it.

Every read is bounded and checked, and a file that fails is a :class:`StudyFileError` whose text
is one line naming the file and the reason, never a traceback or a hang:

* the file must be a regular file of at most :data:`MAX_JSON_BYTES` / :data:`MAX_NPZ_BYTES` (a
  FIFO, ``/dev/zero`` or a sparse huge file is refused from its ``fstat``, never read);
* an ``.npz`` must be a whole zip whose members together decompress to at most
  :data:`MAX_UNPACKED_BYTES` (a 1.5 MB file that would unpack to 1.5 GB is refused from its
  directory, before anything is decompressed), with no pickled objects, and each array of the
  dtype kind and shape its summary implies (``width`` columns, as many frames as times);
* a summary must be a JSON object with a string ``id``, a ``params`` object whose ``N`` and
  ``width`` are in range (a negative or huge width never reaches ``math``), and numbers (or
  null) where a wavelength is; with ``folder`` given, its ``id`` must be the folder's name (a
  copied cell folder is not another seed).

:func:`load_cells` reads a folder of cells: a damaged cell is left out with its reason (the caller
says it in one line), and a cell id given twice is refused.
"""

from __future__ import annotations

import io as _io
import json
import math
import zipfile
import zlib
from pathlib import Path
from typing import Any, Iterable, Mapping

from .io import UnsafeFile, read_bytes_bounded

MAX_JSON_BYTES = 16 * 2**20
MAX_NPZ_BYTES = 256 * 2**20
MAX_UNPACKED_BYTES = 1 * 2**30
#: Largest cell width (in bead diameters) and bead count a summary may give.
MAX_WIDTH = 100_000
MAX_N = 100_000
#: The fields of a summary that hold a length (a number or null).
LENGTHS = ("lambda_measured", "lambda_measured_err", "lambda_peak")


class StudyFileError(ValueError):
    """A stored study file refused: ``path`` and ``reason`` (one line together)."""

    def __init__(self, path: str | Path, reason: str):
        self.path, self.reason = str(path), reason
        super().__init__(f"{path}: {reason}")

    def __str__(self):
        return self.args[0]


def read_raw(path: str | Path, limit: int) -> bytes:
    """The bytes of a stored file, bounded; StudyFileError for a missing, special, huge or
    unreadable file."""
    try:
        return read_bytes_bounded(path, limit)
    except FileNotFoundError:
        raise StudyFileError(path, "no such file") from None
    except UnsafeFile as exc:
        raise StudyFileError(path, str(exc)) from None
    except OSError as exc:
        raise StudyFileError(path, f"unreadable ({exc.strerror or exc})") from None


def read_json(path: str | Path, limit: int = MAX_JSON_BYTES) -> Any:
    raw = read_raw(path, limit)
    if not raw.strip():
        raise StudyFileError(path, "empty")
    try:
        return json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise StudyFileError(path, f"not JSON ({type(exc).__name__}: {str(exc)[:80]})") from None


def read_json_object(path: str | Path, what: str = "a JSON object") -> dict:
    data = read_json(path)
    if not isinstance(data, dict):
        raise StudyFileError(path, f"holds a JSON {type(data).__name__}, not {what}")
    return data


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_summary(s: Any, path: str | Path, folder: str | None = None) -> dict:
    """``s`` if it is a usable cell summary (see the module docstring), else StudyFileError."""
    if not isinstance(s, dict):
        raise StudyFileError(path, f"holds a JSON {type(s).__name__}, not a cell summary (an object)")
    sid = s.get("id")
    if not isinstance(sid, str) or not sid:
        raise StudyFileError(path, f"no cell id (id: {sid!r})")
    if folder is not None and sid != folder:
        raise StudyFileError(path, f"its id {sid!r} is not its folder's name {folder!r} (a copied cell folder?)")
    params = s.get("params")
    if params is None and s.get("status") not in (None, "ok"):
        params = {}  # a failed cell may have none; nothing is measured from it
    if not isinstance(params, dict):
        raise StudyFileError(path, f"no params object (params: {type(params).__name__})")
    for key, top, kind in (("width", MAX_WIDTH, "number"), ("N", MAX_N, "integer")):
        v = params.get(key)
        ok = _number(v) and math.isfinite(v) and 0 < v <= top and (kind == "number" or float(v).is_integer())
        if v is not None and not ok:
            raise StudyFileError(path, f"params.{key} = {v!r}: an {kind} in (0, {top}]")
    for key in LENGTHS:
        v = s.get(key)
        if v is not None and not _number(v):
            raise StudyFileError(path, f"{key} = {v!r}: a number or null")
    return s


def read_summary(path: str | Path, folder: str | None = None) -> dict:
    """A cell's ``summary.json``, read and checked (:func:`check_summary`)."""
    return check_summary(read_json(path), path, folder)


#: The arrays of a stored cell file: name -> (dtype kinds, shape with "F" frames, "W" width,
#: an int, or None for any).
STROBE = {"h_centi_d": ("i", ("F", "W")), "scale": ("fiu", ()), "spp": ("iu", ()), "t": ("fiu", ("F",)),
          "phase": ("iu", ())}
STROBE_OPTIONAL = {"h_robust_centi_d": ("i", ("F", "W")), "phase_robust": ("iu", ())}
HEIGHTS = {"z_centi_d": ("i", (None, "F", "W", None)), "scale": ("fiu", ()), "phases": ("iu", (None,)),
           "spp": ("iu", ()), "t": ("fiu", ("F",)), "width": ("fiu", ()), "missing": ("iu", ())}
#: a ramp's Γ per stored frame: (frames,) or (phases, frames)
HEIGHTS_OPTIONAL = {"gamma": ("f", None)}


def read_npz(path: str | Path, arrays: Mapping[str, tuple], optional: Mapping[str, tuple] | None = None,
             width: int | None = None) -> dict:
    """The arrays of a stored ``.npz``, each checked against ``arrays`` (required) and
    ``optional``: its dtype kind and its shape, where "W" must be ``width`` (when given) and "F"
    the same number of frames everywhere.  Bounded (file size, unpacked size); no pickles.  The
    arrays are read-only views of the file's bytes."""
    raw = read_raw(path, MAX_NPZ_BYTES)
    if not raw:
        raise StudyFileError(path, "empty")
    try:
        with zipfile.ZipFile(_io.BytesIO(raw)) as z:
            members = {i.filename: i for i in z.infolist()}
            unpacked = sum(i.file_size for i in members.values())
            if unpacked > MAX_UNPACKED_BYTES:
                raise StudyFileError(path, f"would unpack to {unpacked / 1e9:.3g} GB (at most "
                                           f"{MAX_UNPACKED_BYTES / 1e9:.3g} GB): not read")
            out, frames = {}, None
            names = sorted(m[:-4] for m in members if m.endswith(".npy"))
            for name, (kinds, shape) in {**arrays, **(optional or {})}.items():
                info = members.get(name + ".npy")
                if info is None:
                    if name in arrays:
                        raise StudyFileError(path, f"no array {name!r} (it has {', '.join(names) or 'none'})")
                    continue
                a = _read_member(z, info, path, name)
                frames = _check_array(a, name, kinds, shape, width, frames, path)
                out[name] = a
        return out
    except StudyFileError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError, NotImplementedError) as exc:
        raise StudyFileError(path, f"not a whole npz file ({type(exc).__name__}: {str(exc)[:80]})") from None


def _read_member(z: zipfile.ZipFile, info: zipfile.ZipInfo, path, name: str):
    """One array of an npz: its header checked first (no object dtype; its size at most what the
    member unpacks to), so a lying header never allocates."""
    import numpy as np
    from numpy.lib import format as npformat

    with z.open(info) as fh:
        version = npformat.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = npformat.read_array_header_1_0(fh)
        else:
            shape, fortran, dtype = npformat.read_array_header_2_0(fh)
        if dtype.hasobject:
            raise StudyFileError(path, f"{name} holds Python objects (a pickle): not read")
        size = math.prod(shape) * dtype.itemsize
        if size > info.file_size:
            raise StudyFileError(path, f"{name} claims {size} bytes of data in a member of {info.file_size} bytes")
        data = fh.read(size)
        if len(data) != size:
            raise StudyFileError(path, f"{name} is cut short ({len(data)} of {size} bytes)")
    a = np.frombuffer(data, dtype=dtype)
    return a.reshape(shape, order="F" if fortran else "C")


def _check_array(a, name: str, kinds: str, shape: tuple | None, width, frames, path):
    if a.dtype.kind not in kinds:
        raise StudyFileError(path, f"{name} is of dtype {a.dtype}, not of kind {kinds!r}")
    if shape is None:
        return frames
    if len(a.shape) != len(shape):
        raise StudyFileError(path, f"{name} has shape {a.shape}, not {len(shape)}-dimensional")
    for n, want in zip(a.shape, shape):
        if want == "W" and width is not None and n != width:
            raise StudyFileError(path, f"{name} has {n} columns, its summary's width is {width}")
        if want == "F":
            frames = n if frames is None else frames
            if n != frames:
                raise StudyFileError(path, f"{name} has {n} frames, another array {frames}")
        if isinstance(want, int) and n != want:
            raise StudyFileError(path, f"{name} has shape {a.shape}")
    return frames


def cell_width(summary: Mapping) -> int | None:
    """The width in columns that a cell's stored arrays must have (None if the summary has none)."""
    w = (summary.get("params") or {}).get("width")
    return None if w is None else int(round(float(w)))


def read_strobe(path: str | Path, summary: Mapping | None = None) -> dict:
    """A cell's ``strobe.npz`` (h_centi_d, scale, spp, t, and the robust arrays if there)."""
    return read_npz(path, STROBE, STROBE_OPTIONAL, cell_width(summary) if summary else None)


def read_heights(path: str | Path, summary: Mapping | None = None) -> dict:
    """A cell's ``heights.npz`` (z_centi_d: phases x frames x width x beads, and its scales)."""
    return read_npz(path, HEIGHTS, HEIGHTS_OPTIONAL, cell_width(summary) if summary else None)


def load_cells(roots: Iterable[str | Path], *, files: Iterable[str] = ()) -> tuple[list[tuple[Path, dict]], list[str]]:
    """(cells, refused) of every ``<root>/<id>/summary.json``: each summary read and checked
    against its folder's name, and each of ``files`` (``strobe.npz``, ``heights.npz``) that the
    cell has read and checked against it.  A damaged cell is left out; ``refused`` has one line
    per cell left out, naming it and why; a cell id found twice (in two roots, say) is refused
    the second time."""
    cells: list[tuple[Path, dict]] = []
    refused: list[str] = []
    seen: dict[str, Path] = {}
    readers = {"strobe.npz": read_strobe, "heights.npz": read_heights}
    for root in roots:
        root = Path(root)
        if not root.is_dir():
            continue
        for d in sorted(p for p in root.iterdir() if p.is_dir()):
            path = d / "summary.json"
            if not path.exists() and not path.is_symlink():
                continue
            try:
                s = read_summary(path, d.name)
                if s["id"] in seen:
                    raise StudyFileError(path, f"cell {s['id']!r} given twice (first in {seen[s['id']]})")
                for name in files:
                    if (d / name).exists() or (d / name).is_symlink():
                        readers[name](d / name, s)
            except StudyFileError as exc:
                refused.append(f"cell {d.name} left out: {exc}")
                continue
            seen[s["id"]] = d
            cells.append((d, s))
    return cells, refused
