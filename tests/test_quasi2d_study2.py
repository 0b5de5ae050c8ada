"""The second dispersion study's plan, cost estimate and stored data (analysis.quasi2d.study2),
and the reclassification of the first study's cells (analysis.quasi2d.reclassify)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from analysis.quasi2d import detector as D
from analysis.studies.dispersion2 import reclassify as RC
from analysis.studies.dispersion2 import plan as S2
from analysis.studies.dispersion1.plan import StudyError
from analysis.cells.quasi2d.experiment import experimental_lambda


def test_top_heights_per_slice():
    x = np.array([0.2, 0.7, 0.5, 1.5, 1.2, 2.9])
    z = np.array([1.0, 3.0, 2.0, 5.0, 4.0, 7.0])
    h = S2.top_heights(x, z, 3.0, 3, ranks=2)
    assert h[0].tolist() == [3.0, 2.0]
    assert h[1].tolist() == [5.0, 4.0]
    assert h[2, 0] == 7.0 and math.isnan(h[2, 1])


def _bed_frames(rng, W, n_per_slice, K, spp, mode, salt=2):
    """(x, z) frames of a bed whose top is an f/2 wave of `mode`, with saltating beads."""
    frames = []
    xs = np.repeat(np.arange(int(W)) + 0.5, n_per_slice)
    layer = np.tile(np.arange(n_per_slice), int(W))
    for f in range(K * spp):
        k = f // spp
        top = 12.0 + 1.5 * np.cos(2 * np.pi * mode * xs / W) * (-1.0) ** k
        z = top - 0.87 * layer + rng.normal(0, 0.1, xs.size)
        j = rng.choice(xs.size, salt, replace=False)
        z[j] = top[j] + rng.uniform(8, 25, salt)
        frames.append((xs + rng.uniform(-0.4, 0.4, xs.size), z))
    return frames


def test_heights_round_trip_and_detector(tmp_path):
    rng = np.random.default_rng(1)
    W, spp, K = 60.0, 4, 32
    frames = _bed_frames(rng, W, 9, K, spp, mode=5)
    blob = S2.heights_npz(frames, W, spp, np.arange(K * spp) / spp, ranks=6, phases=4)
    (tmp_path / "heights.npz").write_bytes(blob)
    H = S2.load_heights(tmp_path / "heights.npz")
    assert sorted(H["zs"]) == [0, 1, 2, 3] and H["width"] == W and H["spp"] == spp
    zs = H["zs"][2]
    assert zs.shape == (K, 60, 6)
    x, z = frames[3 * spp + 2]  # period k = 3, phase index 2
    ref = S2.top_heights(x, z, W, 60, 6)
    assert np.allclose(zs[3], np.round(ref * S2.SCALE) / S2.SCALE)
    res = S2.detect_heights(tmp_path / "heights.npz", D.with_params(window=8))
    assert res["verdict"] == "f/2" and res["mode"] == 5 and res["surface"] == "half_density"
    assert res["n_tests"] == 4


def test_heights_missing_beads_are_nan():
    x, z = np.array([0.5, 0.5]), np.array([1.0, 2.0])
    blob = S2.heights_npz([(x, z)] * 2, 2.0, 1, np.arange(2), ranks=3, phases=1)
    import io

    with np.load(io.BytesIO(blob)) as f:
        a = f["z_centi_d"]
    assert a.shape == (1, 2, 2, 3)
    assert a[0, 0, 0].tolist() == [2 * S2.SCALE, S2.SCALE, S2.MISSING]
    assert (a[0, 0, 1] == S2.MISSING).all()


SECTION = {"physics": {"N": 10}, "wavelengths": 10, "width_step": 10, "rows": [
    {"row": "f", "omega": [1.0, 1.2], "gamma": 3.0, "seeds": [1]},
    {"row": "N", "omega": 1.0, "gamma": 3.0, "N": 20, "wavelengths": 5, "seeds": [1, 2]},
    {"row": "f", "omega": 1.0, "gamma": 3.0, "seeds": [1, 2]},
]}


def test_plan_per_row_wavelengths_order_and_dedup():
    pts = S2.plan(SECTION)
    ids = [p.id for p in pts]
    assert len(ids) == len(set(ids))
    assert ids[0].startswith("N10_w1_G3") and ids[1].startswith("N10_w1.2_G3")
    assert ids[-1].endswith("_s2") and ids[-1].startswith("N10_w1_G3")  # seed 1 not repeated
    for p in pts:
        want = 5 if p.N == 20 else 10
        assert p.width >= want * experimental_lambda(p.omega, p.N) - 1e-9
        assert p.width < want * experimental_lambda(p.omega, p.N) + 10


def test_plan_refuses_bad_rows_by_name():
    with pytest.raises(StudyError, match=r"rows\[0\]"):
        S2.plan({"rows": [{"row": "f", "omega": -1.0, "gamma": 3.0}]})
    with pytest.raises(StudyError, match="rows"):
        S2.plan({"rows": ["not a row"]})
    with pytest.raises(StudyError, match="mapping"):
        S2.plan(["x"])
    twin = [{"row": "f", "omega": 1.0, "gamma": 3.0, "seeds": [1]},
            {"row": "robust", "omega": 1.0, "gamma": 3.0, "transient": 200, "seeds": [1]}]
    with pytest.raises(StudyError, match=r"rows\[1\]: point N10_w1_G3_W\d+_s1 has the id of "
                                         r"rows\[0\]'s point but differs in transient"):
        S2.plan(dict(SECTION, rows=twin))
    same = [{"row": "f", "omega": 1.0, "gamma": 3.0, "seeds": [1]},
            {"row": "pattern", "omega": 1.0, "gamma": 3.0, "seeds": [1, 2]}]
    assert [p.id.rsplit("_s", 1)[1] for p in S2.plan(dict(SECTION, rows=same))] == ["1", "2"]


def test_cost_estimate_and_table(tmp_path):
    for i, v in enumerate([1e-7, 3e-7, 2e-7]):
        (tmp_path / f"c{i}").mkdir()
        (tmp_path / f"c{i}" / "summary.json").write_text(json.dumps(
            {"cost": {"seconds_per_bead_step": v}}))
    (tmp_path / "failed").mkdir()
    (tmp_path / "failed" / "summary.json").write_text(json.dumps({"cost": {}}))
    assert S2.seconds_per_bead_step(tmp_path) == pytest.approx(2e-7)
    p = S2.plan(SECTION)[0]
    from analysis.cells.quasi2d.cell import timing

    tm = timing(p.scene())
    assert S2.estimate_seconds(p, 2e-7) == pytest.approx(tm.nbeads * tm.steps * 2e-7)
    rows = S2.plan_rows(SECTION, tmp_path)
    assert rows[-1]["cumulative_hours"] == pytest.approx(sum(r["cpu_minutes"] for r in rows) / 60)
    assert S2.plan_table(rows).count("\n") == len(rows) + 2


def test_config_section_plans():
    import yaml
    from pathlib import Path

    cfg = yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / f"{S2.SECTION}.yaml").read_text())
    pts = S2.plan(cfg[S2.SECTION])
    assert len(pts) >= 20
    assert all(p.width >= 5 * p.lambda_exp - 1e-9 for p in pts)


# --------------------------------------------------------------------------- reclassify


def _cell(d, h, ripple, mode, status="ok"):
    d.mkdir()
    s = {"id": d.name, "row": "f", "status": status, "reason": None if status == "ok" else "boom",
         "params": {"omega": 1.0, "gamma": 3.0, "N": 10, "width": 120.0, "seed": 1,
                    "lambda_exp": 37.2, "changed": []},
         "ripple": ripple, "lambda_measured": 20.0 if ripple else None,
         "lambda_measured_err": 1.0 if ripple else None, "surface": {"mode": mode},
         "pattern": "disordered", "pattern_robust": "disordered"}
    (d / "summary.json").write_text(json.dumps(s))
    if h is not None:
        q = np.round(h * 100).astype(np.int16)
        np.savez_compressed(d / "strobe.npz", h_centi_d=q, scale=100.0, phase=1, spp=20,
                            t=np.arange(h.shape[0]), h_robust_centi_d=q, phase_robust=2)


def _f2_surface(rng):
    """A noisy surface with an f/2 standing wave at mode 6: 96 periods, 120 slices."""
    x = (np.arange(120) + 0.5)
    k = np.arange(96)[:, None]
    wave = np.cos(2 * np.pi * 6 * x / 120.0)[None, :] * (-1.0) ** k
    return 10 + wave + rng.normal(0, 0.7, (96, 120))


def test_reclassify_rows_and_changes(tmp_path):
    rng = np.random.default_rng(4)
    _cell(tmp_path / "a_gains", _f2_surface(rng), False, 1)
    _cell(tmp_path / "b_loses", 10 + rng.normal(0, 0.7, (96, 120)), True, 6)
    _cell(tmp_path / "c_missing", None, True, 6)
    _cell(tmp_path / "d_failed", None, False, None, status="failed")
    rows = {r["id"]: r for r in RC.reclassify(tmp_path)}
    assert rows["a_gains"]["change"] == "gains a ripple" and rows["a_gains"]["top_mode"] == 6
    assert rows["b_loses"]["change"] == "loses its ripple"
    assert rows["c_missing"]["change"] == "not analysable"
    assert "no strobe.npz" in rows["c_missing"]["top_reason"]
    assert rows["d_failed"]["status"] == "failed" and rows["d_failed"]["reason"] == "boom"
    lines = RC.summary_lines(list(rows.values()))
    assert lines[0].startswith("2 cells reclassified, 2 not")
    md = RC.table_md(list(rows.values()))
    assert md.count("\n") == 4 + 2


def test_collect_rows_and_table(tmp_path):
    ok, failed, bad = (tmp_path / n for n in ("ok", "failed", "bad"))
    for d in (ok, failed, bad):
        d.mkdir()
    (ok / "summary.json").write_text(json.dumps({
        "id": "ok", "status": "ok", "params": {"lambda_exp": 40.0},
        "detector": {"verdict": "f/2", "mode": 6, "lambda": 30.0, "lambda_err": 0.6,
                     "resolution": 0.02, "phase": 5},
        "cost": {"wall_seconds": 600.0, "seconds_per_bead_step": 1e-7},
        "total_wall_seconds": 660.0, "cpu_seconds": 240.0}))
    (failed / "summary.json").write_text(json.dumps({"id": "failed", "status": "failed",
                                                     "reason": "plate guard"}))
    (bad / "summary.json").write_text("{not json")
    rows = {r["id"]: r for r in S2.collect_rows(tmp_path)}
    assert rows["ok"]["ratio"] == pytest.approx(0.75) and rows["ok"]["verdict"] == "f/2"
    assert rows["failed"]["reason"] == "plate guard"
    assert rows["bad"]["status"] == "not analysable"
    md = S2.collect_table(list(rows.values()))
    assert "30 ± 0.6" in md and "2.0 %" in md and "| 11.0 | 4.0 / – |" in md and "plate guard" in md


def test_surface_figure_is_readable(tmp_path):
    from figure_checks import assert_readable

    rng = np.random.default_rng(8)
    _cell(tmp_path / "c1", _f2_surface(rng), False, 1)
    fig = RC.surface_figure(tmp_path, cells=("c1",))
    assert len(fig.axes[0].lines) == 2 * 2 * 2 + 1  # 2 surfaces x (S, A2) x (data, continuum)
    assert_readable(fig)


@pytest.mark.parametrize("status", ["ok", "failed"])
def test_run_point_stores_heights_and_detector(tmp_path, monkeypatch, status):
    """run_point without LAMMPS: the first study's run replaced by a stub, the dump by frames."""
    from analysis.cells.quasi2d import runner

    rng = np.random.default_rng(2)
    W, spp, K = 60.0, 4, 32
    frames = _bed_frames(rng, W, 9, K, spp, mode=5)
    sec = {"physics": {"N": 9, "transient": 2, "measure": K, "samples_per_period": spp},
           "rows": [{"row": "t", "omega": 1.0, "gamma": 3.0, "width": W, "seeds": [1]}]}
    p = S2.plan(sec)[0]
    cell = tmp_path / "cell"
    cell.mkdir()
    (cell / "quasi2d.dcd").write_bytes(b"dump")

    def fake_run_point(p_, outdir, cell_dir, **kw):
        return {"id": p_.id, "status": status, "reason": None if status == "ok" else "boom"}

    monkeypatch.setattr(S2.disp, "run_point", fake_run_point)
    monkeypatch.setattr(runner, "load_surface", lambda d: {"t": np.arange(K * spp) / spp})
    monkeypatch.setattr(S2, "dcd_frames", lambda scene, dcd: iter(frames))
    s = S2.run_point(p, tmp_path / "out", cell)
    saved = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert saved["command"].startswith("PYTHONPATH=. python -m analysis.quasi2d.study2 run ")
    assert "detector_commit" in saved and not (cell / "quasi2d.dcd").exists()
    assert saved["cpu_seconds"] >= 0
    if status == "ok":
        assert (tmp_path / "out" / "heights.npz").exists()
        assert s["detector"]["verdict"] == "f/2" and s["detector"]["mode"] == 5
    else:
        assert "detector" not in saved and saved["reason"] == "boom"


# --------------------------------------------------------------------------- e and e_wall knobs


def _config_section():
    import yaml
    from pathlib import Path

    cfg = yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / f"{S2.SECTION}.yaml").read_text())
    return cfg[S2.SECTION]


@pytest.mark.parametrize("knob,value,suffix", [("e", 0.8, "_e0.8"), ("e_wall", 0.9, "_e_wall0.9"),
                                               ("e", 1, "_e1")])
def test_restitution_knob_changes_id_cell_and_predictions(knob, value, suffix):
    from analysis.cells.quasi2d import cell
    from analysis.studies.dispersion1.plan import PHYSICS

    row = {"row": "robust", "omega": 1.2, "gamma": 3.0, "width": 40.0, "seeds": [1]}
    base = S2.plan({"rows": [row]})[0]
    p = S2.plan({"rows": [dict(row, **{knob: value})]})[0]
    assert p.id == base.id + suffix and p.changed == (knob,)
    other = "e_wall" if knob == "e" else "e"
    assert getattr(p, knob) == value and getattr(p, other) == PHYSICS[other]
    sc = p.scene()
    assert getattr(sc, knob) == value and getattr(sc, other) == PHYSICS[other]
    text = cell.compose_input(sc)
    import re

    assert re.search(rf"^variable {knob} +index {value}$", text, re.M)
    assert text != cell.compose_input(base.scene())
    preds = S2.disp.prediction_scenes(p)
    assert all(getattr(s, knob) == value for s in preds.values())
    assert p.prediction_id != base.prediction_id
    assert p.params()[knob] == value and p.params()["changed"] == [knob]


@pytest.mark.parametrize("knob", ["e", "e_wall"])
@pytest.mark.parametrize("value", [0, -0.5, 1.2, float("nan"), True])
def test_restitution_knob_out_of_range_refused_by_name(knob, value):
    row = {"row": "robust", "omega": 1.2, "gamma": 3.0, knob: value}
    with pytest.raises(StudyError, match=rf"rows\[0\]\.{knob}\b"):
        S2.plan({"rows": [row]})


def test_rows_without_restitution_knobs_unchanged():
    """A row without e/e_wall plans exactly the point of the same row with the knobs set to the
    study's physics: same id (no _e suffix), parameters, scene and LAMMPS input."""
    from analysis.cells.quasi2d import cell
    from analysis.studies.dispersion1.plan import PHYSICS

    sec = _config_section()
    phys = {**PHYSICS, **(sec.get("physics") or {})}
    plain = [r for r in sec["rows"] if "e" not in r and "e_wall" not in r]
    a = S2.plan(dict(sec, rows=plain))
    b = S2.plan(dict(sec, rows=[dict(r, e=phys["e"], e_wall=phys["e_wall"]) for r in plain]))
    assert [p.id for p in a] == [p.id for p in b]
    assert all("_e" not in p.id for p in a)
    assert [p.params() for p in a] == [p.params() for p in b]
    assert [S2.rerun_command(p) for p in a] == [S2.rerun_command(p) for p in b]
    for p, q in list(zip(a, b))[:: max(1, len(a) // 6)]:
        assert cell.compose_input(p.scene()) == cell.compose_input(q.scene())


@pytest.mark.parametrize("study,folder", [("quasi2d_dispersion2", "quasi2d_dispersion2"),
                                          ("quasi2d_dispersion", "quasi2d_dispersion")])
def test_committed_cells_keep_their_ids_and_parameters(study, folder):
    """The cells run so far (their summaries store the parameters the code of their day planned)
    are planned today with the same id and the same parameters."""
    import yaml
    from pathlib import Path

    from analysis.studies.dispersion1 import plan as DISP

    root = Path(__file__).resolve().parents[1]
    sec = yaml.safe_load((root / "config" / f"{study}.yaml").read_text())[study]
    pts = {p.id: p for p in (S2.plan(sec) if study == S2.SECTION else DISP.plan(sec))}
    done = sorted((root / "studies" / folder / "points").glob("*/summary.json"))
    if not done:
        pytest.skip(f"no committed cell of {study}")
    for f in done:
        old = json.loads(f.read_text())
        assert old["id"] in pts, old["id"]
        assert DISP.committed_summary(f.parent.parent, pts[old["id"]]) == f


def test_config_has_the_restitution_one_knob_checks():
    pts = S2.plan(_config_section())
    ids = [p.id for p in pts]
    base = next(p for p in pts if p.omega == 1.2 and p.gamma == 3.0 and p.seed == 1
                and not p.changed and p.N == 10)
    for e in (0.8, 0.9):
        assert f"{base.id}_e{e}" in ids
