"""Quasi-2D cells per hour on this machine: today's settings (issue 14) against the new default
(issue 23), side by side in one run.

    .venv/bin/python benchmarks/quasi2d_cost.py [--point N10_w1_G3_W190_s1] [--periods 10]

Both run the same short cell (the point's N, W, ω, Γ; ``--periods`` periods after settling, half
transient, half samples with the dump and the surface analysis; settled to a kinetic energy per
bead of 1e-4 as the profiles, the study's cells to 1e-6: either way a fixed part of a few % of a
full-length cell):

* **today**: kn = 1e4, dt = t_c/50, the performance knobs of the first study
  (:data:`analysis.studies.quasi2d_cost.plan.TODAY_PERFORMANCE`), one cell at a time on one MPI rank (how
  ``studies/quasi2d_dispersion/run.sh`` ran the first study);
* **new default**: :data:`analysis.studies.dispersion1.plan.PHYSICS` and
  :data:`analysis.cells.quasi2d.cell.PERFORMANCE`, run as :data:`analysis.studies.quasi2d_cost.plan.CELLS_AT_ONCE`
  independent cells side by side (one rank each).

Printed per setting: bead-steps per CPU second (plate-running loop; and of the whole short cell,
settling and analysis included), and cells per hour on the machine for a full-length cell of the
study (transient 50 + measure 100 periods): the short cell's fixed part (settling, set-up,
analysis) plus its loop CPU per period times 150, ``cells at once × 3600 / CPU seconds per cell``
(the machine to itself: one core per cell), and the same from the measured wall time under the
current load.  Then the ratio new / today.  The machine is shared: the load average is printed
with each run.  Checks nothing (no timed assertions in this project).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from analysis.studies.quasi2d_cost import plan as cost  # noqa: E402
from analysis.cells.quasi2d.cell import PERFORMANCE  # noqa: E402
from analysis.studies.quasi2d_cost.profile import side_by_side, short_run  # noqa: E402
from analysis.studies.dispersion1.plan import PHYSICS  # noqa: E402

FULL_PERIODS = PHYSICS["transient"] + PHYSICS["measure"]


def full_cell(r: dict, periods: float) -> tuple[float, float]:
    """(CPU s, wall s) of a full-length cell projected from a short one: the fixed part (all but
    the plate-running loop) plus the loop per period times FULL_PERIODS."""
    loop_cpu = r["cpu_loop"]
    fixed_cpu = r["cpu_seconds"] - loop_cpu
    cpu = fixed_cpu + loop_cpu * FULL_PERIODS / periods
    wall = (r["lammps_seconds"] - r["loop"]) + r["loop"] * FULL_PERIODS / periods
    return cpu, wall


def report(name: str, runs: list[dict], periods: float, cells_at_once: int,
           batch_wall: float) -> dict:
    loop_cpu = sum(r["cpu_loop"] for r in runs)
    bead_steps = sum(r["nbeads"] * r["steps"] for r in runs)
    cpu = sum(r["cpu_seconds"] for r in runs)
    proj = [full_cell(r, periods) for r in runs]
    cpu_cell = sum(c for c, _ in proj) / len(proj)
    wall_cell = max(w for _, w in proj) * batch_wall / max(r["wall_seconds"] for r in runs)
    out = {"bead_steps_per_cpu_s": bead_steps / loop_cpu, "bead_steps_per_cpu_s_all": bead_steps / cpu,
           "cpu_per_cell": cpu_cell, "cells_per_hour": cells_at_once * 3600.0 / cpu_cell,
           "cells_per_hour_wall": cells_at_once * 3600.0 / wall_cell}
    print(f"{name}: {runs[0]['nbeads']} beads, {runs[0]['steps']} steps, {cells_at_once} cell(s) at "
          f"once, load {runs[0]['load_before']}")
    print(f"  bead-steps per CPU second: {out['bead_steps_per_cpu_s']:.3g} (plate-running loop), "
          f"{out['bead_steps_per_cpu_s_all']:.3g} (whole short cell)")
    print(f"  full-length cell ({FULL_PERIODS:g} periods): {cpu_cell:.0f} CPU s; cells per hour on "
          f"the machine: {out['cells_per_hour']:.2f} (CPU: one core per cell), "
          f"{out['cells_per_hour_wall']:.2f} (measured wall, under the current load)")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    ap.add_argument("--point", default="N10_w1_G3_W190_s1")
    ap.add_argument("--periods", type=float, default=10.0)
    ap.add_argument("--config", default=str(REPO / "config.yaml"))
    args = ap.parse_args()
    base = cost.study_points(args.config)[args.point]
    today = cost.rung_point(base, cost.TODAY_PHYSICS).scene()
    new = cost.rung_point(base, {k: PHYSICS[k] for k in ("kn", "dt_fraction")}).scene()
    print(f"today: {cost.TODAY_PHYSICS} {cost.TODAY_PERFORMANCE}")
    print(f"new default: kn {PHYSICS['kn']:g}, dt_fraction {PHYSICS['dt_fraction']:g}, {PERFORMANCE}, "
          f"{cost.CELLS_AT_ONCE} cells side by side")
    t0 = time.perf_counter()
    a = short_run(today, args.periods, cost.TODAY_PERFORMANCE)
    ra = report("today", [a], args.periods, 1, time.perf_counter() - t0)
    if cost.CELLS_AT_ONCE > 1:
        sbs = side_by_side([new] + [new.replace(seed=new.seed + k)
                                    for k in range(1, cost.CELLS_AT_ONCE)], args.periods)
        runs, wall = sbs["runs"], sbs["wall_seconds"]
    else:
        t0 = time.perf_counter()
        runs = [short_run(new, args.periods)]
        wall = time.perf_counter() - t0
    rb = report("new default", runs, args.periods, cost.CELLS_AT_ONCE, wall)
    print(f"ratio new / today: bead-steps per CPU second × {rb['bead_steps_per_cpu_s'] / ra['bead_steps_per_cpu_s']:.2f}; "
          f"CPU per full cell × {ra['cpu_per_cell'] / rb['cpu_per_cell']:.2f} less; "
          f"cells per hour on the machine × {rb['cells_per_hour'] / ra['cells_per_hour']:.2f} "
          f"(CPU), × {rb['cells_per_hour_wall'] / ra['cells_per_hour_wall']:.2f} (measured wall)")


if __name__ == "__main__":
    main()
