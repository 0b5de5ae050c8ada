"""Speed of the reference solver, and exact vs the paper's stepped scheme at equal beta error.

    .venv/bin/python benchmarks/reference_speed.py [--quick]

Part 1: events per second after compilation (best of 3, each run >= ~0.5 s), for
N = 10 and 14 at (omega, a) = (1.15, 2.0) and (1.05, 2.5), e = e' = 0.95, and the
dense case e = e' = 0.7 with both regularizations.  "events" are collisions,
joins and take-offs (bookkeeping re-checks excluded).  The rate is given twice:
with the default 50 samples per period (what a run costs) and with 1 sample per
period (the event loop alone; sampling costs O(N) per sample).

Part 2: exact against stepped at equal beta error, N = 10, (1.15, 2.0), e = 0.95.
Both methods see the same scenes (an ensemble of random initial states, same
seeds, same windows), so their statistical errors are alike.  The exact method's
beta carries only statistical error; a stepped run with step dt adds its bias.
"Equal error" = the coarsest dt whose ensemble beta is statistically
indistinguishable from the exact one (|diff| < 2 x combined standard error, at
the precision this ensemble reaches, printed); the ratio is the stepped CPU time
at that dt over the exact CPU time for the same windows.  The paper's dt = 1e-3 is
shown too.

Prints tables; checks nothing (no timed assertions anywhere in this project).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from analysis.reference import column_of, initial_state, sample_times
from analysis.reference.engine import integrate_exact, integrate_stepped, warm_up
from analysis.run import make_result
from analysis.scene import Scene


def rate(scene, reps=3):
    col = column_of(scene)
    z0, v0 = initial_state(scene)
    ts = sample_times(scene)
    best, cpu = None, math.inf
    for _ in range(reps):
        t0 = time.process_time()  # CPU time: the machine is shared
        raw = integrate_exact(col, z0, v0, ts)
        dt = time.process_time() - t0
        if dt < cpu:
            best, cpu = raw, max(dt, 1e-9)
    periods = best.t_end / scene.period
    c = best.counts
    return {"events": best.events, "seconds": cpu,
            "rate": best.events / cpu, "per_period": best.events / periods,
            "plate_share": (c["plate"] + c["top"]) / max(1, c["collisions"]),
            "recheck_share": c["recheck"] / max(1, best.events)}


def part1(quick):
    print("Part 1: event rate of the exact method after compilation (best of 3, CPU time)")
    print(f"{'scene':44s} {'ev/period':>10s} {'ev/s spp=50':>12s} {'ev/s spp=1':>11s} "
          f"{'plate':>6s} {'recheck':>7s}")
    cases = []
    for N in (10, 14):
        for omega, a in ((1.15, 2.0), (1.05, 2.5)):
            cases.append((f"N={N} (w,a)=({omega},{a}) e=0.95 tc", dict(N=N, omega=omega, a=a, e=0.95,
                                                                         e_wall=0.95)))
    for reg in ("tc", "cluster"):
        cases.append((f"N=14 (w,a)=(1.05,2.5) e=0.7 {reg} [dense]",
                      dict(N=14, omega=1.05, a=2.5, e=0.7, e_wall=0.7, reference=dict(regularization=reg))))
    rows = []
    for name, kw in cases:
        out = {}
        probe = Scene.from_dict(dict(kw, transient=5, measure=20, samples_per_period=1, initial="random"))
        per_period = rate(probe, reps=1)["per_period"]
        target = 3e5 if quick else 3e6  # events per timed run
        periods = max(20, min(200_000, round(target / max(per_period, 1.0))))
        for spp in (50, 1):
            s = Scene.from_dict(dict(kw, transient=5, measure=periods, samples_per_period=spp,
                                     initial="random"))
            out[spp] = rate(s, reps=1 if quick else 3)
        r50, r1 = out[50], out[1]
        rows.append((name, r1))
        print(f"{name:44s} {r1['per_period']:10.0f} {r50['rate']:12.3g} {r1['rate']:11.3g} "
              f"{r1['plate_share']:6.2f} {r1['recheck_share']:7.2f}", flush=True)
    print("\n(plate = share of collisions that involve the plate or the riding stack, each a root"
          "\n search; recheck = extra bookkeeping events of the lazy plate search, not counted.)")
    return rows


def run_many(method, base, seeds, dt=None):
    betas, errs, secs = [], [], 0.0
    zbars = []
    for seed in seeds:
        s = Scene.from_dict(dict(base, seed=seed))
        col = column_of(s)
        z0, v0 = initial_state(s)
        ts = sample_times(s)
        t0 = time.process_time()
        raw = integrate_exact(col, z0, v0, ts) if method == "exact" else integrate_stepped(col, z0, v0, ts, dt)
        secs += time.process_time() - t0
        res = make_result(s, raw.z, events=raw.events, wall_seconds=raw.wall_seconds, method=method)
        betas.append(res["beta"])
        zbars.append(res["sigma"])
    betas = np.array(betas)
    return betas.mean(), betas.std(ddof=1) / math.sqrt(len(betas)), secs


def part2(quick):
    base = dict(N=10, omega=1.15, a=2.0, e=0.95, e_wall=0.95, transient=20,
                measure=100 if quick else 400, samples_per_period=20, initial="random")
    seeds = list(range(1, 5 if quick else 17))
    print(f"\nPart 2: exact vs stepped at equal beta error (N=10, (1.15, 2.0), e=0.95, "
          f"{len(seeds)} seeds x {base['measure']} periods)")
    b_ex, e_ex, s_ex = run_many("exact", base, seeds)
    print(f"{'method':8s} {'dt':>7s} {'beta':>8s} {'+-':>7s} {'diff':>8s} {'+-':>7s} {'cpu s':>8s} "
          f"{'cost ratio':>10s}")
    print(f"{'exact':8s} {'-':>7s} {b_ex:8.4f} {e_ex:7.4f} {'':>8s} {'':>7s} {s_ex:8.3f} {1.0:10.1f}")
    dts = (1e-2, 3e-3, 1e-3) if quick else (1e-2, 3e-3, 1e-3, 3e-4, 1e-4)
    chosen = None
    paper = None
    for dt in dts:
        b, e, s = run_many("stepped", base, seeds, dt)
        diff, de = b - b_ex, math.hypot(e, e_ex)
        ok = abs(diff) < 2 * de
        print(f"{'stepped':8s} {dt:7.0e} {b:8.4f} {e:7.4f} {diff:8.4f} {de:7.4f} {s:8.3f} "
              f"{s / s_ex:10.1f} {'(indistinguishable)' if ok else ''}", flush=True)
        if ok and chosen is None:
            chosen = (dt, s / s_ex)
        if dt == 1e-3:
            paper = s / s_ex
    print()
    prec = f"beta to +-{e_ex:.4f} ({100 * e_ex / abs(b_ex):.0f} %)"
    if chosen:
        print(f"stepped / exact CPU at equal beta error ({prec}): {chosen[1]:.1f} "
              f"(coarsest dt indistinguishable from exact: {chosen[0]:g}; finer dts, which cost more, "
              f"may still be needed at a higher precision)")
    else:
        print(f"no stepped dt reached the exact method's beta within 2 x the combined error ({prec})")
    if paper is not None:
        print(f"stepped / exact CPU at the paper's dt = 1e-3: {paper:.1f}")


def main(argv=None):
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="shorter runs (a smoke test of the script)")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    warm_up("exact")
    warm_up("stepped")
    part1(args.quick)
    part2(args.quick)
    print(f"\n(total {time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
