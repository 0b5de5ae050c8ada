"""What a campaign costs before it starts, and where it stands while it runs.  No Snakemake in here.

* :func:`cpu_estimate`: CPU seconds of the scenes still to compute, from the batch model
  (:func:`.batches.estimate_seconds`, times the ranks of a LAMMPS scene), calibrated per solver
  by the campaign's own finished batches (:func:`.batches.calibration`).
* :func:`check_budget`: a campaign whose remaining estimate is above ``confirm_cpu_hours`` (the
  config key, a day by default) is refused before it starts, in one line that says the estimate
  and how to confirm it (``--config confirm_cpu_hours=...``); ``python -m analysis.campaign
  CONFIG`` says the estimate and whether a start would be refused.
* :func:`status_line`: scenes done, CPU time spent (the records' own ``cpu_seconds``), the
  estimate of what remains and, from the rate the records were finished at, an estimated end.
"""

from __future__ import annotations

import math
import time
from typing import Iterable, Mapping

from ..errors import SceneError
from .batches import estimate_seconds

#: The default of ``confirm_cpu_hours``: a campaign estimated at more is not started unconfirmed.
DEFAULT_CONFIRM_HOURS = 24.0


def scene_cpu_seconds(scene) -> float:
    """Model CPU seconds of one scene: its wall estimate times its MPI ranks (LAMMPS)."""
    ranks = scene.lammps.nprocs if scene.solver == "lammps" else 1
    return estimate_seconds(scene) * max(1, int(ranks))


def cpu_estimate(rows: Iterable, factors: Mapping[str, float] | None = None, skip: Iterable[str] = ()) -> float:
    """CPU seconds of the campaign's rows not in ``skip`` (the scene ids with a valid record),
    each solver's model times its calibration factor (1 where none)."""
    factors, skip = factors or {}, set(skip)
    return sum(scene_cpu_seconds(r.scene) * float(factors.get(r.scene.solver, 1.0))
               for r in rows if r.scene_id not in skip)


def duration_text(seconds: float) -> str:
    """'under 1 s', '40 s', '12 min', '3.2 h', '4.1 days', '2.7 years' (of CPU or of wall time)."""
    if not math.isfinite(seconds):
        return "unknown"
    if 0 < seconds < 0.5:
        return "under 1 s"
    for unit, scale in (("years", 365.25 * 86400), ("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= scale:
            return f"{seconds / scale:.2g} {unit}" if seconds < 10 * scale else f"{seconds / scale:.0f} {unit}"
    return f"{seconds:.0f} s"


class BudgetError(SceneError):
    """A campaign estimated above its confirmed CPU hours; one line."""

    def __init__(self, message: str):
        Exception.__init__(self, message)
        self.args = (message,)

    def __str__(self):
        return self.args[0]


def check_budget(name: str, cpu_seconds: float, confirm_hours: float, scenes: int) -> None:
    """BudgetError if ``cpu_seconds`` is above ``confirm_hours`` CPU hours."""
    if cpu_seconds <= confirm_hours * 3600.0:
        return
    need = math.ceil(cpu_seconds / 3600.0 * 1.1)
    raise BudgetError(
        f"campaign {name}: {scenes} scenes to compute, estimated at {duration_text(cpu_seconds)} of CPU time "
        f"(the batch model), above confirm_cpu_hours = {confirm_hours:g}: to start it, confirm with "
        f"--config confirm_cpu_hours={need} (or set confirm_cpu_hours in the config)")


def status_line(name: str, scenes, rows, factors: Mapping[str, float] | None = None,
                now: float | None = None, counts: str = "") -> str:
    """One line: scenes done, CPU spent, the estimate of the rest and an estimated end.

    ``scenes``: the aggregate's table (:func:`.aggregate.aggregate`); ``counts``: its summary, said
    after the count done.  The end is now + what remains
    at the rate (scenes' model CPU per wall second) at which the done ones were finished, which
    needs two records with their finishing times."""
    import pandas as pd

    now = time.time() if now is None else now
    done_mask = scenes["status"].isin(["ok", "failed"])
    done_ids = set(scenes.loc[done_mask, "scene_id"])
    spent = float(pd.to_numeric(scenes.loc[done_mask, "cpu_seconds"], errors="coerce").fillna(0).sum())
    left = cpu_estimate(rows, factors, done_ids)
    line = (f"campaign {name}: {len(done_ids)}/{len(scenes)} scenes done{f' ({counts})' if counts else ''}; "
            f"{duration_text(spent)} of CPU time spent, {duration_text(left)} estimated to go")
    if not left:
        return line + "; finished"
    finished = pd.to_datetime(scenes.loc[done_mask, "finished_at"], errors="coerce", utc=True).dropna()
    if len(finished) >= 2 and finished.max() > finished.min():
        wall = (finished.max() - finished.min()).total_seconds()
        model_done = cpu_estimate([r for r in rows if r.scene_id in done_ids], factors)
        rate = model_done / wall  # model CPU seconds per wall second: the cores in use
        if rate > 0:
            end = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(now + left / rate))
            return line + f"; at the rate so far ({rate:.2g} CPU s per s) it ends about {end}"
    return line + "; no estimated end yet (fewer than two finished records)"
