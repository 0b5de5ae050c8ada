"""Cost per bead-step of the quasi-2D cell and its MPI speed-up from 1 to 2 ranks, side by side.

    .venv/bin/python benchmarks/quasi2d_scaling.py [--N 10] [--width 200] [--periods 2] [--reps 2]

One scene of about 2000 beads (N = 10 layers, W = 200 d, friction + rotation +
side walls, kn = 1e4, dt = t_c/50) is run with 1 and with 2 MPI ranks,
alternating (1, 2, 1, 2, ...) so that a change of machine load hits both
alike.  The packing is settled loosely (ke per bead < 1e-2: the settling is not
what is measured); the cost is LAMMPS's own loop time of the runs with the
plate moving (transient + sampling), divided by beads x steps.  Printed: the
cost per bead-step for each rank count, the speed-up t(1)/t(2) per pair and its
median, the "% CPU use" LAMMPS reports, and the load average before and after
(the machine is shared: a speed-up measured while other jobs run is a lower
bound).  Target: speed-up >= 1.7 on 2 ranks.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis import quasi2d as q  # noqa: E402

LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
CPU = re.compile(r"([\d.]+)% CPU use with (\d+) MPI tasks")


def one_run(scene, wd: Path, neigh_every: int = 1) -> dict:
    wd.mkdir(parents=True, exist_ok=True)
    infile = wd / "in.lmp"
    infile.write_text(q.compose_input(scene, overrides={"ke_settle": 1e-2, "neigh_every": neigh_every}))
    t0 = time.perf_counter()
    out = subprocess.run(q.lmp_command(scene, infile.name, "log.lammps"), cwd=wd, env=q.child_env(),
                         capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"run failed in {wd}:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    log = (wd / "log.lammps").read_text()
    # everything after the plate starts: the runs following "reset_timestep"
    after = log[log.index("reset_timestep"):]
    loops = [(float(m.group(1)), int(m.group(3)), int(m.group(4))) for m in LOOP.finditer(after)]
    secs = sum(s for s, _, _ in loops)
    steps = sum(n for _, n, _ in loops)
    atoms = loops[0][2]
    cpu = [float(m.group(1)) for m in CPU.finditer(after)]
    return {"seconds": secs, "steps": steps, "atoms": atoms, "wall": wall,
            "per_bead_step": secs / (steps * atoms), "cpu_percent": statistics.mean(cpu) if cpu else None}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--N", type=int, default=10)
    p.add_argument("--width", type=float, default=200.0)
    p.add_argument("--periods", type=float, default=2.0, help="periods with the plate moving, per run")
    p.add_argument("--reps", type=int, default=2, help="pairs of (1 rank, 2 ranks) runs")
    p.add_argument("--kn", type=float, default=1e4)
    p.add_argument("--neigh-every", dest="neigh_every", type=int, default=1,
                   help="steps between neighbour-list checks (quasi2d.lmp neigh_every)")
    args = p.parse_args(argv)

    half = args.periods / 2
    base = q.default_scene(N=args.N, width=args.width, omega=1.0, a=3.0, transient=half,
                           measure=half, samples_per_period=4, lammps={"kn": args.kn, "dt_fraction": 50})
    tm = q.timing(base)
    print(f"quasi2d scaling: {tm.nbeads} beads, W = {args.width:g}, N = {args.N}, effects "
          f"{', '.join(base.effect_names)}; {tm.steps} steps with the plate moving per run "
          f"(dt = {tm.dt:.3g}, {tm.M} steps/period, neighbour check every {args.neigh_every})")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    rows = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="q2d_bench_") as tmp:
        for r in range(args.reps):
            for k in (1, 2):
                sc = base.replace(lammps={"nprocs": k})
                res = one_run(sc, Path(tmp) / f"np{k}_{r}", args.neigh_every)
                rows[k].append(res)
                print(f"  rep {r} np {k}: {res['seconds']:7.2f} s loop, {res['per_bead_step'] * 1e9:7.1f} ns "
                      f"per bead-step, LAMMPS CPU use {res['cpu_percent']:.0f}%", flush=True)
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    speed = [a["seconds"] / b["seconds"] for a, b in zip(rows[1], rows[2])]
    for k in (1, 2):
        c = statistics.median(x["per_bead_step"] for x in rows[k])
        print(f"cost per bead-step, {k} rank{'s' if k > 1 else ' '}: {c * 1e9:.1f} ns "
              f"(x{k} ranks = {c * k * 1e9:.1f} ns of CPU)")
    med = statistics.median(speed)
    print(f"speed-up 1 -> 2 ranks: {' '.join(f'{s:.2f}' for s in speed)} (median {med:.2f}); "
          f"target >= 1.7: {'met' if med >= 1.7 else 'NOT met'}")
    cpu2 = [x["cpu_percent"] for x in rows[2] if x["cpu_percent"] is not None]
    if cpu2 and statistics.median(cpu2) < 80:
        print(f"WARNING: the 2-rank runs had {statistics.median(cpu2):.0f}% of a core per rank, not ~100%: "
              "other jobs were using the cores (with kernel.sched_autogroup_enabled = 1 every session "
              "gets an equal share whatever its nice value), so this speed-up measures the machine, "
              "not the code.  Re-run on an idle machine.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
