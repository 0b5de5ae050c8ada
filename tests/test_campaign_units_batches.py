"""analysis.campaign.batches in process: the cost model (its documented formula), the hash that
decides the cuts, batch keys, the cutting rule itself (every batch checked against the rule in
the module docstring), stability when a point is added or the rows reordered, local targets,
calibration from benchmark files and job resources."""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass

import pytest

from analysis.campaign import batches as B
from analysis.io import write_json_atomic
from analysis.scene import Scene


@dataclass(frozen=True)
class R:  # a row as plan_batches needs it
    scene_id: str
    scene: Scene


def S(**kw) -> Scene:
    return Scene.from_dict(kw)


# --------------------------------------------------------------------------- cost model


def test_events_per_period_follows_its_fit():
    s = S(N=10, e=0.95, e_wall=0.9)  # N (1 - min(e, e')) = 1.0
    assert B.events_per_period(s) == pytest.approx(10 ** (1.8 + 0.55 * 1.0), rel=1e-12)
    s = S(N=20, e=0.8, e_wall=0.9)  # min is e: N (1 - e) = 4; times N / 10 = 2
    assert B.events_per_period(s) == pytest.approx(10 ** (1.8 + 0.55 * 4.0) * 2, rel=1e-12)
    dense = S(N=100, e=0.5, e_wall=0.5)  # capped at 2.5e5 N / 10
    assert B.events_per_period(dense) == pytest.approx(2.5e5 * 10, rel=1e-12)
    tc = S(N=10, e=0.95, e_wall=0.95, reference={"regularization": "tc"})
    assert B.events_per_period(tc) == pytest.approx(10 * 10 ** (1.8 + 0.55 * 0.5), rel=1e-12)
    none = S(N=10, e=0.95, e_wall=0.95, reference={"regularization": "none"})
    assert B.events_per_period(none) == pytest.approx(10 ** (1.8 + 0.55 * 0.5), rel=1e-12)
    # stepped: at least one event per step
    st = S(N=10, e=0.95, e_wall=0.95, omega=1.0, reference={"method": "stepped", "dt": 1e-3})
    assert B.events_per_period(st) == pytest.approx(2 * math.pi / 1e-3, rel=1e-12)
    coarse = S(N=10, e=0.95, e_wall=0.95, omega=1.0, reference={"method": "stepped", "dt": 0.1})
    assert B.events_per_period(coarse) == pytest.approx(10 ** (1.8 + 0.55 * 0.5), rel=1e-12)
    # stepped with tc: the stepped rule, not the tc factor
    st_tc = S(N=10, omega=1.0, reference={"method": "stepped", "dt": 1e-3, "regularization": "tc"})
    assert B.events_per_period(st_tc) == pytest.approx(2 * math.pi / 1e-3, rel=1e-12)


def test_estimate_seconds_reference_formula():
    s = S(N=10, e=0.95, e_wall=0.95, transient=100, measure=400, samples_per_period=20)
    ev = 10 ** (1.8 + 0.55 * 0.5)
    expected = 8e-3 + 500 * (1.5e-5 + 7e-8 * ev) + 3.5e-8 * (10 * 400 * 20)
    assert B.estimate_seconds(s) == pytest.approx(expected, rel=1e-12)
    assert 0.01 < expected < 0.05  # the docstring's measurement: ~0.02 s


def test_estimate_seconds_lammps_formula():
    s = S(N=10, solver="lammps", omega=1.0, transient=10, measure=20, samples_per_period=10,
          lammps={"kn": 2e4, "dt_fraction": 40.0, "nprocs": 2})
    t_c = math.pi / math.sqrt(2 * 2e4)
    steps = 30 * (2 * math.pi) * 40.0 / t_c
    expected = 2.0 + steps * (2e-7 + 2.5e-8 * 10) / 2 + 1e-7 * (10 * 20 * 10)
    assert B.estimate_seconds(s) == pytest.approx(expected, rel=1e-12)
    one = s.replace(lammps={"nprocs": 1})
    assert B.estimate_seconds(one) == pytest.approx(2.0 + steps * (2e-7 + 2.5e-8 * 10) + 1e-7 * 2000, rel=1e-12)


def test_sample_memory_estimate():
    s = S(N=10, measure=400, samples_per_period=50)
    assert B.sample_mem_mb(s) == math.ceil(32 * 10 * 400 * 50 / 2**20) == 7
    assert B.sample_mem_mb(S(N=6, measure=2, samples_per_period=1)) == 1  # rounded up, never 0
    # four float64 copies: 2**15 samples are exactly 1 MiB, one more sample rounds up to 2
    assert B.sample_mem_mb(S(N=8, measure=64, samples_per_period=64)) == 1
    assert B.sample_mem_mb(S(N=8, measure=65, samples_per_period=64)) == 2


def test_unit_hash_is_the_documented_sha256_fraction():
    for text in ("abc", "reference/N~8", ""):
        h = int(hashlib.sha256(text.encode()).hexdigest()[:13], 16)
        assert B._unit(text) == h / 16**13
        assert 0.0 <= B._unit(text) < 1.0


def test_batch_key_is_a_hash_of_ids_and_scenes_in_order():
    a, b = ("r/a", {"N": 8, "x": [1, 2]}), ("r/b", {"N": 9})
    h = hashlib.sha256()
    for sid, sc in (a, b):
        h.update(sid.encode() + b"\0" + json.dumps(sc, sort_keys=True).encode() + b"\n")
    assert B.batch_key("reference", [a, b]) == "reference-" + h.hexdigest()[:12]
    assert B.batch_key("lammps", [a, b]) == "lammps-" + h.hexdigest()[:12]
    assert B.batch_key("reference", [b, a]) != B.batch_key("reference", [a, b])
    assert B.batch_key("reference", [("r/a", {"x": [1, 2], "N": 8}), b]) == B.batch_key("reference", [a, b])
    # the separators matter: ("ab", {}) and ("a", ...) never collide by concatenation
    assert B.batch_key("reference", [("r/a", {"N": 8})]) != B.batch_key("reference", [("r/a", {"N": 9})])


# --------------------------------------------------------------------------- local targets


def test_local_ways_deals_small_campaigns_to_the_cores():
    assert B.MIN_LOCAL_TARGET == 2.0 and B.DEAL_ROUNDS == 4
    assert B.local_ways(30.0, 10.0, None) == 1
    assert B.local_ways(30.0, 10.0, 0) == 1
    assert B.local_ways(30.0, 10.0, 1) == 1  # one core: nothing to share
    assert B.local_ways(30.0, 59.9, 2) == 2  # under one target per core: one batch per core
    assert B.local_ways(30.0, 4.0, 8) == 2  # ... but none of less work than the floor: ceil(4 / 2)
    assert B.local_ways(30.0, 4.1, 8) == 3
    assert B.local_ways(30.0, 0.0, 8) == 1
    assert B.local_ways(30.0, 60.0, 2) == 2  # one target per core: one round
    assert B.local_ways(30.0, 60.1, 2) == 4  # rounds of one batch per core, none above a target
    assert B.local_ways(30.0, 239.9, 2) == 8
    assert B.local_ways(30.0, 240.0, 2) == 1  # DEAL_ROUNDS targets per core: cut at the target
    assert B.local_ways(10.0, 100.0, 3) == 12
    # exactly one target per core is a round, not the floor rule (they differ for a target below the floor)
    assert B.local_ways(1.0, 2.0, 2) == 2 and B.local_ways(1.0, 1.99, 2) == 1


# --------------------------------------------------------------------------- the cuts


def rows_of(n, **kw):
    out = []
    for k in range(n):
        kw = {"N": 8, "transient": 10, "measure": 40, "samples_per_period": 10, **kw}
        s = S(omega=round(0.8 + 0.01 * k, 2), **kw)
        out.append(R(f"reference/N~{s.N}/omega~{s.omega}", s))
    return out


def assert_follows_the_rule(batches, rows, target, limit):
    """Every batch: its scenes in identifier order, its estimate the sum of the scene costs, and it
    ended exactly where the documented rule ends it (or at the end of the rows)."""
    ordered = sorted(rows, key=lambda r: r.scene_id)
    assert [i for b in batches for i in b.scene_ids] == [r.scene_id for r in ordered]
    by_id = {r.scene_id: r for r in rows}
    for j, b in enumerate(batches):
        cost = 0.0
        for k, sid in enumerate(b.scene_ids):
            sc = by_id[sid].scene
            c = B.estimate_seconds(sc)
            cost += c
            natural = cost >= target / 2 and B._unit(sid + json.dumps(sc.to_dict(), sort_keys=True)) < 2 * c / target
            cut = k + 1 >= limit or cost >= 2 * target or natural
            last = k == len(b.scene_ids) - 1
            assert cut == last or (last and j == len(batches) - 1), (j, k)
        assert b.estimate == pytest.approx(cost, rel=1e-12)
        items = [(sid, by_id[sid].scene.to_dict()) for sid in b.scene_ids]
        assert b.key == B.batch_key(b.solver, items)
        assert b.mem_mb == max(B.sample_mem_mb(by_id[sid].scene) for sid in b.scene_ids)


def test_cuts_follow_the_rule_at_several_targets():
    rows = rows_of(40)
    c = B.estimate_seconds(rows[0].scene)
    for target in (0.5 * c, 3 * c, 8 * c, 1000 * c):
        settings = {"target_seconds": target, "cluster_target_seconds": 1.0,
                    "reference": {"max_scenes": 1000}, "lammps": {"max_scenes": 1}}
        got = B.plan_batches(rows, settings)
        assert_follows_the_rule(got, rows, target, 1000)
        assert all(b.solver == "reference" and b.nprocs == 1 for b in got)
    # a huge target: one batch; a tiny one: one scene each (cost >= 2 target)
    one = B.plan_batches(rows, {"target_seconds": 1e6, "cluster_target_seconds": 1, "reference": {"max_scenes": 1000}})
    assert len(one) == 1 and len(one[0].scene_ids) == 40
    each = B.plan_batches(rows, {"target_seconds": c / 2, "cluster_target_seconds": 1,
                                 "reference": {"max_scenes": 1000}})
    assert [len(b.scene_ids) for b in each] == [1] * 40


def test_max_scenes_bounds_a_batch():
    rows = rows_of(10)
    got = B.plan_batches(rows, {"target_seconds": 1e6, "cluster_target_seconds": 1, "reference": {"max_scenes": 3}})
    assert [len(b.scene_ids) for b in got] == [3, 3, 3, 1]
    assert_follows_the_rule(got, rows, 1e6, 3)


def test_cluster_uses_the_cluster_target_and_local_runs_the_local_one():
    rows = rows_of(30)
    c = B.estimate_seconds(rows[0].scene)
    settings = {"target_seconds": 1e6, "cluster_target_seconds": c / 2, "reference": {"max_scenes": 1000}}
    assert len(B.plan_batches(rows, settings)) == 1
    assert len(B.plan_batches(rows, settings, cluster=True)) == 30
    settings = {"target_seconds": c / 2, "cluster_target_seconds": 1e6, "reference": {"max_scenes": 1000}}
    assert len(B.plan_batches(rows, settings)) == 30
    assert len(B.plan_batches(rows, settings, cluster=True)) == 1


def assert_dealt(batches, rows, ways, limit=1000):
    """Every batch holds the scenes the hash deals to one hand, in identifier order (cut only at
    max_scenes); the hands in order; keys, estimates and memory as for cut batches."""
    hands = [[] for _ in range(ways)]
    for r in sorted(rows, key=lambda r: r.scene_id):
        u = B._unit(r.scene_id + json.dumps(r.scene.to_dict(), sort_keys=True))
        hands[int(u * ways)].append(r)
    want = [h[i:i + limit] for h in hands for i in range(0, len(h), limit)]
    assert [b.scene_ids for b in batches] == [tuple(r.scene_id for r in w) for w in want]
    for b, w in zip(batches, want):
        solver = w[0].scene.solver
        assert b.solver == solver and b.nprocs == 1 and b.key.startswith(solver + "-")
        assert b.key == B.batch_key(solver, [(r.scene_id, r.scene.to_dict()) for r in w])
        assert b.estimate == pytest.approx(sum(B.estimate_seconds(r.scene) for r in w), rel=1e-12)
        assert b.mem_mb == max(B.sample_mem_mb(r.scene) for r in w)


def test_local_cores_deal_small_campaigns_but_not_on_a_cluster_nor_for_one_scene_jobs():
    rows = rows_of(30, N=20, e=0.5, e_wall=0.5, transient=100, measure=400)  # ~17 s each
    total = sum(B.estimate_seconds(r.scene) for r in rows)
    settings = {"target_seconds": 2 * total, "cluster_target_seconds": 2 * total, "reference": {"max_scenes": 1000},
                "lammps": {"max_scenes": 1}}
    assert len(B.plan_batches(rows, settings)) == 1
    fine = B.plan_batches(rows, settings, cores=2)
    assert len(fine) == 2 and all(5 <= len(b.scene_ids) <= 25 for b in fine)
    assert_dealt(fine, rows, 2)
    assert len(B.plan_batches(rows, settings, cluster=True, cores=2)) == 1
    # rounds: 1.5 targets per core on 4 cores, 8 hands; max_scenes still bounds each batch
    settings["target_seconds"] = total / 6
    rounds = B.plan_batches(rows, settings, cores=4)
    assert_dealt(rounds, rows, 8)
    settings["reference"]["max_scenes"] = 2
    assert_dealt(B.plan_batches(rows, settings, cores=4), rows, 8, limit=2)
    # a point added changes the key of the one batch it is dealt to; the order of rows nothing
    settings["reference"]["max_scenes"] = 1000
    extra = S(N=20, e=0.5, e_wall=0.5, omega=1.005, transient=100, measure=400)
    new = B.plan_batches(rows + [R("reference/N~20/omega~1.005", extra)], settings, cores=4)
    assert len({b.key for b in new} - {b.key for b in rounds}) == 1
    assert len({b.key for b in rounds} - {b.key for b in new}) == 1
    assert [b.key for b in B.plan_batches(list(reversed(rows)), settings, cores=4)] == [b.key for b in rounds]
    # LAMMPS scenes stay one job each
    lam = [R(f"lammps/k{k}", S(N=8, solver="lammps", omega=1.0 + 0.1 * k, transient=1, measure=2,
                                samples_per_period=10)) for k in range(3)]
    assert [len(b.scene_ids) for b in B.plan_batches(lam, settings, cores=4)] == [1, 1, 1]


def test_solvers_and_mpi_sizes_get_their_own_batches_in_sorted_order():
    ref = rows_of(4)
    lmp = []
    for k, n in enumerate([2, 1, 2, 1]):
        s = S(N=8, solver="lammps", omega=1.0 + 0.1 * k, transient=1, measure=2, samples_per_period=10,
              lammps={"nprocs": n})
        lmp.append(R(f"lammps/k{k}", s))
    settings = {"target_seconds": 1e9, "cluster_target_seconds": 1e9, "reference": {"max_scenes": 1000},
                "lammps": {"max_scenes": 5}}
    got = B.plan_batches(lmp + ref, settings)
    assert [(b.solver, b.nprocs, b.scene_ids) for b in got] == [
        ("lammps", 1, ("lammps/k1", "lammps/k3")), ("lammps", 2, ("lammps/k0", "lammps/k2")),
        ("reference", 1, tuple(sorted(r.scene_id for r in ref)))]
    assert got[0].key.startswith("lammps-") and got[2].key.startswith("reference-")


def test_keys_stay_when_a_point_is_added_or_rows_reordered():
    rows = rows_of(60)
    c = B.estimate_seconds(rows[0].scene)
    settings = {"target_seconds": 6 * c, "cluster_target_seconds": 1, "reference": {"max_scenes": 1000}}
    old = B.plan_batches(rows, settings)
    assert len(old) >= 5
    assert [b.key for b in B.plan_batches(list(reversed(rows)), settings)] == [b.key for b in old]
    extra = S(N=8, omega=1.005, transient=10, measure=40, samples_per_period=10)
    new = B.plan_batches(rows + [R("reference/N~8/omega~1.005", extra)], settings)
    changed = {b.key for b in new} - {b.key for b in old}
    assert 1 <= len(changed) <= 3
    holder = [b for b in new if "reference/N~8/omega~1.005" in b.scene_ids][0]
    assert holder.key in changed


# --------------------------------------------------------------------------- calibration, resources


def bench(tmp_path, key, seconds, manifest):
    d = tmp_path / key
    write_json_atomic(d / "manifest.json", manifest)
    (d / "benchmark.tsv").write_text(f"s\th:m:s\n{seconds}\t0:00:01\n")


def test_calibration_is_the_median_ratio_of_fully_computed_batches_clamped(tmp_path):
    bench(tmp_path, "reference-a", 20.0, {"kept": 0})
    bench(tmp_path, "reference-b", 50.0, {"kept": 0})
    bench(tmp_path, "reference-c", 10.0, {"kept": 0})
    bench(tmp_path, "reference-d", 99.0, {"kept": 2})  # kept scenes: not a measurement
    bench(tmp_path, "reference-e", 99.0, {})  # no 'kept': not a measurement
    bench(tmp_path, "lammps-f", 1.0, {"kept": 0})
    bench(tmp_path, "lammps-g", 2.0, {"kept": 0})
    bench(tmp_path, "reference-z", 5.0, {"kept": 0})  # a model estimate of 0: no ratio
    (tmp_path / "reference-h").mkdir()
    write_json_atomic(tmp_path / "reference-h" / "manifest.json", {"kept": 0})  # no benchmark file
    bench(tmp_path, "reference-i", 1.0, {"kept": 0})
    (tmp_path / "reference-i" / "benchmark.tsv").write_text("s\th:m:s\n")  # header only
    bench(tmp_path, "reference-j", 1.0, {"kept": 0})
    (tmp_path / "reference-j" / "benchmark.tsv").write_text("s\th:m:s\nnan-ish\t1\n")
    # unusable entries first: each is skipped, never the end of the search
    est = {"reference-missing-first": 1.0, "reference-h": 1.0, "reference-a": 10.0, "reference-b": 10.0,
           "reference-c": 10.0, "reference-d": 10.0, "reference-e": 10.0, "lammps-f": 100.0, "lammps-g": 100.0, "reference-i": 1.0,
           "reference-j": 1.0, "reference-z": 0.0, "reference-missing": 1.0}
    assert B.calibration(tmp_path, est) == {"reference": 2.0, "lammps": 0.1}  # 0.015, clamped
    assert B.calibration(tmp_path, {"lammps-f": 0.001}) == {"lammps": 100.0}  # ratio 1000, clamped
    assert B.calibration(tmp_path, {"lammps-f": 1.0}) == {"lammps": 1.0}
    assert B.calibration(tmp_path, {"lammps-f": 2.0, "lammps-g": 2.0}) == {"lammps": 0.75}
    assert B.calibration(tmp_path / "nowhere", est) == {}


def test_batch_resources_three_times_the_calibrated_estimate_plus_a_minute_above_the_floor():
    b = B.Batch("reference-x", "reference", ("a",), 100.0, 1, 50)
    floor = {"runtime": 1, "mem_mb": 1}
    assert B.batch_resources(b, floor) == {"runtime": math.ceil((300 + 60) / 60), "mem_mb": 300 + 100}
    assert B.batch_resources(b, floor, 2.0) == {"runtime": math.ceil((600 + 60) / 60), "mem_mb": 400}
    assert B.batch_resources(b, {"runtime": "30", "mem_mb": "2000"}) == {"runtime": 30, "mem_mb": 2000}
    exact = B.Batch("reference-y", "reference", ("a",), 40.0, 1, 0)  # (120 + 60) / 60 = 3 exactly
    assert B.batch_resources(exact, floor) == {"runtime": 3, "mem_mb": 300}
    assert B.Batch("k", "reference", ("a",), 1.0).nprocs == 1 and B.Batch("k", "reference", ("a",), 1.0).mem_mb == 0


def test_a_batch_never_grows_past_twice_the_target():
    """The cut rule's bound, where it binds: equal unit costs, a target of 8 of them, so a batch
    that meets no natural cut ends at exactly 16 (cost >= 2 target), never at 17."""
    rows = [R(f"reference/k{k:04d}", S(N=6, omega=1.0 + 1e-4 * k)) for k in range(1500)]
    import unittest.mock as um

    settings = {"target_seconds": 8.0, "cluster_target_seconds": 8.0, "reference": {"max_scenes": 10_000}}
    with um.patch.object(B, "estimate_seconds", lambda scene: 1.0):
        got = B.plan_batches(rows, settings)
    sizes = [len(b.scene_ids) for b in got]
    assert max(sizes) == 16 and sizes.count(16) >= 1  # the bound is reached, and holds
    assert all(b.estimate == len(b.scene_ids) for b in got)
    assert all(4 <= n for n in sizes[:-1])  # no cut before half the target


def test_reference_scenes_ignore_a_lammps_process_count():
    rows = [R(f"reference/k{k}", S(N=6, omega=1.0 + 0.1 * k, lammps={"nprocs": 2 + k})) for k in range(3)]
    settings = {"target_seconds": 1e9, "cluster_target_seconds": 1e9, "reference": {"max_scenes": 1000}}
    (b,) = B.plan_batches(rows, settings)
    assert b.nprocs == 1 and b.scene_ids == ("reference/k0", "reference/k1", "reference/k2")


def test_one_scene_jobs_are_listed_in_identifier_order_on_any_number_of_cores():
    rows = rows_of(12, N=20, e=0.5, e_wall=0.5, transient=100, measure=400)  # enough work to deal
    assert B.local_ways(1e9, sum(B.estimate_seconds(r.scene) for r in rows), 8) == 8
    settings = {"target_seconds": 1e9, "cluster_target_seconds": 1e9, "reference": {"max_scenes": 1}}
    want = [(r.scene_id,) for r in sorted(rows, key=lambda r: r.scene_id)]
    for cores in (None, 2, 8):
        assert [b.scene_ids for b in B.plan_batches(rows, settings, cores=cores)] == want
