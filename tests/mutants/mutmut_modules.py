"""Mutation testing of the pure-Python modules with mutmut, each module against its own tests only.

    python tests/mutants/mutmut_modules.py                 # every module in MODULES
    python tests/mutants/mutmut_modules.py stats beta      # some of them
    python tests/mutants/mutmut_modules.py --report        # the scores of the last runs, no new run

Why per module: the issue asks that a module's own test file kills that module's mutants
(``test_stats`` for ``analysis.stats``, not a downstream comparison in ``test_dumps``).  mutmut reads
one ``[tool.mutmut]`` table from ``pyproject.toml`` in its working directory, so each module gets
its own working directory ``.mutants/<module>/``: a copy of the tree (modification times kept, so
mutmut's incremental cache stays valid between runs) and a ``pyproject.toml`` whose
``[tool.mutmut]`` is the repository's with ``only_mutate`` and the test selection of that module.
mutmut then runs, per mutant, only the tests of that selection that execute the mutated function.

Results are kept between runs: a function whose code did not change keeps its killed mutants,
and every mutant that was not killed is tested again (so a new test gets its chance);
``--fresh`` starts over.  The score of a module is (killed + timeout) / (all mutants): a mutant that makes the tests hang
(an endless loop) is caught too.  "no tests" (no selected test executes the function) counts as
not killed.  The survivors
are listed, with mutmut's diff of each, in ``.mutants/<module>/survivors.txt``.

Nothing here is part of ``make test`` or ``.ci/run``; ``make mutants`` calls it.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))
from analysis.io import write_json_atomic, write_text_atomic  # noqa: E402  (every file through analysis.io)

#: module -> (files to mutate, glob patterns relative to the repository; its own test files)
MODULES: dict[str, tuple[list[str], list[str]]] = {
    "stats": (["analysis/stats.py"], ["tests/test_stats.py"]),
    "beta": (["analysis/beta.py"], ["tests/test_beta.py"]),
    "io": (["analysis/io.py"], ["tests/test_io.py"]),
    # the maps stage: the numerics (maps) and the tables behind every figure and verdict
    "maps": (["analysis/maps.py", "analysis/map_tables.py"],
             ["tests/test_maps.py", "tests/test_map_tables.py", "tests/test_seeds.py"]),
    "scene": (["analysis/scene.py"], ["tests/test_scene.py", "tests/test_scene_canon.py"]),
    "campaign": (["analysis/campaign/*"],
                 ["tests/test_campaign.py", "tests/test_campaign_units_records.py",
                  "tests/test_campaign_units_batches.py", "tests/test_campaign_units_config.py",
                  "tests/test_campaign_units_grid.py", "tests/test_campaign_units_aggregate.py",
                  "tests/test_campaign_units_cli.py", "tests/test_campaign_units_execute.py",
                  "tests/test_quickschema.py", "tests/test_seeds.py"]),
}

#: module -> tests of its own files that mutmut leaves out (pytest --deselect), each for a reason:
#: a test that runs a real solver costs ~30 s for every surviving mutant of every function it
#: touches, and a test that starts ``python -m ...`` in a subprocess runs the unmutated copy there
#: (mutmut follows only its own process).  The in-process unit tests cover the same behaviour
#: (tests/test_campaign_units_execute.py with stub solvers, ..._cli.py with ``cli.main(argv)``).
#: ``make test`` still runs all of them.
_SEEDS_LEFT_OUT = ["tests/test_seeds.py::test_the_cli_refuses_a_bad_band_with_one_line",  # a subprocess
                   "tests/test_seeds.py::test_default_campaign_has_seed_ensembles_on_a_strip_only"]  # 13 s
DESELECT: dict[str, list[str]] = {
    "campaign": [f"tests/test_campaign.py::{name}" for name in (
        "test_one_scene_that_raises_does_not_lose_its_batch_mates",       # real solver, 6 scenes
        "test_physics_part_is_byte_identical_across_reruns",              # real solver
        "test_a_failed_trajectory_is_retried_when_retry_failed",          # real solver
        "test_scene_table_is_the_same_from_two_working_directories",     # subprocesses
        "test_aggregate_on_a_path_without_the_campaign_is_an_error",     # subprocess
        "test_impossible_scenes_are_refused_before_any_job_with_the_scene_named",  # subprocesses
    )] + _SEEDS_LEFT_OUT + [
        # 6-10 s each (the default campaign, 10 000 scenes): 45 s per surviving mutant of every
        # grid or config function; the unit tests cover the same code in ms
        "tests/test_campaign.py::test_default_config_and_test_configs_validate",
        "tests/test_campaign.py::test_ten_thousand_reference_scenes_make_at_most_a_hundred_cluster_jobs"],
    "maps": _SEEDS_LEFT_OUT,
}

#: copied into each working directory (what the tests read besides analysis/ and tests/)
COPY = ["analysis", "tests", "workflow", "config.yaml", "lammps_inputs", "pyproject.toml"]
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", ".hypothesis", "mutants")

STATUS = {1: "killed", 3: "killed", 37: "killed", 0: "survived", 5: "no tests", 33: "no tests",
          34: "skipped", 36: "timeout", -24: "timeout", 24: "timeout", 152: "timeout",
          255: "timeout", None: "not checked"}


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return json.dumps(v)  # strings, numbers and lists of them are the same in TOML


def mutmut_table(only_mutate: list[str], tests: list[str]) -> str:
    """The repository's [tool.mutmut] table with one module's files and tests."""
    import tomllib

    base = dict(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["mutmut"])
    base.update(only_mutate=only_mutate, pytest_add_cli_args_test_selection=tests,
                use_git_change_detection=False)
    return "[tool.mutmut]\n" + "".join(f"{k} = {toml_value(v)}\n" for k, v in base.items())


def replace_table(text: str, table: str) -> str:
    """pyproject text with its [tool.mutmut] table replaced by ``table``."""
    m = re.search(r"^\[tool\.mutmut\]\n(?:(?!^\[).*\n?)*", text, flags=re.M)
    head = text[:m.start()] if m else text
    tail = text[m.end():] if m else ""
    return head.rstrip("\n") + "\n\n" + table + ("\n" + tail if tail.strip() else "")


def source_list(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in (root / "analysis").rglob("*.py"))


def prepare(module: str, workdir: Path, files: list[str] | None = None) -> None:
    """A copy of the tree for one module; mutmut's cache is dropped when source files came or went.
    ``files``: mutate only these of the module's files (mutmut generates mutants file by file, and
    on a loaded machine that alone takes minutes per file)."""
    only, tests = MODULES[module]
    only = files or only
    workdir.mkdir(parents=True, exist_ok=True)
    listing = workdir / "sources.json"
    now = source_list(REPO)
    if listing.exists() and json.loads(listing.read_text()) != now:
        shutil.rmtree(workdir / "mutants", ignore_errors=True)
    for name in COPY:
        src, dst = REPO / name, workdir / name
        if src.is_dir():
            shutil.rmtree(dst, ignore_errors=True)
            shutil.copytree(src, dst, ignore=IGNORE)  # copy2: modification times kept
        elif src.exists():
            shutil.copy2(src, dst)
    py = workdir / "pyproject.toml"
    st = os.stat(REPO / "pyproject.toml")
    selection = [t for t in tests if (REPO / t).exists()]
    for node in DESELECT.get(module, []):
        selection += ["--deselect", node]
    write_text_atomic(py, replace_table(py.read_text(), mutmut_table(only, selection)))
    os.utime(py, (st.st_atime, st.st_mtime))
    write_json_atomic(listing, now)
    # mutmut's cache takes a file copied unmutated into mutants/ (left out of an earlier run's
    # --mutate) as up to date; a file to mutate without results is copied anew so it gets mutants
    for pattern in only:
        for src in sorted(REPO.glob(pattern)):
            rel = src.relative_to(REPO)
            copy = workdir / "mutants" / rel
            if src.suffix == ".py" and copy.exists() and not copy.with_name(copy.name + ".meta").exists():
                copy.unlink()
    # mutmut puts mutants/ first on sys.path; made before mutmut starts, so that no import system
    # cache remembers it as missing
    (workdir / "mutants").mkdir(exist_ok=True)


def forget_survivors(workdir: Path) -> None:
    """Mark every mutant not killed last time as unchecked, so new tests get their chance at it."""
    for meta in (workdir / "mutants").rglob("*.py.meta"):
        data = json.loads(meta.read_text())
        codes = data["exit_code_by_key"]
        data["exit_code_by_key"] = {k: (c if STATUS.get(c) == "killed" else None) for k, c in codes.items()}
        write_json_atomic(meta, data)


def statuses(workdir: Path) -> dict[str, str]:
    out = {}
    for meta in sorted((workdir / "mutants").rglob("*.py.meta")):
        for name, code in json.loads(meta.read_text())["exit_code_by_key"].items():
            out[name] = STATUS.get(code, "suspicious")
    return out


def mutmut_exe() -> str:
    exe = Path(sys.executable).with_name("mutmut")
    return str(exe) if exe.exists() else "mutmut"


def run_module(module: str, workdir: Path, max_children: int, timeout: float | None,
               only: list[str] | None = None) -> int:
    # mutmut puts mutants/ first on sys.path of its own process; subprocesses that tests start
    # (python -m analysis ...) get the unmutated copy of the same tree, never another checkout
    env = dict(os.environ, PYTHONPATH=str(workdir))
    log = workdir / "mutmut.log"
    t0 = time.monotonic()
    print(f"[{module}] mutmut run in {workdir} (log: {log})", flush=True)
    with open(log, "w") as fh:
        try:
            rc = subprocess.run([mutmut_exe(), "run", "--max-children", str(max_children), *(only or [])], cwd=workdir,
                                env=env, stdout=fh, stderr=subprocess.STDOUT, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            print(f"[{module}] stopped after {timeout:.0f} s; the next run continues where it stopped")
            rc = -1
    print(f"[{module}] mutmut exited {rc} after {time.monotonic() - t0:.0f} s", flush=True)
    return rc


#: ``mutmut show`` takes about a second per mutant: diffs for this many survivors per module
MAX_DIFFS = 150


def write_survivors(module: str, workdir: Path, st: dict[str, str]) -> list[str]:
    # the real survivors get their diffs first; mutants not checked yet (a stopped run) last
    names = sorted((n for n, s in st.items() if s not in ("killed", "timeout")),
                   key=lambda n: st[n] == "not checked")
    parts = []
    for n in names[MAX_DIFFS:]:
        parts.append(f"## {n}: {st[n]}  (no diff: more than {MAX_DIFFS} survivors; `mutmut show {n}`)\n")
    for n in names[:MAX_DIFFS]:
        diff = subprocess.run([mutmut_exe(), "show", n], cwd=workdir, capture_output=True, text=True,
                              env=dict(os.environ, PYTHONPATH=str(workdir))).stdout
        parts.append(f"## {n}: {st[n]}\n{diff.strip()}\n")
    write_text_atomic(workdir / "survivors.txt", "\n".join(parts))
    return names


def score_line(module: str, st: dict[str, str]) -> str:
    n = len(st)
    count = {k: sum(1 for s in st.values() if s == k) for k in ("killed", "survived", "no tests", "timeout")}
    other = n - sum(count.values())
    score = 100.0 * (count["killed"] + count["timeout"]) / n if n else float("nan")
    return (f"{module:10s} {n:6d} {count['killed']:7d} {count['survived']:9d} {count['no tests']:9d} "
            f"{count['timeout']:8d} {other:6d} {score:7.1f} %")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modules", nargs="*", help=f"modules to test (default: all of {', '.join(MODULES)})")
    ap.add_argument("--workdir", type=Path, default=REPO / ".mutants", help="parent of the working directories")
    ap.add_argument("--max-children", type=int, default=2, help="parallel mutmut workers (default 2)")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per module before stopping mutmut")
    ap.add_argument("--report", action="store_true", help="print the scores of the last runs only")
    ap.add_argument("--fresh", action="store_true", help="forget earlier results of these modules")
    ap.add_argument("--mutate", action="append", metavar="FILE",
                    help="mutate only this file of the module (repeatable), e.g. analysis/campaign/cli.py")
    ap.add_argument("--only", action="append", metavar="PATTERN",
                    help="run only the mutants matching this mutmut name pattern, e.g. "
                         "'analysis.campaign.cli.*' (repeatable; results of the others are kept)")
    args = ap.parse_args(argv)
    bad = [m for m in args.modules if m not in MODULES]
    if bad:
        ap.error(f"unknown module(s) {', '.join(bad)}; known: {', '.join(MODULES)}")
    modules = args.modules or list(MODULES)
    lines = []
    for module in modules:
        workdir = args.workdir / module
        if not args.report:
            if args.fresh:
                shutil.rmtree(workdir, ignore_errors=True)
            prepare(module, workdir, args.mutate)
            forget_survivors(workdir)
            run_module(module, workdir, args.max_children, args.timeout, args.only)
        st = statuses(workdir)
        if not st:
            lines.append(f"{module:10s} no results (run it first)")
            continue
        survivors = write_survivors(module, workdir, st)
        lines.append(score_line(module, st))
        files = sorted({n.rsplit(".", 1)[0] for n in st})
        if len(files) > 1:  # a package: one line per file too
            for f in files:
                lines.append(score_line("  " + f.rsplit(".", 1)[-1],
                                        {n: s for n, s in st.items() if n.rsplit(".", 1)[0] == f}))
        for n in survivors:
            lines.append(f"    {st[n]:9s} {n}")
    print(f"\n{'module':10s} {'total':>6s} {'killed':>7s} {'survived':>9s} {'no tests':>9s} "
          f"{'timeout':>8s} {'other':>6s} {'score':>9s}")
    print("\n".join(lines))
    print(f"\nSurvivors with their diffs: {args.workdir}/<module>/survivors.txt")
    return 0


if __name__ == "__main__":
    sys.exit(main())
