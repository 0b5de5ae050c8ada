"""analysis.campaign.aggregate in process: campaign.csv and profiles.csv tables from hand-made
records (every column, failed / missing / stale / invalid scenes, the order of rows and
columns), and the summary line."""
from __future__ import annotations

import importlib
import json

import pandas as pd
import pytest

from analysis.campaign.config import SCHEMA
from analysis.campaign.grid import COLUMNS, load_campaign
from analysis.campaign.records import make_record
from analysis.io import write_json_atomic

A = importlib.import_module("analysis.campaign.aggregate")  # the package's `aggregate` is the function

PROV = {"attempt": 2, "git_revision": "abc", "git_dirty": True, "host": "h", "pid": 1, "started_at": "then",
        "finished_at": "now", "wall_seconds": 0.6, "cpu_seconds": 0.5}


def camp():
    c = {"campaign": "t", "base": {"transient": 1, "measure": 2, "samples_per_period": 10, "N": 6},
         "grids": [{"name": "g", "omega": [1.0, 1.1, 1.2, 1.3, 1.4], "a": 2.0},
                   {"name": "h", "omega": 1.0, "a": 2.0}]}
    return load_campaign(c, SCHEMA)


def result(n, k=0):
    return {"beta": 0.5 + k, "beta_err": 0.01, "beta_stat_err": 0.02, "beta_total_err": 0.03, "lambda": 12.5,
            "lambda_err": 0.4, "lambda_status": "ok", "fit_error": None, "regime": "2T", "events": 100 + k,
            "steps": 7, "method": "exact", "solver": "reference", "n_samples": 20,
            "zbar": [0.5 + i for i in range(n)], "sigma": [0.1 * (i + 1) for i in range(n)],
            "zbar_err": [0.01 * (i + 1) for i in range(n)], "sigma_err": [0.001 * (i + 1) for i in range(n)],
            "wall_seconds": 0.25, "events_per_second": 400.0, "versions": {"numpy": "2", "a": "1"}}


def write(root, row, status="ok", scene=None, k=0):
    scene = scene or row.scene
    err = None if status == "ok" else {"type": "SimulationError", "message": "budget exhausted", "traceback": "tb"}
    rec = make_record(status=status, campaign="t", scene_id=row.scene_id, scene=scene,
                      result=result(scene.N, k) if status == "ok" else None, error=err,
                      provenance={**PROV, **({"failure_id": "1"} if err else {})})
    write_json_atomic(A.result_path(root, "t", row.scene_id), rec)
    return rec


def test_result_path():
    assert str(A.result_path("res", "c", "reference/x/y")) == "res/c/reference/x/y/result.json"


def test_the_tables_from_hand_made_records(tmp_path):
    cp = camp()
    rows = cp.rows
    write(tmp_path, rows[0], k=0)
    write(tmp_path, rows[1], "failed")
    write(tmp_path, rows[2], scene=rows[2].scene.replace(measure=3))  # stale
    # rows[3]: missing
    p = A.result_path(tmp_path, "t", rows[4].scene_id)
    p.parent.mkdir(parents=True)
    p.write_text("{")  # garbled
    scenes, profiles = A.aggregate(cp, tmp_path)
    assert list(scenes.columns) == list(A.RESULT_COLUMNS) + [c for c in COLUMNS if c not in A.RESULT_COLUMNS]
    assert list(scenes["scene_id"]) == [r.scene_id for r in rows]  # the campaign's order
    assert list(scenes["status"]) == ["ok", "failed", "stale", "missing", "invalid"]
    assert list(scenes["grids"]) == ["g;h", "g", "g", "g", "g"]
    for i, r in enumerate(rows):
        row = scenes.iloc[i]
        assert row["solver"] == "reference" and row["result_file"] == str(A.result_path(tmp_path, "t", r.scene_id))
        assert row["Gamma"] == r.scene.Gamma and row["a_omega"] == pytest.approx(r.scene.a * r.scene.omega)
        assert json.loads(row["scene"]) == r.scene.to_dict() and row["scene"] == json.dumps(r.scene.to_dict(),
                                                                                             sort_keys=True)
        for c in COLUMNS:
            assert row[c] == r.values[c] or (pd.isna(row[c]) and pd.isna(r.values[c])), c
    ok = scenes.iloc[0]
    res = result(6)
    for k in A.PHYSICS_KEYS:
        assert ok[k] == res.get(k) or (res.get(k) is None and pd.isna(ok[k])), k
    assert "beta_total_dof" not in res and pd.isna(ok["beta_total_dof"])  # a record older than issue 31 loads
    assert pd.isna(ok["error"])
    assert (ok["wall_seconds"], ok["events_per_second"], ok["cpu_seconds"]) == (0.25, 400.0, 0.5)
    assert ok["versions"] == '{"a": "1", "numpy": "2"}'
    assert (ok["git_revision"], ok["git_dirty"], ok["finished_at"], ok["attempt"]) == ("abc", True, "now", 2)
    failed = scenes.iloc[1]
    assert failed["error"] == "SimulationError: budget exhausted"
    assert failed["wall_seconds"] == 0.6 and failed["cpu_seconds"] == 0.5 and failed["attempt"] == 2
    assert failed["git_revision"] == "abc" and failed["finished_at"] == "now"
    for k in A.PHYSICS_KEYS + ("events_per_second", "versions"):
        assert pd.isna(failed[k]), k  # no numbers, never 0
    stale = scenes.iloc[2]
    assert stale["error"] == "record was made for a different scene; re-run the workflow"
    assert pd.isna(stale["beta"]) and pd.isna(stale["git_revision"])
    missing = scenes.iloc[3]
    assert missing["error"] == f"no file {A.result_path(tmp_path, 't', rows[3].scene_id)}"
    invalid = scenes.iloc[4]
    assert invalid["error"].startswith("garbled: not JSON (")
    # profiles: one row per bead of each ok scene, beads from 1
    assert list(profiles.columns) == ["scene_id", "bead", "zbar", "zbar_err", "sigma", "sigma_err"]
    assert list(profiles["scene_id"]) == [rows[0].scene_id] * 6 and list(profiles["bead"]) == [1, 2, 3, 4, 5, 6]
    assert list(profiles["zbar"]) == res["zbar"] and list(profiles["zbar_err"]) == res["zbar_err"]
    assert list(profiles["sigma"]) == res["sigma"] and list(profiles["sigma_err"]) == res["sigma_err"]


def test_two_ok_scenes_keep_their_profiles_in_order_and_an_empty_campaign_has_the_columns(tmp_path):
    cp = camp()
    write(tmp_path, cp.rows[1], k=1)
    write(tmp_path, cp.rows[0], k=0)
    scenes, profiles = A.aggregate(cp, tmp_path)
    assert list(scenes["beta"][:2]) == [0.5, 1.5]
    assert list(profiles["scene_id"]) == [cp.rows[0].scene_id] * 6 + [cp.rows[1].scene_id] * 6
    _, empty = A.aggregate(cp, tmp_path / "none")
    assert list(empty.columns) == ["scene_id", "bead", "zbar", "zbar_err", "sigma", "sigma_err"] and empty.empty


def test_a_record_without_timing_has_empty_timing_columns(tmp_path):
    cp = camp()
    r = cp.rows[0]
    res = {k: v for k, v in result(6).items() if k not in ("wall_seconds", "events_per_second", "versions")}
    rec = make_record(status="ok", campaign="t", scene_id=r.scene_id, scene=r.scene, result=res, error=None,
                      provenance=PROV)
    write_json_atomic(A.result_path(tmp_path, "t", r.scene_id), rec)
    row = A.aggregate(cp, tmp_path)[0].iloc[0]
    assert row["status"] == "ok" and row["versions"] == "null"
    assert pd.isna(row["wall_seconds"])


def test_summary_line_counts_each_status_most_frequent_first():
    df = pd.DataFrame({"status": ["ok", "missing", "ok", "failed", "ok", "missing"]})
    assert A.summary_line(df) == "6 scenes, 3 ok, 2 missing, 1 failed"
    assert A.summary_line(pd.DataFrame({"status": ["ok"]})) == "1 scenes, 1 ok"


def test_aggregate_reads_results_in_the_current_directory_by_default(tmp_path, monkeypatch):
    cp = camp()
    write(tmp_path / "results", cp.rows[0])
    monkeypatch.chdir(tmp_path)
    scenes, _ = A.aggregate(cp)
    assert list(scenes["status"]) == ["ok"] + ["missing"] * (len(cp.rows) - 1)
    assert scenes["result_file"].iloc[0] == str(A.result_path("results", "t", cp.rows[0].scene_id))


def test_a_record_filed_under_another_scene_id_is_stale(tmp_path):
    cp = camp()
    r0, r1 = cp.rows[0], cp.rows[1]
    rec = write(tmp_path, r0)
    other = A.result_path(tmp_path, "t", r1.scene_id)
    other.parent.mkdir(parents=True, exist_ok=True)
    # r0's record (its scene and id) copied where r1's belongs, then r1's scene put in: right scene, wrong id
    from analysis.campaign.records import make_record

    moved = make_record(status="ok", campaign="t", scene_id=r0.scene_id, scene=r1.scene, result=result(r1.scene.N),
                        error=None, provenance=PROV)
    write_json_atomic(other, moved)
    scenes, _ = A.aggregate(cp, tmp_path)
    assert list(scenes["status"][:2]) == ["ok", "stale"] and rec["scene_id"] == r0.scene_id
