"""``python -m analysis.campaign CONFIG [--csv | --aggregate [RESULTS] | --status [RESULTS]]``."""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import SceneError
from .config import SCHEMA, resolve_config


def _aggregate(camp, results: str) -> int:
    from ..io import write_csv_atomic
    from .aggregate import aggregate, summary_line

    out = Path(results) / camp.name
    if not out.is_dir() or not any(out.glob("*/*/*/result.json")):
        print(f"--aggregate: no campaign {camp.name!r} under {results}/ (no {out}/<solver>/<scene>/result.json); "
              "nothing written", file=sys.stderr)
        return 2
    scenes, profiles = aggregate(camp, results)
    try:
        write_csv_atomic(out / "profiles.csv", profiles)
        write_csv_atomic(out / "campaign.csv", scenes)
    except OSError as exc:
        print(f"--aggregate: cannot write into {out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    print(f"{out / 'campaign.csv'}: {summary_line(scenes)}")
    return 0


def _status(camp, results: str) -> int:
    from .aggregate import aggregate, summary_line

    scenes, _ = aggregate(camp, results)
    done = int(scenes["status"].isin(["ok", "failed"]).sum())
    print(f"campaign {camp.name}: {done}/{len(scenes)} scenes done ({summary_line(scenes)})")
    return 0


def build_parser():
    """The command line of ``python -m analysis.campaign`` (the documentation renders it too)."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m analysis.campaign", description=main.__doc__, allow_abbrev=False)
    p.add_argument("config", help="campaign YAML (e.g. config.yaml)")
    p.add_argument("--schema", default=str(SCHEMA))
    p.add_argument("--csv", action="store_true", help="print the scene table as CSV")
    p.add_argument("--aggregate", metavar="RESULTS", nargs="?", const="results",
                   help="write RESULTS/<campaign>/campaign.csv and profiles.csv from whatever records exist "
                        "(unfinished scenes are marked missing); for a campaign whose jobs crashed hard")
    p.add_argument("--status", metavar="RESULTS", nargs="?", const="results",
                   help="print how many scenes are done (valid records under RESULTS/<campaign>/), of how many")
    return p


def main(argv=None) -> int:
    """Check a campaign config and list its scenes, print its scene table, aggregate whatever
    records exist, or count the scenes done."""
    from ..yamlio import YamlError

    args = build_parser().parse_args(argv)
    try:
        from .batches import plan_batches
        from .grid import load_campaign

        from .config import load_schema

        # a schema file that does not exist: the project's; any other file must be a JSON schema
        schema = load_schema(args.schema) if Path(args.schema).exists() else None
        config = resolve_config([args.config], schema=schema)
        camp = load_campaign(config, schema)
    except YamlError as exc:  # names the file itself
        print(exc, file=sys.stderr)
        return 2
    except (SceneError, OSError) as exc:
        print(f"{args.config}: {exc}", file=sys.stderr)
        return 2
    if args.aggregate:
        return _aggregate(camp, args.aggregate)
    if args.status:
        return _status(camp, args.status)
    if args.csv:
        try:
            sys.stdout.write(camp.table().to_csv(index=False))
            sys.stdout.flush()
        except BrokenPipeError:
            sys.stdout = None
        return 0
    solvers: dict[str, int] = {}
    for r in camp.rows:
        solvers[r.scene.solver] = solvers.get(r.scene.solver, 0) + 1
    batches = plan_batches(camp.rows, camp.config["batching"])
    print(f"campaign {camp.name}: {len(camp.rows)} scenes "
          + ", ".join(f"{n} {s}" for s, n in solvers.items())
          + f"; {len(camp.trajectories)} trajectories; {len(batches)} batches (local); "
          f"map slices: {', '.join(camp.map_slices()) or '-'}")
    for g, spec in camp.grids.items():
        print(f"  grid {g:12s} use={','.join(spec.get('use') or []) or '-':12s} "
              f"{len(camp.rows_of(g))} scenes")
    return 0
