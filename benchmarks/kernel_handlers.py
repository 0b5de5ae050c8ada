"""The reference solver's kernels against those of an older commit: identical output, and speed.

    .venv/bin/python benchmarks/kernel_handlers.py [--quick] [--reps 5] [--commit b56702f]

The old kernels and their engine are taken from git (``git show COMMIT:...``) into a
package in the temporary directory (kept between runs, so numba's cache spares the second
compilation) and run side by side with the working tree's, in one process.

Part 1, identity: on the test scenes (fluidized, dense with the cluster and TC
regularizations, resting column below Gamma = 1, static plate, Gamma = 10, the
one_minus_cos law, no gravity, an event log with every gap and the energy checked after
every event, and the stepped scheme) every output array of both is compared with ==:
samples, energies, counters, min gap and its time, max energy, end time and state, log.

Part 2, speed: events per CPU second of each, best of --reps runs (of 0.2-1 s each),
old and new interleaved, and the ratio new/old (> 1: the new kernels are faster).  Prints tables;
checks nothing (no timed assertions anywhere in this project); exits 1 if any output
differs.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from analysis.errors import SimulationError  # noqa: E402
from analysis.io import write_text_atomic  # noqa: E402
from analysis.reference import column_of, initial_state, sample_times  # noqa: E402
from analysis.reference import engine as new_engine  # noqa: E402
from analysis.scene import Scene  # noqa: E402

FILES = ("_kernels.py", "engine.py")


def load_old(commit: str):
    """The engine module of ``commit`` (with its kernels), imported as a package of its own."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=12", commit], check=True,
                         capture_output=True, text=True).stdout.strip()
    name = f"kernels_{sha}"
    pkg = Path(tempfile.gettempdir()) / "kernel_handlers" / name
    sources = {"__init__.py": f'"""The reference kernels of commit {sha} (kernel_handlers.py)."""\n'}
    for f in FILES:
        src = subprocess.run(["git", "-C", str(ROOT), "show", f"{sha}:analysis/reference/{f}"],
                             check=True, capture_output=True, text=True).stdout
        sources[f] = src.replace("from ..errors import", "from analysis.errors import")
    for f, src in sources.items():
        p = pkg / f
        if not p.exists() or p.read_text() != src:  # unchanged files keep numba's cache valid
            write_text_atomic(p, src)
    sys.path.insert(0, str(pkg.parent))
    return importlib.import_module(f"{name}.engine"), sha


def scene(**kw):
    base = dict(N=10, omega=1.15, a=2.0, e=0.95, e_wall=0.95, transient=5, measure=40,
                samples_per_period=20, initial="random", seed=1)
    base.update(kw)
    return Scene.from_dict(base)


IDENTITY = [
    ("fluidized N=10 cluster", scene(), {}),
    ("fluidized N=10 tc", scene(reference=dict(regularization="tc")), {}),
    ("fluidized N=14 none (1.05, 2.5)", scene(N=14, omega=1.05, a=2.5,
                                              reference=dict(regularization="none")), {}),
    ("dense N=14 e=0.7 cluster", scene(N=14, omega=1.05, a=2.5, e=0.7, e_wall=0.7), {}),
    ("dense N=14 e=0.7 tc", scene(N=14, omega=1.05, a=2.5, e=0.7, e_wall=0.7,
                                  reference=dict(regularization="tc")), {}),
    ("collapse N=14 e=0.3 cluster", scene(N=14, omega=1.0, a=2.5, e=0.3, e_wall=0.3, measure=5), {}),
    ("collapse N=14 e=0.3 tc", scene(N=14, omega=1.0, a=2.5, e=0.3, e_wall=0.3, measure=5,
                                     reference=dict(regularization="tc", tc=1e-4)), {}),
    ("e=0 cluster (one body)", scene(omega=1.0, e=0.0, e_wall=0.0, initial="touching"), {}),
    ("resting Gamma<1 cluster", scene(omega=0.6, e=0.8, e_wall=0.8, transient=20, measure=10), {}),
    ("resting Gamma<1 tc", scene(omega=0.6, e=0.8, e_wall=0.8, transient=20, measure=10,
                                 reference=dict(regularization="tc", tc=1e-3)), {}),
    ("static plate cluster", scene(a=0.0, e=0.8, e_wall=0.8, measure=3), {}),
    ("Gamma=10 none", scene(omega=2.0, a=2.5, e=0.9, e_wall=0.9, reference=dict(regularization="none")), {}),
    ("one_minus_cos cluster", scene(plate_law="one_minus_cos", e=0.8, e_wall=0.9), {}),
    ("no gravity", scene(effects=["plate", "normal"], a=0.5, measure=5), {}),
    ("log + every-event checks, tc", scene(N=6, measure=10, reference=dict(regularization="tc")),
     dict(log_events=20000, check_every_event=True, energy_every_event=True)),
    ("log + every-event checks, cluster", scene(N=6, e=0.5, e_wall=0.6, measure=10),
     dict(log_events=20000, check_every_event=True, energy_every_event=True)),
    ("not lazy, cluster", scene(measure=10), dict(lazy=False)),
    ("chunked (progress), cluster", scene(measure=10), dict(chunk=7)),
    ("collapse, no regularization: budget error", scene(N=14, omega=1.0, a=2.5, e=0.3, e_wall=0.3, measure=5,
                                                        reference=dict(regularization="none",
                                                                       max_events_per_period=100_000)), {}),
]
STEPPED = [
    ("stepped dt=1e-3", scene(measure=10), 1e-3),
    ("stepped dt=2e-3 dense", scene(N=14, omega=1.05, a=2.5, e=0.7, e_wall=0.7, measure=10), 2e-3),
    ("stepped dt=1e-2 dense: pass-through error", scene(N=14, omega=1.05, a=2.5, e=0.7, e_wall=0.7,
                                                        measure=10), 1e-2),
]


def _cols(engine, s):
    col = column_of(s)
    return engine.Column(**dataclasses.asdict(col))


def attempt(f, *args, **kw):
    """f's RawRun, or the message of the SimulationError it raised."""
    try:
        return f(*args, **kw)
    except SimulationError as exc:
        return str(exc)


def same(a, b) -> list[str]:
    """Names of the outputs of two RawRuns that differ (== on arrays, NaN equal to NaN)."""
    if isinstance(a, str) or isinstance(b, str):
        return [] if a == b else ["error"]
    bad = []
    for name in ("z", "energy"):
        if not np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True):
            bad.append(name)
    for name in ("counts", "log", "t_end"):
        if getattr(a, name) != getattr(b, name):
            bad.append(name)
    for name in ("min_gap", "t_min_gap", "max_energy"):
        x, y = getattr(a, name), getattr(b, name)
        if not (x == y or (math.isnan(x) and math.isnan(y))):
            bad.append(name)
    if a.extra.keys() != b.extra.keys():
        bad.append("extra")
    for key in a.extra.keys() & b.extra.keys():
        if not np.array_equal(a.extra[key], b.extra[key]):
            bad.append(key)
    return bad


def identity(old) -> bool:
    print("Part 1: outputs of the new kernels == those of the old ones")
    ok = True
    for name, s, kw in IDENTITY:
        z0, v0 = initial_state(s)
        ts = sample_times(s)
        a = attempt(old.integrate_exact, _cols(old, s), z0, v0, ts, **kw)
        b = attempt(new_engine.integrate_exact, column_of(s), z0, v0, ts, **kw)
        bad = same(a, b)
        ok &= not bad
        n = "error" if isinstance(a, str) else f"{a.events} events"
        print(f"  {name:44s} {n:>16s}  {'identical' if not bad else 'DIFFER: ' + ', '.join(bad)}")
    for name, s, dt in STEPPED:
        z0, v0 = initial_state(s)
        ts = sample_times(s)
        a = attempt(old.integrate_stepped, _cols(old, s), z0, v0, ts, dt)
        b = attempt(new_engine.integrate_stepped, column_of(s), z0, v0, ts, dt)
        bad = [x for x in same(a, b) if x not in ("z_end", "v_end", "extra")]  # (new: the end state)
        ok &= not bad
        n = "error" if isinstance(a, str) else f"{a.counts['steps']} steps"
        print(f"  {name:44s} {n:>16s}  {'identical' if not bad else 'DIFFER: ' + ', '.join(bad)}")
    return ok


def timed(engine, s):
    col = _cols(engine, s) if engine is not new_engine else column_of(s)
    z0, v0 = initial_state(s)
    ts = sample_times(s)
    t0 = time.process_time()  # CPU time: the machine is shared
    raw = engine.integrate_exact(col, z0, v0, ts)
    return raw.events, time.process_time() - t0


SPEED = [
    ("N=14 (1.05,2.5) e=0.95 tc spp=1", dict(N=14, omega=1.05, a=2.5, reference=dict(regularization="tc"),
                                            samples_per_period=1), 40000),
    ("N=14 (1.05,2.5) e=0.95 tc spp=50", dict(N=14, omega=1.05, a=2.5, reference=dict(regularization="tc"),
                                             samples_per_period=50), 6000),
    ("N=10 (1.15,2.0) e=0.95 cluster spp=50", dict(samples_per_period=50), 8000),
    ("N=14 (1.05,2.5) e=0.7 cluster spp=1 [dense]", dict(N=14, omega=1.05, a=2.5, e=0.7, e_wall=0.7,
                                                         samples_per_period=1), 2000),
]


def speed(old, reps, quick):
    print(f"\nPart 2: events per CPU second, best of {reps}, old and new interleaved")
    print(f"{'scene':46s} {'events':>10s} {'old ev/s':>10s} {'new ev/s':>10s} {'new/old':>8s}")
    ratios = []
    for name, kw, periods in SPEED:
        s = scene(**dict(kw, transient=5, measure=max(10, periods // (10 if quick else 1))))
        best = {"old": math.inf, "new": math.inf}
        events = {}
        for _ in range(reps):
            for label, eng in (("old", old), ("new", new_engine)):
                n, cpu = timed(eng, s)
                events[label] = n
                best[label] = min(best[label], max(cpu, 1e-9))
        assert events["old"] == events["new"]
        r_old, r_new = events["old"] / best["old"], events["new"] / best["new"]
        ratios.append(r_new / r_old)
        print(f"{name:46s} {events['new']:>10d} {r_old:>10.3g} {r_new:>10.3g} {r_new / r_old:>8.3f}")
    print(f"{'geometric mean':46s} {'':>10s} {'':>10s} {'':>10s} "
          f"{math.exp(np.mean(np.log(ratios))):>8.3f}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--commit", default="b56702f", help="the old kernels (default b56702f)")
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--quick", action="store_true", help="windows 10x shorter")
    p.add_argument("--identity-only", action="store_true")
    args = p.parse_args(argv)
    old, sha = load_old(args.commit)
    print(f"old: {sha} (from git, in {Path(old.__file__).parent});  new: {new_engine.__file__}")
    with open("/proc/loadavg") as fh:
        print("load average before:", fh.read().split()[:3])
    for eng in (old, new_engine):
        eng.warm_up("exact")
        eng.warm_up("stepped")
    ok = identity(old)
    if not args.identity_only:
        speed(old, args.reps, args.quick)
    with open("/proc/loadavg") as fh:
        print("load average after:", fh.read().split()[:3])
    print("outputs identical" if ok else "OUTPUTS DIFFER")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
