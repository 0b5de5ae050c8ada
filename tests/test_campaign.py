"""Campaign expansion, identifiers, records and aggregation (analysis.campaign), and the map
numerics (analysis.maps).  Pure Python: no Snakemake, no solver runs."""
from __future__ import annotations

import hashlib

import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
from wfhelpers import REPO  # noqa: E402

from analysis import campaign as C  # noqa: E402
from analysis import maps as M  # noqa: E402
from analysis.errors import SceneError  # noqa: E402
from analysis.scene import Scene, canon  # noqa: E402

SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


def cfg(**grids_and_more):
    base = {"transient": 1, "measure": 2, "samples_per_period": 10}
    out = {"campaign": "t", "base": base, "grids": [{"name": "g", "N": 8, "omega": 1.0, "a": 2.0}]}
    out.update(grids_and_more)
    return out


# --------------------------------------------------------------------------- schema


def test_default_config_and_test_configs_validate():
    for path in [REPO / "config.yaml", *sorted((REPO / "tests" / "configs").glob("*.yaml"))]:
        camp = C.load_campaign(yaml.safe_load(path.read_text()), SCHEMA)
        assert camp.rows, path


def test_schema_knows_every_scene_field_and_column():
    schema = C.load_schema(SCHEMA)
    scene_props = schema["$defs"]["scene"]["properties"]
    assert set(scene_props) == set(f for f in Scene.__dataclass_fields__)
    ref = schema["$defs"]["reference_settings"]["properties"]
    lmp = schema["$defs"]["lammps_settings"]["properties"]
    assert {"reference_" + k for k in ref} == set(C.REFERENCE_COLUMNS)
    assert {"lammps_" + k for k in lmp} == set(C.LAMMPS_COLUMNS)
    grid_props = schema["$defs"]["grid"]["properties"]
    assert set(C.COLUMNS) <= set(grid_props)


# --------------------------------------------------------------------------- expansion


def test_product_ranges_and_canonical_floats():
    c = cfg(grids=[{"name": "g", "N": [8, 10], "omega": {"start": 0.8, "stop": 1.0, "step": 0.1},
                    "a": {"start": 1.0, "stop": 2.0, "num": 3}, "e": 0.1 + 0.2}])
    camp = C.load_campaign(c, SCHEMA)
    assert len(camp.rows) == 2 * 3 * 3
    omegas = sorted({r.scene.omega for r in camp.rows})
    assert [canon(w) for w in omegas] == ["0.8", "0.9", "1"]
    assert sorted({r.scene.a for r in camp.rows}) == [1.0, 1.5, 2.0]
    for r in camp.rows:
        assert r.scene.e == 0.3  # 0.30000000000000004 went through its canonical text
        assert "e~0.3_" in r.scene_id
        assert Scene.from_dict(r.scene.to_dict()) == r.scene
        # the identifier spells the scene's own canonical values
        assert f"omega~{canon(r.scene.omega)}_a~{canon(r.scene.a)}_seed~{r.scene.seed}" in r.scene_id
        assert r.scene_id.startswith(f"reference/N~{r.scene.N}_e~0.3_e_wall~")


def test_e_wall_tied_to_e_and_points():
    c = cfg(grids=[{"name": "g", "N": 8, "e": [0.5, 0.9], "e_wall": "e",
                    "points": [{"omega": 1.0, "a": 2.0}, {"omega": 1.2, "a": 3.0}]}])
    camp = C.load_campaign(c, SCHEMA)
    assert len(camp.rows) == 4
    assert all(r.scene.e == r.scene.e_wall for r in camp.rows)
    assert {(r.scene.omega, r.scene.a) for r in camp.rows} == {(1.0, 2.0), (1.2, 3.0)}


def test_identical_scenes_from_two_grids_run_once_and_irrelevant_settings_are_reset():
    c = cfg(grids=[
        {"name": "a", "N": 8, "omega": 1.0, "a": 2.0},
        {"name": "b", "N": 8, "omega": [1.0, 1.1], "a": 2.0, "solver": ["reference", "lammps"],
         "lammps_kn": [1.0e5, 1.0e6]},
    ])
    camp = C.load_campaign(c, SCHEMA)
    ids = [r.scene_id for r in camp.rows]
    assert len(ids) == len(set(ids))
    # reference rows ignore lammps_kn: 2 omegas; lammps rows: 2 omegas x 2 kn
    assert len(camp.ids("reference")) == 2
    assert len(camp.ids("lammps")) == 4
    shared = camp.by_id["reference/N~8_e~0.95_e_wall~0.95/omega~1_a~2_seed~1"]
    assert set(shared.grids) == {"a", "b"}
    assert all("lammps_kn" not in i for i in camp.ids("reference"))
    kn = {i for i in camp.ids("lammps") if "lammps_kn~1000000" in i}
    assert len(kn) == 2  # the non-base stiffness is spelled out; the base one is not


def test_identifiers_are_injective_and_stable_when_grids_are_added():
    g1 = {"name": "g1", "N": 8, "omega": [1.0, 1.1], "a": [2.0, 3.0]}
    g2 = {"name": "g2", "N": 8, "omega": 1.0, "a": 2.0, "measure": [2, 4], "seed": [1, 2],
          "reference_tc": [1e-4, 1e-3]}
    one = C.load_campaign(cfg(grids=[g1]), SCHEMA)
    two = C.load_campaign(cfg(grids=[g1, g2]), SCHEMA)
    assert set(one.ids()) <= set(two.ids())
    for sid in one.ids():
        assert one.by_id[sid].scene == two.by_id[sid].scene
    # two different scenes never share an identifier
    scenes = {}
    for r in two.rows:
        assert r.scene_id not in scenes
        scenes[r.scene_id] = r.scene
    assert len(set(map(repr, scenes.values()))) == len(scenes)
    assert any("measure~4" in s and "reference_tc~0.001" in s for s in two.ids())


def test_map_slices_need_two_omegas_and_two_amplitudes():
    c = cfg(grids=[{"name": "m", "use": ["maps"], "N": [8, 10], "omega": [1.0, 1.1], "a": [2.0, 3.0]},
                   {"name": "line", "use": ["maps"], "N": 12, "omega": [1.0, 1.1], "a": 2.0}])
    camp = C.load_campaign(c, SCHEMA)
    assert camp.map_slices() == ["N~8_e~0.95_e_wall~0.95", "N~10_e~0.95_e_wall~0.95"]


@pytest.mark.parametrize("mutate, key", [
    (lambda c: c.update(bogus=1), "bogus"),
    (lambda c: c["base"].update(omega="fast"), "base.omega"),
    (lambda c: c["base"].update(Nbeads=3), "base.Nbeads"),
    (lambda c: c["grids"][0].update(omega=[1.0, "x"]), "grids[0].omega"),
    (lambda c: c["grids"][0].update(kn=1e5), "grids[0].kn"),
    (lambda c: c["grids"][0].update(N=3), "grids[0].N"),
    (lambda c: c["grids"][0].update(e=1.5), "grids[0].e"),
    (lambda c: c["grids"][0].update(reference_tc=-1.0), "grids[0].reference_tc"),
    (lambda c: c["grids"][0].update(use=["pictures"]), "grids[0].use[0]"),
    (lambda c: c.pop("grids"), "grids"),
    (lambda c: c.update(campaign="a/b"), "campaign"),
    (lambda c: c["base"].update(reference={"tc": 1e-3, "speed": 2}), "base.reference.speed"),
    (lambda c: c["base"].update(effects=["gravity", "plate", "normal", "magic"]), "base.effects[3].name"),
    (lambda c: c["grids"][0].update(measure=0.1, samples_per_period=10), "grids[0]"),
    (lambda c: c.update(trajectories=[{"omega": -1}]), "trajectories[0].omega"),
])
def test_bad_keys_and_values_are_named(mutate, key):
    c = cfg()
    mutate(c)
    with pytest.raises(SceneError) as info:
        C.load_campaign(c, SCHEMA)
    msg = str(info.value)
    assert key in msg, msg
    assert "allowed" in msg


# --------------------------------------------------------------------------- records


def test_atomic_write_leaves_no_partial_file(tmp_path, monkeypatch):
    target = tmp_path / "x" / "result.json"

    class Boom(Exception):
        pass

    def bad_fsync(fd):
        raise Boom()

    import analysis.io as aio

    monkeypatch.setattr(aio.os, "fsync", bad_fsync)
    with pytest.raises(Boom):
        C.write_json_atomic(target, {"status": "ok"})
    assert not target.exists()
    assert list(target.parent.iterdir()) == []


def _record(scene, status, scene_id="reference/x", **res):
    """A record as execute_scene writes it (through the one record builder)."""
    prov = {"attempt": 1, "git_revision": "abc", "git_dirty": False, "host": "h", "pid": 1,
            "started_at": "then", "finished_at": "now", "wall_seconds": 0.6, "cpu_seconds": 0.5}
    result = error = None
    if status == "ok":
        result = {"beta": 0.5, "beta_err": 0.01, "beta_stat_err": 0.02, "beta_total_err": 0.0224,
                  "lambda": 12.566, "lambda_err": 0.5, "regime": "irregular", "events": 100,
                  "wall_seconds": 0.4, "method": "exact", "versions": {"numpy": "x"}, "solver": scene.solver,
                  "n_samples": 20, "fit_error": None,
                  "zbar": [0.5] * scene.N, "sigma": [0.1] * scene.N, "zbar_err": [0.01] * scene.N,
                  "sigma_err": [0.01] * scene.N, **res}
    else:
        error = {"type": "SimulationError", "message": "budget exhausted at event 3", "traceback": "tb"}
        prov["failure_id"] = "0001"
    return C.records.make_record(status=status, campaign="t", scene_id=scene_id, scene=scene, result=result,
                                 error=error, provenance=prov)


def _scene():
    return Scene.from_dict({"N": 8, "transient": 1, "measure": 2, "samples_per_period": 10})


def test_a_record_splits_physics_from_provenance_and_checks_itself(tmp_path):
    s = _scene()
    rec = _record(s, "ok")
    assert rec["record"] == C.records.RECORD_FORMAT
    # the solver's timing keys are provenance, not physics
    assert "wall_seconds" not in rec["result"] and "versions" not in rec["result"]
    assert rec["provenance"]["timing"] == {"wall_seconds": 0.4, "versions": {"numpy": "x"}}
    p = tmp_path / "result.json"
    C.write_json_atomic(p, rec)
    got, problem, _ = C.inspect_record(p, s, "reference/x")
    assert problem is None and got == json.loads(json.dumps(rec))
    # provenance may change freely: the physics checksum does not cover it
    other = _record(s, "ok")
    other["provenance"].update(host="elsewhere", wall_seconds=9.0)
    assert other["physics_sha256"] == rec["physics_sha256"]


@pytest.mark.parametrize("damage, problem", [
    (lambda p, rec: p.write_text(p.read_text()[: len(p.read_text()) // 2]), "garbled"),      # truncated
    (lambda p, rec: p.write_bytes(b"\x00\xff\xfe garbage \x89PNG"), "garbled"),              # garbled
    (lambda p, rec: p.unlink(), "missing"),                                                  # deleted file
    (lambda p, rec: __import__("shutil").rmtree(p.parent), "missing"),                      # deleted folder
    (lambda p, rec: p.write_text('{"status": "ok"}'), "invalid"),                            # incomplete
    (lambda p, rec: p.write_text(json.dumps({**rec, "result": {"beta": 0.5}})), "invalid"),   # result replaced
    (lambda p, rec: p.write_text(json.dumps({**rec, "result": {**rec["result"], "beta": 0.7}})), "tampered"),
    (lambda p, rec: p.write_text(json.dumps({**rec, "result": {**rec["result"], "zbar": [0.5]},
                                             "physics_sha256": C.physics_checksum(
                                                 {**rec, "result": {**rec["result"], "zbar": [0.5]}})})),
     "incomplete"),                                                                          # too few beads
    (lambda p, rec: p.write_text("[1, 2, 3]"), "invalid"),
])
def test_damaged_records_are_refused_with_the_reason(tmp_path, damage, problem):
    s = _scene()
    rec = _record(s, "ok")
    p = tmp_path / "reference" / "x" / "result.json"
    C.write_json_atomic(p, rec)
    damage(p, rec)
    got, why, detail = C.inspect_record(p, s, "reference/x")
    assert got is None and why == problem, (why, detail)
    assert C.read_result(p) is None
    assert detail


def test_stale_record_is_refused_and_quarantine_moves_never_deletes(tmp_path):
    s = _scene()
    p = tmp_path / "result.json"
    C.write_json_atomic(p, _record(s, "ok"))
    assert C.inspect_record(p, s.replace(measure=3), "reference/x")[1] == "stale"
    assert C.inspect_record(p, s, "reference/y")[1] == "stale"
    before = p.read_bytes()
    reason = C.quarantine(p, "stale", "made for another scene")
    assert not p.exists()
    moved = json.loads(reason.read_text())["moved_to"]
    assert Path(moved).read_bytes() == before  # moved aside byte for byte
    assert json.loads(reason.read_text())["problem"] == "stale"
    assert len(C.records.quarantine_history(p)) == 1


def test_batch_token_changes_only_after_a_failure_or_a_damaged_record(tmp_path):
    s = _scene()
    p = tmp_path / "a" / "result.json"
    q = tmp_path / "b" / "result.json"
    assert C.batch_token([p, q]) == "new"
    C.write_json_atomic(p, _record(s, "ok"))
    C.write_json_atomic(q, _record(s, "ok"))
    assert C.batch_token([p, q]) == "new"  # finished first time: the token it started with

    def fail(path, fid):
        rec = _record(s, "failed")
        rec["provenance"]["failure_id"] = fid
        C.write_json_atomic(path.parent / "failures" / f"{fid}.json", rec)
        C.write_json_atomic(path, rec)

    fail(q, "0001")
    t1 = C.batch_token([p, q])
    assert t1 != "new"  # a failure: a new token, so Snakemake reruns the batch
    assert C.batch_token([p, q], retry_failed=False) == "new"  # ... unless retries are off
    fail(q, "0002")  # the retry failed again
    t2 = C.batch_token([p, q])
    assert t2 not in (t1, "new")
    assert C.batch_token([p, q], retry_failed=False) == t1
    C.write_json_atomic(q, _record(s, "ok"))
    assert C.batch_token([p, q]) == t2  # the retry finished: stable from now on
    # a damaged record moved aside changes the token once; a dry run sees the same change coming
    pending = C.batch_token([p, q], pending={str(p): "garbled"})
    assert pending != t2
    C.quarantine(p, "garbled", "x")
    t3 = C.batch_token([p, q])
    assert t3 not in (t2,) and C.batch_token([p, q]) == t3
    assert C.failure_history(q) == ["0001", "0002"]


def test_check_campaign_reads_only_and_gives_the_token_the_batch_job_leaves(tmp_path):
    """check_campaign (every Snakemake parse) moves nothing; the token it gives a batch with damaged
    records is the one the batch has after its first step has moved them aside, so the batch runs
    once."""
    c = cfg(grids=[{"name": "g", "N": 8, "omega": [1.0, 1.1, 1.2], "a": 2.0}])
    camp = C.load_campaign(c, SCHEMA)
    ids = [r.scene_id for r in camp.rows]
    scenes = {r.scene_id: r.scene for r in camp.rows}
    cdir = tmp_path / "t"
    key = "reference-000000000000"
    for r in camp.rows:
        C.write_json_atomic(cdir / r.scene_id / "result.json", _record(r.scene, "ok", r.scene_id))
    listing = {sid: {"file_sha256": hashlib.sha256((cdir / sid / "result.json").read_bytes()).hexdigest()}
               for sid in ids}
    C.records.write_listing(cdir / "batches" / key, listing)
    batches = [(key, ids)]
    tokens, damaged = C.check_campaign(batches, scenes, cdir)
    assert damaged == [] and tokens == {key: "new"}
    (cdir / ids[0] / "result.json").write_text("{")  # truncated
    (cdir / ids[1] / "result.json").unlink()  # deleted
    edited = json.loads((cdir / ids[2] / "result.json").read_text())
    edited["result"]["beta"] = 0.123  # an edit with its checksum recomputed: valid, but not what the batch wrote
    edited["physics_sha256"] = C.physics_checksum(edited)
    C.write_json_atomic(cdir / ids[2] / "result.json", edited)
    before = sorted(p for p in tmp_path.rglob("*"))
    pending, dmg = C.check_campaign(batches, scenes, cdir)
    assert {(d[0], d[1]) for d in dmg} == {(ids[0], "garbled"), (ids[1], "missing"), (ids[2], "changed")}
    assert sorted(p for p in tmp_path.rglob("*")) == before  # nothing moved or written
    assert pending[key] != "new" and C.check_campaign(batches, scenes, cdir)[0] == pending
    for sid, problem, detail in dmg:  # what the batch job does first
        C.quarantine(cdir / sid / "result.json", problem, detail)
    assert [d[1] for d in C.check_campaign(batches, scenes, cdir)[1]] == ["missing"] * 3  # listed, not there
    assert list((cdir / ids[0] / "quarantine").glob("*-result.json"))  # kept, not deleted
    for r in camp.rows:  # ... then it recomputes them and lists what it wrote
        C.write_json_atomic(cdir / r.scene_id / "result.json", _record(r.scene, "ok", r.scene_id))
    C.records.write_listing(cdir / "batches" / key, {
        sid: {"file_sha256": hashlib.sha256((cdir / sid / "result.json").read_bytes()).hexdigest()} for sid in ids})
    after, dmg2 = C.check_campaign(batches, scenes, cdir)
    assert dmg2 == [] and after == pending  # the token the batch ran with: it is not rerun again
    # a batch that never finished (no listing): a missing record is just not computed yet
    (cdir / "batches" / key / "checksums.json").unlink()
    assert C.check_campaign(batches, scenes, cdir)[1] == []


def test_aggregate_marks_failed_missing_and_stale_scenes(tmp_path):
    c = cfg(grids=[{"name": "g", "N": 8, "omega": [1.0, 1.1, 1.2, 1.3, 1.4], "a": 2.0}])
    camp = C.load_campaign(c, SCHEMA)
    rows = camp.rows
    C.write_json_atomic(C.result_path(tmp_path, "t", rows[0].scene_id), _record(rows[0].scene, "ok", rows[0].scene_id))
    C.write_json_atomic(C.result_path(tmp_path, "t", rows[1].scene_id),
                        _record(rows[1].scene, "failed", rows[1].scene_id))
    C.write_json_atomic(C.result_path(tmp_path, "t", rows[2].scene_id),
                        _record(rows[2].scene.replace(measure=3), "ok", rows[2].scene_id))
    C.write_json_atomic(C.result_path(tmp_path, "t", rows[4].scene_id), {"status": "ok"})
    scenes, profiles = C.aggregate(camp, tmp_path)
    st = dict(zip(scenes["scene_id"], scenes["status"]))
    assert [st[r.scene_id] for r in rows] == ["ok", "failed", "stale", "missing", "invalid"]
    failed = scenes[scenes["status"] == "failed"].iloc[0]
    assert "budget exhausted" in failed["error"]
    for k in ("beta", "beta_total_err", "lambda"):
        assert failed[k] is None or math.isnan(failed[k])  # never 0
    ok = scenes[scenes["status"] == "ok"].iloc[0]
    assert ok["beta"] == 0.5 and ok["git_revision"] == "abc" and ok["seed"] == 1
    assert json.loads(ok["versions"]) == {"numpy": "x"}
    assert json.loads(ok["scene"]) == json.loads(json.dumps(rows[0].scene.to_dict(), sort_keys=True))
    assert len(profiles) == 8 and set(profiles["scene_id"]) == {rows[0].scene_id}


# --------------------------------------------------------------------------- maps


def test_local_maxima_need_to_stand_above_the_error_bars():
    beta = np.full((5, 5), 1.0)
    beta[2, 2] = 1.5
    err = np.full((5, 5), 0.1)
    is_max, edge = M.local_maxima(beta, err, size=3, n_sigma=1.0)
    assert is_max[2, 2] and is_max.sum() == 1 and not edge[2, 2]
    err[2, 2] = 0.45  # 1.5 - 0.45 = 1.05 < 1.0 + 0.1: not above the bars
    is_max, _ = M.local_maxima(beta, err, size=3, n_sigma=1.0)
    assert not is_max.any()
    is_max, _ = M.local_maxima(beta, err, size=3, n_sigma=0.0)
    assert is_max[2, 2]
    beta[2, 3] = np.nan  # an unknown neighbour blocks the maximum
    is_max, _ = M.local_maxima(beta, np.full((5, 5), 0.01), size=3, n_sigma=1.0)
    assert not is_max[2, 2]


def test_local_maxima_on_edge_are_flagged():
    beta = np.zeros((4, 4))
    beta[0, 1] = 1.0
    is_max, edge = M.local_maxima(beta, np.zeros((4, 4)))
    assert is_max[0, 1] and edge[0, 1]


def test_nearest_regular_branch():
    reg = np.array([["T", "irregular", "irregular", "2T"]], dtype=object)
    near = M.nearest_regular(reg)
    assert list(near[0]) == ["T", "T", "2T", "2T"]
    assert M.branch_of("T") == "f/2" and M.branch_of("2T") == "f/4" and M.branch_of("") == "unassigned"


def test_fit_line_recovers_a_line_and_its_x_intercept():
    rng = np.random.default_rng(3)
    x = np.linspace(1.8, 3.0, 25)
    y = 17.0 * x - 30.0 + rng.normal(0, 0.3, x.size)
    f = M.fit_line(x, y, np.full(x.size, 0.3))
    assert abs(f.slope - 17.0) < 3 * f.slope_err
    assert abs(f.x_intercept - 30.0 / 17.0) < 3 * f.x_intercept_err
    # covariance agrees with numpy's (weights 1/sigma, no rescaling of a good fit)
    p, cov = np.polyfit(x, y, 1, w=np.full(x.size, 1 / 0.3), cov="unscaled")
    assert np.allclose([f.slope, f.intercept], p)
    assert np.isclose(f.slope_err, math.sqrt(cov[0, 0]) * max(1.0, math.sqrt(f.chi2_red)))
    # the delta-method error of x0 agrees with Monte Carlo over the fit's own covariance
    draws = rng.multivariate_normal([f.slope, f.intercept],
                                    [[f.slope_err**2, f.cov], [f.cov, f.intercept_err**2]], 20000)
    mc = np.std(-draws[:, 1] / draws[:, 0])
    assert abs(mc - f.x_intercept_err) / mc < 0.05


def _column(gaps, z1=0.6):
    return z1 + np.r_[0.0, np.cumsum(1.0 + np.asarray(gaps, dtype=float))]


def test_two_part_profile_criterion():
    # compact block from bead 2 to bead 8, then a dilated top of 3 beads
    z = _column([0.8, 0.1, 0.2, 0.1, 0.3, 0.2, 0.1, 0.9, 1.5, 2.5])
    tp = M.two_part_profile(z, np.linspace(1, 3, 11))
    assert tp.two_part and tp.n_solid == 7 and tp.upper_gap_mean == pytest.approx((0.9 + 1.5 + 2.5) / 3)
    assert tp.solid_gap_mean == pytest.approx(np.mean([0.1, 0.2, 0.1, 0.3, 0.2, 0.1]))
    # the whole column as one block (resting, cluster motion): no dilated upper part
    block = M.two_part_profile(_column([0.05] * 9))
    assert block.n_solid == 9 and not block.two_part
    # a dilute gas: no solid-like part
    gas = M.two_part_profile(_column([1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5, 6]))
    assert gas.n_solid == 0 and not gas.two_part
    # a top that separates only a little is not dilated
    assert not M.two_part_profile(_column([0.5, 0.1, 0.1, 0.1, 0.1, 0.1, 0.4, 0.45])).two_part
    # settings: bead 1 included, or a stricter solid gap
    assert M.two_part_profile(z, skip_bottom=0).n_solid == 0
    assert M.two_part_profile(z, solid_gap=0.15).n_solid == 2
    # a single dilated bead on top is not an upper part
    assert not M.two_part_profile(_column([0.5, 0.1, 0.1, 0.1, 0.1, 3.0])).two_part


def test_onset_threshold():
    x = [0.1, 0.2, 0.4, 0.8, 1.6]
    assert M.onset(x, [False, False, True, True, True]) == (0.4, 0.2, True, pytest.approx(0.3))
    x_yes, x_no, clean, _ = M.onset(x, [False, True, False, True, True])
    assert (x_yes, x_no, clean) == (0.2, 0.1, False)
    assert math.isnan(M.onset(x, [False] * 5)[0])


# --------------------------------------------------------------------------- one meaning of a config


def test_defaults_come_from_the_schema_and_every_entry_point_resolves_alike(tmp_path, monkeypatch):
    path = REPO / "tests" / "configs" / "fail.yaml"
    one = C.resolve_config([path])
    assert one["retry_failed"] is True and one["batching"]["reference"] == {"max_scenes": 2000}
    assert one["figures"]["trajectories"] == {"periods": 4, "samples_per_period": 100}
    assert one["trajectories"] == []  # nothing merged from the project's config.yaml
    monkeypatch.chdir(tmp_path)
    two = C.resolve_config([path])
    assert one == two
    assert C.resolve_config([]) == C.resolve_config([REPO / "config.yaml"])


def test_scene_table_is_the_same_from_two_working_directories(tmp_path):
    import subprocess

    cfgfile = REPO / "tests" / "configs" / "fail.yaml"
    outs = []
    for cwd in (REPO, tmp_path):
        proc = subprocess.run([sys.executable, "-m", "analysis.campaign", str(cfgfile), "--csv"], cwd=cwd,
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        outs.append(proc.stdout)
    assert outs[0] == outs[1] and outs[0].count("\n") == 4


@pytest.mark.parametrize("name", ["quasi2d", "accuracy", "Accuracy", "quasi2d_wide"])
def test_reserved_campaign_names_are_refused(name):
    with pytest.raises(SceneError) as info:
        C.load_campaign(cfg(campaign=name), SCHEMA)
    assert "campaign" in str(info.value) and "reserved" in str(info.value)


def test_a_campaign_may_not_take_the_quasi2d_results_folder():
    with pytest.raises(SceneError, match="reserved"):
        C.load_campaign(cfg(campaign="cells", quasi2d={"name": "cells"}), SCHEMA)


@pytest.mark.parametrize("key, value", [
    ("target_seconds", 0), ("target_seconds", -5), ("target_seconds", "fast"), ("target_seconds", float("nan")),
    ("cluster_target_seconds", 0), ("reference", {"max_scenes": 0}), ("reference", {"max_scenes": -1}),
    ("lammps", {"max_scenes": 2.5}), ("reference", {"max_scenes": "many"}),
])
def test_bad_batch_sizes_and_targets_are_refused_naming_the_key(key, value):
    with pytest.raises(SceneError) as info:
        C.load_campaign(cfg(batching={key: value}), SCHEMA)
    msg = str(info.value)
    assert f"batching.{key}" in msg and "allowed" in msg, msg


# --------------------------------------------------------------------------- impossible scenes


@pytest.mark.parametrize("grid_extra, base_extra, needle", [
    ({}, {"effects": ["gravity", "plate", "normal", "rotation", {"name": "friction", "mu": 0.5}]}, "friction"),
    ({"solver": "lammps", "e": 0.0, "e_wall": 0.0}, {}, "e"),
    ({"solver": "lammps", "lammps_dt_fraction": 1.0}, {}, "dt"),
    ({"solver": "lammps", "lammps_nprocs": 3}, {}, "nprocs"),
    ({"measure": 1.0e7, "samples_per_period": 100000}, {}, "memory"),
])
def test_impossible_scenes_are_refused_before_any_job_with_the_scene_named(tmp_path, grid_extra, base_extra,
                                                                             needle):
    import subprocess

    c = cfg()
    c["base"].update(base_extra)
    c["grids"][0].update(grid_extra)
    with pytest.raises(SceneError) as info:
        C.load_campaign(c, SCHEMA)
    msg = str(info.value)
    assert "scene " in msg and needle in msg, msg
    # through the command line and Snakemake: one line, nothing written
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(c))
    proc = subprocess.run([sys.executable, "-m", "analysis.campaign", str(path)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and needle in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


# --------------------------------------------------------------------------- batches


def _rows(omegas, N=8, **extra):
    c = cfg(grids=[{"name": "g", "N": N, "omega": omegas, "a": [2.0, 2.5, 3.0], **extra}])
    return C.load_campaign(c, SCHEMA)


def test_batch_keys_are_stable_when_points_are_added_or_grids_reordered():
    settings = {"target_seconds": 0.05, "cluster_target_seconds": 1.0, "cluster": False,
                "reference": {"max_scenes": 1000}, "lammps": {"max_scenes": 1}}
    omegas = [round(0.8 + 0.01 * k, 2) for k in range(40)]
    old = C.plan_batches(_rows(omegas).rows, settings)
    assert 3 <= len(old) < 60
    assert sorted(i for b in old for i in b.scene_ids) == sorted(_rows(omegas).ids())
    new = C.plan_batches(_rows(omegas[:20] + [0.805] + omegas[20:]).rows, settings)
    kept = {b.key for b in old} & {b.key for b in new}
    assert len(kept) >= len(old) - 2  # only the batch the new point falls into changes
    rev = C.plan_batches(list(reversed(_rows(omegas).rows)), settings)
    assert [b.key for b in rev] == [b.key for b in old]  # the config's order does not matter
    # a scene that changes (same identifier, another base) changes its batch's key
    c = cfg(grids=[{"name": "g", "N": 8, "omega": omegas, "a": [2.0, 2.5, 3.0]}])
    c["base"]["transient"] = 2
    assert not {b.key for b in C.plan_batches(C.load_campaign(c, SCHEMA).rows, settings)} & {b.key for b in old}


def test_batches_follow_the_cost_estimate_and_lammps_is_one_job_per_scene():
    settings = {"target_seconds": 30, "cluster_target_seconds": 240, "cluster": False,
                "reference": {"max_scenes": 2000}, "lammps": {"max_scenes": 1}}
    camp = _rows([round(0.8 + 0.01 * k, 2) for k in range(30)], solver=["reference", "lammps"])
    batches = C.plan_batches(camp.rows, settings)
    lam = [b for b in batches if b.solver == "lammps"]
    assert len(lam) == len(camp.ids("lammps")) and all(len(b.scene_ids) == 1 for b in lam)
    ref = [b for b in batches if b.solver == "reference"]
    assert len(ref) <= 3 and sum(len(b.scene_ids) for b in ref) == 90
    # dense columns cost far more per period than fluid ones
    fluid = Scene.from_dict({"N": 10, "e": 0.95, "e_wall": 0.95})
    dense = Scene.from_dict({"N": 20, "e": 0.5, "e_wall": 0.5})
    assert C.estimate_seconds(dense) > 100 * C.estimate_seconds(fluid)
    longer = fluid.replace(measure=2 * fluid.measure)
    assert C.estimate_seconds(longer) > C.estimate_seconds(fluid)


def test_ten_thousand_reference_scenes_make_at_most_a_hundred_cluster_jobs():
    settings = C.resolve_config([REPO / "config.yaml"])["batching"]
    c = cfg(grids=[{"name": "g", "N": 10, "omega": {"start": 0.8, "stop": 1.3, "num": 100},
                    "a": {"start": 1.5, "stop": 5.0, "num": 100}}])
    c["base"].update(transient=100, measure=400, samples_per_period=20)
    camp = C.load_campaign(c, SCHEMA)
    assert len(camp.rows) == 10_000
    cluster = C.plan_batches(camp.rows, settings, cluster=True)
    local = C.plan_batches(camp.rows, settings)
    assert len(cluster) <= 100 and len(local) <= len(camp.rows) / 10
    res = [C.batch_resources(b, {"runtime": 30, "mem_mb": 1000}) for b in cluster]
    assert all(r["runtime"] >= 30 for r in res)


def test_one_scene_that_raises_does_not_lose_its_batch_mates(tmp_path, monkeypatch):
    camp = _rows([1.0, 1.1])
    import analysis.campaign.execute as E

    real = E._run_solver
    calls = []

    def flaky(scene, wd, progress):
        calls.append(scene.omega)
        if scene.omega == 1.1 and scene.a == 2.5:
            raise MemoryError("out of memory in one scene")  # not a solver error: a crash
        return real(scene, wd, progress)

    monkeypatch.setattr(E, "_run_solver", flaky)
    items = [{"scene_id": r.scene_id, "scene": r.scene.to_dict()} for r in camp.rows]
    manifest = tmp_path / "batches" / "b" / "manifest.json"
    summary = C.run_batch(items, tmp_path, manifest, campaign="t", batch="b")
    st = {e["scene_id"]: e["status"] for e in summary["scenes"]}
    assert sorted(st.values()) == ["failed"] + ["ok"] * 5
    assert summary["computed"] == 6 and manifest.exists()
    # a rerun computes nothing that is there; with retry it retries the failed one only
    again = C.run_batch(items, tmp_path, manifest, campaign="t", batch="b", retry_failed=False)
    assert again["computed"] == 0 and again["kept"] == 6
    monkeypatch.setattr(E, "_run_solver", real)
    retry = C.run_batch(items, tmp_path, manifest, campaign="t", batch="b")
    assert retry["computed"] == 1 and all(e["status"] == "ok" for e in retry["scenes"])


def test_physics_part_is_byte_identical_across_reruns(tmp_path):
    from analysis.campaign.records import canonical_bytes, physics_of

    camp = _rows([1.0])
    r = camp.rows[0]
    recs = []
    for k in range(2):
        out = tmp_path / str(k) / "result.json"
        C.execute_scene(r.scene.to_dict(), out, campaign="t", scene_id=r.scene_id, progress=False)
        recs.append(json.loads(out.read_text()))
    assert canonical_bytes(physics_of(recs[0])) == canonical_bytes(physics_of(recs[1]))
    assert recs[0]["physics_sha256"] == recs[1]["physics_sha256"]
    assert recs[0]["provenance"]["started_at"] and recs[0]["provenance"]["pid"] == os.getpid()


# --------------------------------------------------------------------------- --aggregate


def test_aggregate_on_a_path_without_the_campaign_is_an_error(tmp_path):
    import subprocess

    proc = subprocess.run([sys.executable, "-m", "analysis.campaign", str(REPO / "tests/configs/fail.yaml"),
                           "--aggregate", str(tmp_path / "nowhere")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "no campaign 'fail'" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "nowhere").exists()


def test_aggregate_into_a_read_only_directory_is_one_line(tmp_path, monkeypatch, capsys):
    import errno

    import analysis.io as aio
    from analysis.campaign.cli import main

    camp = C.load_campaign(C.resolve_config([REPO / "tests/configs/fail.yaml"]))
    r = camp.rows[0]
    C.write_json_atomic(C.result_path(tmp_path, "fail", r.scene_id), _record(r.scene, "ok", r.scene_id))
    (tmp_path / "fail").chmod(0o555)

    def refuse(path, *a, **k):  # what a read-only directory does (also for root, who ignores the mode)
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(aio, "write_csv_atomic", refuse)
    try:
        code = main([str(REPO / "tests/configs/fail.yaml"), "--aggregate", str(tmp_path)])
    finally:
        (tmp_path / "fail").chmod(0o755)
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "cannot write" in err and "Permission denied" in err
    assert not (tmp_path / "fail" / "campaign.csv").exists()


def test_local_runs_deal_small_campaigns_to_every_core():
    from analysis.campaign.batches import MIN_LOCAL_TARGET, local_ways

    assert local_ways(30.0, 1000.0, 2) == 1  # plenty of work: cut at the configured target
    assert local_ways(30.0, 240.0, 2) == 1  # four targets per core: cut at the target
    assert local_ways(30.0, 100.0, 2) == 4  # two rounds of one batch per core
    assert local_ways(30.0, 40.0, 2) == 2  # less than a target per core: one batch per core
    assert local_ways(30.0, 100.0, None) == 1 and local_ways(30.0, 10.0, 1) == 1  # cluster, CLI, one core
    assert local_ways(30.0, 1.5 * MIN_LOCAL_TARGET, 8) == 2  # no batch of less work than the floor
    assert local_ways(30.0, 1e-6, 8) == 1
    settings = {"target_seconds": 1000, "cluster_target_seconds": 240, "cluster": False,
                "reference": {"max_scenes": 2000}, "lammps": {"max_scenes": 1}}
    c = cfg(grids=[{"name": "g", "N": 20, "e": 0.6, "e_wall": "e", "omega": [0.9, 1.0, 1.1, 1.2],
                    "a": [2.0, 2.5, 3.0, 3.5, 4.0]}])
    c["base"].update(transient=100, measure=400)
    camp = C.load_campaign(c, SCHEMA)
    assert 100 < sum(C.estimate_seconds(r.scene) for r in camp.rows) < 1000
    coarse = C.plan_batches(camp.rows, settings)
    fine = C.plan_batches(camp.rows, settings, cores=2)
    assert len(coarse) == 1 and len(fine) >= 2


def test_a_failed_trajectory_is_retried_when_retry_failed(tmp_path):
    """A trajectory that fails writes a '# failed:' CSV and keeps the failure, which changes its
    attempt token (so the next start reruns it) unless retry_failed is off."""
    out = tmp_path / "trajectories" / "t" / "trajectory.csv"
    assert C.attempt_token(out) == "new"
    scene = Scene.from_dict({"N": 8, "transient": 1, "measure": 2, "samples_per_period": 10,
                             "reference": {"max_events_per_period": 1}})
    assert C.execute_trajectory(scene.to_dict(), out, progress=False) is False
    assert out.read_text().startswith("# failed: SimulationError")
    t1 = C.attempt_token(out)
    assert t1 != "new" and C.attempt_token(out, retry_failed=False) == "new"
    ok = scene.replace(reference=scene.reference.__class__())
    assert C.execute_trajectory(ok.to_dict(), out, progress=False) is True
    assert C.attempt_token(out) == t1  # the retry finished: stable from now on


def test_status_counts_the_scenes_done(tmp_path):
    from analysis.campaign.cli import main

    camp = C.load_campaign(C.resolve_config([REPO / "tests/configs/fail.yaml"]))
    r = camp.rows[0]
    C.write_json_atomic(C.result_path(tmp_path, "fail", r.scene_id), _record(r.scene, "ok", r.scene_id))
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main([str(REPO / "tests/configs/fail.yaml"), "--status", str(tmp_path)]) == 0
    assert "1/3 scenes done" in buf.getvalue()


def test_resources_come_from_the_estimate_calibrated_on_benchmark_files(tmp_path):
    from analysis.campaign.batches import Batch

    small = Batch("reference-000000000001", "reference", ("a",), 10.0, 1, 10)
    big = Batch("reference-000000000002", "reference", ("b",), 3000.0, 1, 5000)
    floor = {"runtime": 30, "mem_mb": 1000}
    assert C.batch_resources(small, floor) == {"runtime": 30, "mem_mb": 1000}  # the config's floor
    r = C.batch_resources(big, floor)
    assert r["runtime"] == math.ceil((3 * 3000 + 60) / 60) and r["mem_mb"] == 300 + 2 * 5000
    assert C.batch_resources(big, floor, factor=2.0)["runtime"] > r["runtime"]
    # calibration: measured / model seconds of batches that computed all their scenes
    for key, est, measured, kept in [("reference-aaaaaaaaaaaa", 10.0, 20.0, 0),
                                     ("reference-bbbbbbbbbbbb", 10.0, 40.0, 0),
                                     ("reference-cccccccccccc", 10.0, 30.0, 0),
                                     ("reference-dddddddddddd", 10.0, 1.0, 5)]:  # mostly kept: not a measure
        d = tmp_path / key
        C.write_json_atomic(d / "manifest.json", {"computed": 1, "kept": kept})
        (d / "benchmark.tsv").write_text(f"s\th:m:s\n{measured}\t0:00:{int(measured):02d}\n")
    est = {"reference-aaaaaaaaaaaa": 10.0, "reference-bbbbbbbbbbbb": 10.0, "reference-cccccccccccc": 10.0,
           "reference-dddddddddddd": 10.0, "reference-eeeeeeeeeeee": 10.0}
    assert C.calibration(tmp_path, est) == {"reference": 3.0}
    assert C.calibration(tmp_path / "none", est) == {}
