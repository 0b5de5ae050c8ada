r"""What accuracy costs in the quasi-2D cell (issue 23): the accuracy–cost ladder.

A **rung** is one full-length cell of the first dispersion study (same point, transient, measure,
samples and analysis) with one knob changed from the study's settings: a physics knob
(``dt_fraction``, ``kn``, ``normal``) or a combination chosen as a new default.  Its summary is the
study's summary (:func:`analysis.studies.dispersion1.plan.summarize_point`) plus ``rung`` (what changed),
``settings`` (every physics and performance knob the cell ran with), the CPU seconds of the LAMMPS
processes and the machine's load (``/proc/loadavg``) before and after.

**Accurate** (:func:`accuracy`): the rung's λ and S(q) peak power agree with its reference cell
(the committed first-study cell at the same point) by the study's rule, |x − x_ref| ≤
2 sqrt(σ² + σ_ref²) (:func:`analysis.studies.dispersion1.rules.verdict`), and its pattern class is the
reference's by both pattern rules (rule 1 ``pattern``, rule 2 ``pattern_band``); where neither
cell shows a ripple, λ counts as agreeing.  A setting is accurate when it is so at both ripple
points.

A cell that blows up (the overlap guard, lost atoms) or that the time-step check refuses is a
**failed rung** with its reason (status failed); the ladder goes on.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import replace
from pathlib import Path

from analysis.errors import SceneError, SimulationError
from analysis.codehash import stamped
from analysis.io import write_json_atomic
from analysis.studies.quasi2d_cost.profile import loadavg
from analysis.studies.dispersion1.plan import Point, points_by_id

#: the two ripple points of the ladder and their committed references (first study)
RIPPLE_POINTS = ("N10_w0.8_G3_W240_s1", "N10_w1_G3_W190_s1")
REFERENCES = "studies/quasi2d_dispersion/points"
RUNGS = "studies/quasi2d_cost/rungs"
#: the first study's cells the chosen default is rerun at (second seed, and a point without ripple)
CHECK_POINTS = ("N10_w0.8_G3_W240_s2", "N10_w1_G3_W190_s2", "N10_w1_G4_W190_s1")
#: extra committed references at omega = 1 (kn x 10, dt / 2): more expensive settings that agree
EXTRA_REFERENCES = ("N10_w1_G3_W190_s1_kn100000", "N10_w1_G3_W190_s1_dt_fraction100")

#: the first study's settings ("today" in issue 23): physics, performance knobs, one cell at a time
TODAY_PHYSICS = {"kn": 1.0e4, "dt_fraction": 50.0}
TODAY_PERFORMANCE = {"skin": 0.3, "neigh_every": 1, "sort_every": 1000, "sort_bin": 0.0,
                     "guard_per_tc": 5.0, "thermo_per_period": 4, "threads": 1}
TODAY_CELLS_AT_ONCE = 1
#: the new default runs this many independent one-rank cells side by side on the 2-core machine
CELLS_AT_ONCE = 2

#: physics knobs of a rung: name -> Point field (normal is a scene setting, not a Point field)
PHYSICS_KNOBS = ("dt_fraction", "kn", "normal")


def study_points(config: str | Path = "config.yaml") -> dict[str, Point]:
    from analysis.study_config import read_section  # strict: duplicate keys, YAML 1.1 numbers, alias bombs refused

    return points_by_id(read_section(config, "quasi2d_dispersion"))


def rung_id(base: str, physics: dict, performance: dict | None = None) -> str:
    """``<base point id>_<knob><value>...`` (physics knobs, then performance knobs, sorted)."""
    from analysis.scene import canon

    parts = [f"{k}{canon(v) if not isinstance(v, str) else v}" for k, v in sorted(physics.items())]
    parts += [f"{k}{canon(v)}" for k, v in sorted((performance or {}).items())]
    return "_".join([base] + parts)


def rung_point(base: Point, physics: dict) -> Point:
    """``base`` with the physics knobs ``dt_fraction`` and ``kn`` changed (``normal`` goes to the
    scene, :func:`rung_scene`)."""
    fields = {k: float(v) for k, v in physics.items() if k in ("dt_fraction", "kn")}
    unknown = sorted(set(physics) - set(PHYSICS_KNOBS))
    if unknown:
        raise SceneError("rung", unknown[0], f"one of {', '.join(PHYSICS_KNOBS)}")
    changed = tuple(k for k in ("kn", "dt_fraction") if k in fields)
    return replace(base, changed=changed, **fields)


def rung_scene(point: Point, physics: dict):
    """The scene of a rung: the point's scene with ``lammps.normal`` when the rung sets it."""
    from analysis.scene import Scene

    sc = point.scene()
    if "normal" not in physics:
        return sc
    data = sc.to_dict()
    data["lammps"] = {**data["lammps"], "normal": physics["normal"]}
    return Scene.from_dict(data)


def run_rung(base: Point, physics: dict, outdir: str | Path, cell_dir: str | Path,
             performance: dict | None = None, progress: bool = False) -> dict:
    """Run one rung (full-length cell) and write ``outdir/summary.json`` and ``strobe.npz``.

    Never raises for a refused setting or a blown-up cell: that is a failed rung."""
    from analysis.io import write_bytes_atomic
    from analysis.cells.quasi2d.cell import performance_settings
    from analysis.studies.dispersion1.plan import summarize_point
    from analysis.cells.quasi2d.runner import load_surface, run

    from analysis.cells.quasi2d.runner import children_cpu

    outdir, cell_dir = Path(outdir), Path(cell_dir)
    p = rung_point(base, physics)
    load0, t0, cpu0 = loadavg(), time.perf_counter(), children_cpu()
    res, blob = None, None
    try:
        perf = performance_settings(performance)
        sc = rung_scene(p, physics)
        res = run(sc, workdir=cell_dir, progress=progress, performance=perf)
        summary, blob = summarize_point(p, res, load_surface(cell_dir), None)
    except (SimulationError, SceneError) as exc:
        summary, _ = summarize_point(p, None, None, None, error=f"{type(exc).__name__}: {exc}",
                                     wall=time.perf_counter() - t0)
    summary["id"] = rung_id(base.id, physics, performance)
    summary["rung"] = {"base": base.id, "physics": dict(physics),
                       "performance": dict(performance or {})}
    summary["settings"] = settings_of(p, physics, performance)
    summary["command"] = rung_command(base.id, physics, performance)
    cost = summary.setdefault("cost", {})
    # a failed cell's CPU too (this process's finished children: LAMMPS, up to the failure)
    cost["cpu_seconds"] = (res or {}).get("cpu_seconds", children_cpu() - cpu0)
    cost["load_before"], cost["load_after"] = load0, loadavg()
    if blob is not None:
        write_bytes_atomic(outdir / "strobe.npz", blob)
    summary = stamped(summary, "quasi2d-cost")
    write_json_atomic(outdir / "summary.json", summary)
    if summary["status"] == "ok":
        dump = cell_dir / "quasi2d.dcd"
        if dump.exists():
            os.unlink(dump)
    return summary


def settings_of(p: Point, physics: dict | None = None, performance: dict | None = None) -> dict:
    """Every knob a cell runs with: physics (normal, kn, dt_fraction) and performance."""
    from analysis.cells.quasi2d.cell import PERFORMANCE

    perf = {**PERFORMANCE, **(performance or {})}
    return {"normal": (physics or {}).get("normal", "hooke"), "kn": p.kn,
            "dt_fraction": p.dt_fraction, "nprocs": p.nprocs, **perf}


def rung_command(base: str, physics: dict, performance: dict | None = None) -> str:
    knobs = " ".join(f"--{k.replace('_', '-')} {v}" for k, v in sorted(physics.items()))
    perf = " ".join(f"--perf {k}={v}" for k, v in sorted((performance or {}).items()))
    return " ".join(x for x in (f"python -m analysis.quasi2d.cost rung --point {base}", knobs,
                                perf) if x)


# --------------------------------------------------------------------------- accuracy


def load_cell(d: str | Path) -> dict | None:
    """A summary with the per-cell strobe columns (peak power, rule-2 pattern) of the study."""
    from analysis.studies.dispersion1.rules import cell_row, load_summaries
    from analysis.studies.dispersion1.robustness import strobe_metrics

    rows = load_summaries([d])
    if not rows:
        return None
    row = cell_row(rows[0])
    row.update(strobe_metrics(rows[0]), summary=rows[0])
    return row


def accuracy(rung: dict, ref: dict) -> dict:
    """The rung against its reference (module docstring): verdicts and ``accurate``."""
    from analysis.studies.dispersion1.robustness import compare_to_base

    if rung.get("status") != "ok":
        return {"accurate": False, "why": f"failed: {rung.get('reason')}"}
    c = compare_to_base(rung, ref, cell_size=False)
    if rung.get("lambda_measured") is None and ref.get("lambda_measured") is None:
        c["lambda_verdict"] = "agrees"  # no ripple in either: the same answer
    same_pattern = (rung.get("pattern") == ref.get("pattern")
                    and rung.get("pattern_band") == ref.get("pattern_band"))
    ok = c["lambda_verdict"] == "agrees" and c["peak_verdict"] == "agrees" and same_pattern
    why = [] if ok else [w for w, bad in (
        (f"λ {c['lambda_verdict']}", c["lambda_verdict"] != "agrees"),
        (f"peak power {c['peak_verdict']}", c["peak_verdict"] != "agrees"),
        (f"pattern {c['patterns']} vs {c['patterns_base']}", not same_pattern)) if bad]
    return {**c, "same_pattern": same_pattern, "accurate": ok, "why": "; ".join(why)}


def main(argv=None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.quasi2d.cost", description=(
        "The quasi-2D accuracy–cost ladder (issue 23): run one rung, or tabulate the rungs."))
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("rung", help="run one full-length rung cell")
    r.add_argument("--point", required=True, help="base point id of the first study")
    r.add_argument("--dt-fraction", dest="dt_fraction", type=float)
    r.add_argument("--kn", type=float)
    r.add_argument("--normal", choices=("hooke", "hertz"))
    r.add_argument("--perf", action="append", default=[], metavar="KNOB=VALUE",
                   help="a performance knob (analysis.cells.quasi2d.cell.PERFORMANCE)")
    r.add_argument("--out", default=RUNGS, help="folder of the rungs' summaries")
    r.add_argument("--cells", default="results/quasi2d_cost/cells", help="LAMMPS work folders")
    r.add_argument("--config", default="config.yaml")
    r.add_argument("--progress", action="store_true")
    r.add_argument("--force", action="store_true", help="rerun a rung that has a summary")
    f = sub.add_parser("profile", help="timer profiles of a point's cell, its floor, 3 widths")
    f.add_argument("--point", default="N10_w1_G3_W190_s1")
    f.add_argument("--periods", type=float, default=4.0)
    f.add_argument("--out", default="studies/quasi2d_cost/profile.json")
    f.add_argument("--config", default="config.yaml")
    t = sub.add_parser("perf", help="~10-period timing runs of the performance-only knobs")
    t.add_argument("--point", default="N10_w1_G3_W190_s1")
    t.add_argument("--periods", type=float, default=10.0)
    t.add_argument("--dt-fraction", dest="dt_fraction", type=float)
    t.add_argument("--kn", type=float)
    t.add_argument("--base", action="append", default=[], metavar="KNOB=VALUE",
                   help="performance knobs of the baseline")
    t.add_argument("--out", default="studies/quasi2d_cost/perf.json")
    t.add_argument("--config", default="config.yaml")
    args = ap.parse_args(argv)
    if args.command == "perf":
        from analysis.studies.quasi2d_cost.profile import perf_suite

        physics = {k: getattr(args, k) for k in ("dt_fraction", "kn") if getattr(args, k)}
        p = rung_point(study_points(args.config)[args.point], physics)
        base = {kv.partition("=")[0]: float(kv.partition("=")[2]) for kv in args.base}
        perf_suite(p.scene(), periods=args.periods, base=base, out=args.out)
        return 0
    if args.command == "profile":
        from analysis.studies.quasi2d_cost.profile import profile_suite

        base = study_points(args.config)[args.point]
        w = base.width
        profile_suite(base.scene(), widths=(w / 2, w, 2 * w), periods=args.periods, out=args.out,
                      workdir="results/quasi2d_cost/profile", performance=TODAY_PERFORMANCE)
        return 0
    physics = {k: getattr(args, k) for k in PHYSICS_KNOBS if getattr(args, k) is not None}
    try:
        perf = {}
        for kv in args.perf:
            k, _, v = kv.partition("=")
            perf[k] = float(v)
        base = study_points(args.config)[args.point]
        from analysis.cells.quasi2d.cell import performance_settings

        performance_settings(perf)  # a bad knob is bad input, not a failed rung
    except SceneError as exc:
        print(f"{ap.prog}: {exc}", file=sys.stderr)
        return 2
    except KeyError:
        print(f"{ap.prog}: point: {args.point!r} is not a point of {args.config}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"{ap.prog}: --perf: {exc}", file=sys.stderr)
        return 2
    rid = rung_id(base.id, physics, perf)
    if (Path(args.out) / rid / "summary.json").exists() and not args.force:
        print(f"{rid}: has a summary in {args.out} (--force reruns it)")
        return 0
    s = run_rung(base, physics, Path(args.out) / rid, Path(args.cells) / rid, performance=perf,
                 progress=args.progress)
    print(f"{rid}: {s['status']} {s.get('reason') or ''} pattern {s.get('pattern')} λ "
          f"{s.get('lambda_measured')} ± {s.get('lambda_measured_err')} cpu "
          f"{s['cost'].get('cpu_seconds')} s wall {s['cost'].get('wall_seconds')} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
