"""Fault injection on the single-scene command line (issue 13, items 3, 4 and 6).

Every user error ends in one line on stderr and a non-zero exit, never a traceback; a fault
injected into the machinery (a broken LAMMPS or MPI library, a read-only file system, a closed
output pipe, Ctrl-C) is reported in one line and leaves no half-written file.  Paths with spaces
work everywhere (workdir, a clone of the repository), and every file the CLI writes is readable by
others under umask 022.

The README's fault-injection counts come from ``tests/fault_inventory.py``, which counts these
cases by pytest collection.
"""
from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PY = sys.executable
TINY_REF = ["--N", "8", "--transient", "2", "--measure", "4", "--samples-per-period", "10"]
TINY_LMP = ["--N", "8", "--transient", "1", "--measure", "1", "--samples-per-period", "10",
            "--kn", "1e4"]


def cli(*args, env=None, cwd=None, timeout=600):
    e = dict(os.environ if env is None else env)
    e.setdefault("PYTHONPATH", str(REPO))
    return subprocess.run([PY, "-m", "analysis", *args], capture_output=True, text=True,
                          timeout=timeout, env=e, cwd=cwd)


def one_line_error(p, code=None):
    """The process failed with exactly one line on stderr and no traceback."""
    err = p.stderr.strip()
    assert p.returncode != 0, (p.returncode, p.stdout[-500:], err[-2000:])
    if code is not None:
        assert p.returncode == code, (p.returncode, err[-2000:])
    assert "Traceback" not in p.stderr, err[-3000:]
    assert err and "\n" not in err, err[-3000:]
    return err


# --------------------------------------------------------------------------- bad --scene files


def _scene_files(tmp):
    (tmp / "syntax.yaml").write_text("N: [10, 12\nomega: 0.9\n")
    (tmp / "tabs.yaml").write_text("N: 10\n\tomega: 0.9\n")
    (tmp / "binary.yaml").write_bytes(bytes(range(256)) * 4)
    (tmp / "list.yaml").write_text("- 1\n- 2\n")
    (tmp / "scalar.yaml").write_text("just text\n")
    (tmp / "unknown.yaml").write_text("N: 10\nomgea: 0.9\n")
    (tmp / "folder.yaml").mkdir()
    return {"syntax.yaml": "valid YAML", "tabs.yaml": "valid YAML", "binary.yaml": "binary",
            "list.yaml": "mapping", "scalar.yaml": "mapping", "unknown.yaml": "omgea",
            "folder.yaml": "folder", "missing.yaml": "existing"}


BAD_SCENE_FILES = ["syntax.yaml", "tabs.yaml", "binary.yaml", "list.yaml", "scalar.yaml",
                   "unknown.yaml", "folder.yaml", "missing.yaml"]


@pytest.mark.parametrize("name", BAD_SCENE_FILES)
@pytest.mark.parametrize("solver", ["reference", "lammps"])
def test_bad_scene_file_is_one_line(tmp_path, name, solver):
    expect = _scene_files(tmp_path)
    p = cli(solver, "--scene", str(tmp_path / name))
    err = one_line_error(p, 2)
    assert "--scene" in err or "omgea" in err
    assert expect[name] in err, err


def test_a_good_scene_file_runs_and_flags_override_it(tmp_path):
    (tmp_path / "s.yaml").write_text("N: 8\nomega: 1.0\ntransient: 2\nmeasure: 4\nsamples_per_period: 10\n")
    p = cli("reference", "--scene", str(tmp_path / "s.yaml"), "--omega", "1.1", "--json")
    assert p.returncode == 0, p.stderr
    import json

    sc = json.loads(p.stdout)["scene"]
    assert (sc["N"], sc["omega"]) == (8, 1.1)


# --------------------------------------------------------------------------- bad flags


REPEATED = [["--N", "10", "--N", "12"], ["--omega", "0.9", "--omega", "0.9"],
            ["--progress", "--progress"], ["--json", "--json"], ["--e-wall", "0.9", "--e-wall", "0.8"]]


@pytest.mark.parametrize("args", REPEATED, ids=[" ".join(a) for a in REPEATED])
def test_repeated_flag_is_refused(args):
    err = one_line_error(cli("reference", *TINY_REF, *args), 2)
    assert "given twice" in err and args[0] in err


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "lots"])
def test_bad_memory_limit_is_refused(value):
    err = one_line_error(cli("reference", *TINY_REF, "--memory-limit-gb", value), 2)
    assert "--memory-limit-gb" in err


def test_scene_over_the_memory_limit_is_refused_before_running(tmp_path):
    """The issue's example, and a small limit that a small scene exceeds: nothing runs."""
    err = one_line_error(cli("reference", "--measure", "1e7", "--samples-per-period", "100000"), 2)
    assert "estimated memory 272 TB" in err and "limit 16 GB" in err
    err = one_line_error(cli("lammps", *TINY_LMP, "--workdir", str(tmp_path / "wd"),
                             "--memory-limit-gb", "0.01"), 2)
    assert "within the limit 10 MB" in err
    assert not (tmp_path / "wd").exists()


IMPOSSIBLE = [("reference", ["--effects", "gravity,plate,normal,friction,rotation"], "friction"),
              ("lammps", ["--e", "0"], "e:"), ("lammps", ["--e-wall", "0"], "e_wall"),
              ("lammps", ["--np", "3"], "lammps.nprocs"),
              ("lammps", ["--dt-fraction", "2"], "lammps.dt_fraction")]


@pytest.mark.parametrize("solver, args, field", IMPOSSIBLE, ids=[" ".join(c[1]) for c in IMPOSSIBLE])
def test_impossible_scene_is_refused_and_nothing_is_written(tmp_path, solver, args, field):
    extra = ["--workdir", str(tmp_path / "wd")] if solver == "lammps" else []
    base = TINY_LMP if solver == "lammps" else TINY_REF
    err = one_line_error(cli(solver, *base, *args, *extra, cwd=tmp_path), 2)
    assert field in err
    assert sorted(os.listdir(tmp_path)) == []


# --------------------------------------------------------------------------- --workdir


def test_workdir_that_is_a_file(tmp_path):
    (tmp_path / "f").write_text("x")
    err = one_line_error(cli("lammps", *TINY_LMP, "--workdir", str(tmp_path / "f")), 2)
    assert "--workdir" in err and "file" in err


def test_workdir_below_a_file(tmp_path):
    (tmp_path / "f").write_text("x")
    err = one_line_error(cli("lammps", *TINY_LMP, "--workdir", str(tmp_path / "f" / "wd")), 2)
    assert "--workdir" in err


def test_workdir_that_cannot_be_created():
    err = one_line_error(cli("lammps", *TINY_LMP, "--workdir", "/proc/self/no/such/wd"), 2)
    assert "--workdir" in err


def test_workdir_with_a_quote_is_refused(tmp_path):
    wd = tmp_path / 'it"s'
    err = one_line_error(cli("lammps", *TINY_LMP, "--workdir", str(wd)), 2)
    assert "quote" in err


_READ_ONLY = r"""
import errno, os, sys
from analysis import cli
mode = sys.argv[1]
real_open, real_access = os.open, os.access
def ro_open(path, flags, *a, **k):
    if flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
    return real_open(path, flags, *a, **k)
if mode == "access":      # the folder exists on a read-only file system: access(W_OK) says no
    os.access = lambda p, m, **k: False if m & os.W_OK else real_access(p, m, **k)
else:                     # the file system turns read-only once the run starts writing
    import analysis.io as io
    io.os.open = ro_open
sys.exit(cli.main(sys.argv[2:]))
"""


@pytest.mark.parametrize("mode, code", [("access", 2), ("write", 1)])
def test_read_only_file_system(tmp_path, mode, code):
    """Injected EROFS: refused up front (2), or one line naming the file when a write fails (1)."""
    wd = tmp_path / "wd"
    wd.mkdir()
    p = subprocess.run([PY, "-c", _READ_ONLY, mode, "lammps", *TINY_LMP, "--workdir", str(wd)],
                       capture_output=True, text=True, timeout=300,
                       env={**os.environ, "PYTHONPATH": str(REPO)})
    err = one_line_error(p, code)
    assert ("writable" in err) if mode == "access" else ("Read-only file system" in err and str(wd) in err)
    assert not any(n.endswith(".partial") for n in os.listdir(wd))


# --------------------------------------------------------------------------- broken LAMMPS / MPI


def _fake_lammps(tmp, body):
    pkg = tmp / "fake" / "lammps"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(body)
    return tmp / "fake"


BROKEN = {
    "import error": 'raise ImportError("liblammps.so.0: cannot open shared object file")\n',
    "missing module": 'raise ModuleNotFoundError("No module named \'lammps\'")\n',
    "broken library": 'raise OSError("liblammps.so: invalid ELF header")\n',
    "library fails on construction": (
        "class lammps:\n"
        "    def __init__(self, *a, **k):\n"
        "        raise OSError('liblammps.so: undefined symbol: MPI_Init')\n"),
}


@pytest.mark.parametrize("what", list(BROKEN))
def test_broken_lammps_module_is_one_line(tmp_path, what):
    fake = _fake_lammps(tmp_path, BROKEN[what])
    env = {**os.environ, "PYTHONPATH": f"{fake}{os.pathsep}{REPO}"}
    err = one_line_error(cli("lammps", *TINY_LMP, "--workdir", str(tmp_path / "wd"), env=env), 1)
    assert "LAMMPS is not available" in err


def test_broken_mpi_library_is_one_line(tmp_path):
    """A fake 'mpich' distribution whose libmpi.so.12 is not a library."""
    site = tmp_path / "site"
    info = site / "mpich-9.9.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mpich\nVersion: 9.9\n")
    (site / "libmpi.so.12").write_text("not an ELF file\n")
    (info / "RECORD").write_text("libmpi.so.12,,\nmpich-9.9.dist-info/METADATA,,\n")
    env = {**os.environ, "PYTHONPATH": f"{site}{os.pathsep}{REPO}"}
    err = one_line_error(cli("lammps", *TINY_LMP, "--workdir", str(tmp_path / "wd"), env=env), 1)
    assert "LAMMPS is not available" in err and "libmpi.so.12" in err


# --------------------------------------------------------------------------- pipes and signals


@pytest.mark.parametrize("fmt", [[], ["--json"]])
def test_closed_output_pipe_is_one_line(fmt):
    """`... | head` when head has already gone: the write fails with EPIPE."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen([PY, "-m", "analysis", "reference", *TINY_REF, *fmt],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.close()  # the reader is gone before anything is written
    err = proc.stderr.read().decode()
    proc.wait(timeout=300)
    assert proc.returncode == 141, err
    assert "Traceback" not in err and err.strip().count("\n") == 0 and "broken pipe" in err


SIGNALS = [("lammps", signal.SIGINT), ("lammps", signal.SIGTERM), ("reference", signal.SIGINT)]


@pytest.mark.parametrize("solver, sig", SIGNALS, ids=[f"{s}-{g.name}" for s, g in SIGNALS])
def test_interrupted_run_is_one_line_and_leaves_no_result(tmp_path, solver, sig):
    """Ctrl-C (SIGINT) or SIGTERM in the middle of a long run, once its first progress line is
    out: SIGINT exits 130 with one line, SIGTERM ends the process; no traceback, no result.json,
    no finished-looking dump.  The reference solver sees Ctrl-C between chunks of its event loop."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    wd = tmp_path / "wd"
    if solver == "lammps":
        args = ["--N", "8", "--transient", "0", "--measure", "2000", "--kn", "1e4", "--workdir", str(wd)]
    else:
        args = ["--N", "2000", "--transient", "1000", "--measure", "10", "--regularization", "tc"]
    # A shell without job control starts background commands with SIGINT ignored, and Python keeps
    # an inherited SIG_IGN: give the run the default disposition a terminal's Ctrl-C meets.
    proc = subprocess.Popen([PY, "-m", "analysis", solver, *args, "--progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    first = proc.stderr.readline()  # the first progress line: the run is under way
    assert "%" in first, first
    proc.send_signal(sig)
    try:
        out, rest = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"{solver} did not stop within 120 s of {sig.name}")
    assert "Traceback" not in rest, rest[-3000:]
    if sig == signal.SIGINT:
        lines = [l for l in rest.strip().splitlines() if "%" not in l]
        assert proc.returncode == 130, rest[-2000:]
        assert len(lines) == 1 and "interrupted" in lines[0], lines
    else:
        assert proc.returncode == -signal.SIGTERM
    assert out == ""
    assert not (wd / "result.json").exists() and not (wd / "samples.dump").exists()


# --------------------------------------------------------------------------- spaces, modes


def _umask022(fn):
    old = os.umask(0o022)
    try:
        return fn()
    finally:
        os.umask(old)


def _modes(folder: Path) -> dict:
    return {str(p.relative_to(folder)): stat.S_IMODE(p.stat().st_mode)
            for p in folder.rglob("*") if p.is_file()}


def test_lammps_workdir_with_spaces_keeps_every_file_inside_and_files_are_0644(tmp_path):
    import json

    root = tmp_path / "sp ace"
    wd = root / "w d#1$x"
    p = _umask022(lambda: cli("lammps", *TINY_LMP, "--workdir", str(wd), "--json", cwd=tmp_path))
    assert p.returncode == 0, p.stderr[-3000:]
    assert sorted(os.listdir(tmp_path)) == ["sp ace"]  # nothing at /tmp/sp or beside it
    assert sorted(os.listdir(root)) == ["w d#1$x"]
    names = set(os.listdir(wd))
    assert {"in.lmp", "in.setup.lmp", "log.lammps", "samples.dump", "result.json"} <= names
    assert json.loads((wd / "result.json").read_text())["beta"] == json.loads(p.stdout)["beta"]
    modes = _modes(wd)
    assert modes and all(m == 0o644 for m in modes.values()), modes


def test_a_clone_at_a_path_with_spaces_runs_both_solvers(tmp_path):
    """A copy of the repository under 'my projects/granular ripples' runs one tiny scene of each
    solver through the CLI, with the copy's own analysis package and lammps_inputs."""
    clone = tmp_path / "my projects" / "granular ripples"
    shutil.copytree(REPO, clone, ignore=shutil.ignore_patterns(
        ".git", ".venv", "results", ".snakemake", "__pycache__", ".pytest_cache", ".hypothesis"))
    env = {**os.environ, "PYTHONPATH": str(clone)}
    ref = cli("reference", *TINY_REF, "--json", env=env, cwd=clone)
    assert ref.returncode == 0, ref.stderr[-2000:]
    wd = clone / "runs" / "lammps scene"
    lmp = cli("lammps", *TINY_LMP, "--workdir", "runs/lammps scene", "--json", env=env, cwd=clone)
    assert lmp.returncode == 0, lmp.stderr[-3000:]
    assert (wd / "samples.dump").exists() and (wd / "result.json").exists()
    text = (wd / "in.setup.lmp").read_text()
    assert "variable dumpfile           index '\"runs/lammps scene/samples.dump.part\"'" in text


def test_tiny_campaign_in_a_folder_with_spaces_writes_every_file_0644(tmp_path):
    """Snakemake run from 'campaign runs/my study' under umask 022, with both solvers and the
    LAMMPS files kept: every file under results/ is readable by others, no temporary is left."""
    import copy

    import yaml

    sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
    from wfhelpers import CONFIGS, snakemake_cmd

    cfg = copy.deepcopy(yaml.safe_load((CONFIGS / "tiny.yaml").read_text()))
    cfg["campaign"] = "spaces"
    cfg["base"].update(transient=4, measure=8)
    cfg["grids"][0].update(omega=[0.9, 1.0], a=[1.5, 2.25])
    cfg["grids"][1].update(N=[6, 8], e=[0.95])
    cfg["keep_lammps_files"] = True
    work = tmp_path / "campaign runs" / "my study"
    work.mkdir(parents=True)
    config = work / "my config.yaml"
    config.write_text(yaml.safe_dump(cfg, sort_keys=False))
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(REPO)}
    proc = subprocess.run(snakemake_cmd(work, config, "--cores", "2"), cwd=str(work), env=env,
                          capture_output=True, text=True, timeout=900,
                          preexec_fn=lambda: os.umask(0o022))
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-5000:]
    results = work / "results"
    modes = _modes(results)
    assert any(n.endswith("result.json") and "lammps" in n for n in modes), sorted(modes)
    assert any(n.endswith("samples.dump") for n in modes), sorted(modes)  # LAMMPS files kept
    assert any(n.endswith(".png") for n in modes) and any(n.endswith("campaign.csv") for n in modes)
    bad = {n: oct(m) for n, m in modes.items() if m != 0o644}
    assert not bad, bad
    assert not [n for n in modes if n.endswith((".partial", ".part"))]
    assert sorted(os.listdir(tmp_path)) == ["campaign runs"]


def test_sigkill_leaves_a_lock_that_unlock_removes(tmp_path):
    """What the README says to do after a SIGKILL: the rerun stops with Snakemake's LockException,
    `--unlock` removes the stale lock, and the run goes on."""
    sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
    from wfhelpers import CONFIGS, kill_like_a_power_cut, run_snakemake, snakemake_cmd

    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(snakemake_cmd(tmp_path, CONFIGS / "tiny.yaml", "--cores", "1"),
                            cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    locks = tmp_path / ".snakemake" / "locks"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not (locks.exists() and any(locks.iterdir())):
        assert proc.poll() is None, "snakemake ended before it could be killed"
        time.sleep(0.05)
    assert locks.exists() and any(locks.iterdir()), "no lock within 300 s"
    kill_like_a_power_cut(proc)
    proc.wait(timeout=60)
    again = run_snakemake(tmp_path, CONFIGS / "tiny.yaml", "--cores", "1", timeout=300)
    out = again.stdout + again.stderr
    assert again.returncode != 0 and "LockException" in out and "--unlock" in out, out[-3000:]
    unlock = run_snakemake(tmp_path, CONFIGS / "tiny.yaml", "--unlock", timeout=300)
    assert unlock.returncode == 0, unlock.stderr[-2000:]
    dry = run_snakemake(tmp_path, CONFIGS / "tiny.yaml", "--cores", "1", "-n", timeout=300)
    assert dry.returncode == 0 and "LockException" not in dry.stdout + dry.stderr


# --------------------------------------------------------------------------- damaged records (issue 26)


def _batch_of(tmp_path, n=3):
    from analysis.scene import Scene

    scenes = [{"scene_id": f"reference/w{w}", "scene": Scene.from_dict(
        {"N": 8, "omega": w, "a": 2.0, "transient": 1, "measure": 2, "samples_per_period": 10}).to_dict()}
        for w in (0.9, 1.0, 1.1)[:n]]
    root = tmp_path / "results" / "c"
    return scenes, root, root / "batches" / "reference-000000000000" / "manifest.json"


def _fifo(p):
    p.unlink()
    os.mkfifo(p)


def _dev_zero(p):
    p.unlink()
    p.symlink_to("/dev/zero")


def _sparse(p):
    with open(p, "r+b") as fh:
        fh.truncate(3 * 10**9)


def _edited(p):
    import json

    from analysis.campaign.records import physics_checksum

    rec = json.loads(p.read_text())
    rec["result"]["beta"], rec["result"]["regime"] = 0.123456, "T"
    rec["physics_sha256"] = physics_checksum(rec)  # valid, but not the record its batch wrote
    p.write_text(json.dumps(rec))


def _quarantine_is_a_file(p):
    p.write_text("{")
    (p.parent / "quarantine").write_text("a file")


def _scene_folder_is_a_file(p):
    shutil.rmtree(p.parent)
    p.parent.write_text("a file")


def _deleted(p):
    p.unlink()


DAMAGE = {"fifo": (_fifo, "unreadable", "FIFO"), "symlink to /dev/zero": (_dev_zero, "unreadable", "character device"),
          "sparse 3 GB": (_sparse, "unreadable", "3 GB, over the limit"),
          "edited with its checksum": (_edited, "changed", "not the one its batch wrote"),
          "quarantine is a file": (_quarantine_is_a_file, "garbled", "not JSON"),
          "scene folder is a file": (_scene_folder_is_a_file, "unreadable", "NotADirectoryError"),
          "deleted after its batch": (_deleted, "missing", "no file")}


@pytest.mark.parametrize("what", list(DAMAGE))
def test_damaged_record_is_found_read_only_then_moved_aside_by_its_batch_and_recomputed(tmp_path, what):
    """The parse-time check reads only (bounded: never a hang or a MemoryError) and gives the
    batch the token it will have after its job; the job moves the record aside first, with its
    reason, and recomputes it alone."""
    import hashlib
    import json

    from analysis.campaign import check_campaign, read_result, run_batch
    from analysis.campaign.records import read_listing
    from analysis.scene import Scene

    damage, problem, says = DAMAGE[what]
    scenes, root, manifest = _batch_of(tmp_path)
    run_batch(scenes, root, manifest, campaign="c", batch="b", repo=REPO)
    target = root / scenes[1]["scene_id"] / "result.json"
    keep = {s["scene_id"]: (root / s["scene_id"] / "result.json").read_bytes() for s in scenes if s is not scenes[1]}
    damage(target)
    batches = [("reference-000000000000", [s["scene_id"] for s in scenes])]
    objs = {s["scene_id"]: Scene.from_dict(s["scene"]) for s in scenes}
    listing = sorted((str(p), p.is_symlink()) for p in tmp_path.rglob("*"))
    token, damaged = check_campaign(batches, objs, root)
    assert [(d[0], d[1]) for d in damaged] == [(scenes[1]["scene_id"], problem)] and says in damaged[0][2]
    assert sorted((str(p), p.is_symlink()) for p in tmp_path.rglob("*")) == listing  # nothing moved
    summary = run_batch(scenes, root, manifest, campaign="c", batch="b", repo=REPO)
    assert (summary["computed"], summary["kept"]) == (1, 2)
    rec = read_result(target, objs[scenes[1]["scene_id"]])
    assert rec is not None and rec["result"]["beta"] != 0.123456
    for sid, raw in keep.items():
        assert (root / sid / "result.json").read_bytes() == raw  # batch-mates untouched
    (reason,) = (target.parent / "quarantine").glob(f"*-{problem}-reason.json")
    assert json.loads(reason.read_text())["problem"] == problem
    aside = list(target.parent.glob("quarantine.*.not-a-folder")) + list(
        target.parent.parent.glob(f"{target.parent.name}.*.not-a-folder"))
    assert [x.read_text() for x in aside] == (["a file"] if "is a file" in what else [])  # renamed, kept
    assert check_campaign(batches, objs, root) == (token, [])  # the token it ran with: it runs once
    listed = read_listing(manifest.parent)[scenes[1]["scene_id"]]
    assert listed["file_sha256"] == hashlib.sha256(target.read_bytes()).hexdigest()
