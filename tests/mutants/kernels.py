"""Hand-made mutants of the reference solver's numba kernels, and whether the kernel tests kill them.

    .venv/bin/python tests/mutants/kernels.py [--only NAME ...] [-k EXPR] [--list] [--no-baseline]

Each mutant is a one-line change of the kind a real bug is (a restitution squared, the
wrong wall's restitution, a sign of gravity, an off-by-one bead index, < for <=, a
sampling time shifted by a step, a cluster threshold, ...).  For each, the package is
copied to a temporary directory (never the work tree), the mutant is applied to the copy
of the one kernel file that has its line (``analysis/reference/_kernels.py`` or
``_stepped.py``), and the kernels' own tests
(``tests/test_reference*.py``) run against the copy (PYTHONPATH points at it, numba
compiles it afresh).  A mutant is *killed* if any test fails (or the run times out),
*survived* if all pass; one listed as *equivalent* (with the reason it can change no
result) is left out of the score.  First the unmutated copy must pass, else the score
means nothing.  Prints one line per mutant and the score; exits 1 if a mutant survived
or no longer applies (its line changed: update the list).

Not a test module (pytest collects only test_*.py) and not part of ``make test``: numba
recompiles the kernels for every mutant, about a minute each.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from analysis.io import write_bytes_atomic  # noqa: E402

KERNELS = ("analysis/reference/_kernels.py", "analysis/reference/_stepped.py")
TESTS = sorted(p.name for p in (ROOT / "tests").glob("test_reference*.py"))
TIMEOUT = 900  # seconds per mutant (a hang counts as killed)


@dataclass(frozen=True)
class Mutant:
    name: str
    old: str  # must occur exactly once in the kernel files
    new: str
    what: str
    equivalent: str = ""  # why no test can kill it (it changes no result), if so


MUTANTS = [
    # restitution, each scheme and each wall
    Mutant("exact_pair_e_squared",
           "    ee = params[E]\n    if mode == MODE_TC and (t - t_last[j] < tcm or t - t_last[j + 1] < tcm):",
           "    ee = params[E] * params[E]\n    if mode == MODE_TC and (t - t_last[j] < tcm or t - t_last[j + 1] < tcm):",
           "exact scheme: pair restitution e -> e^2"),
    Mutant("exact_plate_e_wall_squared", "    ee = params[EW]\n", "    ee = params[EW] * params[EW]\n",
           "exact scheme: plate restitution e' -> e'^2"),
    Mutant("exact_stack_top_e_squared",
           "    ee = params[E]\n    if options[OPT_MODE] == MODE_TC and (t - t_last[m] < tcm",
           "    ee = params[E] * params[E]\n    if options[OPT_MODE] == MODE_TC and (t - t_last[m] < tcm",
           "exact scheme: collision with the riding stack e -> e^2"),
    Mutant("stepped_pair_e_squared", "    e = params[E]\n    ew = params[EW]\n",
           "    e = params[E] * params[E]\n    ew = params[EW]\n",
           "stepped scheme: pair restitution e -> e^2 (issue 18)"),
    Mutant("stepped_plate_e_wall_squared", "            u = (1.0 + ew) * vpc - ew * vc",
           "            u = (1.0 + ew * ew) * vpc - ew * ew * vc",
           "stepped scheme: plate restitution e' -> e'^2"),
    Mutant("exact_plate_uses_e", "    ee = params[EW]\n", "    ee = params[E]\n",
           "exact scheme: the plate collides with the beads' e instead of e'"),
    Mutant("stick_threshold_walls_swapped",
           "(params[EW] if m == 0 else params[E]) * w < params[VST]",
           "(params[E] if m == 0 else params[EW]) * w < params[VST]",
           "cluster: the plate's stick test with e, the stack's with e'"),
    # gravity
    Mutant("stepped_gravity_sign", "            v[j] = v[j] - g * h", "            v[j] = v[j] + g * h",
           "stepped scheme: gravity accelerates upward in a step"),
    Mutant("stepped_sample_gravity_sign", "                zj = z[j] + tau * (v[j] - 0.5 * g * tau)",
           "                zj = z[j] + tau * (v[j] + 0.5 * g * tau)",
           "stepped scheme: samples inside a step with the wrong sign of g tau^2/2"),
    # indices
    Mutant("pair_above_not_predicted",
           "    if j + 1 < N - 1:\n        _predict_pair(j + 1, t, params, t_ref, z_ref, v_ref, pair_t)\n    if j == m:",
           "    if j + 1 < N - 2:\n        _predict_pair(j + 1, t, params, t_ref, z_ref, v_ref, pair_t)\n    if j == m:",
           "exact scheme: after a pair collision the pair above is not predicted if it is the top one"),
    Mutant("stepped_first_pair_skipped", "        for i in range(1, N):", "        for i in range(2, N):",
           "stepped scheme: off-by-one, the lowest pair (beads 0, 1) is never collided"),
    Mutant("cluster_release_off_by_one", "        if j >= 1:\n            bond[j - 1] = 0",
           "        if j >= 2:\n            bond[j - 1] = 0",
           "cluster: a collision of pair (1, 2) does not release bead 1 from bead 0",
           equivalent="beads 0 and 1, bonded, moved together; the collision slows bead 1 relative to "
                      "bead 0 (u1 < v1 for any e), so the pair (0, 1) touches again at once, and "
                      "that event rewrites bond[0] (collide_pair or form_cluster) before anything "
                      "reads it"),
    Mutant("takeoff_stack_not_bonded", "            bond[q] = 1 if cluster else 0", "            bond[q] = 0",
           "cluster: the riding stack takes off as separate beads, not one rigid chain"),
    # comparisons and thresholds
    Mutant("cluster_threshold_le", "params[E] * w < params[VST]", "params[E] * w <= params[VST]",
           "cluster: e w = v_stick sticks (< -> <=)"),
    Mutant("cluster_threshold_on_approach_speed", "params[E] * w < params[VST]", "w < params[VST]",
           "cluster: the stick test on the approach speed instead of the separation speed"),
    Mutant("tc_pair_checks_one_bead",
           "(t - t_last[j] < tcm or t - t_last[j + 1] < tcm)", "(t - t_last[j] < tcm)",
           "TC model: a pair collision is elastic only if the lower bead collided recently"),
    # time
    Mutant("riding_bead_sampled_off_by_one",
           "            zj = zp + j + 0.5\n            vj = vp\n        else:\n            zj, vj = _pos(j, t, t_ref, z_ref, v_ref, g)\n        if zj != zj",
           "            zj = zp + j - 0.5\n            vj = vp\n        else:\n            zj, vj = _pos(j, t, t_ref, z_ref, v_ref, g)\n        if zj != zj",
           "exact scheme: a bead riding on the plate is sampled one diameter low"),
    Mutant("stepped_sample_time_shift", "            tau = t_samples[k] - ta", "            tau = t_samples[k] - tb",
           "stepped scheme: samples taken one step early"),
    Mutant("takeoff_without_plate_velocity", "        _restart(q, t, zp + q + 0.5, vp, t_ref, z_ref, v_ref)",
           "        _restart(q, t, zp + q + 0.5, 0.0, t_ref, z_ref, v_ref)",
           "take-off: the stack leaves at rest instead of with the plate's velocity"),
    # the plate's root finder
    Mutant("plate_band_unpadded", "    pad = 1e-6 * (1.0 + amp)", "    pad = 0.0",
           "root finder: the plate's band not padded (a root at its edge, e.g. a static plate)"),
    Mutant("lazy_bound_without_plate", "        Gq = g + amp * w * w", "        Gq = g",
           "root finder: the cheap lower bound ignores the plate's acceleration"),
]


def copy_tree(dst: Path) -> None:
    """The package and the kernel tests (and pytest's configuration) into dst."""
    files = [p for p in (ROOT / "analysis").rglob("*") if p.is_file() and "__pycache__" not in p.parts
             and p.suffix not in (".nbi", ".nbc", ".pyc")]
    files += [ROOT / "tests" / t for t in TESTS] + [ROOT / "pyproject.toml"]
    for p in files:
        write_bytes_atomic(dst / p.relative_to(ROOT), p.read_bytes())


def run_tests(where: Path, stop_first: bool = True, select: str | None = None) -> tuple[str, str, float]:
    """('killed' | 'survived', the first failing test or '', seconds); ``select``: pytest -k."""
    env = dict(os.environ, PYTHONPATH=str(where), NUMBA_CACHE_DIR=str(where / ".numba_cache"),
               PYTHONDONTWRITEBYTECODE="1")
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rf"]
    cmd += (["-x"] if stop_first else []) + (["-k", select] if select else [])
    cmd += [f"tests/{t}" for t in TESTS]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=where, env=env, capture_output=True, text=True, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return "killed", f"(timeout after {TIMEOUT} s)", time.perf_counter() - t0
    spent = time.perf_counter() - t0
    if p.returncode == 0:
        return "survived", "", spent
    failed = [ln.split(" ", 1)[1] for ln in p.stdout.splitlines() if ln.startswith(("FAILED ", "ERROR "))]
    return "killed", (failed[0] if failed else f"(pytest exit {p.returncode})"), spent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these mutants")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--no-baseline", action="store_true", help="skip the run of the unmutated copy")
    ap.add_argument("-k", dest="select", metavar="EXPR",
                    help="run only the tests pytest -k EXPR selects (does one test kill a mutant?)")
    args = ap.parse_args(argv)
    sources = {f: (ROOT / f).read_text() for f in KERNELS}
    stale = {m.name for m in MUTANTS if sum(src.count(m.old) for src in sources.values()) != 1}
    home = {m.name: next(f for f, src in sources.items() if m.old in src) for m in MUTANTS if m.name not in stale}
    if args.list:
        for m in MUTANTS:
            print(f"{m.name:38s} {m.what}{'  [DOES NOT APPLY]' if m.name in stale else ''}")
        return 0
    chosen = [m for m in MUTANTS if not args.only or m.name in args.only]
    if args.only and len(chosen) != len(set(args.only)):
        ap.error(f"unknown mutant in --only; known: {', '.join(m.name for m in MUTANTS)}")
    print(f"{len(chosen)} kernel mutants of {' and '.join(KERNELS)}, tests: {' '.join(TESTS)}")
    if not args.no_baseline:
        with tempfile.TemporaryDirectory(prefix="kernel_mutant_") as tmp:
            copy_tree(Path(tmp))
            verdict, first, spent = run_tests(Path(tmp), stop_first=False, select=args.select)
        print(f"{'(unmutated)':38s} {'passes' if verdict == 'survived' else 'FAILS: ' + first}  {spent:5.0f} s")
        if verdict != "survived":
            return 1
    killed = equivalent = 0
    for m in chosen:
        if m.name in stale:
            print(f"{m.name:38s} DOES NOT APPLY (its line changed; update tests/mutants/kernels.py)")
            continue
        with tempfile.TemporaryDirectory(prefix="kernel_mutant_") as tmp:
            copy_tree(Path(tmp))
            f = home[m.name]
            write_bytes_atomic(Path(tmp) / f, sources[f].replace(m.old, m.new).encode())
            verdict, first, spent = run_tests(Path(tmp), select=args.select)
        if m.equivalent and verdict == "survived":
            equivalent += 1
            verdict, first = "equivalent", "(survived: " + m.equivalent + ")"
        elif m.equivalent:
            verdict = "killed (listed as equivalent: it is not)"
        killed += verdict.startswith("killed")
        print(f"{m.name:38s} {verdict:10s} {spent:5.0f} s  {first or m.what}", flush=True)
    scored = len(chosen) - len([m for m in chosen if m.name in stale]) - equivalent
    print(f"score: {killed}/{scored} killed ({100.0 * killed / max(scored, 1):.0f} %)"
          + (f", {equivalent} equivalent mutant(s) not counted" if equivalent else ""))
    return 0 if killed == scored and not stale.intersection(m.name for m in chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
