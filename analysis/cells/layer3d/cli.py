"""``python -m analysis.cells.layer3d``: run, resume or print the input of one 3D layer cell.

    python -m analysis.cells.layer3d run --workdir results/my_layer --omega 0.7287 --a 5.65 --measure 20
    python -m analysis.cells.layer3d run --workdir results/my_layer          # resumes a stopped run
    python -m analysis.cells.layer3d input --omega 1.1875 --a 2.127 > in.lmp   # then: lmp -in in.lmp
    python -m analysis.cells.layer3d contact                                   # e(v) beside Bizon's law

A cell starts from the benchmark's layer (Bizon et al. 1998: 100 d × 100 d, 6 beads per d²,
1 % polydispersity, e = 0.7 at √(g d) rising to 1 below it, μ = 0.5) and takes the options given.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from ...errors import SceneError, SimulationError

_KEYS = (("Lx", float, "box side L_x (d)"), ("Ly", float, "box side L_y (d)"),
         ("depth", float, "beads per unit plate area (d⁻²)"),
         ("polydispersity", float, "relative standard deviation of the diameters"),
         ("omega", float, "plate angular frequency (√(g/d))"), ("a", float, "plate amplitude (d)"),
         ("e", float, "constant restitution bead-bead (with --impact-law none)"),
         ("e_wall", float, "constant restitution bead-plate (with --impact-law none)"),
         ("mu", float, "Coulomb friction (0: none, no rotation)"),
         ("transient", int, "periods before the measured ones (both are stored)"),
         ("measure", int, "periods measured"), ("samples_per_period", int, "plate phases sampled"),
         ("seed", int, "seed of the packing"), ("kn", float, "normal stiffness"),
         ("dt_fraction", float, "dt = (two-body contact time) / this"), ("nprocs", int, "MPI ranks"))


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m analysis.cells.layer3d", description=__doc__.split("\n\n")[0],
                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, helptext in (("run", "run or resume a cell in --workdir (writes summary.json)"),
                           ("input", "print the cell's LAMMPS input (runnable with lmp -in)")):
        s = sub.add_parser(name, help=helptext)
        for key, kind, h in _KEYS:
            s.add_argument(f"--{key.replace('_', '-')}", dest=key, type=kind, help=h)
        s.add_argument("--impact-law", dest="impact_law", default="0.7", metavar="E_REF|none",
                       help="e at v = √(g d) of the speed-dependent restitution, or none")
        s.add_argument("--box-walls", dest="box_walls", action="store_true",
                       help="side walls instead of periodic sides")
        s.add_argument("--segment-periods", dest="segment_periods", type=int, default=10,
                       help="periods between restart files")
        s.add_argument("--allow-small-box", dest="allow_small_box", action="store_true",
                       help="run a box below 2 experimental wavelengths (recorded)")
        if name == "run":
            s.add_argument("--workdir", required=True, help="the cell's folder")
            s.add_argument("--quiet", action="store_true", help="no progress lines")
    sub.add_parser("contact", help="the contact law's e(v) beside the benchmark's")
    return p


def _entry(args) -> dict:
    out = {k: getattr(args, k) for k, _, _ in _KEYS if getattr(args, k) is not None}
    if args.impact_law.lower() == "none":
        out["impact_law"] = None
    else:
        try:
            out["impact_law"] = float(args.impact_law)
        except ValueError:
            raise SceneError("--impact-law", args.impact_law, "a number in (0, 1) or none") from None
    if args.box_walls:
        out["box_walls"] = True
    return out


def main(argv=None) -> int:
    from . import cell, contact

    args = build_parser().parse_args(argv)
    if args.command == "contact":
        print(f"{'v/√(gd)':>8} {'Bizon':>7} {'impact_law':>11} {'constant':>9}")
        for r in contact.comparison_table():
            print(f"{r['v']:8.2f} {r['e_bizon']:7.3f} {r['e_impact_law']:11.3f} {r['e_constant']:9.3f}")
        return 0
    try:
        scene = cell.scene_from_entry(_entry(args))
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            if args.command == "input":
                sys.stdout.write(cell.compose_input(scene, segment_periods=args.segment_periods,
                                                    check_box=not args.allow_small_box))
                return 0
            from .runner import run_cell

            rec = run_cell(scene, args.workdir, progress=not args.quiet,
                           segment_periods=args.segment_periods, check_box=not args.allow_small_box)
    except (SceneError, SimulationError) as exc:
        print(f"python -m analysis.cells.layer3d: {exc}", file=sys.stderr)
        return 2
    pat = rec.get("detector") or {}
    print(json.dumps({"summary": f"{args.workdir}/summary.json", "pattern": pat.get("pattern"),
                      "period": pat.get("period"), "lambda": pat.get("lambda"),
                      "lambda_err": pat.get("lambda_err"), "cpu_seconds": rec["cost"]["cpu_seconds"]}))
    return 0
