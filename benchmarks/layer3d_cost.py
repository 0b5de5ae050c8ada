"""The 3D layer's cost on this machine: ns per bead-step on one core, the 2-rank speed-up, OpenMP
threads, and cells per hour, side by side in one run.

    .venv/bin/python benchmarks/layer3d_cost.py [--L 40] [--periods 2] [--kn 1e4]

One layer of the benchmark's depth and contact law (6 beads per d², e(v), μ = 0.5, 1 %
polydispersity) in an L × L box at Bizon's case a (ω = 0.7287, Γ = 3) is settled once (to a
kinetic energy per bead of 1e-3: a timing run, not a cell) and run one period; its restart file is
then run on for ``--periods`` periods in each configuration:

* ``1 rank``: one MPI rank, one thread (the default of a cell);
* ``2 ranks``: ``mpirun -np 2`` (the box cut in two along its longer side);
* ``1 rank × 2 threads``: ``-sf omp -pk omp 2`` (OPENMP styles where they exist: nve/sphere/omp,
  gravity/omp; pair granular and fix wall/gran have none);
* ``2 threads, passive``: the same with ``OMP_WAIT_POLICY=PASSIVE`` (threads sleep at barriers
  instead of spinning);
* ``dt = t_c/10``: one rank at a larger time step (its own settled start: dt is in the restart).

Printed: the loop's ns per bead-step (wall and CPU), the speed-up against ``1 rank`` measured in
this run, and Bizon cells per hour on the machine (60 000 beads, 200 periods, dt = t_c/15: from the
measured ns per bead-step; ``2 ranks``: one cell on both cores; ``1 rank``: two cells side by side,
each on a core).  The machine is shared; the load average is printed.  Checks nothing.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from analysis.cells.layer3d import cell  # noqa: E402
from analysis.cells.quasi2d.cell import child_env, lmp_command  # noqa: E402

_LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_CPU = re.compile(r"([\d.]+)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads")
BIZON_BEADS, BIZON_PERIODS = 60000, 200


def _run(scene, wd: Path, resume: int, threads: int = 1, segment_periods: int = 1,
         env_extra: dict | None = None) -> list[dict]:
    text = cell.compose_input(scene, segment_periods=segment_periods, resume_segment=resume,
                              check_box=False, performance={"threads": threads},
                              overrides={"ke_settle": 1e-3})
    (wd / "in.lmp").write_text(text)
    log = f"log.{resume}.{scene.lammps.nprocs}.{threads}.lammps"
    env = {**child_env(threads), **(env_extra or {})}
    subprocess.run(lmp_command(scene, "in.lmp", log, threads=threads), cwd=wd,
                   env=env, check=True, stdout=subprocess.DEVNULL)
    out, seg = [], False
    for line in (wd / log).read_text().splitlines():
        if "layer3d: segment" in line and "steps" in line and "done" not in line:
            seg = True
        m = _LOOP.search(line)
        if m and seg:
            out.append({"wall": float(m.group(1)), "steps": int(m.group(3)), "atoms": int(m.group(4))})
            seg = False
        m = _CPU.search(line)
        if m and out and "cpu_pct" not in out[-1]:
            out[-1]["cpu_pct"] = float(m.group(1))
    return out


def measure(scene, base: Path, name: str, periods: int, threads: int = 1,
            env_extra: dict | None = None) -> dict:
    wd = base / name
    shutil.copytree(base / "start", wd)
    sc = scene.replace(measure=1 + periods)
    segs = _run(sc, wd, resume=1, threads=threads, env_extra=env_extra)
    wall = sum(s["wall"] for s in segs)
    cpu = sum(s["wall"] * s.get("cpu_pct", 100.0) / 100.0 for s in segs)
    bead_steps = sum(s["steps"] * s["atoms"] for s in segs)
    return {"name": name, "ns_wall": 1e9 * wall / bead_steps, "ns_cpu": 1e9 * cpu / bead_steps,
            "ranks": sc.lammps.nprocs, "threads": threads}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--L", type=float, default=40.0, help="box side (d); 40: 9 600 beads")
    p.add_argument("--periods", type=int, default=2)
    p.add_argument("--kn", type=float, default=1e4)
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")
    base = Path(tempfile.mkdtemp(prefix="layer3d_cost_"))
    try:
        sc1 = cell.default_scene(width=args.L, length=args.L, measure=1, lammps={"kn": args.kn})
        (base / "start").mkdir()
        t0 = time.perf_counter()
        _run(sc1, base / "start", resume=0)
        print(f"settled + 1 period: {time.perf_counter() - t0:.0f} s wall "
              f"({sc1.n_beads} beads, load {os.getloadavg()[0]:.1f})")
        rows = [measure(sc1, base, "1 rank", args.periods),
                measure(sc1.replace(lammps={"nprocs": 2}), base, "2 ranks", args.periods),
                measure(sc1, base, "1 rank × 2 threads", args.periods, threads=2),
                measure(sc1, base, "2 threads, passive", args.periods, threads=2,
                        env_extra={"OMP_WAIT_POLICY": "PASSIVE"})]
        fresh = sc1.replace(lammps={"dt_fraction": 10.0})
        (base / "dt10").mkdir()
        segs = _run(fresh.replace(measure=1 + args.periods), base / "dt10", resume=0)[1:]
        bs = sum(s["steps"] * s["atoms"] for s in segs)
        w = sum(s["wall"] for s in segs)
        c = sum(s["wall"] * s.get("cpu_pct", 100) / 100 for s in segs)
        rows.append({"name": "dt = t_c/10", "ns_wall": 1e9 * w / bs, "ns_cpu": 1e9 * c / bs,
                     "ranks": 1, "threads": 1, "step_ratio": 15.0 / 10.0})
        ref = rows[0]
        M = cell.timing(cell.default_scene()).M
        print(f"\nload average now {os.getloadavg()[0]:.1f} (2 cores); Bizon cell: {BIZON_BEADS} beads, "
              f"{BIZON_PERIODS} periods, {M} steps per period at dt = t_c/15")
        print(f"{'setting':<22}{'ns/bead-step wall':>18}{'CPU':>8}{'speed-up':>10}{'Bizon cells/h':>15}")
        for r in rows:
            steps = BIZON_BEADS * BIZON_PERIODS * M / r.get("step_ratio", 1.0)
            per_cell_h = steps * r["ns_wall"] * 1e-9 / 3600
            side_by_side = 2 // (r["ranks"] * r["threads"])
            r["cells_per_hour"] = max(side_by_side, 1) / per_cell_h
            speed = ref["ns_wall"] / r["ns_wall"] * r.get("step_ratio", 1.0)
            print(f"{r['name']:<22}{r['ns_wall']:>18.0f}{r['ns_cpu']:>8.0f}{speed:>10.2f}"
                  f"{r['cells_per_hour']:>15.3f}")
        print("\nanchor: the LAMMPS granular chute benchmark, 91.5 ns per atom-step on one core at "
              "32 000 atoms")
    finally:
        shutil.rmtree(base, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
