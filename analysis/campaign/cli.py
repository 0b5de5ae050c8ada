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


def _factors(camp, results: str) -> dict:
    from .batches import calibration, plan_batches

    batches = plan_batches(camp.rows, camp.config["batching"])
    return calibration(Path(results) / camp.name / "batches", {b.key: b.estimate for b in batches})


def _status(camp, results: str) -> int:
    from .aggregate import aggregate, summary_line
    from .budget import status_line

    scenes, _ = aggregate(camp, results)
    print(status_line(camp.name, scenes, camp.rows, _factors(camp, results), counts=summary_line(scenes)))
    line = code_line(scenes, Path(results) / camp.name)
    if line:
        print(line)
    return 0


def code_line(scenes, where) -> str:
    """One line on the records of the campaign table ``scenes`` (:func:`.aggregate.aggregate`) that
    other code wrote, with what to run; "" when none did.  Records without a hash (older than the
    hashes) are of unknown code: counted in that line, never a line of their own."""
    from ..codehash import judge, survey_line

    done = scenes[scenes["status"].isin(["ok", "failed"])]
    s = {"current": 0, "other": 0, "unknown": 0, "unreadable": 0, "example": None, "scopes": set()}
    for sid, scope, h in zip(done["scene_id"], done["code_scope"], done["code_hash"]):
        code = {"scope": scope, "hash": h} if isinstance(scope, str) and isinstance(h, str) else None
        verdict = judge(code)
        s[verdict] += 1
        if verdict == "other":
            s["scopes"].add(scope)
            s["example"] = s["example"] or (sid, code)
    return "code of the records: " + survey_line(where, s) if s["other"] else ""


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
                   help="print how many scenes are done (valid records under RESULTS/<campaign>/), of how many, "
                        "the CPU time spent, the estimate of what remains and an estimated end")
    return p


def main(argv=None) -> int:
    """Check a campaign config and list its scenes, print its scene table, aggregate whatever
    records exist, or count the scenes done."""
    from ..yamlio import YamlError

    parser = build_parser()
    args = parser.parse_args(argv)
    given = [f"--{k}" for k in ("csv", "aggregate", "status") if getattr(args, k)]
    if len(given) > 1:
        parser.error(f"{' and '.join(given)} conflict: give one of --csv, --aggregate, --status")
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
    from .budget import BudgetError, check_budget, cpu_estimate, duration_text

    cpu = cpu_estimate(camp.rows, _factors(camp, "results"))
    print(f"  estimated CPU time of all its scenes: {duration_text(cpu)} (the batch model)")
    try:
        check_budget(camp.name, cpu, float(camp.config["confirm_cpu_hours"]), len(camp.rows))
    except BudgetError as exc:
        print(f"  a start would be refused: {exc}")
    return 0
