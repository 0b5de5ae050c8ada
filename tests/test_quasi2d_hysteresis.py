"""The hysteresis ramp of the f/2 onset (analysis.studies.dispersion2.hysteresis): the per-segment detector
and the onset rules on synthetic surfaces with a known loop."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.studies.dispersion2 import hysteresis as HY

W, NS, MODE = 120.0, 120, 6


def _ramp_surfaces(rng, gammas, pps, on, amp=1.0, noise=0.7, lag=5):
    """One phase per period: noise, plus an f/2 standing wave at MODE while on(Γ, direction).
    The wave follows a switch only after `lag` periods (a transient, inside the skipped 8)."""
    x = np.arange(NS) + 0.5
    shape = np.cos(2 * np.pi * MODE * x / W)
    top = gammas.index(max(gammas))
    K = len(gammas) * pps
    h = 10 + rng.normal(0, noise, (K, NS))
    gam = np.repeat(gammas, pps).astype(float)
    state = False
    for j, g in enumerate(gammas):
        new = on(g, "up" if j <= top else "down")
        for k in range(j * pps, (j + 1) * pps):
            if k - j * pps >= lag:
                state = new
            if state:
                h[k] += amp * shape * (-1.0) ** k
    return h, gam


def test_ramp_gammas():
    g = HY.ramp_gammas(2.0, 3.2, 0.1)
    assert g[:13] == [round(2.0 + 0.1 * i, 10) for i in range(13)] and g[12] == 3.2
    assert g[13:] == g[11::-1] and len(g) == 25 and g[-1] == 2.0
    with pytest.raises(HY.RampError, match="whole number"):
        HY.ramp_gammas(2.0, 3.25, 0.1)
    with pytest.raises(HY.RampError, match=r"gamma_ramp\[2\]"):
        HY.ramp_gammas(2.0, 3.0, 0.0)
    with pytest.raises(HY.RampError, match="top"):
        HY.ramp_gammas(3.0, 2.0, 0.1)


def test_known_loop_is_found():
    """f/2 switches on at Γ = 2.6 going up and off below Γ = 2.2 going down."""
    rng = np.random.default_rng(11)
    gammas = HY.ramp_gammas(2.0, 3.0, 0.2)  # 2.0 .. 3.0 .. 2.0: 11 segments
    h, gam = _ramp_surfaces(rng, gammas, 24,
                            lambda g, d: g >= (2.6 if d == "up" else 2.2) - 1e-9)
    res = HY.analyse_ramp({0: h}, gam, W)
    segs = res["segments"]
    assert [s["gamma"] for s in segs] == gammas
    assert [s["direction"] for s in segs] == ["up"] * 6 + ["down"] * 5
    assert all(s["status"] == "ok" and s["windows"] == 2 and s["analysed_periods"] == 16
               for s in segs)
    want = [(g >= 2.6 - 1e-9) if s["direction"] == "up" else (g >= 2.2 - 1e-9)
            for g, s in zip(gammas, segs)]
    assert [s["verdict"] == "f/2" for s in segs] == want
    assert all(s["mode"] == MODE for s in segs if s["verdict"] == "f/2")
    on = [s["f2_excess"] for s in segs if s["verdict"] == "f/2"]
    off = [s["f2_power"] for s in segs if s["verdict"] != "f/2"]
    assert min(on) > 0.1 and min(s["f2_power"] for s in segs if s["verdict"] == "f/2") > max(off)
    assert res["onset_up"] == 2.6 and res["onset_down"] == 2.2
    assert res["hysteresis"] == "hysteretic" and res["width"] == pytest.approx(0.4)
    assert res["up"]["clean"] and res["down"]["clean"] and res["resolution"] == 0.2
    lines = HY.summary_lines(res)
    assert lines[0].startswith("onset going up Γ = 2.6, going down Γ = 2.2 (resolution 0.2): "
                               "hysteretic") and len(lines) == 1 + len(segs)


def test_no_loop_and_no_wave():
    rng = np.random.default_rng(12)
    gammas = HY.ramp_gammas(2.0, 2.8, 0.4)
    h, gam = _ramp_surfaces(rng, gammas, 24, lambda g, d: g >= 2.4 - 1e-9)
    res = HY.analyse_ramp({0: h}, gam, W)
    assert res["onset_up"] == res["onset_down"] == 2.4 and res["hysteresis"] == "none"
    h, gam = _ramp_surfaces(rng, gammas, 24, lambda g, d: False)
    res = HY.analyse_ramp({0: h, 1: h[:, ::-1]}, gam, W)
    assert res["onset_up"] is None and res["hysteresis"] == "undecided"
    assert "up and down branches" in res["reason"]


def test_short_segments_not_analysable_and_straddling_periods():
    rng = np.random.default_rng(13)
    gammas = HY.ramp_gammas(2.0, 2.4, 0.2)
    h, gam = _ramp_surfaces(rng, gammas, 20, lambda g, d: True)
    res = HY.analyse_ramp({0: h}, gam, W)
    assert all(s["status"] == "not analysable" for s in res["segments"])
    assert "fewer than 2 windows" in res["segments"][0]["reason"]
    assert ">= 24" in res["segments"][0]["reason"]
    assert res["hysteresis"] == "undecided"
    # Γ per stored frame (2 phases): a period whose phases disagree belongs to no segment
    g2 = np.stack([gam, gam])
    g2[1, 19] = gam[20]
    assert HY.segments(HY.period_gammas(g2))[0] == (0, 19, 2.0)
    with pytest.raises(HY.RampError, match="gamma"):
        HY.analyse_ramp({0: h}, gam[:-1], W)


# --------------------------------------------------------------------------- the ramp row and input

RAMP_ROW = {"row": "hysteresis", "omega": 1.0, "gamma_ramp": [2.0, 3.2, 0.1],
            "periods_per_step": 24, "wavelengths": 5, "seeds": [1]}


def test_ramp_row_plans_one_cell():
    from analysis.studies.dispersion2 import plan as S2

    (p,) = S2.plan({"rows": [RAMP_ROW]})
    assert p.id == f"N10_w1_G2to3.2by0.1_W{p.width:g}_s1_ramp24"
    assert p.gamma == 3.2 and p.measure == 25 * 24 and p.ramp_gammas() == HY.ramp_gammas(2, 3.2, .1)
    sc = p.scene()
    assert sc.plate_law == "one_minus_cos" and sc.a == pytest.approx(3.2) and sc.measure == 600
    r = p.ramp()
    assert r["periods"] == 24 and r["a"] == pytest.approx(p.ramp_gammas())
    prm = p.params()
    assert prm["gamma_ramp"] == [2.0, 3.2, 0.1] and prm["periods_per_step"] == 24
    (q,) = S2.plan({"rows": [{k: v for k, v in RAMP_ROW.items()
                              if k not in ("gamma_ramp", "periods_per_step")} | {"gamma": 3.2}]})
    assert "gamma_ramp" not in q.params() and "periods_per_step" not in q.params()
    assert q.ramp() is None and q.scene().plate_law == "sin"


@pytest.mark.parametrize("change,match", [
    ({"periods_per_step": 20}, "periods_per_step"),
    ({"periods_per_step": 24.5}, "periods_per_step"),
    ({"gamma": 3.0}, "gamma is set by gamma_ramp"),
    ({"measure": 100}, "measure is set by gamma_ramp"),
    ({"gamma_ramp": [2.0, 3.2]}, "gamma_ramp"),
    ({"gamma_ramp": [2.0, 3.25, 0.1]}, "whole number"),
    ({"transient": 50.5}, "transient"),
])
def test_bad_ramp_rows_refused_by_name(change, match):
    from analysis.studies.dispersion2 import plan as S2
    from analysis.studies.dispersion1.plan import StudyError

    with pytest.raises(StudyError, match=rf"rows\[0\].*{match}"):
        S2.plan({"rows": [{**RAMP_ROW, **change}]})


def _tiny_ramp_scene(**kw):
    from analysis import quasi2d as q

    base = dict(N=2, width=12.0, omega=1.0, a=0.35, transient=1, measure=6, samples_per_period=40,
                plate_law="one_minus_cos", lammps={"kn": 1e4, "dt_fraction": 30, "nprocs": 1})
    return q.default_scene(**{**base, **kw})


def test_input_without_ramp_is_the_input_before_ramps(tmp_path, monkeypatch):
    """Without a ramp the `# @ramp` lines vanish: the composed input is the one of quasi2d.lmp
    without them, i.e. the input every cell had before the ramp existed."""
    from analysis.cells.quasi2d import cell
    from analysis.studies.dispersion2 import plan as S2

    sc = S2.plan({"rows": [{"row": "f", "omega": 1.0, "gamma": 3.0, "width": 40}]})[0].scene()
    now = cell.compose_input(sc)
    assert "ramp" not in now
    ramped = cell.compose_input(_tiny_ramp_scene(), ramp={"a": [0.2, 0.35, 0.25], "periods": 2})
    lines = cell.BASE.read_text().splitlines(keepends=True)
    assert sum("# @ramp" in ln for ln in lines) >= 3
    old = tmp_path / "quasi2d.lmp"
    old.write_text("".join(ln for ln in lines if "# @ramp" not in ln))
    monkeypatch.setattr(cell, "BASE", old)
    assert cell.compose_input(sc) == now
    assert "variable use_ramp           index 1" in ramped
    assert "variable ramp_a       index 0.2 0.35 0.25" in ramped
    assert cell.RAMP.read_text().splitlines()[0] in ramped


@pytest.mark.parametrize("change,ramp,name", [
    ({"plate_law": "sin"}, None, "plate_law"),
    ({"transient": 1.5}, None, "transient"),
    ({"measure": 8}, None, "measure"),
    ({}, {"a": [0.2, 0.5, 0.25], "periods": 2}, "ramp.a"),
    ({}, {"a": [0.2, 0.3, 0.25], "periods": 0}, "ramp.periods"),
])
def test_ramp_input_refusals(change, ramp, name):
    from analysis.errors import SceneError
    from analysis.cells.quasi2d import cell

    with pytest.raises(SceneError, match=rf"\b{name}\b"):
        cell.compose_input(_tiny_ramp_scene(**change),
                           ramp=ramp or {"a": [0.2, 0.35, 0.25], "periods": 2})


def test_ramp_cell_runs_and_the_wall_follows_the_piecewise_law(tmp_path):
    """Γ = a ω² < 1: the bottom beads never leave the plate, so the lowest bead centre is the
    wall + 1/2 - (a small overlap) in every frame.  The wall must follow
    z = A_j (1 - cos ωt) with the amplitude A_j of segment j, position and velocity continuous."""
    import math

    from analysis import quasi2d as q

    amps = [0.2, 0.35, 0.25]
    sc = _tiny_ramp_scene()
    q.simulate(sc, workdir=tmp_path, ramp={"a": amps, "periods": 2})
    log = (tmp_path / "log.lammps").read_text()
    tm = q.timing(sc)
    starts = [int(ln.split("from step")[1]) for ln in log.splitlines()
              if ln.startswith("quasi2d: ramp segment")]
    assert starts == [tm.origin, tm.first_sample + 2 * tm.M, tm.first_sample + 4 * tm.M]
    # the overlap guard of every segment, as LAMMPS substituted it: lo + A_j + 1/2 - A_j cos(...)
    import re

    guard = re.findall(r"^variable\s+plate_overlap equal ([\d.]+)-([\d.]+)\*cos\([\d.]+\*"
                       r"\(step-\d+\)\*dt\)-c_plate_zmin$", log, re.M)
    lo = math.ceil(sc.a) + 1.0
    got = np.array(guard[-3:], dtype=float)
    np.testing.assert_allclose(got, [(lo + A + 0.5, A) for A in amps], rtol=1e-12)
    u = q.open_dcd(tmp_path / "quasi2d.dcd", tm.nbeads, 1.0)
    zmin = np.array([ts.positions[:, 2].min() for ts in u.trajectory]) - (math.ceil(sc.a) + 1.0)
    assert zmin.size == tm.n_samples
    steps = tm.sample_steps()
    t = tm.scene_time(steps)
    seg = (steps - tm.first_sample) // (2 * tm.M)
    A = np.array(amps)[seg]
    law = A * (1 - np.cos(sc.omega * t))
    dev = zmin - (law + 0.5)
    load = 3.0 * (sc.N + 1) * (1 + max(amps) * sc.omega ** 2) / sc.lammps.kn
    assert np.all(dev < 0) and np.all(dev > -load)
    # velocity: central differences of the lowest bead against the law's derivative, which is
    # continuous (zero) at the switches; a switch anywhere but a lowest point would kick it
    h = sc.period / sc.samples_per_period
    v = (zmin[2:] - zmin[:-2]) / (2 * h)
    v_law = A[1:-1] * sc.omega * np.sin(sc.omega * t[1:-1])
    sw = np.flatnonzero(np.diff(seg)) + 1  # first frame of each new segment
    assert sw.size == 2 and np.all((steps[sw] - tm.origin) % tm.M == 0)
    assert np.max(np.abs(v - v_law)) < 0.01
    assert np.max(np.abs(v[sw - 1])) < 0.01  # across the switch


def test_lammps_refuses_amplitudes_that_do_not_fill_measure(tmp_path):
    """Run by hand (lmp -in quasi2d.lmp -var ...): more amplitudes than measure/ramp_periods
    segments stop the run with exit code 6 and a message."""
    import subprocess

    from analysis.lammps_env import lmp_executable
    from analysis.cells.quasi2d import cell

    v = {"use_ramp": 1, "plate_law": "one_minus_cos", "width": 12, "N": 2, "a": 0.35,
         "transient": 1, "measure": 4, "samples_per_period": 8, "kn": 10000, "dt_fraction": 30,
         "ramp_periods": 2, "inputs": str(cell.INPUTS), "dumpfile": str(tmp_path / "q.dcd"),
         "settledfile": str(tmp_path / "s.dump")}
    cmd = [str(lmp_executable()), "-in", str(cell.BASE), "-log", str(tmp_path / "log"), "-nocite"]
    for k, x in v.items():
        cmd += ["-var", k, str(x)]
    cmd += ["-var", "ramp_a", "0.2", "0.3", "0.25"]
    r = subprocess.run(cmd, env=cell.child_env(), capture_output=True, text=True, cwd=tmp_path,
                       timeout=120)
    assert r.returncode == 6, r.stdout[-2000:]
    assert "quasi2d: ERROR ramp: more amplitudes than measure/ramp_periods = 2 segments" in r.stdout
    assert r.stdout.count("quasi2d: ramp segment") == 2


# --------------------------------------------------------------------------- stored data and the cell


def test_heights_store_gamma_and_run_point_reads_the_ramp(tmp_path, monkeypatch):
    """run_point of a ramp cell without LAMMPS (the run stubbed, the dump replaced by frames):
    heights.npz holds Γ of every stored frame; the summary holds the per-segment analysis."""
    import json

    from analysis.cells.quasi2d import runner
    from analysis.studies.dispersion2 import plan as S2

    rng = np.random.default_rng(5)
    Wc, spp, pps = 60.0, 4, 24
    row = {"row": "hysteresis", "omega": 1.0, "gamma_ramp": [2.0, 2.2, 0.2],
           "periods_per_step": pps, "width": Wc, "seeds": [1]}
    sec = {"physics": {"N": 9, "transient": 2, "samples_per_period": spp}, "rows": [row]}
    (p,) = S2.plan(sec)
    K = int(p.measure)
    gam = S2.frame_gammas(p, K * spp)
    assert gam.tolist() == [2.0] * (pps * spp) + [2.2] * (pps * spp) + [2.0] * (pps * spp)
    xs = np.repeat(np.arange(int(Wc)) + 0.5, 9)
    layer = np.tile(np.arange(9), int(Wc))
    frames = []
    for f in range(K * spp):
        k = f // spp
        amp = 1.5 if 24 + 8 <= k < 48 else 0.0  # the wave lives in the top segment only
        top = 12.0 + amp * np.cos(2 * np.pi * 5 * xs / Wc) * (-1.0) ** k
        frames.append((xs + rng.uniform(-0.4, 0.4, xs.size),
                       top - 0.87 * layer + rng.normal(0, 0.1, xs.size)))
    cell_dir = tmp_path / "cell"
    cell_dir.mkdir()
    monkeypatch.setattr(S2.disp, "run_point", lambda p_, o, c, **kw: {"id": p_.id, "status": "ok",
                                                                       "reason": None})
    monkeypatch.setattr(runner, "load_surface", lambda d: {"t": np.arange(K * spp) / spp})
    monkeypatch.setattr(S2, "dcd_frames", lambda scene, dcd: iter(frames))
    S2.run_point(p, tmp_path / "out", cell_dir)
    H = S2.load_heights(tmp_path / "out" / "heights.npz")
    assert H["gamma"].shape == (4, K) and np.all(H["gamma"] == gam[::spp][None, :])
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["detector"]["status"] == "not analysable" and "hysteresis" in s["detector"]["reason"]
    hy = s["hysteresis"]
    assert [x["gamma"] for x in hy["segments"]] == [2.0, 2.2, 2.0]
    # only the f/2 verdicts matter for the onsets (another verdict in a wave-less segment is the
    # detector's business: a spurious peak of S or A1 at its nominal rate)
    assert [x["verdict"] == "f/2" for x in hy["segments"]] == [False, True, False]
    assert hy["segments"][1]["mode"] == 5
    assert hy["onset_up"] == hy["onset_down"] == 2.2 and hy["hysteresis"] == "none"
