"""CPU time each method needs to reach beta within 2 % (or the statistical floor), as ratios to the
reference solver, for the fluidized scene and one dense scene (issue 5).

    .venv/bin/python benchmarks/accuracy_cost.py [--csv results/accuracy/full/accuracy.csv]
        [--scenes fluid dense_e07] [--periods 20]

Which settings are accurate comes from the accuracy pipeline's measurements (``snakemake
accuracy_cost``: ensembles of seeds against the best converged answer; default: the full-mode CSV
if it exists, else the quick-mode one); this script does not re-decide accuracy.  What it measures
here, side by side in one process on one machine, is the CPU cost of every candidate setting
(``time.process_time``, kernels and libraries loaded first): reference-solver settings over one run
of transient + min(100, P) periods of their own dynamics (no fixed part); LAMMPS from one run of
2 + ``--periods`` periods, split into the run loop's CPU per period (its cost per period does not
depend on the dynamics: the step count per period is fixed) and a fixed part (set-up, dump
parsing).

Time to reach 2 %: every setting that reaches the best answer has, by definition, no bias beyond
the tolerance, so what it still needs is statistics: P periods such that the statistical error of
beta is 2 % of beta, P = R W (se_best / (0.02 |beta_best|))^2 from the best run (R runs of W
periods, standard error se_best), plus one transient; at least 50 periods.  When beta_best = 0 and
the answer is deterministic (a rigid or resting column) P = 50 periods.  time = (CPU per period) x
(transient + P).  A method none of whose settings reaches the best answer gets no time ("never"):
more periods do not remove a bias.  time = fixed + (CPU per period) x (transient + P).  Ratios are against the reference solver (the scene's
reference method at its cheapest setting that reaches).  Goal: the reference solver >= 1000x
cheaper than the best LAMMPS setting at equal accuracy in 1D.

Prints tables; checks nothing (no timed assertions anywhere in this project).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from analysis.studies import accuracy as A  # noqa: E402

P_MIN = 50.0


def cost_model(cfg, scene_name, method, label, periods, ref_transient, ref_window):
    """(fixed CPU s, CPU s per simulated period) of one setting, from one run (seed 1).

    Reference solver: all of the run's CPU time over its (transient + window) periods, no fixed
    part.  LAMMPS: the run loop's own CPU time per period (measured by the driver around LAMMPS
    ``run`` commands) plus the rest of the run (set-up, dump parsing) as the fixed part.
    """
    base = cfg.scenes[scene_name]
    settings = {s.label: s for s in A.ladder(cfg, scene_name, method)} if method in cfg.spec["ladders"] else {}
    s = settings.get(label.split(" [best")[0])
    if s is None:
        return math.nan, math.nan, "setting not in this config"
    if method.startswith("lammps"):
        tr, w = 2.0, float(periods)
    else:
        tr, w = float(ref_transient), float(ref_window)
    sc = s.scene(base, 1).replace(transient=tr, measure=w)
    A.warm(sc)
    c0 = time.process_time()
    try:
        traj = A.simulate(sc)
    except Exception as exc:  # noqa: BLE001 - a failing setting is reported, not fatal
        return math.nan, math.nan, f"failed: {str(exc)[:60]}"
    cpu = time.process_time() - c0
    if method.startswith("lammps"):
        per = traj.extra["run_cpu_seconds_per_period"]
        return max(cpu - per * (tr + w), 0.0), per, ""
    return 0.0, cpu / (tr + w), ""


def periods_needed(best, rel_tol):
    b, se = best["beta"], best["beta_se"]
    R, W = best["seeds"], best["window"]
    if b is None or not math.isfinite(b) or not best.get("beta_resolved", True):
        return P_MIN, "beta_best = 0"
    if not se or not math.isfinite(se) or se == 0:
        return P_MIN, "deterministic"
    return max(P_MIN, R * W * (se / (rel_tol * abs(b))) ** 2), f"se_best {se:.2g} at {R:g} x {W:g} T"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.split("\n\n")[0])
    p.add_argument("--csv", default=None, help="accuracy.csv of `snakemake accuracy_cost` "
                   "(default results/accuracy/full/accuracy.csv, else .../quick/...)")
    p.add_argument("--scenes", nargs="+", default=["fluid", "dense_e07"])
    p.add_argument("--periods", type=float, default=20.0, help="periods per LAMMPS cost run")
    args = p.parse_args(argv)
    csv = args.csv
    if csv is None:
        for mode in ("full", "quick"):
            c = REPO / "results" / "accuracy" / mode / "accuracy.csv"
            if c.exists():
                csv = str(c)
                break
    if csv is None or not Path(csv).exists():
        print("no accuracy CSV: run `snakemake accuracy_cost` (or with --config 'accuracy={mode: quick}') first",
              file=sys.stderr)
        return 2
    mode = Path(csv).parent.name
    section = A.default_section()  # config.yaml's accuracy section, validated against the schema
    cfg = A.load_config(section, mode if mode in section["modes"] else None)
    df = pd.read_csv(csv)
    rel_tol = cfg.criteria["rel_tol"]
    print(f"accuracy from {csv} (mode {mode}); CPU per period measured now, side by side "
          f"(time.process_time, one process)")
    for name in args.scenes:
        d = df[df["scene"] == name]
        if not len(d):
            print(f"\n{name}: not in the CSV")
            continue
        best = d[d["is_best"].astype(bool)].iloc[0]
        ref_method = best["method"]
        P, why = periods_needed(best, rel_tol)
        tr = float(best["transient"])
        print(f"\n== {name}: reference {ref_method} ({best['setting']}), beta_best = {best['beta']:.4g} "
              f"+- {best['beta_se']:.2g}; periods for 2 %: {P:.0f} ({why}) + transient {tr:g}")
        print(f"{'method':13s} {'setting':16s} {'reaches':>7s} {'error':>7s} {'floor':>7s} "
              f"{'CPU s/T':>10s} {'fixed s':>8s} {'time to 2%':>11s} {'x reference':>12s}  note")
        rows = []
        for r in d[~d["is_best"].astype(bool) & (d["method"] != "window")].itertuples():
            if r.status not in ("ok", "partial"):
                continue
            if r.method.startswith("lammps") or r.reach == True:  # noqa: E712
                o, c, note = cost_model(cfg, name, r.method, r.setting, args.periods, tr, min(100.0, P))
                rows.append((r, o, c, note))
        ref_time = math.inf
        for r, o, c, note in rows:
            if r.method == ref_method and r.reach == True and math.isfinite(c):  # noqa: E712
                ref_time = min(ref_time, o + c * (tr + P))
        best_lammps = (math.inf, None)
        for r, o, c, note in rows:
            reach = r.reach == True  # noqa: E712
            t = o + c * (tr + P) if reach and math.isfinite(c) else math.inf
            if r.method.startswith("lammps") and t < best_lammps[0]:
                best_lammps = (t, f"{r.method} {r.setting}")
            ratio = t / ref_time if math.isfinite(t) and math.isfinite(ref_time) else math.nan
            err = r.primary_error
            print(f"{r.method:13s} {r.setting:16s} {'yes' if reach else 'no':>7s} "
                  f"{100 * err:6.2g}% {100 * r.primary_floor:6.2g}% {c:10.3g} {o:8.2g} "
                  f"{(f'{t:.3g} s' if math.isfinite(t) else 'never'):>11s} "
                  f"{(f'{ratio:.3g}' if math.isfinite(ratio) else '-'):>12s}  {note}")
        lam = [(c, r) for r, o, c, _ in rows if r.method.startswith("lammps") and math.isfinite(c)]
        ref_c = [c for r, o, c, _ in rows if r.method == ref_method and r.reach == True  # noqa: E712
                 and math.isfinite(c)]
        if best_lammps[1] is not None and math.isfinite(ref_time):
            print(f"-> the reference solver is {best_lammps[0] / ref_time:.3g}x cheaper than the best LAMMPS "
                  f"setting that reaches 2 % ({best_lammps[1]}); goal >= 1000x")
        else:
            print("-> no LAMMPS setting reaches the best answer here: equal accuracy is not attainable with "
                  "LAMMPS at any cost")
        if lam and ref_c:
            cmin = min(c for c, _ in lam)
            print(f"   steady cost per period alone (any accuracy): cheapest LAMMPS setting / cheapest "
                  f"reaching reference setting = {cmin / min(ref_c):.3g}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
