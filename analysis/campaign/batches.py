"""Batches: many cheap scenes per job, with stable keys, sized by a cost estimate.

The scene table of each solver is cut into batches; one job runs one batch in one process
(:func:`analysis.campaign.execute.run_batch`).  Settings (config ``batching``, defaults in the
schema): ``target_seconds`` (local runs) or ``cluster_target_seconds`` (a cluster executor), the
wall time a batch aims at, and per solver ``max_scenes``, the most scenes in one batch (1 = one
job per scene, the LAMMPS default).

Stable keys
-----------
Scenes are taken in the order of their identifiers, not of the config.  Once a batch holds half
the target, it ends after a scene with probability 2 cost/target, decided by a hash of that scene
(content-defined cuts, as in rsync), or when it reaches ``max_scenes`` or twice the target.  A
batch's key is a hash of its scenes (identifiers and full scene dicts).  So adding a grid point, or
reordering grids, changes the batch the new point falls into (and at most a neighbour or two
until the cuts meet again); every other batch keeps its key and is not rerun.

Small local campaigns
---------------------
A local run knows its cores.  When a solver's whole estimate is small (less than
:data:`DEAL_ROUNDS` targets per core), cutting at the target would leave cores idle, and cuts
between half and twice a target are too uneven to share few batches fairly.  Its scenes are then
dealt, by the same hash of each scene, into one batch per core (or a whole number of rounds of
them, each batch at most about a target; :func:`local_ways`): about equal shares, and a batch of
less than :data:`MIN_LOCAL_TARGET` of work does not get a process of its own.  Adding a point
changes the key of the one batch it is dealt to; the others keep theirs.  (A campaign that grows
into another number of rounds, or another ``--cores``, is dealt anew: the renamed batches keep
every valid record and recompute nothing.)

Cost
----
:func:`estimate_seconds` is a model of one scene's wall time: per period, a fixed cost plus the
events of the column (which grow steeply with N(1 - e) as the column becomes dense), plus the
samples (N x measure x samples_per_period); LAMMPS from its steps.  The cuts use the model alone
(so keys do not move when measurements arrive).  The resources of a batch job (runtime, memory)
use the model times a calibration factor from the ``benchmark:`` files of earlier batches of the
campaign, where they exist (:func:`calibration`).
"""

from __future__ import annotations

import hashlib
import json
import math
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

from ..scene import Scene


@dataclass(frozen=True)
class Batch:
    key: str                      # <solver>-<hash>: its folder under results/<campaign>/batches/
    solver: str
    scene_ids: tuple[str, ...]
    estimate: float               # model seconds (uncalibrated)
    nprocs: int = 1
    mem_mb: int = 0               # largest sample array estimate of its scenes


def events_per_period(scene: Scene) -> float:
    """Event-driven solver: collisions per period, a rough fit of measured runs (N = 6 ... 20,
    e = 0.5 ... 0.99): ~10^(1.8 + 0.55 N(1-e)) (N / 10), at most 2.5e5 (N / 10)."""
    x = scene.N * (1.0 - min(scene.e, scene.e_wall))
    ev = min(10 ** (1.8 + 0.55 * x), 2.5e5) * scene.N / 10
    if scene.reference.method == "stepped":
        ev = max(ev, scene.period / max(scene.reference.dt, 1e-9))
    elif scene.reference.regularization == "tc":
        ev *= 10.0
    return ev


def estimate_seconds(scene: Scene) -> float:
    """Model wall seconds of one scene (no start-up): a fixed cost (statistics, the record),
    periods x (per-period cost, mostly events) plus N x measure x samples_per_period x (per-sample
    cost).  Reference coefficients measured on this project's 2-core machine: N = 10, e = 0.95,
    100 + 400 T, 20 samples per T takes ~0.02 s; N = 20, e = 0.5, 200 T ~7 s."""
    periods = scene.transient + scene.measure
    samples = scene.N * scene.measure * scene.samples_per_period
    if scene.solver == "reference":
        return 8e-3 + periods * (1.5e-5 + 7e-8 * events_per_period(scene)) + 3.5e-8 * samples
    t_c = math.pi / math.sqrt(2.0 * scene.lammps.kn)  # two-body contact time, order of magnitude
    steps = periods * scene.period * scene.lammps.dt_fraction / t_c
    return 2.0 + steps * (2e-7 + 2.5e-8 * scene.N) / max(1, scene.lammps.nprocs) + 1e-7 * samples


def sample_mem_mb(scene: Scene) -> int:
    """Memory of the sampled heights (four float64 copies of N x measure x samples_per_period), in MiB."""
    return int(math.ceil(4 * 8 * scene.N * scene.measure * scene.samples_per_period / 2**20))


def _unit(text: str) -> float:
    """A number in [0, 1) from a hash of ``text`` (the same on every machine and run)."""
    return int(hashlib.sha256(text.encode()).hexdigest()[:13], 16) / 16**13


def batch_key(solver: str, items: Sequence[tuple[str, Mapping]]) -> str:
    h = hashlib.sha256()
    for sid, scene in items:
        h.update(sid.encode() + b"\0" + json.dumps(scene, sort_keys=True).encode() + b"\n")
    return f"{solver}-{h.hexdigest()[:12]}"


#: A batch job's fixed cost (Python, imports, numba's cache) is ~2 s: a small local campaign is
#: not dealt into batches of less estimated work than this.
MIN_LOCAL_TARGET = 2.0


#: A local campaign of less than this many targets per core is dealt to the cores.
DEAL_ROUNDS = 4


def local_ways(target: float, total: float, cores: int | None) -> int:
    """Into how many batches a local run on ``cores`` cores deals a solver's scenes of ``total``
    estimated seconds: ``min(cores, ceil(total / MIN_LOCAL_TARGET))`` when ``total`` is less than
    one ``target`` per core; ``cores x ceil(total / (cores x target))`` (rounds of one batch per
    core, none above the target on average) when it is less than :data:`DEAL_ROUNDS` targets per
    core; else 1: cut at the target (enough batches for the cores to share them out)."""
    if not cores or cores < 2 or total >= DEAL_ROUNDS * cores * target:
        return 1
    if total < cores * target:
        return max(1, min(int(cores), math.ceil(total / MIN_LOCAL_TARGET)))
    return int(cores) * math.ceil(total / (cores * target))


def plan_batches(rows, settings: Mapping, *, cluster: bool = False, cores: int | None = None) -> list[Batch]:
    """Cut the rows (objects with ``scene_id`` and ``scene``) of each solver into batches
    (``cores``: of a local run; a small campaign is dealt to the cores, see :func:`local_ways`)."""
    base_target = float(settings["cluster_target_seconds"] if cluster else settings["target_seconds"])
    by_solver: dict[str, list] = {}
    for r in rows:
        by_solver.setdefault(r.scene.solver, []).append(r)
    out: list[Batch] = []
    for solver in sorted(by_solver):
        limit = int(settings[solver]["max_scenes"])
        ways = 1
        if not cluster and limit > 1:
            ways = local_ways(base_target, sum(estimate_seconds(r.scene) for r in by_solver[solver]), cores)
        # one batch holds scenes of one MPI size only (its job asks for that many tasks)
        groups: dict[int, list] = {}
        for r in sorted(by_solver[solver], key=lambda r: r.scene_id):
            groups.setdefault(int(r.scene.lammps.nprocs) if solver == "lammps" else 1, []).append(r)
        for nprocs, group in sorted(groups.items()):
            if ways == 1:
                out += _cut(solver, group, base_target, limit, nprocs)
                continue
            hands: list[list] = [[] for _ in range(ways)]
            for r in group:
                hands[min(int(_unit(_hash_text(r)) * ways), ways - 1)].append(r)
            for hand in hands:  # each in identifier order, cut only at max_scenes
                out += _cut(solver, hand, math.inf, limit, nprocs) if hand else []
    return out


def _hash_text(r) -> str:
    return r.scene_id + json.dumps(r.scene.to_dict(), sort_keys=True)


def _cut(solver: str, rows: Sequence, target: float, limit: int, nprocs: int) -> list[Batch]:
    out, cur, cost = [], [], 0.0

    def close():
        items = [(r.scene_id, r.scene.to_dict()) for r in cur]
        out.append(Batch(batch_key(solver, items), solver, tuple(r.scene_id for r in cur), cost, nprocs,
                         max(sample_mem_mb(r.scene) for r in cur)))

    for r in rows:
        c = estimate_seconds(r.scene)
        cur.append(r)
        cost += c
        # past half the target, a cut with probability c / (target / 2): batches of about the
        # target, between half and twice it
        natural = cost >= target / 2 and _unit(_hash_text(r)) < 2 * c / target
        if len(cur) >= limit or cost >= 2 * target or natural:
            close()
            cur, cost = [], 0.0
    if cur:
        close()
    return out


def calibration(batches_dir: str | Path, estimates: Mapping[str, float]) -> dict[str, float]:
    """Measured / model wall time per solver, the median over the batches of this campaign that
    have a ``benchmark.tsv`` (Snakemake's ``benchmark:`` file) and a manifest that computed all
    its scenes; 1.0 where there is none.  ``estimates``: batch key -> model seconds."""
    ratios: dict[str, list[float]] = {}
    for key, est in estimates.items():
        d = Path(batches_dir) / key
        try:
            manifest = json.loads((d / "manifest.json").read_text())
            lines = (d / "benchmark.tsv").read_text().splitlines()
            seconds = float(lines[1].split("\t")[0])
        except (OSError, ValueError, IndexError):
            continue
        if manifest.get("kept", 1) == 0 and est > 0:
            ratios.setdefault(key.split("-")[0], []).append(seconds / est)
    return {s: min(max(statistics.median(v), 0.1), 100.0) for s, v in ratios.items()}


def batch_resources(batch: Batch, floor: Mapping, factor: float = 1.0) -> dict[str, int]:
    """Runtime (minutes) and memory (MB) of a batch job: at least the config's per-job
    ``resources`` of its solver, more when the calibrated estimate asks for it (3x margin plus
    the start-up)."""
    runtime = math.ceil((3.0 * factor * batch.estimate + 60.0) / 60.0)
    mem = 300 + 2 * batch.mem_mb
    return {"runtime": max(int(floor["runtime"]), runtime), "mem_mb": max(int(floor["mem_mb"]), mem)}
