"""The one file writer (analysis.io): atomic, crash-safe, umask-derived modes.

Failures are injected where a real crash or a full disk would strike: in the middle of the data
(half written, then ENOSPC), at fsync, at the rename, and before any byte (an object JSON cannot
encode).  After each, the target is absent (fresh write) or byte-for-byte the previous good
version (rewrite), and no temporary file is left next to it.
"""
from __future__ import annotations

import dataclasses
import errno
import json
import math
import os
import stat
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import io as aio
from analysis.io import (dumps_json, json_default, save_figure, write_bytes_atomic, write_csv_atomic,
                         write_json_atomic, write_text_atomic)


def entries(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


@pytest.fixture
def umask():
    """Set the process umask for one test, restore it afterwards."""
    old = os.umask(0o022)
    os.umask(old)
    yield lambda m: os.umask(m)
    os.umask(old)


# --------------------------------------------------------------------------- failure injection


class _HalfThenFull:
    """A file object that writes half of the data, flushes it to the file, then fails."""

    def __init__(self, fh):
        self._fh = fh

    def write(self, data):
        self._fh.write(data[: len(data) // 2])
        self._fh.flush()
        raise OSError(errno.ENOSPC, "No space left on device")

    def __getattr__(self, name):
        return getattr(self._fh, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._fh.close()
        return False


def fail_mid_write(monkeypatch):
    real = os.fdopen
    monkeypatch.setattr(os, "fdopen", lambda fd, *a, **k: _HalfThenFull(real(fd, *a, **k)))


def fail_fsync(monkeypatch):
    def boom(fd):
        raise OSError(errno.EIO, "Input/output error")
    monkeypatch.setattr(os, "fsync", boom)


def fail_rename(monkeypatch):
    def boom(src, dst):
        raise OSError(errno.EXDEV, "Invalid cross-device link")
    monkeypatch.setattr(os, "replace", boom)


def interrupt_at_fsync(monkeypatch):
    def boom(fd):
        raise KeyboardInterrupt
    monkeypatch.setattr(os, "fsync", boom)


FAILURES = {"mid-write": (fail_mid_write, OSError), "fsync": (fail_fsync, OSError),
            "rename": (fail_rename, OSError), "interrupt": (interrupt_at_fsync, KeyboardInterrupt)}

WRITERS = {
    "bytes": (write_bytes_atomic, b"first record\n" * 50, b"second, longer record\n" * 80),
    "text": (write_text_atomic, "premier enregistrement, \u00e9t\u00e9\n" * 50, "second\n" * 300),
    "json": (write_json_atomic, {"status": "ok", "beta": 0.0123, "sigma": [0.1] * 40},
             {"status": "failed", "error": "x" * 2000}),
    "csv": (write_csv_atomic, pd.DataFrame({"a": range(50), "b": np.linspace(0, 1, 50)}),
            pd.DataFrame({"a": range(500)})),
}


def read_back(kind, path):
    if kind == "bytes":
        return path.read_bytes()
    if kind == "text":
        return path.read_text(encoding="utf-8")
    if kind == "json":
        return json.loads(path.read_text())
    return pd.read_csv(path)


def same(kind, got, want):
    if kind == "csv":
        pd.testing.assert_frame_equal(got, want)
        return True
    return got == want


@pytest.mark.parametrize("failure", FAILURES)
@pytest.mark.parametrize("kind", WRITERS)
def test_failed_fresh_write_leaves_nothing(tmp_path, monkeypatch, kind, failure):
    writer, first, _ = WRITERS[kind]
    inject, exc = FAILURES[failure]
    target = tmp_path / "out" / "record.dat"
    inject(monkeypatch)
    with pytest.raises(exc):
        writer(target, first)
    monkeypatch.undo()
    assert not target.exists()
    assert entries(target.parent) == set()  # no partial target, no temporary


@pytest.mark.parametrize("failure", FAILURES)
@pytest.mark.parametrize("kind", WRITERS)
def test_failed_rewrite_keeps_the_previous_good_record(tmp_path, monkeypatch, kind, failure):
    writer, first, second = WRITERS[kind]
    inject, exc = FAILURES[failure]
    target = tmp_path / "record.dat"
    writer(target, first)
    before = target.read_bytes()
    inject(monkeypatch)
    with pytest.raises(exc):
        writer(target, second)
    monkeypatch.undo()
    assert target.read_bytes() == before
    assert same(kind, read_back(kind, target), first)
    assert entries(tmp_path) == {"record.dat"}


@pytest.mark.parametrize("kind", WRITERS)
def test_rewrite_replaces_the_record_and_leaves_no_temporary(tmp_path, kind):
    writer, first, second = WRITERS[kind]
    target = tmp_path / "deep" / "er" / "record.dat"  # parents are created
    writer(target, first)
    assert same(kind, read_back(kind, target), first)
    writer(target, second)
    assert same(kind, read_back(kind, target), second)
    assert entries(target.parent) == {"record.dat"}


def test_unencodable_json_fails_before_touching_the_target(tmp_path):
    target = tmp_path / "r.json"
    write_json_atomic(target, {"ok": 1})
    loop: list = []
    loop.append(loop)
    with pytest.raises(ValueError, match="[Cc]ircular"):
        write_json_atomic(target, loop)
    assert json.loads(target.read_text()) == {"ok": 1}
    assert entries(tmp_path) == {"r.json"}


def test_data_is_flushed_and_fsynced_in_the_temporary_before_the_rename(tmp_path, monkeypatch):
    target = tmp_path / "r.bin"
    data = b"0123456789" * 1000
    seen = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        seen.append(("fsync", os.fstat(fd).st_size, target.exists()))
        real_fsync(fd)

    def replace(src, dst):
        src = Path(src)
        seen.append(("replace", src.parent == target.parent, src.name.startswith("."),
                     src.name.endswith(".partial"), Path(dst) == target))
        real_replace(src, dst)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    write_bytes_atomic(target, data)
    # the whole data reached the temporary file before fsync; the target appeared only at the rename
    assert seen == [("fsync", len(data), False), ("replace", True, True, True, True)]
    assert target.read_bytes() == data


def test_temporary_names_are_unique_hidden_and_next_to_the_target(tmp_path):
    target = tmp_path / "sub" / "result.json"
    names = {aio._temporary_name(target) for _ in range(200)}
    assert len(names) == 200
    for n in names:
        assert n.parent == target.parent
        assert n.name.startswith(".result.json.") and n.name.endswith(".partial")
        assert f".{os.getpid()}." in n.name


def test_a_stale_temporary_of_the_same_name_is_not_overwritten(tmp_path, monkeypatch):
    """O_EXCL: a temporary that exists already (another writer's) makes the write fail, untouched."""
    target = tmp_path / "r.txt"
    fixed = tmp_path / ".r.txt.fixed.partial"
    fixed.write_text("another writer's")
    monkeypatch.setattr(aio, "_temporary_name", lambda p: fixed)
    with pytest.raises(FileExistsError):
        write_text_atomic(target, "mine")
    assert fixed.read_text() == "another writer's" and not target.exists()


# --------------------------------------------------------------------------- modes


@pytest.mark.parametrize("mask,mode", [(0o022, 0o644), (0o027, 0o640), (0o002, 0o664), (0o077, 0o600)])
@pytest.mark.parametrize("kind", WRITERS)
def test_mode_comes_from_the_umask(tmp_path, umask, kind, mask, mode):
    writer, first, second = WRITERS[kind]
    umask(mask)
    target = tmp_path / "r.dat"
    writer(target, first)
    assert stat.S_IMODE(target.stat().st_mode) == mode
    target.chmod(0o600)  # a rewrite does not inherit a narrower mode either
    writer(target, second)
    assert stat.S_IMODE(target.stat().st_mode) == mode


def test_figure_mode_comes_from_the_umask(tmp_path, umask):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    umask(0o022)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    save_figure(tmp_path / "f.png", fig)
    assert stat.S_IMODE((tmp_path / "f.png").stat().st_mode) == 0o644


# --------------------------------------------------------------------------- formats


@dataclasses.dataclass
class _Point:
    x: float
    tags: tuple


def test_json_text_format_and_encodings():
    data = {"a": np.float64(0.5), "n": np.int64(3), "arr": np.arange(3), "b": np.bool_(True),
            "nan": math.nan, "inf": math.inf, "set": {2}, "tup": (1, 2), "p": _Point(1.5, ("u",)),
            "path": Path("x/y"), "s": "\u00e9"}
    text = dumps_json(data)
    assert text.endswith("}\n") and not text.endswith("\n\n")
    assert text.startswith('{\n "a": 0.5,\n "n": 3,\n "arr": [\n  0,\n  1,\n  2\n ],')  # indent 1
    assert "NaN" in text and "Infinity" in text
    back = json.loads(text)
    assert back["a"] == 0.5 and type(back["n"]) is int and back["arr"] == [0, 1, 2] and back["b"] is True
    assert math.isnan(back["nan"]) and back["inf"] == math.inf
    assert back["set"] == [2] and back["tup"] == [1, 2] and back["p"] == {"x": 1.5, "tags": ["u"]}
    assert back["path"] == "x/y" and back["s"] == "\u00e9"
    assert text == json.dumps(data, indent=1, allow_nan=True, default=json_default) + "\n"


def test_json_default_of_each_kind():
    assert json_default(np.float32(0.25)) == 0.25 and type(json_default(np.float32(0.25))) is float
    assert json_default(np.array([[1, 2]])) == [[1, 2]]
    assert json_default(_Point(2.0, (1,))) == {"x": 2.0, "tags": (1,)}
    assert json_default({3}) == [3] and json_default((4, 5)) == [4, 5]
    assert json_default(Path("p")) == "p"


def test_written_json_and_text_are_utf8(tmp_path):
    write_json_atomic(tmp_path / "r.json", {"name": "\u00e9t\u00e9", "x": [1, 2.5]})
    raw = (tmp_path / "r.json").read_bytes()
    assert raw == dumps_json({"name": "\u00e9t\u00e9", "x": [1, 2.5]}).encode("utf-8")
    write_text_atomic(tmp_path / "t.txt", "\u03b2 = 0.03\n")
    assert (tmp_path / "t.txt").read_bytes() == "\u03b2 = 0.03\n".encode("utf-8")


def test_csv_has_no_index_and_comment_lines_first(tmp_path):
    df = pd.DataFrame({"scene_id": ["a/b", "c"], "beta": [0.01, np.nan]})
    write_csv_atomic(tmp_path / "t.csv", df, comment="campaign t\nsecond line")
    text = (tmp_path / "t.csv").read_text()
    assert text == "# campaign t\n# second line\n" + df.to_csv(index=False)
    assert text.splitlines()[2] == "scene_id,beta"
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "t.csv", comment="#"), df)
    write_csv_atomic(tmp_path / "u.csv", df)
    assert (tmp_path / "u.csv").read_text() == df.to_csv(index=False)
    write_csv_atomic(tmp_path / "v.csv", df, comment="")
    assert (tmp_path / "v.csv").read_text() == df.to_csv(index=False)


def test_save_figure_writes_a_png_at_the_dpi_and_closes_the_figure(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2.0, 1.5))
    ax.plot([0, 1], [1, 0])
    save_figure(tmp_path / "f.png", fig, dpi=50)
    raw = (tmp_path / "f.png").read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(raw[16:20], "big"), int.from_bytes(raw[20:24], "big")
    assert (width, height) == (100, 75)
    assert not plt.fignum_exists(fig.number)
    fig2, _ = plt.subplots(figsize=(1.0, 1.0))
    save_figure(tmp_path / "g.png", fig2, close=False)
    raw = (tmp_path / "g.png").read_bytes()
    assert int.from_bytes(raw[16:20], "big") == 120  # default dpi 120
    assert plt.fignum_exists(fig2.number)
    plt.close(fig2)
    assert entries(tmp_path) == {"f.png", "g.png"}


def test_failed_figure_rewrite_keeps_the_previous_png(tmp_path, monkeypatch):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, _ = plt.subplots()
    save_figure(tmp_path / "f.png", fig)
    before = (tmp_path / "f.png").read_bytes()
    fig2, _ = plt.subplots()
    fail_fsync(monkeypatch)
    with pytest.raises(OSError):
        save_figure(tmp_path / "f.png", fig2)
    monkeypatch.undo()
    plt.close(fig2)
    assert (tmp_path / "f.png").read_bytes() == before
    assert entries(tmp_path) == {"f.png"}


def test_failed_cleanup_does_not_hide_the_original_error(tmp_path, monkeypatch):
    target = tmp_path / "r.txt"
    fail_fsync(monkeypatch)

    def unlink(p):
        raise PermissionError(errno.EACCES, "Permission denied", str(p))
    monkeypatch.setattr(os, "unlink", unlink)
    with pytest.raises(OSError) as exc:
        write_text_atomic(target, "x")
    assert exc.value.errno == errno.EIO  # the fsync failure, not the cleanup's


def test_figures_are_png_whatever_the_rc_format(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with matplotlib.rc_context({"savefig.format": "svg"}):
        fig, _ = plt.subplots()
        save_figure(tmp_path / "f.png", fig)
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_save_figure_closes_the_figure_it_saved_not_the_current_one(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, _ = plt.subplots()
    other, _ = plt.subplots()  # the current figure now
    save_figure(tmp_path / "f.png", fig)
    assert not plt.fignum_exists(fig.number) and plt.fignum_exists(other.number)
    plt.close(other)


# --------------------------------------------------------------------------- durability


def test_the_text_and_json_writers_pass_their_durable_flag_on(tmp_path, monkeypatch):
    fsynced = []
    real = os.fsync
    monkeypatch.setattr(aio.os, "fsync", lambda fd: fsynced.append(fd) or real(fd))
    write_text_atomic(tmp_path / "a.txt", "x")
    write_json_atomic(tmp_path / "a.json", {"x": 1})
    n = len(fsynced)
    assert n >= 2  # durable by default: each fsynced
    write_text_atomic(tmp_path / "b.txt", "x", durable=False)
    write_json_atomic(tmp_path / "b.json", {"x": 1}, durable=False)
    assert len(fsynced) == n  # no fsync at all
    assert (tmp_path / "b.txt").read_text() == "x" and json.loads((tmp_path / "b.json").read_text()) == {"x": 1}


def test_sync_to_disk_syncs_the_file_system_of_the_path_and_closes_its_descriptor(tmp_path, monkeypatch):
    aio.sync_to_disk(tmp_path)  # a real syncfs (or os.sync) succeeds
    aio.sync_to_disk(tmp_path / ".")
    seen = []

    def fake_syncfs(fd):
        seen.append((os.fstat(fd).st_ino, os.fstat(fd).st_dev))
        return 0

    monkeypatch.setattr(aio, "_syncfs", lambda: fake_syncfs)
    closed = []
    real_close = os.close
    monkeypatch.setattr(aio.os, "close", lambda fd: closed.append(fd) or real_close(fd))
    f = tmp_path / "f.txt"
    f.write_text("x")
    aio.sync_to_disk(f)
    st_ = os.stat(f)
    assert seen == [(st_.st_ino, st_.st_dev)] and len(closed) == 1
    with pytest.raises(OSError):
        os.fstat(closed[0])  # closed
    with pytest.raises(FileNotFoundError):
        aio.sync_to_disk(tmp_path / "nowhere")


def test_sync_to_disk_reports_the_file_systems_error(tmp_path, monkeypatch):
    import ctypes

    def eio(fd):
        ctypes.set_errno(errno.EIO)
        return -1

    monkeypatch.setattr(aio, "_syncfs", lambda: eio)
    with pytest.raises(OSError) as info:
        aio.sync_to_disk(tmp_path)
    assert info.value.errno == errno.EIO and info.value.filename == str(tmp_path)
    assert info.value.strerror == f"syncfs: {os.strerror(errno.EIO)}"
    monkeypatch.setattr(aio, "_syncfs", lambda: (lambda fd: 1))  # any non-zero return is a failure
    with pytest.raises(OSError):
        aio.sync_to_disk(tmp_path)


def test_sync_to_disk_falls_back_to_sync_without_syncfs(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(aio, "_syncfs", lambda: None)
    monkeypatch.setattr(aio.os, "sync", lambda: calls.append(1))
    monkeypatch.setattr(aio.os, "open", lambda *a, **k: pytest.fail("no descriptor is needed for sync()"))
    aio.sync_to_disk(tmp_path / "even-a-missing-path")
    assert calls == [1]


def test_syncfs_is_found_on_linux():
    import sys

    fn = aio._syncfs()
    if sys.platform.startswith("linux"):
        assert fn is not None and fn.argtypes is not None
