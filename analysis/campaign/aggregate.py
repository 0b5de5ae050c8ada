"""Aggregation: one row per scene of a campaign from the records on disk, and the per-bead
profiles.  Every record is read through :func:`.records.classify`, so a row says ``ok``
or ``failed`` only for a valid record that is there and is the one its batch listed; otherwise
``missing``, ``stale`` or ``invalid`` (with the reason: a record changed after its batch is
``invalid`` with ``changed: ...``, so a table never shows a value its batch did not write).
No Snakemake in here.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .grid import COLUMNS, Campaign
from .records import LISTING, classify, read_listing

#: Columns of the aggregated campaign CSV, in order (then every scene column).
RESULT_COLUMNS = (
    "scene_id", "grids", "status", "error", "solver", "method", "regime",
    "beta", "beta_err", "beta_stat_err", "beta_total_err", "beta_total_dof", "lambda", "lambda_err",
    "lambda_status", "fit_error", "Gamma", "a_omega", "events", "steps", "wall_seconds", "cpu_seconds", "events_per_second",
    "n_samples", "git_revision", "git_dirty", "code_scope", "code_hash", "versions", "finished_at", "attempt",
    "result_file",
    "scene",
)
PHYSICS_KEYS = ("method", "regime", "beta", "beta_err", "beta_stat_err", "beta_total_err", "beta_total_dof", "lambda",
                "lambda_err", "lambda_status", "fit_error", "events", "steps", "n_samples")


def result_path(results_root: str | Path, campaign: str, scene_id: str) -> Path:
    return Path(results_root) / campaign / scene_id / "result.json"


def campaign_listing(cdir: str | Path) -> dict[str, dict]:
    """scene id -> its listed checksums, from every batch of the campaign folder (a scene listed
    by two batches, of the local and the cluster plan: the newer listing)."""
    found = []
    for d in Path(cdir).glob("batches/*"):
        for name in (LISTING, "manifest.json"):
            try:
                found.append(((d / name).stat().st_mtime_ns, d))
                break
            except OSError:
                continue
    out: dict[str, dict] = {}
    for _, d in sorted(found):
        out.update(read_listing(d))
    return out


def _row_of(rec: dict, row: dict, prof: list, scene_id: str) -> None:
    prov = rec["provenance"]
    row.update(status=rec["status"], git_revision=prov.get("git_revision"), git_dirty=prov.get("git_dirty"),
               finished_at=prov.get("finished_at"), attempt=prov.get("attempt"),
               cpu_seconds=prov.get("cpu_seconds"))
    code = prov.get("code") or {}  # none: a record from before records carried a code hash
    row.update(code_scope=code.get("scope"), code_hash=code.get("hash"))
    if rec["status"] == "failed":
        err = rec["error"]
        row.update(error=f"{err.get('type')}: {err.get('message')}", wall_seconds=prov.get("wall_seconds"))
        return
    res, timing = rec["result"], prov.get("timing") or {}
    for k in PHYSICS_KEYS:
        row[k] = res.get(k)
    row["wall_seconds"] = timing.get("wall_seconds")
    row["events_per_second"] = timing.get("events_per_second")
    row["versions"] = json.dumps(timing.get("versions"), sort_keys=True)
    zbe, sge = res["zbar_err"], res["sigma_err"]
    for i, (a, b, c, d) in enumerate(zip(res["zbar"], zbe, res["sigma"], sge), 1):
        prof.append({"scene_id": scene_id, "bead": i, "zbar": a, "zbar_err": b, "sigma": c, "sigma_err": d})


def aggregate(camp: Campaign, results_root: str | Path = "results"):
    """One row per scene of the campaign (ok / failed / missing / stale / invalid), and the
    per-bead profiles.

    Returns (scenes, profiles) as pandas DataFrames.  A failed scene keeps its row with status
    'failed' and the error, and no numbers (NaN, never 0).  A record made for a different scene
    is 'stale'; a damaged one (unreadable, garbled, not matching the record schema, checksum
    wrong, incomplete) is 'invalid' with the reason; no record is 'missing'.
    """
    import pandas as pd

    rows, prof = [], []
    listed = campaign_listing(Path(results_root) / camp.name)
    for r in camp.rows:
        path = result_path(results_root, camp.name, r.scene_id)
        rec, problem, detail, _ = classify(path, r.scene, r.scene_id, listed)
        if rec is None and problem is None:  # not computed yet
            problem, detail = "missing", f"no file {path}"
        s = r.scene
        row: dict[str, Any] = {k: None for k in RESULT_COLUMNS}
        row.update(scene_id=r.scene_id, grids=";".join(r.grids), solver=s.solver,
                   Gamma=s.Gamma, a_omega=s.a * s.omega, result_file=str(path),
                   scene=json.dumps(s.to_dict(), sort_keys=True))
        if problem in ("missing", "stale"):
            row.update(status=problem, error=detail if problem == "missing" else
                       "record was made for a different scene; re-run the workflow")
        elif problem is not None:
            row.update(status="invalid", error=f"{problem}: {detail}")
        else:
            _row_of(rec, row, prof, r.scene_id)
        row.update({k: v for k, v in r.values.items()})
        rows.append(row)
    scenes = pd.DataFrame(rows)
    cols = list(RESULT_COLUMNS) + [c for c in COLUMNS if c not in RESULT_COLUMNS]
    scenes = scenes[cols]
    profiles = pd.DataFrame(prof, columns=["scene_id", "bead", "zbar", "zbar_err", "sigma", "sigma_err"])
    return scenes, profiles


def summary_line(scenes) -> str:
    counts = scenes["status"].value_counts().to_dict()
    return f"{len(scenes)} scenes, " + ", ".join(f"{n} {k}" for k, n in counts.items())
