"""Campaign throughput: a reference beta map through Snakemake (local profile, batched scenes)
against the same scenes computed back to back in one Python process.

    .venv/bin/python benchmarks/campaign_throughput.py [--cores 2] [--maps 30 12] [--keep DIR]

For each map size n (default 30 and 12): an n x n map in the (omega, a) plane, N = 10,
e = e' = 0.95, 100 + 400 periods, 20 samples per period (30 x 30: omega 0.8-1.3, a 1.5-5.0;
12 x 12: omega 0.9-1.3, a 2.2-5.0, the maps of issue 15).  Measured in the same run, on the same
machine:

* Snakemake: ``snakemake --profile workflow/profiles/local --cores C`` on a fresh folder, to
  campaign.csv (the scene batches and the aggregation), wall time of the whole command;
* one process: the same scenes with ``analysis.run.run_scene`` back to back in this process
  (after one warm-up scene, so numba's cache is loaded), wall time of the loop.

Prints both, their ratio, the batches, and the load average before and after (the machine may
be shared).  The targets of issue 15: 30 x 30 through Snakemake under 60 s, ratio <= 2x; 12 x 12
<= 3x.  Checks nothing (no timed assertions anywhere in this project).

Also printed, because a shared machine makes wall times noisy:

* CPU seconds of both (the Snakemake command with every job it ran, from ``getrusage`` of its
  children; the loop, from ``time.process_time``) and their ratio: the work the Snakemake path
  adds, whatever the load;
* where the Snakemake wall time went (from the batch manifests' ``timing``, the aggregate job's
  ``benchmark.tsv`` and the command's own start and end): Snakemake's start-up and DAG up to the
  first batch process, each batch's start-up (Python and imports), first scene (numba's cache),
  solver, record writing, checks and syncs, the aggregation job, and the rest (Snakemake's
  bookkeeping between jobs and at the end);
* Snakemake's floor (``--floor``, on by default): the same command on the finished, up-to-date
  target (nothing to run), and a workflow of one trivial Python script job, on the same machine
  in the same run.  Any campaign through Snakemake costs at least that.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAPS = {30: ((0.8, 1.3), (1.5, 5.0)), 12: ((0.9, 1.3), (2.2, 5.0))}


def config(n: int) -> dict:
    (w0, w1), (a0, a1) = MAPS.get(n, MAPS[30])
    return {"campaign": f"bench{n}", "base": {"N": 10, "e": 0.95, "e_wall": 0.95, "transient": 100,
                                              "measure": 400, "samples_per_period": 20},
            "grids": [{"name": "map", "use": ["maps"], "omega": {"start": w0, "stop": w1, "num": n},
                       "a": {"start": a0, "stop": a1, "num": n}}]}


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_snakemake(args: list[str], workdir: Path, snakefile: Path = REPO / "Snakefile") -> dict:
    """Run Snakemake with the local profile; its wall time, CPU seconds (with its jobs), start and
    end (epoch seconds)."""
    cmd = [sys.executable, "-m", "snakemake", "-s", str(snakefile), "--directory", str(workdir),
           "--profile", str(REPO / "workflow" / "profiles" / "local"), *args]
    c0, e0, t0 = _children_cpu(), time.time(), time.perf_counter()
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    wall, c1, e1 = time.perf_counter() - t0, _children_cpu(), time.time()
    if proc.returncode != 0:
        sys.exit(f"snakemake failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    return {"wall": wall, "cpu": c1 - c0, "start": e0, "end": e1, "log": proc.stdout + proc.stderr}


def through_snakemake(cfg_path: Path, workdir: Path, cores: int, target: str) -> dict:
    return run_snakemake(["--cores", str(cores), target, "--configfile", str(cfg_path)], workdir)


def in_one_process(rows) -> tuple[float, float]:
    """Wall and CPU seconds of the scenes back to back (after a warm-up scene)."""
    from analysis.run import run_scene

    run_scene(rows[0].scene)  # warm-up: numba's cache loaded, as in any long-running process
    t0, c0 = time.perf_counter(), time.process_time()
    for r in rows:
        run_scene(r.scene)
    return time.perf_counter() - t0, time.process_time() - c0


def breakdown(cdir: Path, smk: dict) -> list[tuple[str, float]]:
    """Where the wall time of one Snakemake run went (see the module docstring)."""
    manifests = sorted(cdir.glob("batches/*/manifest.json"))
    timings = [json.loads(m.read_text())["timing"] for m in manifests]
    first = min(t["process_started"] or t["started"] for t in timings)
    last = max(t["finished"] for t in timings)
    touched = max(m.stat().st_mtime for m in manifests)  # Snakemake touches a job's outputs when it ends
    agg = float((cdir / "logs" / "aggregate.benchmark.tsv").read_text().splitlines()[1].split("\t")[0])
    out = [("Snakemake start-up and DAG, to the first batch process", first - smk["start"]),
           (f"batch jobs, first process start to the last manifest ({len(timings)} jobs in parallel)", last - first)]
    for key, what in (("startup", "Python start-up and imports"), ("first_scene", "first scene (numba's cache)"),
                      ("solver", "solver, the other scenes"), ("record", "writing the records"),
                      ("check", "checking records on disk"), ("sync", "syncs to disk")):
        vals = [t.get(f"{key}_seconds") or 0.0 for t in timings]
        out.append((f"  in the batches: {what} (per job: {', '.join(f'{v:.2f}' for v in vals)})", max(vals)))
    out.append(("the last batch process's exit, and Snakemake's post-processing of it", touched - last))
    out.append(("aggregation job (campaign.csv, profiles.csv)", agg))
    out.append(("the rest: Snakemake starting the aggregation job, its post-processing, the end",
                smk["end"] - touched - agg))
    return out


def floor(done: Path, cfg_path: Path, target: str, cores: int) -> list[tuple[str, dict]]:
    """Snakemake on an up-to-date target, and a workflow of one trivial script job."""
    from analysis.io import write_text_atomic

    up = through_snakemake(cfg_path, done, cores, target)
    wd = Path(tempfile.mkdtemp(prefix="throughput-floor-"))
    write_text_atomic(wd / "Snakefile", 'rule trivial:\n    output:\n        "done.txt",\n'
                      '    script:\n        "noop.py"\n')
    write_text_atomic(wd / "noop.py", "from analysis.io import write_text_atomic\n\n"
                      "write_text_atomic(snakemake.output[0], 'done\\n')  # noqa: F821\n")
    trivial = run_snakemake(["--cores", str(cores), "done.txt"], wd, snakefile=wd / "Snakefile")
    return [(f"the same command on the finished {done.name}, nothing to run", up),
            ("a workflow of one trivial Python script job", trivial)]


def main(argv=None) -> int:
    import yaml

    from analysis import campaign as C

    p = argparse.ArgumentParser(allow_abbrev=False, description=__doc__.splitlines()[0])
    p.add_argument("--cores", type=int, default=2)
    p.add_argument("--maps", type=int, nargs="+", default=[30, 12])
    p.add_argument("--keep", type=Path, help="keep the Snakemake folders under this directory")
    p.add_argument("--floor", action=argparse.BooleanOptionalAction, default=True,
                   help="also measure Snakemake's floor (default: on)")
    args = p.parse_args(argv)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs",
          flush=True)
    rows_out = []
    for n in args.maps:
        base = args.keep or Path(tempfile.mkdtemp(prefix=f"throughput{n}-"))
        wd = base / f"map{n}"
        wd.mkdir(parents=True, exist_ok=True)
        cfg = config(n)
        cfg_path = wd / "campaign.yaml"
        cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
        camp = C.load_campaign(C.resolve_config([cfg_path]))
        batches = C.plan_batches(camp.rows, camp.config["batching"], cores=args.cores)  # as Snakemake cuts them
        target = f"results/{cfg['campaign']}/campaign.csv"
        smk = through_snakemake(cfg_path, wd, args.cores, target)
        one, one_cpu = in_one_process(camp.rows)
        cdir = wd / "results" / cfg["campaign"]
        ok = (__import__("pandas").read_csv(cdir / "campaign.csv")["status"] == "ok").sum()
        rows_out.append((n, len(camp.rows), len(batches), smk, one, one_cpu))
        print(f"{n} x {n}: {len(camp.rows)} scenes in {len(batches)} batches "
              f"({', '.join(str(len(b.scene_ids)) for b in batches)} scenes); {ok} ok", flush=True)
        try:
            parts = breakdown(cdir, smk)
        except (OSError, KeyError, ValueError, IndexError) as exc:  # a checkout without the timing files
            parts = []
            print(f"  (no breakdown: {type(exc).__name__}: {exc})")
        if parts:
            print(f"  where the {smk['wall']:.1f} s went:")
        for what, sec in parts:
            print(f"    {sec:6.2f} s  {what}")
        if args.floor and n == args.maps[-1]:
            floors = floor(wd, cfg_path, target, args.cores)
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print()
    print(f"| map | scenes | batch jobs | Snakemake ({args.cores} cores) | one process | ratio "
          "| CPU: Snakemake | CPU: one process | CPU ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, ns, nb, smk, one, one_cpu in rows_out:
        print(f"| {n} x {n} | {ns} | {nb} | {smk['wall']:.1f} s | {one:.1f} s | {smk['wall'] / one:.2f}x "
              f"| {smk['cpu']:.1f} s | {one_cpu:.1f} s | {smk['cpu'] / one_cpu:.2f}x |")
    if args.floor:
        print()
        print("Snakemake's floor (local profile, same machine, same run):")
        for what, r in floors:
            print(f"  {r['wall']:5.1f} s wall, {r['cpu']:4.1f} s CPU: {what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
