"""LAMMPS (soft spheres) against the event-driven reference (hard spheres), and how it depends on kn.

For one point of the paper (N = 10, omega = 0.9, a = 2; e = e' = 0.95 fluidized
by default, --e 0.7 for the dense regime) it runs an ensemble of independent
runs of each solver (random initial gaps, seeds 1..R), and compares the
ensemble means of sigma_i and beta with their standard errors over the ensemble
(runs are independent, so the ensemble error is honest even when the block
errors of a single chaotic run are not).  For every kn it prints beta +- SE,
the per-bead z-scores of sigma_LAMMPS - sigma_reference, chi^2 per bead and the
rms relative sigma difference.  A JSON summary goes to --out.

    .venv/bin/python benchmarks/lammps_vs_reference.py [--e 0.95] [--kn 1e4 1e5 1e6]
        [--seeds 8] [--measure 400] [--transient 100] [--out results/lammps_vs_reference.json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from analysis.run import run_scene  # noqa: E402
from analysis.scene import Scene  # noqa: E402


def ensemble(base: dict, seeds, **extra) -> dict:
    """Ensemble mean and standard error of sigma_i, zbar_i and beta over independent runs."""
    sig, zb, beta, cost = [], [], [], 0.0
    for s in seeds:
        sc = Scene.from_dict({**base, **extra, "seed": int(s), "initial": "random"})
        r = run_scene(sc)
        sig.append(r["sigma"])
        zb.append(r["zbar"])
        beta.append(r["beta"] if r["beta"] is not None else math.nan)
        cost += r["wall_seconds"]
    sig, zb, beta = np.array(sig), np.array(zb), np.array(beta)
    n = len(seeds)
    return {"n": n, "sigma": sig.mean(0).tolist(), "sigma_se": (sig.std(0, ddof=1) / math.sqrt(n)).tolist(),
            "zbar": zb.mean(0).tolist(), "zbar_se": (zb.std(0, ddof=1) / math.sqrt(n)).tolist(),
            "beta": float(np.nanmean(beta)), "beta_se": float(np.nanstd(beta, ddof=1) / math.sqrt(n)),
            "betas": beta.tolist(), "wall_seconds": cost}


def compare(a: dict, b: dict) -> dict:
    sa, sb = np.array(a["sigma"]), np.array(b["sigma"])
    se = np.hypot(a["sigma_se"], b["sigma_se"])
    z = (sa - sb) / se
    return {"sigma_z": z.tolist(), "chi2_per_bead": float(np.mean(z**2)), "max_abs_z": float(np.max(np.abs(z))),
            "rms_rel_sigma_diff": float(np.sqrt(np.mean(((sa - sb) / sb) ** 2))),
            "beta_diff": a["beta"] - b["beta"], "beta_z": (a["beta"] - b["beta"]) / math.hypot(a["beta_se"], b["beta_se"])}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    p.add_argument("--e", type=float, default=0.95, help="e = e'")
    p.add_argument("--kn", type=float, nargs="*", default=[1e4, 1e5, 1e6])
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--measure", type=float, default=400.0)
    p.add_argument("--transient", type=float, default=100.0)
    p.add_argument("--out", default=None)
    p.add_argument("--ref-tc", type=float, nargs="+", default=[None],
                   help="reference TC-model times to compare (default: the scene default)")
    p.add_argument("--ref-regularization", choices=["tc", "cluster", "none"], default=None)
    args = p.parse_args(argv)
    base = dict(N=10, omega=0.9, a=2.0, e=args.e, e_wall=args.e, transient=args.transient,
                measure=args.measure, samples_per_period=50)
    seeds = range(1, args.seeds + 1)
    t0 = time.time()
    print(f"N=10 omega=0.9 a=2 e=e'={args.e}: ensembles of {args.seeds} runs x {args.measure:g} periods "
          f"(+{args.transient:g} transient), random initial gaps")
    out = {"point": base, "seeds": args.seeds, "reference": {}, "lammps": {}}
    for tc in args.ref_tc:
        settings = {}
        if tc is not None:
            settings["tc"] = tc
        if args.ref_regularization:
            settings["regularization"] = args.ref_regularization
        r = ensemble(base, seeds, solver="reference", reference=settings)
        key = ",".join(f"{k}={v}" for k, v in settings.items()) or "default"
        out["reference"][key] = r
        print(f"reference (hard spheres, {key}): beta = {r['beta']:.4f} +- {r['beta_se']:.4f}   "
              f"sigma = {np.round(r['sigma'], 3).tolist()}   ({r['wall_seconds']:.0f} s)", flush=True)
    ref = next(iter(out["reference"].values()))  # LAMMPS is compared with the first
    for kn in args.kn:
        lam = ensemble(base, seeds, solver="lammps", lammps={"kn": kn})
        c = compare(lam, ref)
        out["lammps"][f"{kn:g}"] = {**lam, **c}
        print(f"lammps kn={kn:8.0e}: beta = {lam['beta']:.4f} +- {lam['beta_se']:.4f} "
              f"(diff {c['beta_diff']:+.4f}, z {c['beta_z']:+.1f})  sigma chi2/bead {c['chi2_per_bead']:.2f} "
              f"max|z| {c['max_abs_z']:.1f} rms rel diff {c['rms_rel_sigma_diff']:.3f}  "
              f"({lam['wall_seconds']:.0f} s)", flush=True)
        print(f"      sigma = {np.round(lam['sigma'], 3).tolist()}")
        print(f"      z     = {np.round(c['sigma_z'], 1).tolist()}")
    print(f"total {time.time() - t0:.0f} s")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
