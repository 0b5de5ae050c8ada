"""The console command ``ripples``: one entry point for a user, beside ``python -m analysis``.

    ripples scene reference --N 10 --omega 1 --a 2     one scene on the reference solver
    ripples scene lammps --N 10 --omega 1 --a 2        the same scene on LAMMPS
    ripples campaign check examples/quick.yaml         check a campaign and list its scenes
    ripples campaign run examples/quick.yaml           run it with Snakemake (2 cores)
    ripples campaign status examples/quick.yaml        scenes done, of how many
    ripples campaign table examples/quick.yaml         its β maps as tables, and where its files are
    ripples where                                      where the default campaign's report is

Each subcommand hands its arguments to the module that owns them (analysis.cli,
analysis.campaign.cli, Snakemake), so ``ripples scene reference ...`` and
``python -m analysis reference ...`` are one command.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

#: The repository holding the Snakefile (an editable install: the folder above analysis/).
ROOT = Path(__file__).resolve().parent.parent

USAGE = __doc__.split("\n\n")[1]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ripples", allow_abbrev=False, formatter_class=argparse.RawTextHelpFormatter,
                                description="Ripples of a vibrated granular column (after Sano 2014): scenes, "
                                            "campaigns, figures.\n\n" + USAGE)
    sub = p.add_subparsers(dest="command", required=True, metavar="{scene,campaign,where}")
    sc = sub.add_parser("scene", help="run one scene (ripples scene reference --help)", add_help=False)
    sc.add_argument("rest", nargs=argparse.REMAINDER)
    cp = sub.add_parser("campaign", help="check, run, follow or tabulate a campaign",
                        formatter_class=argparse.RawTextHelpFormatter)
    cs = cp.add_subparsers(dest="action", required=True, metavar="{check,run,status,table}")
    for name, text in (("check", "check the campaign file and list its scenes, batches and map slices"),
                       ("status", "print how many of its scenes are done"),
                       ("table", "print each map of β as a table, and the paths of its tables and figures")):
        a = cs.add_parser(name, help=text, description=text)
        a.add_argument("config", help="campaign YAML, e.g. examples/quick.yaml")
        if name in ("status", "table"):
            a.add_argument("--results", default="results", help="results folder (default: %(default)s)")
    r = cs.add_parser("run", help="run the campaign with Snakemake (local profile)",
                      description="Run the campaign with Snakemake's local profile; extra arguments after -- "
                                  "go to Snakemake (e.g. -- -n for a dry run).")
    r.add_argument("config", help="campaign YAML, e.g. examples/quick.yaml")
    r.add_argument("--cores", type=int, default=2, help="cores to use (default: %(default)s)")
    r.add_argument("--target", default="all",
                   help="what to make: all (every figure, the comparison) or maps (the β maps only); "
                        "default: %(default)s")
    r.add_argument("snakemake_args", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    sub.add_parser("where", help="print where the default campaign's report and figures are")
    return p


def _snakemake() -> str:
    """Snakemake beside this Python (the venv), else on PATH."""
    here = Path(sys.executable).parent / "snakemake"
    return str(here) if here.exists() else (shutil.which("snakemake") or "snakemake")


def run_campaign(config: str, cores: int = 2, target: str = "all", extra=()) -> int:
    """Snakemake on the campaign file ``config`` from the repository root (the Snakefile's folder)."""
    if not Path(config).is_file():
        print(f"ripples campaign run: error: {config}: no such file", file=sys.stderr)
        return 2
    extra = [x for x in extra if x != "--"]
    cmd = [_snakemake(), target, "--snakefile", str(ROOT / "Snakefile"), "--profile",
           str(ROOT / "workflow" / "profiles" / "local"), "--cores", str(cores),
           "--configfile", str(Path(config).resolve()), *extra]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.call(cmd, cwd=ROOT, env=env)


def _cell(beta, err) -> str:
    if beta is None or not math.isfinite(beta):
        return "–"
    from .fmt import pm

    return pm(beta, err if err is not None and math.isfinite(err) else None)


def map_text(tab) -> str:
    """One map table (a beta_map_<slice>.csv) as text: a (rows) by ω (columns), β ± its 1σ error
    in 1/d, the regime below each value."""
    omegas = sorted(tab["omega"].astype(float).unique())
    amps = sorted(tab["a"].astype(float).unique(), reverse=True)
    by = {(float(r["omega"]), float(r["a"])): r for _, r in tab.iterrows()}
    head = ["a \\ ω"] + [f"{w:g}" for w in omegas]
    rows = []
    for a in amps:
        cells = [by.get((w, a)) for w in omegas]
        rows.append([f"{a:g}"] + [_cell(float(c["beta"]), float(c["beta_total_err"])) if c is not None else ""
                                  for c in cells])
        rows.append([""] + [str(c["regime"]) if c is not None else "" for c in cells])
    width = [max(len(r[k]) for r in [head, *rows]) for k in range(len(head))]
    return "\n".join("  ".join(x.rjust(n) for x, n in zip(r, width)) for r in [head, *rows])


def campaign_table(config: str, results: str = "results") -> int:
    """Print every map slice of the campaign as a table of β, then the paths of its files."""
    from .campaign.config import resolve_config
    from .campaign.grid import load_campaign
    from .fmt import slice_name
    from .map_tables import read_table

    camp = load_campaign(resolve_config([config]))
    figdir = Path(results) / camp.name / "figures"
    shown = 0
    for s in camp.map_slices():
        csv = figdir / f"beta_map_{s}.csv"
        if not csv.exists():
            print(f"{csv}: not made yet (ripples campaign run {config} --target maps)")
            continue
        print(f"β (1/d) ± 1σ, {slice_name(s)}; the regime below each value:\n{map_text(read_table(csv))}\n")
        print(f"table:  {csv}\nfigure: {csv.with_suffix('.png')}\n")
        shown += 1
    return 0 if shown else 1


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["scene"]:  # every flag of a scene belongs to analysis.cli
        from .cli import main as scene_main

        if len(argv) == 1 or argv[1] in ("-h", "--help"):
            print("usage: ripples scene {reference,lammps} [flags]\n\nOne scene on the reference solver "
                  "(event-driven hard spheres) or on LAMMPS (soft spheres); its flags: "
                  "ripples scene reference --help")
            return 0
        return scene_main(argv[1:])
    args = _parser().parse_args(argv)
    if args.command == "where":
        from .cli import main as scene_main

        return scene_main(["where"])
    from .errors import SceneError
    from .yamlio import YamlError

    try:
        if args.action == "run":
            return run_campaign(args.config, args.cores, args.target, args.snakemake_args)
        if args.action == "table":
            return campaign_table(args.config, args.results)
        from .campaign.cli import main as campaign_main

        return campaign_main([args.config] + (["--status", args.results] if args.action == "status" else []))
    except (SceneError, YamlError, OSError) as exc:
        print(f"ripples campaign {args.action}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
