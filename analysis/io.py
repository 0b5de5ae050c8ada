"""The one place that writes files: atomically, and with the mode the user's umask gives.

Every writer here takes ``(path, data)`` in that order.  It writes to a temporary file of a unique
name next to ``path`` (so two writers of the same file never share a temporary), flushes and
fsyncs it, then renames it into place.  A crash or an exception at any point leaves ``path``
either absent or exactly as it was before, and removes the temporary file.

Durability.  By default every file is fsynced before its rename, so it survives an OS crash or a
power cut as soon as the writer returns.  ``durable=False`` skips that fsync (about 7 ms per file
on this project's ext4 disk, as long as a cheap scene takes to compute): the file is still
written whole to the temporary and renamed, so every reader, and every later process after this
one is killed (SIGKILL, the OOM killer: the kernel's page cache survives the process), sees the
old file or the whole new one, never a part.  Only an OS crash or a power cut before the kernel
writes the data back (after ``vm.dirty_expire_centisecs``: 30 s by default, 600 s on the machine
these numbers come from; or at :func:`sync_to_disk`) can leave such a file empty or cut short
under its final name.  The scene records of a batch (``analysis.campaign.execute.run_batch``)
are the only files written this way, and a torn record fails validation and is recomputed.  A
batch calls :func:`sync_to_disk` every few seconds and before its manifest, so a manifest on disk
means its records are on disk (durability at batch granularity, one sync instead of one per
file).

Files are created with ``os.open(..., 0o666)``, so the process umask decides their mode (0644
under umask 022): collaborators on a shared cluster file system can read them.  ``tempfile.mkstemp``
is not used because it creates files 0600.
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import os
import secrets
import stat
from pathlib import Path

__all__ = ["read_bytes_bounded", "UnsafeFile", "write_bytes_atomic", "write_text_atomic", "write_json_atomic", "write_csv_atomic",
           "save_figure", "json_default", "dumps_json", "sync_to_disk"]


class UnsafeFile(OSError):
    """A file that is not read: not a regular file (a FIFO, a device, a folder), or over the size
    limit (``too_big``).  The message says which, in words."""

    def __init__(self, message: str, path, too_big: bool = False):
        super().__init__(message)
        self.filename, self.too_big = str(path), too_big

    def __str__(self):
        return self.args[0]


_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def _size_text(n: int) -> str:
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} bytes"


def read_bytes_bounded(path: str | Path, limit: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them.

    Never blocks and never reads without bound: the file is opened non-blocking (a FIFO opens at
    once), and anything but a regular file (a FIFO, ``/dev/zero`` or a symlink to it, a folder) or
    a file over ``limit`` bytes (a sparse 3 GB file) raises :class:`UnsafeFile` before a byte is
    read.  A file that grows while it is read is cut at ``limit + 1`` bytes and refused too.
    Other errors (missing, no permission) are the usual OSError."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = next((k for test, k in _KINDS if test(st.st_mode)), "a special file")
            raise UnsafeFile(f"{kind}, not a regular file", path)
        if st.st_size > limit:
            raise UnsafeFile(f"{_size_text(st.st_size)}, over the limit of {_size_text(limit)}", path, True)
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > limit:
            raise UnsafeFile(f"over the limit of {_size_text(limit)} (it grew while read)", path, True)
        return b"".join(chunks)
    finally:
        os.close(fd)


def _temporary_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.partial")


def write_bytes_atomic(path: str | Path, data: bytes, *, durable: bool = True) -> None:
    """Write ``data`` to ``path`` through a unique temporary file, fsync (unless ``durable`` is
    false: see the module's docstring) and rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary_name(path)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | Path, text: str, *, durable: bool = True) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"), durable=durable)


def json_default(o):
    """JSON encoding of numpy scalars and arrays, dataclasses, sets and tuples; else ``str``."""
    try:
        import numpy as np

        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
    except ImportError:  # pragma: no cover
        pass
    if dataclasses.is_dataclass(o):
        return dataclasses.asdict(o)
    if isinstance(o, (set, tuple)):
        return list(o)
    return str(o)


def dumps_json(data) -> str:
    """The project's one JSON text format (indent 1, NaN and inf allowed, trailing newline)."""
    return json.dumps(data, indent=1, allow_nan=True, default=json_default) + "\n"


def write_json_atomic(path: str | Path, data, *, durable: bool = True) -> None:
    """Write ``data`` as JSON to ``path`` atomically."""
    write_text_atomic(path, dumps_json(data), durable=durable)


@functools.lru_cache(maxsize=1)
def _syncfs():
    """glibc's ``syncfs(2)`` (Linux), or None where there is none."""
    try:
        import ctypes

        fn = ctypes.CDLL(None, use_errno=True).syncfs
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int]
    return fn


def sync_to_disk(path: str | Path) -> None:
    """Write every file written so far on the file system that holds ``path`` (a file or a
    folder that exists) to disk: data and renames, with one ``syncfs(2)`` (Linux; ``os.sync()``
    elsewhere).  Makes the ``durable=False`` writes before it as durable as fsynced ones.
    Raises OSError if the file system reports a write error."""
    fn = _syncfs()
    if fn is None:
        os.sync()
        return
    fd = os.open(path, os.O_RDONLY)
    try:
        if fn(fd) != 0:
            import ctypes

            err = ctypes.get_errno()
            raise OSError(err, f"syncfs: {os.strerror(err)}", str(path))
    finally:
        os.close(fd)


def write_csv_atomic(path: str | Path, df, comment: str | None = None) -> None:
    """Write a DataFrame as CSV (no index) atomically, optionally after ``# comment`` lines."""
    text = df.to_csv(index=False)
    if comment:
        text = "".join(f"# {line}\n" for line in comment.splitlines()) + text
    write_text_atomic(path, text)


def save_figure(path: str | Path, fig, *, dpi: int = 120, close: bool = True) -> None:
    """Save a matplotlib figure as PNG atomically (rendered to memory first), then close it."""
    import io as _io

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    write_bytes_atomic(path, buf.getvalue())
    if close:
        import matplotlib.pyplot as plt

        plt.close(fig)
