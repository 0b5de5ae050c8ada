"""What simulating only the needed effects saves: the 1D column, minimal set vs everything on.

Runs the paper's column (omega = 0.9, a = 2, e = e' = 0.95, kn = 1e5; N = 10 by
default, more with --N 10 40 160) with LAMMPS twice per N, side by side in this
one process and interleaved (minimal, all, minimal, all, ...):

* minimal: gravity, plate, normal  (frictionless, no history, fix nve)
* all at vanishing strength: + rotation (fix nve/sphere), friction mu = 0
  (linear_history: per-contact history), rolling mu_roll = 0 (SDS, more history),
  drag gamma = 0 (fix viscous).  Cohesion is not offered by the LAMMPS 1D driver
  (LAMMPS's coeff_restitution damping refuses cohesive normal models).

Prints the cost per simulated period of each (best of the repeats; CPU time of
the LAMMPS run loop, which the other users of a shared machine disturb least,
and the wall time of the whole run including setup and reading the dump), the
ratio, and beta of each with its error.  With --breakdown, each set is run once
more by the `lmp` executable with `-var timer normal` and LAMMPS's own per-section
times (Pair, Neigh, Comm, Output, Modify = fixes, Other) are printed in us per
step: they show where a step's time goes, and so what leaving effects out can save.
Target (issue 7): minimal >= 2x cheaper at the same beta within error.  Nothing is
asserted; the script reports.

    .venv/bin/python benchmarks/effects_cost.py [--N 10 40] [--measure 100] [--repeats 2] [--kn 1e5] [--breakdown]
"""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.lammps_driver import compose_input, simulate  # noqa: E402
from analysis.lammps_env import lmp_executable, mpi_env  # noqa: E402
from analysis.scene import Scene  # noqa: E402

MINIMAL = ["gravity", "plate", "normal"]
VANISHING = MINIMAL + ["rotation", {"name": "friction", "mu": 0.0},
                       {"name": "rolling", "mu_roll": 0.0}, {"name": "drag", "gamma": 0.0}]
SECTIONS = ("Pair", "Neigh", "Comm", "Output", "Modify", "Other")
_LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps")


def breakdown(scene: Scene, wd: Path) -> dict[str, float]:
    """LAMMPS's per-section time of the final (measured) run of ``scene``, in us per step."""
    wd.mkdir(parents=True, exist_ok=True)
    (wd / "in.lmp").write_text(compose_input(scene))
    out = subprocess.run([str(lmp_executable()), "-in", "in.lmp", "-var", "timer", "normal",
                          "-log", "log.lammps", "-screen", "none", "-nocite"],
                         cwd=wd, env=mpi_env(), capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"lmp failed in {wd}:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    log = (wd / "log.lammps").read_text()
    last = log[log.rindex("Loop time of"):]
    steps = int(_LOOP.search(last).group(2))
    sec = {}
    for line in last.split("Nlocal")[0].splitlines():  # "Pair | min | avg | max | %varavg | %total"
        cells = [c.strip() for c in line.split("|")]
        if len(cells) >= 3 and cells[0] in SECTIONS:
            sec[cells[0]] = float(cells[2])
    return {name: sec.get(name, 0.0) / steps * 1e6 for name in SECTIONS} | {
        "total": float(_LOOP.search(last).group(1)) / steps * 1e6}


def measure_n(n: int, args) -> dict:
    scenes = {
        name: Scene.from_dict(dict(solver="lammps", N=n, omega=0.9, a=2.0, e=0.95, e_wall=0.95,
                                   transient=args.transient, measure=args.measure,
                                   effects=eff, lammps={"kn": args.kn}))
        for name, eff in (("minimal", MINIMAL), ("all, vanishing", VANISHING))
    }
    cost = {k: math.inf for k in scenes}
    wall = {k: math.inf for k in scenes}
    result, parts = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            for name, sc in scenes.items():
                traj = simulate(sc, workdir=Path(tmp) / f"{r}_{name[:3]}")
                cost[name] = min(cost[name], traj.extra["run_cpu_seconds_per_period"])
                wall[name] = min(wall[name], traj.extra["seconds_per_period"])
                result[name] = traj.result(sc)
                print(f"  N={n} repeat {r + 1}: {name:15s} run loop "
                      f"{traj.extra['run_cpu_seconds_per_period']:.4f} CPU s/period, "
                      f"whole run {traj.extra['seconds_per_period']:.4f} s/period", file=sys.stderr)
        if args.breakdown:
            for name, sc in scenes.items():
                parts[name] = breakdown(sc, Path(tmp) / f"breakdown_{name[:3]}")
    print(f"\n1D column N={n} omega=0.9 a=2 e=e'=0.95 kn={args.kn:g}, "
          f"{args.transient:g}+{args.measure:g} periods, best of {args.repeats}")
    print(f"{'set':16s} {'CPU s/T':>8s} {'wall s/T':>8s} {'us/step':>8s} {'beta':>8s} {'+-':>7s}  effects")
    for name, sc in scenes.items():
        res = result[name]
        print(f"{name:16s} {cost[name]:8.4f} {wall[name]:8.4f} "
              f"{cost[name] / res['steps_per_period'] * 1e6:8.3f} "
              f"{res['beta']:8.4f} {res['beta_total_err']:7.4f}  {', '.join(sc.effect_names)}")
    if parts:
        print(f"LAMMPS per-section time, us per step (timer normal; its clock reads add to every section):")
        print(f"  {'set':16s} " + " ".join(f"{s:>7s}" for s in SECTIONS + ('total',)))
        for name, p in parts.items():
            print(f"  {name:16s} " + " ".join(f"{p[s]:7.3f}" for s in SECTIONS + ('total',)))
        extra = parts["all, vanishing"]["total"] - parts["minimal"]["total"]
        print(f"  the optional effects add {extra:.3f} us per step to the minimal set's "
              f"{parts['minimal']['total']:.3f}")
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
    return {"N": n, "ratio": ratio, "same": same}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    p.add_argument("--N", type=int, nargs="+", default=[10], help="column lengths to measure")
    p.add_argument("--measure", type=float, default=100.0, help="measured periods per run")
    p.add_argument("--transient", type=float, default=20.0)
    p.add_argument("--repeats", type=int, default=2, help="interleaved repeats (cost: best of them)")
    p.add_argument("--kn", type=float, default=1e5)
    p.add_argument("--breakdown", action="store_true",
                   help="also print LAMMPS's per-section time of each set (one more run each)")
    args = p.parse_args(argv)
    rows = [measure_n(n, args) for n in args.N]
    if len(rows) > 1:
        print("\nsummary: cost ratio all/minimal per N: "
              + ", ".join(f"N={r['N']}: {r['ratio']:.2f}" for r in rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
