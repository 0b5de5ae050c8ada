"""``python -m analysis.quasi2d``: the command line of the quasi-2D comparison and study."""

from __future__ import annotations

from pathlib import Path

from ..errors import SceneError, SimulationError
from analysis.studies.dispersion1.compare import compare


def _parser_class():
    import argparse
    import sys

    class OneLine(argparse.ArgumentParser):
        def __init__(self, *args, **kwargs):
            kwargs.setdefault("allow_abbrev", False)  # no abbreviated flags (--out is not --outdir)
            super().__init__(*args, **kwargs)

        def error(self, message):  # one line, exit code 2 (as python -m analysis)
            print(f"{self.prog}: error: {message}", file=sys.stderr)
            raise SystemExit(2)

    return OneLine


def main(argv=None) -> int:
    """The command line; a closed output pipe (``... | head``) ends quietly."""
    import os
    import sys

    try:
        return _main(argv)
    except BrokenPipeError:
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):  # pragma: no cover - stdout without a descriptor
            pass
        return 141


def build_parser():
    """The command line of ``python -m analysis.quasi2d`` (the documentation renders it too)."""
    p = _parser_class()(prog="python -m analysis.quasi2d", description=(
        "Quasi-2D ripples: measured lambda beside 2 pi d / beta of the 1D column (and of the layer)."))
    sub = p.add_subparsers(dest="command", required=True, parser_class=type(p))
    c = sub.add_parser("compare", help="run the comparison at several (omega, a) points")
    c.add_argument("--points", nargs="+", required=True, metavar="OMEGA:A",
                   help="points as omega:a, e.g. 0.9:2.0 1.0:3.0")
    c.add_argument("--out", required=True, help="output folder")
    c.add_argument("--N", type=int, default=10)
    c.add_argument("--width", type=float, default=160.0)
    c.add_argument("--transient", type=float, default=50)
    c.add_argument("--measure", type=float, default=100)
    c.add_argument("--samples-per-period", dest="spp", type=int, default=20)
    c.add_argument("--kn", type=float, help="normal stiffness (default: the quasi-2D default, "
                   "analysis.cells.quasi2d.cell.DEFAULT_CONTACT)")
    c.add_argument("--dt-fraction", dest="dt_fraction", type=float,
                   help="dt = (two-body contact time) / this (default: analysis.cells.quasi2d.cell.DEFAULT_CONTACT)")
    c.add_argument("--e", type=float, default=0.95)
    c.add_argument("--e-wall", dest="e_wall", type=float, default=0.95)
    c.add_argument("--seed", type=int, default=1,
                   help="seed of the packing's jitter (an integer; recorded in each result)")
    c.add_argument("--np", dest="nprocs", type=int, default=1, help="MPI ranks of the quasi-2D runs")
    c.add_argument("--no-1d", dest="one_d", action="store_false", help="skip the 1D partner runs")
    c.add_argument("--force", action="store_true", help="recompute existing results")
    c.add_argument("--progress", action="store_true")
    d = sub.add_parser("plan", help="list the dispersion study's point ids in the order of value")
    d.add_argument("--config", default="config.yaml", help="config with a quasi2d_dispersion section")
    d.add_argument("--long", action="store_true", help="also the parameters of each point")
    r = sub.add_parser("dispersion-report", help=(
        "dispersion.csv, table.md, verdicts.md and the figures from per-point summaries (no run)"))
    r.add_argument("--points", default="studies/quasi2d_dispersion/points",
                   help="folder of <point-id>/summary.json")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--readme", nargs="+", metavar="PAGE",
                   help="also rewrite the study's generated blocks in these pages (the README's headline, "
                        "the results on docs/quasi2d/first_study.md)")
    r.add_argument("--check", action="store_true",
                   help="with --readme: write nothing into the pages (and no figures), exit 1 when a "
                        "block differs")
    r.add_argument("--config", default="config.yaml",
                   help="config whose quasi2d_dispersion section lists the planned cells")
    m = sub.add_parser("resummarize", help=(
        "rewrite a cell's summary from its finished LAMMPS folder with this code (no run)"))
    m.add_argument("--point", required=True, help="point id (python -m analysis.quasi2d plan)")
    m.add_argument("--cell", required=True, help="the cell's folder (result.json, surface.npz)")
    m.add_argument("--out", required=True, help="folder of summary.json (an existing one keeps "
                   "its run commit and predictions)")
    m.add_argument("--config", default="config.yaml")
    return p


def _main(argv=None) -> int:
    import sys

    p = build_parser()
    args = p.parse_args(argv)
    if args.command == "resummarize":
        return _resummarize(args, p.prog)
    if args.command == "plan":
        return _plan(args, p.prog)
    if args.command == "dispersion-report":
        return _dispersion_report(args, p.prog)
    try:
        pts = [tuple(float(v) for v in s.split(":")) for s in args.points]
        if any(len(t) != 2 for t in pts):
            raise ValueError
    except ValueError:
        print(f"{p.prog}: error: --points takes omega:a pairs, got {args.points}", file=sys.stderr)
        return 2
    try:
        out_folder("--out", args.out)
        if not args.out.isascii():  # the LAMMPS folders of the cells go under it
            raise SceneError("--out", args.out, "a path of ASCII characters only (LAMMPS cannot read or "
                             "write files at a path with other characters)")
        rows = compare(pts, args.out, N=args.N, width=args.width, transient=args.transient,
                       measure=args.measure, samples_per_period=args.spp, kn=args.kn,
                       dt_fraction=args.dt_fraction, nprocs=args.nprocs, one_d=args.one_d,
                       force=args.force, progress=args.progress, e=args.e, e_wall=args.e_wall,
                       seed=args.seed)
    except SceneError as exc:
        print(f"{p.prog}: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"{p.prog}: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a full disk, a file that cannot be written
        print(f"{p.prog}: error: {_os_text(exc)}", file=sys.stderr)
        return 1
    for r in rows:
        def f(x):
            return "-" if x is None else (f"{x:.3g}" if isinstance(x, float) else str(x))
        print(f"omega {f(r['omega'])} a {f(r['a'])}: pattern {r['pattern']}, lambda measured "
              f"{f(r['lambda_measured'])} (peak {f(r['lambda_peak'])}, prominence {f(r['prominence'])}); "
              f"2 pi/beta: 1D ref {f(r['lambda_1d_reference'])}, 1D LAMMPS {f(r['lambda_1d_lammps'])}, "
              f"layers {f(r['lambda_q2d_layers'])}; paper line {f(r['lambda_paper_line'])}")
    print(f"wrote {Path(args.out) / 'comparison.csv'}")
    return 0




def _os_text(exc: OSError) -> str:
    where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
    return f"{where}{exc.strerror or exc}"


def out_folder(flag: str, name: str) -> Path:
    """An output folder argument: an existing writable folder, or one that can be created there (not
    a plain file, a FIFO or a device such as /dev/full); SceneError otherwise, before anything runs.
    Creates nothing (a refusal later must leave nothing behind)."""
    import os

    path = Path(name)
    if path.exists() and not path.is_dir():
        raise SceneError(flag, name, "a folder (this is a file, a FIFO or a device)")
    base = path
    while not base.exists() and base.parent != base:
        base = base.parent
    if not base.is_dir():
        raise SceneError(flag, name, f"a folder that can be created ({base} is not a folder)")
    if not os.access(base, os.W_OK | os.X_OK):
        raise SceneError(flag, name, f"a writable folder ({base} is not writable)")
    return path


def _section(config: str) -> dict:
    """The quasi2d_dispersion section of a config, read strictly (analysis.yamlio); SceneError
    (a YamlError) or StudyError for a file that is not a mapping."""
    from ..yamlio import read_yaml_mapping
    from analysis.studies.dispersion1.plan import StudyError

    data = read_yaml_mapping(config, "a mapping of config keys")
    section = data.get("quasi2d_dispersion")
    if section is None or isinstance(section, dict):  # config/quasi2d_dispersion.yaml under it
        from ..study_config import section as study_section

        section = study_section("quasi2d_dispersion", data)
    if section is not None and not isinstance(section, dict):
        raise StudyError(f"{config}: quasi2d_dispersion must be a mapping, got {type(section).__name__}")
    return section or {}


def _dispersion_report(args, prog: str) -> int:
    """Every argument checked (the config, --readme and its marker, --points, --out) before a file is
    written; then the tables and figures, then the README block."""
    import sys

    from analysis.studies.dispersion1.plan import StudyError, plan
    from analysis.studies.dispersion1.report import BLOCK_MARKERS, update_pages, write_all

    try:
        planned = None
        if args.readme or Path(args.config).exists():
            planned = plan(_section(args.config))
        texts = [_page_text(page) for page in args.readme or []]
        for name, (begin, end) in BLOCK_MARKERS.items() if args.readme else ():
            if not any(begin in t and end in t for t in texts):
                raise SceneError("--readme", " ".join(args.readme), f"pages of which one has the {name} markers")
        if not Path(args.points).is_dir():
            raise SceneError("--points", args.points, "a folder of <point-id>/summary.json")
        out_folder("--out", args.out)
    except (SceneError, StudyError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    dirs = sorted(q.parent for q in Path(args.points).glob("*/summary.json"))
    if args.check and not dirs:  # nothing to check the blocks against: never "agree"
        print(f"{prog}: error: --check: no cell (<point-id>/summary.json) under {args.points}", file=sys.stderr)
        return 1
    try:
        out = write_all(dirs, Path(args.out), planned=planned, figures=not args.check)
        changed = update_pages(args.readme, out, [pt.id for pt in planned], check=args.check) if args.readme else []
    except OSError as exc:
        print(f"{prog}: error: {_os_text(exc)}", file=sys.stderr)
        return 1
    except ValueError as exc:  # a garbled summary.json
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    print(f"{len(dirs)} points; wrote {Path(args.out) / 'dispersion.csv'}, table.md, "
          f"verdicts.md" + ("" if args.check else " and the figures"))
    if args.readme:
        if args.check and changed:
            print(f"{', '.join(map(str, changed))}: the study's generated blocks differ from the committed "
                  "cells; refresh them with the same command without --check")
            return 1
        print(f"{', '.join(args.readme)}: the study's generated blocks "
              + ("agree" if args.check else ("updated" if changed else "unchanged")))
    return 0


def _page_text(page: str) -> str:
    """A page given to --readme, read (bounded) as UTF-8; SceneError naming it otherwise."""
    from ..io import UnsafeFile, read_bytes_bounded

    try:
        return read_bytes_bounded(page, 16 * 2**20).decode("utf-8")
    except UnsafeFile as exc:
        raise SceneError("--readme", page, f"a Markdown file ({exc})") from None
    except OSError as exc:
        raise SceneError("--readme", page, f"a readable Markdown file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise SceneError("--readme", page, "a Markdown file in UTF-8") from None


def _plan(args, prog: str) -> int:
    import sys

    from analysis.studies.dispersion1.plan import StudyError, plan

    try:
        points = plan(_section(args.config))
    except (OSError, StudyError, SceneError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    for pt in points:
        print(pt.id if not args.long else
              f"{pt.id}  row {pt.row}  lambda_exp {pt.lambda_exp:.1f} d  beads {round(pt.N * pt.width)}"
              f"{'  NARROW' if pt.narrow else ''}")
    return 0


def _resummarize(args, prog: str) -> int:
    import json
    import sys

    from ..io import read_bytes_bounded
    from analysis.studies.dispersion1.plan import StudyError, points_by_id, resummarize

    try:
        point = points_by_id(_section(args.config))[args.point]
    except KeyError:
        print(f"{prog}: point: {args.point!r} is not a point of {args.config}", file=sys.stderr)
        return 2
    except (OSError, StudyError, SceneError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    cell = Path(args.cell)
    missing = [n for n in ("result.json", "surface.npz") if not (cell / n).is_file()]
    old_path = Path(args.out) / "summary.json"
    try:
        if missing:
            raise SceneError("--cell", args.cell, f"a finished cell's folder (no {', '.join(missing)} in it)")
        old = None
        if old_path.exists():
            try:
                old = json.loads(read_bytes_bounded(old_path, 64 * 2**20).decode("utf-8"))
            except (OSError, ValueError) as exc:
                raise SceneError("--out", args.out, f"a folder whose summary.json is a JSON summary "
                                 f"({type(exc).__name__}: {' '.join(str(exc).split())[:120]})") from None
            if not isinstance(old, dict):
                raise SceneError("--out", args.out, "a folder whose summary.json is a JSON object")
        out_folder("--out", args.out)
    except SceneError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    try:
        s = resummarize(point, args.cell, args.out, old)
    except OSError as exc:
        print(f"{prog}: error: {_os_text(exc)}", file=sys.stderr)
        return 1
    except (ValueError, KeyError) as exc:  # a garbled result.json or surface.npz in the cell
        print(f"{prog}: error: {args.cell}: cannot be summarized ({type(exc).__name__}: "
              f"{' '.join(str(exc).split())[:200]})", file=sys.stderr)
        return 1
    print(f"{point.id}: {s['status']}, pattern {s.get('pattern')} "
          f"({s.get('pattern_robust')} by the 3rd-highest bead), lambda {s.get('lambda_measured')}")
    return 0
