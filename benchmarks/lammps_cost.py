"""What accuracy costs in LAMMPS: cost per simulated period of the 1D column vs stiffness kn.

N = 10, omega = 0.9, a = 2, e = e' = 0.95 (the paper's fluidized point),
dt = t_c/dt_fraction.  For kn in 1e4, 1e5, 1e6 (and optionally more) it runs a
few periods and prints steps per period, dt, run-loop CPU seconds per simulated
period and per step, and the wall time of the whole run.  Cost grows like
sqrt(kn) (t_c ~ 1/sqrt(kn)) at a fixed cost per step.

    .venv/bin/python benchmarks/lammps_cost.py [--kn 1e4 1e5 1e6] [--periods 4] [--normal hooke]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.lammps_driver import simulate  # noqa: E402
from analysis.scene import Scene  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    p.add_argument("--kn", type=float, nargs="+", default=[1e4, 1e5, 1e6])
    p.add_argument("--periods", type=float, default=4.0, help="simulated periods per kn (1 transient)")
    p.add_argument("--normal", choices=["hooke", "hertz"], default="hooke")
    p.add_argument("--dt-fraction", type=float, default=50.0)
    p.add_argument("--repeats", type=int, default=3,
                   help="runs per kn, interleaved over the kn values; the cheapest is printed "
                        "(a shared machine only ever adds time)")
    args = p.parse_args(argv)
    print(f"1D column N=10 omega=0.9 a=2 e=e'=0.95, {args.normal}, dt = t_c/{args.dt_fraction:g}, "
          f"{args.periods:g} periods each, best of {args.repeats}")
    print(f"{'kn':>9s} {'t_c':>9s} {'dt':>10s} {'steps/T':>9s} {'CPU s/T':>9s} {'us/step':>8s} "
          f"{'wall s/T':>9s} {'max overlap':>12s}")
    base = None
    best: dict[float, tuple[float, dict]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            for kn in args.kn:
                sc = Scene.from_dict(dict(solver="lammps", N=10, omega=0.9, a=2.0, e=0.95, e_wall=0.95,
                                          transient=1.0, measure=args.periods - 1.0,
                                          lammps={"kn": kn, "normal": args.normal,
                                                  "dt_fraction": args.dt_fraction}))
                x = simulate(sc, workdir=Path(tmp) / f"{r}_{kn:g}").extra
                cpu = x["run_cpu_seconds_per_period"]
                if kn not in best or cpu < best[kn][0]:
                    best[kn] = (cpu, x)
    for kn in args.kn:
        cpu, x = best[kn]
        base = base or cpu
        print(f"{kn:9.3g} {x['t_c']:9.3g} {x['dt']:10.4g} {x['steps_per_period']:9d} {cpu:9.4f} "
              f"{cpu / x['steps_per_period'] * 1e6:8.3f} {x['seconds_per_period']:9.4f} "
              f"{max(x['overlap']['max_pair_overlap'], x['overlap']['max_wall_overlap']):12.3g}"
              f"   x{cpu / base:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
