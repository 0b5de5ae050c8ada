"""What simulating only the needed effects saves: the 1D column, minimal set vs everything on.

Runs the paper's column (N = 10, omega = 0.9, a = 2, e = e' = 0.95, kn = 1e5)
with LAMMPS twice, side by side in this one process and interleaved
(minimal, all, minimal, all, ...):

* minimal: gravity, plate, normal  (frictionless, no history, fix nve)
* all at vanishing strength: + rotation (fix nve/sphere), friction mu = 0
  (linear_history: per-contact history), rolling mu_roll = 0 (SDS, more history),
  drag gamma = 0 (fix viscous).  Cohesion is not offered by the LAMMPS 1D driver
  (LAMMPS's coeff_restitution damping refuses cohesive normal models).

Prints the cost per simulated period of each (best of the repeats; CPU time of
the LAMMPS run loop, which the other users of a shared machine disturb least,
and the wall time of the whole run including setup and reading the dump), the
ratio, and beta of each with its error.  Target (issue 7): minimal >= 2x cheaper at
the same beta within error.  Nothing is asserted; the script reports.

    .venv/bin/python benchmarks/effects_cost.py [--measure 100] [--repeats 2] [--kn 1e5]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.lammps_driver import simulate  # noqa: E402
from analysis.scene import Scene  # noqa: E402

MINIMAL = ["gravity", "plate", "normal"]
VANISHING = MINIMAL + ["rotation", {"name": "friction", "mu": 0.0},
                       {"name": "rolling", "mu_roll": 0.0}, {"name": "drag", "gamma": 0.0}]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--measure", type=float, default=100.0, help="measured periods per run")
    p.add_argument("--transient", type=float, default=20.0)
    p.add_argument("--repeats", type=int, default=2, help="interleaved repeats (cost: best of them)")
    p.add_argument("--kn", type=float, default=1e5)
    args = p.parse_args(argv)

    scenes = {
        name: Scene.from_dict(dict(solver="lammps", N=10, omega=0.9, a=2.0, e=0.95, e_wall=0.95,
                                   transient=args.transient, measure=args.measure,
                                   effects=eff, lammps={"kn": args.kn}))
        for name, eff in (("minimal", MINIMAL), ("all, vanishing", VANISHING))
    }
    cost = {k: math.inf for k in scenes}
    wall = {k: math.inf for k in scenes}
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            for name, sc in scenes.items():
                traj = simulate(sc, workdir=Path(tmp) / f"{r}_{name[:3]}")
                cost[name] = min(cost[name], traj.extra["run_cpu_seconds_per_period"])
                wall[name] = min(wall[name], traj.extra["seconds_per_period"])
                result[name] = traj.result(sc)
                print(f"  repeat {r + 1}: {name:15s} run loop {traj.extra['run_cpu_seconds_per_period']:.4f} "
                      f"CPU s/period, whole run {traj.extra['seconds_per_period']:.4f} s/period",
                      file=sys.stderr)
    print(f"1D column N=10 omega=0.9 a=2 e=e'=0.95 kn={args.kn:g}, "
          f"{args.transient:g}+{args.measure:g} periods, best of {args.repeats}")
    print(f"{'set':16s} {'CPU s/T':>8s} {'wall s/T':>8s} {'us/step':>8s} {'beta':>8s} {'+-':>7s}  effects")
    for name, sc in scenes.items():
        res = result[name]
        print(f"{name:16s} {cost[name]:8.4f} {wall[name]:8.4f} "
              f"{cost[name] / res['steps_per_period'] * 1e6:8.3f} "
              f"{res['beta']:8.4f} {res['beta_total_err']:7.4f}  {', '.join(sc.effect_names)}")
    ratio = cost["all, vanishing"] / cost["minimal"]
    print(f"whole-run wall-time ratio: {wall['all, vanishing'] / wall['minimal']:.2f}")
    a, b = result["minimal"], result["all, vanishing"]
    err = math.hypot(a["beta_total_err"], b["beta_total_err"])
    same = abs(a["beta"] - b["beta"]) <= 2 * err
    identical = a["zbar"] == b["zbar"] and a["sigma"] == b["sigma"]
    print(f"cost ratio (all / minimal) per simulated period, run loop CPU: {ratio:.2f}  "
          f"(target >= 2: {'met' if ratio >= 2 else 'NOT met'})")
    print(f"beta difference {a['beta'] - b['beta']:+.2e} vs 2 x combined error {2 * err:.2e}: "
          f"{'same within error' if same else 'DIFFERENT'}"
          f"{' (trajectories bit-identical)' if identical else ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
