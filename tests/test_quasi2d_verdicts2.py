"""The second quasi-2D study's verdict rules V1-V10 (analysis/studies/dispersion2/rules.py) on synthetic
cells with known answers: every rule can give each of its verdicts."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from analysis.cells.quasi2d import experiment as xp
from analysis.studies.dispersion2 import plan as study2
from analysis.studies.dispersion2 import rules as v2
from analysis.studies.dispersion2 import report as rep

ROOT = Path(__file__).resolve().parents[1]


def cell(study=2, N=10, omega=1.0, gamma=3.0, width=400.0, seed=1, lam=None, err=None, mode=8,
         verdict=None, row="f", kn=1e4, status="ok", n_rest=1.0, preds=None, max_S_mode=None,
         reason=""):
    """One synthetic cell as verdicts2.load_cells gives it."""
    verdict = verdict or ("f/2" if lam is not None else "none")
    return {"id": f"N{N}_w{omega:g}_G{gamma:g}_W{width:g}_s{seed}_kn{kn:g}", "study": study,
            "row": row, "N": N, "omega": omega, "gamma": gamma, "width": width, "seed": seed,
            "kn": kn, "dt_fraction": 15.0, "mu": 0.5, "e": 0.7, "e_wall": 0.7,
            "a": gamma / omega ** 2, "a_omega": gamma / omega, "changed": "", "status": status,
            "reason": reason, "surface": "half-density", "verdict": verdict, "mode": mode,
            "lambda_": lam, "err": err, "phases_used": 2, "preds": preds or {}, "n_rest": n_rest,
            "n_rest_from": "measured", "max_S_mode": max_S_mode}


def test_experimental_relation_and_its_exponent_error():
    for omega, H in ((0.6, 10.0), (1.0, 7.0), (1.4, 20.0)):
        lam, err = v2.experimental(omega, H)
        assert lam == pytest.approx(xp.experimental_lambda(omega, H), rel=1e-12)
        lo, _ = v2.experimental(omega, H, xp.EXP_EXPONENT - 0.03)
        hi, _ = v2.experimental(omega, H, xp.EXP_EXPONENT + 0.03)
        assert err == pytest.approx(max(abs(lo - lam), abs(hi - lam)))
        assert err > 0


def test_cell_error_takes_the_spread_over_phases():
    blk = {"lambda": 25.7, "lambda_err": 0.52, "phases": {
        "0": {"verdict": "f/2", "lambda": 26.8, "lambda_err": 0.6},
        "5": {"verdict": "f/2", "lambda": 28.6, "lambda_err": 0.36},
        "10": {"verdict": "f/4", "lambda": 58.9, "lambda_err": 4420.0},
        "15": {"verdict": "f/2", "lambda": 25.7, "lambda_err": 0.52}}}
    sig, s_phi, n = v2.cell_error(blk)
    assert n == 3
    assert s_phi == pytest.approx(np.std([26.8, 28.6, 25.7], ddof=1))
    assert sig == pytest.approx(math.hypot(0.52, s_phi))
    blk["phases"] = {"0": blk["phases"]["0"], "9": {"verdict": "f/2", "lambda": 30.0, "lambda_err": 9.0}}
    sig, s_phi, n = v2.cell_error(blk)  # the second phase is undetermined (σ/λ = 0.3)
    assert (n, s_phi, sig) == (1, 0.0, 0.52)


def _triangular(W: int, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """x, z of a triangular packing of unit discs, W per row, rows horizontal (2/√3 per d²)."""
    r, i = np.divmod(np.arange(W * rows), W)
    return (i + 0.5 * (r % 2) + 0.25) % W, 0.5 + r * math.sqrt(3) / 2


def test_rest_density_of_a_hexagonal_packing(tmp_path):
    """A triangular packing of unit discs, rows horizontal: 2/√3 beads per d²."""
    W = 60
    x, z = _triangular(W, 12)
    spp = 4
    frames = [(x, z)] * (spp * 3)
    blob = study2.heights_npz(frames, float(W), spp, np.arange(spp * 3, dtype=float))
    (tmp_path / "heights.npz").write_bytes(blob)
    assert v2.rest_density(tmp_path / "heights.npz") == pytest.approx(2 / math.sqrt(3), rel=0.03)


def test_pool_follows_the_first_study_rule_and_v3():
    a = cell(lam=30.0, err=1.0, seed=1)
    b = cell(lam=32.0, err=2.0, seed=2)
    c = cell(seed=3)  # no ripple: not pooled into lambda
    (g,) = v2.pool([a, b, c])
    assert g["lambda_"] == pytest.approx(31.0)
    assert g["err"] == pytest.approx(math.sqrt(np.var([30, 32], ddof=1) + (1 + 4) / 2))
    assert (g["seeds"], g["seeds_row"]) == (3, 2)
    lp, ep = v2.experimental(1.0, 10.0)
    assert g["agree_exp_Nd"] is (abs(31.0 - lp) <= 2 * math.hypot(g["err"], ep))
    assert v2.agree(10.0, 1.0, 12.0, 0.0) is True and v2.agree(10.0, 1.0, 12.1, 0.0) is False
    assert v2.agree(None, 1.0, 12.0, 0.0) is None


def test_a_row_needs_f2_at_mode_five():
    assert v2.is_row(cell(lam=30.0, err=1.0, mode=5))
    assert not v2.is_row(cell(lam=30.0, err=1.0, mode=4))
    assert not v2.is_row(cell(lam=30.0, err=1.0, verdict="f/4"))


def _on_relation(omegas, p=xp.EXP_EXPONENT, rel=0.02, N=10):
    out = []
    for om in omegas:
        x = xp.drive_frequency(om) * math.sqrt(N)
        lam = N * (1 + 1.1 * x ** (-p))
        out.append(cell(N=N, omega=om, lam=lam, err=rel * lam))
    return out


def test_exponent_recovers_the_experimental_exponent_and_refuses_another():
    pts = v2.pool(_on_relation([0.6, 0.7, 0.8, 1.0, 1.2, 1.4]))
    r = v2.exponent(pts)["Nd"]
    assert r["p"] == pytest.approx(1.32, abs=1e-6) and r["verdict"] == "agrees"
    assert v2.follows(pts)["Nd"]["verdict"] == "holds"
    r = v2.exponent(v2.pool(_on_relation([0.6, 0.7, 0.8, 1.0, 1.2, 1.4], p=0.9)))["Nd"]
    assert r["p"] == pytest.approx(0.9, abs=1e-6) and r["verdict"] == "differs"
    r = v2.exponent(v2.pool(_on_relation([0.8, 1.0, 1.2])))["Nd"]
    assert r["verdict"].startswith("inconclusive")


def test_exponent_takes_the_widest_cell_of_each_omega():
    pts = _on_relation([0.6, 0.7, 0.8, 1.0])
    pts.append(cell(omega=1.0, width=800.0))  # wider, no ripple: omega = 1 has no row
    r = v2.exponent(v2.pool(pts))["Nd"]
    assert r["verdict"].startswith("inconclusive: 3")


def _column(lams, Ns=(5, 7, 10, 15, 20)):
    return v2.pool([cell(N=n, row="N", lam=l, err=0.01 * l) for n, l in zip(Ns, lams)])


def test_saturation_verdicts():
    exp = [v2.experimental(1.0, n)[0] for n in (5, 7, 10, 15, 20)]
    assert v2.saturation(_column(exp))["verdict"]["Nd"] == "keeps growing as experiment does"
    assert v2.saturation(_column([22, 26, 29, 31, 31]))["verdict"]["Nd"] == "saturates"
    assert v2.saturation(_column([22, 26, 29, 31, 90]))["verdict"]["Nd"].startswith(
        "inconclusive: consistent with neither")
    assert v2.saturation(_column([22, 26], Ns=(5, 7)))["verdict"]["Nd"].startswith("inconclusive: 2")


def test_undulation_or_ripple_by_the_2w_cell():
    w = cell(N=15, row="N", width=240.0, lam=30.0, err=1.0)
    assert v2.undulation(v2.pool([w]))[0]["verdict"].startswith("inconclusive: the 2W")
    keeps = cell(N=15, row="robust", width=480.0, lam=30.5, err=1.0)
    assert v2.undulation(v2.pool([w, keeps]))[0]["verdict"].startswith("ripple")
    follows_ = cell(N=15, row="robust", width=480.0, lam=60.0, err=1.5)
    assert v2.undulation(v2.pool([w, follows_]))[0]["verdict"].startswith("undulation")
    a = cell(N=20, row="N", width=280.0, max_S_mode=1)
    b = cell(N=20, row="robust", width=560.0, max_S_mode=1)
    assert v2.undulation(v2.pool([a, b]))[0]["verdict"].startswith("undulation: the largest")
    b["max_S_mode"] = 2
    assert v2.undulation(v2.pool([a, b]))[0]["verdict"].startswith("inconclusive: no row")


def _f4_row(verdicts, omega=1.0, conv=None):
    cs = [cell(omega=omega, gamma=g, kn=1e5, row="pattern", verdict=vv,
               status="failed" if vv == "failed" else "ok", reason="guard" if vv == "failed" else "")
          for g, vv in zip((5.5, 6.0, 6.5, 7.0), verdicts)]
    if conv:
        cs.append(cell(omega=omega, gamma=6.0, kn=3e5, row="robust", verdict=conv))
    return cs


def test_f4_onset_verdicts():
    r = v2.f4_onset([], _f4_row(["none", "f/4", "f/4", "f/4"]))[1.0]
    assert (r["onset"], r["verdict"]) == (6.0, "agrees")
    assert v2.f4_onset([], _f4_row(["none", "none", "none", "f/4"]))[1.0]["verdict"] == "differs"
    assert v2.f4_onset([], _f4_row(["none"] * 4))[1.0]["verdict"] == "differs: no f/4 up to Γ = 7"
    r = v2.f4_onset([], _f4_row(["failed", "failed", "f/4", "f/4"]))[1.0]
    assert r["verdict"].startswith("inconclusive: 2 analysable") and r["reasons"]
    r = v2.f4_onset([], _f4_row(["none", "f/4", "f/4", "f/4"], conv="none"))[1.0]
    assert r["verdict"] == "inconclusive: not converged in kn"
    r = v2.f4_onset([], _f4_row(["none", "f/4", "f/4", "f/4"], conv="f/4"))[1.0]
    assert r["verdict"] == "agrees" and r["convergence"] == ("f/4", "f/4")


def test_follows_fails_for_experiment_and_judges_beta_apart():
    pts = v2.pool([cell(omega=om, lam=0.7 * v2.experimental(om, 10)[0], err=0.1,
                        preds={"lammps_1d": (0.7 * v2.experimental(om, 10)[0], 0.1)})
                   for om in (0.8, 1.0, 1.2)])
    fo = v2.follows(pts)
    assert fo["Nd"]["verdict"] == "fails for experiment"
    assert fo["beta"]["lammps_1d"] == (3, 3)
    assert fo["beta_verdict"].startswith("some")


def test_scaling_names_a_power_law_when_no_line_fits():
    pts = v2.pool([cell(omega=om, gamma=3.0, lam=40.0 * (3 / om) ** -2.0, err=0.01)
                   for om in (0.6, 0.8, 1.0, 1.2, 1.4)])
    sc = v2.scaling(pts)["Nd"]
    assert not sc["line_fits"]
    assert sc["powers"]["aω"][0] == pytest.approx(0.0, abs=1e-9)
    assert sc["best_power"] == "aω" or sc["powers"][sc["best_power"]][0] == pytest.approx(0.0, abs=1e-9)


def test_report_on_committed_cells(tmp_path):
    """The report runs on a committed new cell and three reclassified cells (nothing is run)."""
    new = tmp_path / "points"
    shutil.copytree(ROOT / "studies/quasi2d_dispersion2/points/N7_w1_G3_W320_s1",
                    new / "N7_w1_G3_W320_s1")
    (new / "broken").mkdir()
    (new / "broken" / "summary.json").write_text("{not json")
    rows = json.loads((ROOT / "studies/quasi2d_dispersion2/reclassify/reclassify.json").read_text())
    keep = [r for r in rows if r["id"] in ("N10_w0.8_G3_W240_s1", "N5_w1_G3_W190_s1",
                                           "N10_w1_G6_W190_s1")]
    (tmp_path / "re.json").write_text(json.dumps(keep))
    assert rep.main(["--points", str(new), "--reclassify", str(tmp_path / "re.json"),
                     "--first", str(ROOT / "studies/quasi2d_dispersion/points"),
                     "--out", str(tmp_path / "out")]) == 0
    args = ["--points", str(new), "--reclassify", str(tmp_path / "re.json"),
            "--first", str(ROOT / "studies/quasi2d_dispersion/points"), "--out", str(tmp_path / "out")]
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n" + rep.SUMMARY[0] + "\nold table\n" + rep.SUMMARY[1] + "\n\n"
                      + rep.HEADLINE[0] + "\nold text\n" + rep.HEADLINE[1] + "\nrest\n")
    before = readme.read_text()
    assert rep.main(args + ["--readme", str(readme), "--check"]) == 1
    assert readme.read_text() == before  # --check writes nothing
    assert rep.main(args + ["--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "old text" not in text and "old table" not in text and text.endswith("rest\n")
    assert "cells with an f/2 ripple at mode ≥ 5" in text
    # the first table: one row per claim, five columns (the last: the same rule with the
    # statistics of issue 31, post hoc), every verdict in words, none empty
    table = text.split(rep.SUMMARY[0])[1].split(rep.SUMMARY[1])[0].strip().splitlines()
    assert table[0] == ("| claim | verdict (pre-registered rule) | error | evidence | with the statistics "
                        "of issue 31 (post hoc) |")
    assert all(r.count(" | ") == 4 and "[second study](" in r for r in table[2:]) and len(table) >= 4
    assert all(r.split(" | ")[4].strip(" |") for r in table[2:])
    assert any("2πd/β" in r and "**differs**" in r for r in table[2:])
    assert rep.main(args + ["--readme", str(readme), "--check"]) == 0
    md = (tmp_path / "out" / "verdicts.md").read_text()
    assert "`N7_w1_G3_W320`" in md and "not analysable: `broken`" in md
    assert "failed: `N10_w1_G6_W190_s1`" in md and "bead–plate overlap guard" in md
    assert "Fix halt" not in md  # the raw LAMMPS message stays in the cell's summary
    assert "- **V4, H = N d: " in md and "- **V8, the f/4 onset at ω = 1: " in md
    assert "- **Post hoc: the same rules with the statistics of issue 31**" in md
    assert "  V4, H = N d: **" in md and "(pre-registered: " in md
    cells = v2.load_cells(new, tmp_path / "re.json", ROOT / "studies/quasi2d_dispersion/points")
    measured = [c for c in cells if c.get("n_rest_from") == "measured"]
    assert [c["id"] for c in measured] == ["N7_w1_G3_W320_s1"]
    for c in cells:  # the first study's cells take the V3 fall-back: all new cells (no N = 10, 5)
        if c["study"] == 1 and c["status"] == "ok":
            assert c["n_rest_from"] == "all new cells" and c["n_rest"] == measured[0]["n_rest"]
    assert next(c for c in cells if c["id"] == "broken")["status"] == "not analysable"
    for f in ("dispersion.csv", "lambda_over_H.png", "lambda_vs_N.png", "onsets.png", "spectra.png",
              "hysteresis.png"):
        assert (tmp_path / "out" / f).stat().st_size > 0


def test_report_refuses_missing_inputs(tmp_path, capsys):
    # one line each, before any work (issue 34: no usage text, no traceback)
    assert rep.main(["--points", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--points" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()
    assert rep.main(["--check", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--check needs --readme" in err and err.count("\n") == 1


def _wave_heights(tmp_path, amp_of_period, W=64, rows=10, K=48, mode=4, spp=4):
    """heights.npz of a triangular packing whose rows carry a standing f/2 wave of amplitude
    amp_of_period(k) at ``mode`` (the wave inverts every period)."""
    x0, z0 = _triangular(W, rows)
    frames = []
    for k in range(K):
        for _ in range(spp):
            frames.append((x0, z0 + amp_of_period(k) * (-1) ** k * np.cos(2 * math.pi * mode * x0 / W)))
    (tmp_path / "heights.npz").write_bytes(
        study2.heights_npz(frames, float(W), spp, np.arange(K * spp, dtype=float)))
    return tmp_path / "heights.npz"


def test_stationarity_of_a_steady_and_of_a_growing_wave(tmp_path):
    steady = v2.stationarity(_wave_heights(tmp_path, lambda k: 0.8), 0, 4)
    assert steady == pytest.approx(1.0, rel=0.05)
    growing = v2.stationarity(_wave_heights(tmp_path, lambda k: 0.2 + 0.02 * k), 0, 4)
    assert growing > 4.0
    assert v2.max_s_mode(tmp_path / "heights.npz", 0) == 4


def test_exponent_error_against_numpy_and_its_scaled_variant():
    rng = np.random.default_rng(7)
    cs = []
    for om in (0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.4):
        lam = v2.experimental(om, 10.0)[0]
        cs.append(cell(omega=om, lam=lam * (1 + 0.05 * rng.standard_normal()), err=0.01 * lam))
    pts = v2.pool(cs)
    r = v2.exponent(pts)["Nd"]
    H = 10.0
    lam = np.array([g["lambda_"] for g in pts])
    e = np.array([g["err"] for g in pts])
    x = np.log(np.array([xp.drive_frequency(g["omega"]) for g in pts]) * math.sqrt(H))
    y, ey = np.log(lam / H - 1), e / H / (lam / H - 1)
    coef, cov = np.polyfit(x, y, 1, w=1 / ey, cov="unscaled")
    assert r["p"] == pytest.approx(-coef[0], rel=1e-9)
    assert r["p_err"] == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-9)
    assert r["chi2_dof"] > 1
    assert r["p_err_scaled"] == pytest.approx(r["p_err"] * math.sqrt(r["chi2_dof"]), rel=1e-9)
    for key, se in (("verdict", r["p_err"]), ("verdict_scaled", r["p_err_scaled"])):
        assert r[key] == ("agrees" if abs(r["p"] - 1.32) <= 2 * math.hypot(se, 0.03) else "differs")


def test_saturation_ratio_error_and_the_both_case():
    sa = v2.saturation(_column([22, 26, 29, 31, 33]))
    assert sa["r"] == pytest.approx(33 / 31)
    assert sa["r_err"] == pytest.approx(33 / 31 * math.hypot(0.01, 0.01))
    wide = v2.pool([cell(N=n, row="N", lam=l, err=0.2 * l)
                    for n, l in zip((5, 7, 10, 15, 20), (22, 26, 29, 31, 33))])
    assert v2.saturation(wide)["verdict"]["Nd"] == "inconclusive: consistent with both"


def test_undulation_without_modes_is_inconclusive():
    a = cell(N=20, row="N", width=280.0, max_S_mode=None)
    b = cell(N=20, row="robust", width=560.0, max_S_mode=None)
    assert v2.undulation(v2.pool([a, b]))[0]["verdict"].startswith("inconclusive: no largest")


def test_scaling_leaves_out_changed_knobs_and_robustness_rows():
    base = [cell(omega=om, lam=30.0 + 5 * om, err=0.5) for om in (0.8, 1.0, 1.2)]
    odd = cell(omega=1.0, lam=300.0, err=0.5, kn=1e5)
    odd["changed"] = "kn"
    rob = cell(omega=1.0, lam=300.0, err=0.5, width=800.0, row="robust")
    assert v2.scaling(v2.pool(base + [odd, rob]))["Nd"] == v2.scaling(v2.pool(base))["Nd"]


def test_pool_takes_predictions_from_the_seeds_that_ran():
    bad = cell(seed=1, status="failed", reason="guard", lam=None)
    bad["preds"] = {}
    a = cell(seed=2, lam=30.0, err=1.0, preds={"layers": (200.0, 10.0), "lammps_1d": (90.0, 3.0)})
    b = cell(seed=3, lam=31.0, err=1.0, preds={"layers": (220.0, 10.0), "lammps_1d": (90.0, 3.0)})
    (g,) = v2.pool([bad, a, b])
    assert g["layers"] == pytest.approx(210.0)
    assert g["layers_err"] == pytest.approx(math.sqrt(100 + np.var([200, 220], ddof=1)))
    assert (g["lammps_1d"], g["lammps_1d_err"]) == (90.0, 3.0)
    assert g["n_rest"] == 1.0 and g["reasons"] == [f"{bad['id']}: guard"]


def test_a_ramp_cell_is_reported_by_its_own_rules_and_pooled_nowhere(tmp_path):
    pts = tmp_path / "points"
    d = pts / "N10_w1_G2to3.2by0.1_W190_s1_ramp24"
    d.mkdir(parents=True)
    segs = [{"index": i, "gamma": g, "direction": dr, "status": "ok", "verdict": v,
             "f2_excess": 0.1, "f2_power": 0.2}
            for i, (g, dr, v) in enumerate([(2.5, "up", "none"), (2.6, "up", "f/2"),
                                            (2.5, "down", "f/2"), (2.4, "down", "none")])]
    hyst = {"segments": segs, "onset_up": 2.6, "onset_down": 2.5, "resolution": 0.1,
            "hysteresis": "hysteretic", "width": 0.1, "reason": None}
    params = {"row": "hysteresis", "omega": 1.0, "gamma": 3.2, "N": 10, "width": 190.0, "seed": 1,
              "kn": 1e4, "dt_fraction": 15.0, "mu": 0.5, "e": 0.7, "e_wall": 0.7, "a": 3.2,
              "a_omega": 3.2, "lambda_exp": 37.2, "changed": []}
    (d / "summary.json").write_text(json.dumps({"id": d.name, "params": params, "status": "ok",
                                                "hysteresis": hyst}))
    cells = [v2.new_cell(d)]
    assert v2.pool(cells) == []
    lines = rep.verdict_lines(cells, v2.pool(cells))
    (line,) = [x for x in lines if "Hysteresis" in x]
    assert "onset going up Γ = 2.6, going down Γ = 2.5" in line and "hysteretic" in line
    from analysis.io import save_figure

    save_figure(tmp_path / "h.png", rep.fig_hysteresis(cells))
    save_figure(tmp_path / "h0.png", rep.fig_hysteresis([]))
    assert (tmp_path / "h.png").stat().st_size > (tmp_path / "h0.png").stat().st_size
    hyst.pop("onset_up")
    (d / "summary.json").write_text(json.dumps({"id": d.name, "params": params, "status": "ok",
                                                "hysteresis": hyst}))
    lines = rep.verdict_lines([v2.new_cell(d)], [])
    assert any("not analysable" in x for x in lines if "Hysteresis" in x)


def test_a_row_needs_a_determined_wavelength():
    ok = cell(lam=30.0, err=7.4, mode=6)
    loose = cell(lam=30.0, err=7.6, mode=6)
    assert v2.is_row(ok) and not v2.undetermined(ok)
    assert not v2.is_row(loose) and v2.undetermined(loose)
    (g,) = v2.pool([loose])
    assert g["lambda_"] is None
    assert any("undetermined λ" in x and loose["id"] in x for x in rep.verdict_lines([loose], [g]))


# --------------------------------------------------------------------------- the statistics of issue 31 (post hoc)


def test_cell_dof_is_welch_of_fisher_and_the_phase_spread():
    assert v2.cell_dof({"fisher": 1.0, "s_phi": 1.0, "phases_used": 4}) == pytest.approx(4.0 / (1.0 / 3))
    assert v2.cell_dof({"fisher": 1.0, "s_phi": 0.0, "phases_used": 4}) == math.inf
    assert v2.cell_dof({"fisher": 1.0, "s_phi": 0.5, "phases_used": 1}) == math.inf


def _row_cell(cid, lam, err, seed, **kw):
    c = {"id": cid, "study": 2, "row": "N", "omega": 1.0, "gamma": 3.0, "N": 10, "width": 190.0,
         "seed": seed, "kn": 1e4, "dt_fraction": 15.0, "mu": 0.5, "e": 0.7, "e_wall": 0.7, "a": 3.0,
         "a_omega": 3.0, "changed": "", "surface": "half-density", "status": "ok", "verdict": "f/2",
         "mode": 6, "lambda_": lam, "fisher": err, "s_phi": 0.0, "phases_used": 1, "err": err,
         "preds": {}, "preds_ph": {}, "n_rest": 1.0, "seen_before": False}
    c.update(kw)
    return c


def test_post_hoc_pool_is_the_inference_pool_and_the_preregistered_one_stays():
    from analysis import inference as I

    cells = [_row_cell("a_s1", 31.3, 3.3, 1), _row_cell("a_s2", 28.2, 6.0, 2)]
    pre, = v2.pool(cells)
    post, = v2.pool(cells, v2.POST)
    assert pre["err"] == pytest.approx(math.sqrt(np.std([31.3, 28.2], ddof=1) ** 2 + (3.3**2 + 6.0**2) / 2))
    ref = I.pool([31.3, 28.2], [3.3, 6.0], [math.inf, math.inf])
    assert (post["lambda_"], post["err"], post["dof"], post["pool_method"]) == (
        pytest.approx(ref.value), pytest.approx(ref.err), ref.dof, ref.method)
    assert post["stats"] == v2.POST and pre["stats"] == v2.PRE and pre["dof"] is None


def test_post_hoc_v6_uses_student_t_at_the_ratios_dof():
    """r − 1 = 2.05 σ_r: beyond 2σ for Gaussian errors (keeps growing), within it when each λ's
    error has 3 dof (the ratio's Welch dof is 6: Student-t 2σ = t₆(Φ(2)) / t₃(Φ(1)) σ_r = 2.10 σ_r)."""
    from analysis import inference as I

    sr = 0.09
    r = 1.0 + 2.05 * sr

    def pts(dof):
        out = []
        for N, lam in ((5, 20.0), (7, 25.0), (10, 25.0 * r)):
            out.append({"N": N, "omega": 1.0, "gamma": 3.0, "width": 190.0 + N, "study": 2, "row": "N",
                        "changed": "", "kn": 1e4, "mu": 0.5, "lambda_": lam, "err": sr / r / math.sqrt(2) * lam,
                        "dof": dof, "stats": v2.POST, "ids": [f"N{N}"], "exp_Nd": lam, "exp_packed": lam,
                        "seen_before": False})
        return out

    wide, narrow = v2.saturation(pts(math.inf)), v2.saturation(pts(3.0))
    assert wide["r"] == pytest.approx(r) and wide["r_err"] == pytest.approx(sr) and wide["r_dof"] == math.inf
    assert wide["verdict"]["Nd"] == "keeps growing as experiment does"
    assert narrow["r_dof"] == pytest.approx(6.0)  # Welch: two equal terms of 3 dof
    assert narrow["r_err"] == pytest.approx(sr * I.t_factor(6) / I.t_factor(3))
    assert I.t_factor(6, 2.0) / I.t_factor(3) == pytest.approx(2.10, abs=0.01)
    assert narrow["verdict"]["Nd"] == "inconclusive: consistent with both"
