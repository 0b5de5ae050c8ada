"""Command line: ``python -m analysis reference|lammps|where ...``.

The flags of ``reference`` and ``lammps`` are contracts other tools call; keep
them.  A user error never ends in a traceback: bad arguments, a flag given twice,
an unreadable or invalid ``--scene`` file, a scene no solver can run
(:func:`analysis.checks.check_runnable`, memory included) and a ``--workdir``
that is not a writable folder exit with code 2 and one line on stderr; a failed
simulation, a missing or broken LAMMPS, or a file that cannot be written exit
with code 1 and one line; Ctrl-C exits with 130; a closed output pipe
(``... | head``) ends quietly.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from .checks import DEFAULT_MEMORY_LIMIT_GB, check_runnable
from .errors import AnalysisError, SceneError, SimulationError
from .scene import Scene, effect_doc, read_yaml_mapping


def _once(action_class):
    """An argparse action that refuses to be given twice (``--N 10 --N 12``)."""

    class Once(action_class):
        def __call__(self, parser, namespace, values, option_string=None):
            shown = option_string if values in (None, []) else f"{option_string} {values}"
            given = namespace.__dict__.setdefault("_given", {})
            if self.dest in given:
                parser.error(f"argument {option_string}: given twice ({given[self.dest]} and "
                             f"{shown}); give each flag once")
            given[self.dest] = shown
            super().__call__(parser, namespace, values, option_string)

    return Once


class OneLineParser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)  # `--dt 60` is --dt, never --dt-fraction
        super().__init__(*args, **kwargs)
        self.register("action", None, _once(argparse._StoreAction))
        self.register("action", "store", _once(argparse._StoreAction))
        self.register("action", "store_true", _once(argparse._StoreTrueAction))

    def error(self, message):  # one line, exit code 2
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: a number > 0")
    return value


def scene_flags(p: argparse.ArgumentParser) -> None:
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
    g.add_argument("--progress", action="store_true",
                   help="print progress to stderr (at least every few seconds)")
    g.add_argument("--memory-limit-gb", dest="memory_limit_gb", type=_positive,
                   default=DEFAULT_MEMORY_LIMIT_GB,
                   help="refuse a scene whose estimated memory exceeds this many GB "
                        f"(default {DEFAULT_MEMORY_LIMIT_GB:g})")


#: What ``--help`` tells a user (the module docstring above is for developers).
USER_HELP = """Run one scene of a vibrated granular column and print its result: the mean height and the
spread σᵢ of every bead, the growth rate β of the spread, the wavelength λ = 2πd/β, the regime.

  python -m analysis reference --N 10 --omega 0.9 --a 2.0     the event-driven hard-sphere solver
  python -m analysis lammps --N 10 --omega 0.9 --a 2.0        the same scene on LAMMPS (soft spheres)
  python -m analysis where                                    where the default campaign's report is

Units: m = d = g = 1 (ω in √(g/d), a in d).  A bad flag or value stops with one line naming it
(exit code 2); a failed simulation exits with code 1.  Every flag: python -m analysis reference --help."""


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="python -m analysis", description=USER_HELP,
                formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    r = sub.add_parser("reference", help="run the event-driven hard-sphere reference solver",
                       description="One scene on the event-driven hard-sphere reference solver (exact "
                                   "collisions); the scene's flags, then the solver's.",
                       formatter_class=argparse.RawTextHelpFormatter)
    scene_flags(r)
    r.add_argument("--method", choices=["exact", "stepped"])
    r.add_argument("--regularization", choices=["tc", "cluster", "none"])
    r.add_argument("--tc", type=float, help="TC-model time")
    r.add_argument("--v-stick", dest="v_stick", type=float, help="cluster-regularization threshold speed")
    r.add_argument("--dt", type=float, help="time step of the stepped method")

    lp = sub.add_parser("lammps", help="run the soft-sphere LAMMPS solver",
                        description="One scene on LAMMPS (soft spheres, a spring-dashpot contact); the "
                                    "scene's flags, then LAMMPS's.",
                        formatter_class=argparse.RawTextHelpFormatter)
    scene_flags(lp)
    lp.add_argument("--kn", type=float, help="normal stiffness")
    lp.add_argument("--dt-fraction", dest="dt_fraction", type=float, help="dt = (two-body contact time) / dt_fraction")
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


def read_scene_file(name: str) -> dict:
    """The mapping in the YAML file ``name``; SceneError (one line) for anything else."""
    return read_yaml_mapping(name, "--scene")


def check_workdir(name: str) -> Path:
    """``--workdir``: an existing writable folder, or one that can be created; SceneError otherwise.
    LAMMPS reads its input and writes its log as bytes it decodes as UTF-8 piecewise, so a path with
    a non-ASCII character is refused here rather than failing in LAMMPS."""
    path = Path(name)
    if "'" in name or '"' in name:
        raise SceneError("--workdir", name, "a path without quote characters (' or \") for LAMMPS")
    if not name.isascii():
        raise SceneError("--workdir", name, "a path of ASCII characters only (LAMMPS cannot read or "
                         "write files at a path with other characters)")
    if path.exists() and not path.is_dir():
        raise SceneError("--workdir", name, "a folder (this is a file)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SceneError("--workdir", name, f"a folder that can be created ({exc.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise SceneError("--workdir", name, "a writable folder")
    return path


def scene_from_args(args) -> Scene:
    data = read_scene_file(args.scene) if args.scene else {}
    for k in SCENE_KEYS:
        v = getattr(args, k, None)
        if v is not None:
            data[k] = v
    if args.effects is not None:
        data["effects"] = [s.strip() for s in args.effects.split(",") if s.strip()]
    data["solver"] = args.command
    given = data.get(args.command)
    if given is not None and not isinstance(given, dict):
        raise SceneError(f"--scene {args.command}", given, f"a mapping of {args.command} settings")
    settings = dict(given or {})
    for k in SOLVER_KEYS[args.command]:
        v = getattr(args, k, None)
        if v is not None:
            settings[k] = v
    data[args.command] = settings
    scene = Scene.from_dict(data)
    _refuse_ignored(args, scene)
    return scene


#: Flags that do something only for some scenes: flag -> (dest, does it act on this scene?, when).
IGNORED_UNLESS = {
    "--regularization": ("regularization", lambda s: s.reference.method == "exact",
                         "--method exact (the stepped method has none)"),
    "--tc": ("tc", lambda s: s.reference.method == "exact" and s.reference.regularization == "tc",
             "--method exact --regularization tc"),
    "--v-stick": ("v_stick", lambda s: s.reference.method == "exact" and s.reference.regularization == "cluster",
                  "--method exact --regularization cluster"),
    "--dt": ("dt", lambda s: s.reference.method == "stepped", "--method stepped"),
    "--width": ("width", lambda s: s.geometry == "quasi2d", "--geometry quasi2d"),
}


def _refuse_ignored(args, scene: Scene) -> None:
    """A flag given that this scene would ignore is refused (``reference --regularization cluster
    --tc 0.5`` would run without a TC time)."""
    for flag, (dest, acts, when) in IGNORED_UNLESS.items():
        if getattr(args, dest, None) is not None and not acts(scene):
            raise SceneError(flag, getattr(args, dest), f"only with {when} (this scene would ignore it)")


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
        f"beta    {_fmt(res['beta'])} ± {_fmt(res.get('beta_total_err'))} "
        f"(fit {_fmt(res['beta_err'])}, stat {_fmt(res.get('beta_stat_err'))})",
        f"lambda  {_fmt(res['lambda'])} ± {_fmt(res.get('lambda_err'))} d",
        f"regime  {res['regime']}",
        f"cost    {res['events']} events, {_fmt(res['wall_seconds'])} s, "
        f"{_fmt(res.get('events_per_second'))} events/s",
    ]
    if res.get("fit_error"):
        lines.append(f"fit     {res['fit_error']}")
    if res.get("surface") is not None:  # quasi-2D cell: the free surface and its ripple
        lines.append(f"surface pattern {res['pattern']}, structure-factor peak at {_fmt(res['lambda_peak'])} d"
                     + (f", ripple lambda {_fmt(res['lambda_measured'])} ± {_fmt(res['lambda_measured_err'])} d"
                        if res.get("lambda_measured") is not None else ", no ripple above the noise"))
        lines.append(f"layers  {res['layers_used']} layers by height rank within slices; beta above is theirs")
    lines.append(" bead       zbar      sigma  sigma_err")
    for i, (z, s, se) in enumerate(zip(res["zbar"], res["sigma"], res["sigma_err"]), 1):
        lines.append(f"{i:5d} {z:10.4f} {s:10.5f} {se:10.2g}")
    return "\n".join(lines)


def _run(args) -> int:
    """Build, check and run the scene of ``args``; print the result.  Raises on errors."""
    scene = scene_from_args(args)
    from .run import lammps_backend, run_scene

    if args.command == "lammps" and args.print_input:
        print(lammps_backend(scene).compose_input(scene))
        return 0
    check_runnable(scene, memory_limit_gb=args.memory_limit_gb)
    workdir = getattr(args, "workdir", None)
    if workdir is not None:
        check_workdir(workdir)
    res = run_scene(scene, workdir=workdir, progress=args.progress)
    if args.json:
        sys.stdout.write(json.dumps(res, allow_nan=True) + "\n")
    else:
        sys.stdout.write(table(res) + "\n")
    sys.stdout.flush()
    return 0


def _fail(command: str, kind: str, message: str, code: int) -> int:
    try:
        print(f"python -m analysis {command}: {kind}: {' '.join(str(message).split())}",
              file=sys.stderr, flush=True)
    except OSError:  # stderr closed too
        pass
    return code


def _quiet_stdout() -> None:
    """After a closed pipe: point stdout at /dev/null so that Python's exit flush stays silent."""
    try:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
    except (OSError, ValueError):  # pragma: no cover - stdout without a descriptor
        pass


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "where":
        for p in ("results/report.html", "results/default/figures"):
            print(f"{p}{'' if Path(p).exists() else '  (not made yet: run `make run`)'}")
        return 0
    from .lammps_env import LammpsUnavailable

    cmd = args.command
    try:
        return _run(args)
    except BrokenPipeError:  # the reader of our output went away (`| head`)
        _quiet_stdout()
        return _fail(cmd, "error", "output closed early (broken pipe)", 141)
    except KeyboardInterrupt:
        return _fail(cmd, "interrupted", "stopped by the user (no result written)", 130)
    except SceneError as exc:
        return _fail(cmd, "error", exc, 2)
    except SimulationError as exc:
        return _fail(cmd, "simulation failed", exc, 1)
    except LammpsUnavailable as exc:
        return _fail(cmd, "error", f"LAMMPS is not available: {exc}", 1)
    except AnalysisError as exc:
        return _fail(cmd, "error", exc, 1)
    except MemoryError:
        return _fail(cmd, "error", "out of memory (lower --memory-limit-gb to refuse such scenes "
                     "up front, or measure fewer samples)", 1)
    except OSError as exc:  # a file that cannot be written or read: disk full, read-only, ...
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        return _fail(cmd, "error", f"{where}{exc.strerror or exc}", 1)
