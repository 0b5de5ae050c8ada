"""Command line: ``python -m analysis reference|lammps|where ...``.

The flags of ``reference`` and ``lammps`` are contracts other tools call; keep
them.  Bad arguments exit with code 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from .errors import AnalysisError, SceneError, SimulationError
from .scene import Scene, effect_doc


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _scene_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("scene")
    g.add_argument("--scene", metavar="YAML", help="load the scene from a YAML file; flags override it")
    g.add_argument("--N", type=int, help="number of beads (>= 6)")
    g.add_argument("--omega", type=float, help="plate angular frequency (units sqrt(g/d))")
    g.add_argument("--a", type=float, help="plate amplitude (units d)")
    g.add_argument("--e", type=float, help="bead-bead restitution")
    g.add_argument("--e-wall", dest="e_wall", type=float, help="bead-plate restitution e'")
    g.add_argument("--plate-law", dest="plate_law", choices=["sin", "one_minus_cos"],
                   help="plate motion: a*sin(wt) (default) or a*(1-cos(wt))")
    g.add_argument("--transient", type=float, help="periods discarded before measuring")
    g.add_argument("--measure", type=float, help="periods measured")
    g.add_argument("--samples-per-period", dest="samples_per_period", type=int)
    g.add_argument("--seed", type=int)
    g.add_argument("--initial", choices=["touching", "random"])
    g.add_argument("--geometry", choices=["column1d", "quasi2d"])
    g.add_argument("--width", type=float, help="quasi2d cell width (units d)")
    g.add_argument("--effects", help="comma-separated effect names (default: the geometry's minimal set):\n"
                   + effect_doc())
    g.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    g.add_argument("--progress", action="store_true", help="print progress to stderr")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m analysis", description=__doc__,
                formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("reference", help="run the event-driven hard-sphere reference solver",
                       formatter_class=argparse.RawTextHelpFormatter)
    _scene_flags(r)
    r.add_argument("--method", choices=["exact", "stepped"])
    r.add_argument("--regularization", choices=["tc", "cluster", "none"])
    r.add_argument("--tc", type=float, help="TC-model time")
    r.add_argument("--v-stick", dest="v_stick", type=float, help="cluster-regularization threshold speed")
    r.add_argument("--dt", type=float, help="time step of the stepped method")

    lp = sub.add_parser("lammps", help="run the soft-sphere LAMMPS solver",
                        formatter_class=argparse.RawTextHelpFormatter)
    _scene_flags(lp)
    lp.add_argument("--kn", type=float, help="normal stiffness")
    lp.add_argument("--dt-fraction", dest="dt_fraction", type=float, help="dt = t_c / dt_fraction")
    lp.add_argument("--normal", choices=["hooke", "hertz"])
    lp.add_argument("--max-overlap", dest="max_overlap", type=float)
    lp.add_argument("--np", dest="nprocs", type=int, help="MPI ranks")
    lp.add_argument("--workdir", help="folder for the LAMMPS log and dump (default: a temporary one)")
    lp.add_argument("--print-input", action="store_true",
                    help="print the composed LAMMPS input for this scene and exit")

    sub.add_parser("where", help="print where the default campaign's report and figures are")
    return p


SCENE_KEYS = ("N", "omega", "a", "e", "e_wall", "plate_law", "transient", "measure",
              "samples_per_period", "seed", "initial", "geometry", "width")
SOLVER_KEYS = {"reference": ("method", "regularization", "tc", "v_stick", "dt"),
               "lammps": ("kn", "dt_fraction", "normal", "max_overlap", "nprocs")}


def scene_from_args(args) -> Scene:
    data = {}
    if args.scene:
        import yaml

        path = Path(args.scene)
        if not path.exists():
            raise SceneError("--scene", args.scene, "an existing YAML file")
        data = yaml.safe_load(path.read_text()) or {}
        if not isinstance(data, dict):
            raise SceneError("--scene", args.scene, "a YAML mapping")
    for k in SCENE_KEYS:
        v = getattr(args, k, None)
        if v is not None:
            data[k] = v
    if args.effects is not None:
        data["effects"] = [s.strip() for s in args.effects.split(",") if s.strip()]
    data["solver"] = args.command
    settings = dict(data.get(args.command) or {})
    for k in SOLVER_KEYS[args.command]:
        v = getattr(args, k, None)
        if v is not None:
            settings[k] = v
    data[args.command] = settings
    return Scene.from_dict(data)


def _fmt(x, nd=4):
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{nd}g}" if math.isfinite(x) else str(x)
    return str(x)


def table(res: dict) -> str:
    sc = res["scene"]
    lines = [
        f"scene   N={sc['N']} omega={sc['omega']} a={sc['a']} e={sc['e']} e'={sc['e_wall']} "
        f"solver={res['solver']}/{res['method']} seed={sc['seed']}",
        f"beta    {_fmt(res['beta'])} +- {_fmt(res.get('beta_total_err'))} "
        f"(fit {_fmt(res['beta_err'])}, stat {_fmt(res.get('beta_stat_err'))})",
        f"lambda  {_fmt(res['lambda'])} +- {_fmt(res.get('lambda_err'))} d",
        f"regime  {res['regime']}",
        f"cost    {res['events']} events, {_fmt(res['wall_seconds'])} s, "
        f"{_fmt(res.get('events_per_second'))} events/s",
    ]
    if res.get("fit_error"):
        lines.append(f"fit     {res['fit_error']}")
    if res.get("surface") is not None:  # quasi-2D cell: the free surface and its ripple
        lines.append(f"surface pattern {res['pattern']}, structure-factor peak at {_fmt(res['lambda_peak'])} d"
                     + (f", ripple lambda {_fmt(res['lambda_measured'])} +- {_fmt(res['lambda_measured_err'])} d"
                        if res.get("lambda_measured") is not None else ", no ripple above the noise"))
        lines.append(f"layers  {res['layers_used']} layers by height rank within slices; beta above is theirs")
    lines.append(" bead       zbar      sigma  sigma_err")
    for i, (z, s, se) in enumerate(zip(res["zbar"], res["sigma"], res["sigma_err"]), 1):
        lines.append(f"{i:5d} {z:10.4f} {s:10.5f} {se:10.2g}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "where":
        for p in ("results/report.html", "results/default/figures"):
            print(f"{p}{'' if Path(p).exists() else '  (not made yet: run `make run`)'}")
        return 0
    try:
        scene = scene_from_args(args)
        from .run import lammps_backend, run_scene

        if args.command == "lammps" and args.print_input:
            print(lammps_backend(scene).compose_input(scene))
            return 0

        res = run_scene(scene, workdir=getattr(args, "workdir", None), progress=args.progress)
    except SceneError as exc:
        print(f"python -m analysis {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"python -m analysis {args.command}: simulation failed: {exc}", file=sys.stderr)
        return 1
    except AnalysisError as exc:
        print(f"python -m analysis {args.command}: error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        json.dump(res, sys.stdout, allow_nan=True)
        sys.stdout.write("\n")
    else:
        print(table(res))
    return 0
