"""The quasi-2D dispersion study (issue 14): experimental relation, classifier, lambda from S(q),
the plan and its refusals, failures as data, seeds pooled, verdicts, figures, and one small
end-to-end run of the workflow target."""

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis.cells.quasi2d import surface as surf
from analysis.errors import SceneError, SimulationError
from analysis.quasi2d import check_supported, default_scene
from analysis.studies.dispersion1 import rules as collect, plan as D
from analysis.studies.dispersion1 import figures as DF
from analysis.cells.quasi2d import experiment as X
from analysis.plots import quasi2d as F
from figure_checks import ascii_problems, assert_readable

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_quasi2d_dispersion")

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")


# ----------------------------------------------------------------------------- experiment


def test_experimental_relation_at_a_point_computed_by_hand():
    # f = omega / 2 pi = 0.5 and H = 4: f sqrt(H/g) = 1, so lambda / H = 1.0 + 1.1 = 2.1
    assert X.experimental_lambda(math.pi, 4.0) == pytest.approx(8.4, rel=1e-12)
    # f sqrt(H/g) = 0.5: lambda/H = 1 + 1.1 * 2**1.32
    assert X.experimental_lambda(math.pi, 1.0) == pytest.approx(1.0 + 1.1 * 2 ** 1.32, rel=1e-12)
    # the width rule: W >= 240 d at omega = 0.8, N = 10
    assert 230 < X.min_width(0.8, 10) <= 240
    with pytest.raises(ValueError, match="omega"):
        X.experimental_lambda(0.0, 10)
    with pytest.raises(ValueError, match="H"):
        X.experimental_lambda(1.0, 0.0)


# ----------------------------------------------------------------------------- the classifier


def _standing(K, n=120, m=6, A=2.0, signs=None, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    x = np.arange(n) + 0.5
    wave = A * np.cos(2 * np.pi * m * x / n)
    s = np.array([signs[k % len(signs)] for k in range(K)], dtype=float)
    return 5.0 + s[:, None] * wave[None, :] + noise * rng.standard_normal((K, n))


@pytest.mark.parametrize("signs, expected", [
    ((1, -1), "f/2"),          # inverted every T, repeats every 2T
    ((1, 1, -1, -1), "f/4"),   # inverted every 2T, repeats every 4T
    ((1,), "f"),               # the same relief every period
])
def test_classifier_on_standing_waves(signs, expected):
    p = surf.classify_pattern(_standing(40, signs=signs, noise=0.1))
    assert p.pattern == expected


def test_classifier_flat_and_noise():
    rng = np.random.default_rng(3)
    flat = 5.0 + 0.05 * rng.standard_normal((40, 120))
    assert surf.classify_pattern(flat).pattern == "flat"
    noise = 5.0 + 2.0 * rng.standard_normal((40, 120))
    assert surf.classify_pattern(noise).pattern == "disordered"


# ----------------------------------------------------------------------------- lambda from S(q)


def test_wavelength_of_a_noisy_surface_of_known_wavelength():
    W, lam = 200, 25.0  # mode 8
    h = _standing(60, n=W, m=int(W / lam), A=1.0, signs=(1, -1), noise=0.5, seed=7)
    wl = surf.wavelength(h, float(W))
    assert wl.significant and wl.mode == 8
    assert abs(wl.wavelength - lam) <= 2 * wl.wavelength_err
    assert wl.wavelength_err > 0


def test_pure_noise_gives_no_significant_peak():
    rng = np.random.default_rng(11)
    wl = surf.wavelength(rng.standard_normal((60, 200)), 200.0)
    assert not wl.significant


# ----------------------------------------------------------------------------- plan and refusals


def _section(**row):
    base = {"row": "f", "omega": 1.0, "gamma": 3.0, "seeds": [1, 2]}
    base.update(row)
    return {"physics": {"transient": 1, "measure": 2, "samples_per_period": 8},
            "rows": [base, {"row": "N", "omega": 1.0, "gamma": 3.0, "N": [10, 5], "seeds": [1]}]}


def test_plan_orders_by_value_deduplicates_and_sizes_cells():
    pts = D.plan(_section())
    ids = [p.id for p in pts]
    assert ids[0].endswith("_s1") and ids[1].endswith("_s2")  # seed 1 first
    assert len(ids) == len(set(ids)) == 3  # the N = 10 point of row N is the row f point
    for p in pts:
        assert p.width >= 5 * X.experimental_lambda(p.omega, p.N) and not p.narrow
        assert p.a == pytest.approx(p.gamma / p.omega ** 2)
    narrow = D.plan({"rows": [{"row": "x", "omega": 1.0, "gamma": 3.0, "width": 50}]})[0]
    assert narrow.narrow


@pytest.mark.parametrize("row, name", [
    ({"N": 1}, "N"), ({"gamma": 0.0}, "gamma"), ({"gamma": -1.0}, "gamma"),
    ({"width": 0}, "width"), ({"width": -5}, "width"), ({"seeds": [1.5]}, "seed"),
    ({"seeds": ["a"]}, "seed"), ({"omega": 0}, "omega"),
])
def test_bad_points_are_refused_naming_the_parameter(row, name):
    with pytest.raises(D.StudyError, match=name):
        D.plan(_section(**row))


def test_quasi2d_cell_refuses_one_layer_and_no_vibration():
    with pytest.raises(SceneError, match="N"):
        check_supported(default_scene(N=1))
    with pytest.raises(SceneError, match="Gamma"):
        check_supported(default_scene(a=0.0))


def test_point_scene_carries_seed_knobs_and_friction_choice():
    p = D.plan({"rows": [{"row": "r", "omega": 1.2, "gamma": 3.0, "mu": 0, "seeds": [7],
                          "kn": 2e4}]})[0]
    sc = p.scene()
    assert sc.seed == 7 and sc.lammps.kn == 2e4 and sc.a == pytest.approx(3.0 / 1.44)
    assert not sc.has("friction") and not sc.has("rotation") and sc.has("side_walls")
    assert p.id.endswith("_kn20000_mu0") and p.changed == ("kn", "mu")
    assert default_scene().has("friction")


# ----------------------------------------------------------------------------- failures and summaries


def test_a_cell_that_blows_up_is_a_failed_point_with_its_reason(tmp_path, monkeypatch):
    from analysis.cells.quasi2d import runner

    def boom(scene, workdir=None, progress=False):
        raise SimulationError(scene.label, "step 1234", "lost atoms: 2398 of 2400")

    monkeypatch.setattr(runner, "run", boom)
    p = D.plan(_section())[0]
    s = D.run_point(p, tmp_path / "out", tmp_path / "cell", predictions=None)
    assert s["status"] == "failed" and "lost atoms" in s["reason"]
    on_disk = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert on_disk["status"] == "failed" and on_disk["params"]["id"] == p.id
    rows = [collect.cell_row(dict(on_disk, _dir=str(tmp_path / "out")))]
    g = collect.group_rows(rows)[0]
    assert g["seeds_failed"] == 1 and "lost atoms" in g["failed_reasons"]


def test_committed_point_is_copied_only_with_the_same_parameters(tmp_path):
    p, q = D.plan(_section())[:2]
    src = tmp_path / "committed" / p.id
    src.mkdir(parents=True)
    (src / "summary.json").write_text(json.dumps({"params": p.params(), "id": p.id}))
    assert D.copy_committed(tmp_path / "committed", p, tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").exists()
    assert not D.copy_committed(tmp_path / "committed", q, tmp_path / "out2")
    changed = D.plan(_section(transient=3))[0]
    assert changed.id == p.id and not D.copy_committed(tmp_path / "committed", changed, tmp_path / "o3")


# ----------------------------------------------------------------------------- verdicts and seeds


def test_verdict_rule():
    assert collect.verdict(30.0, 2.0, 34.0, 0.0) == "agrees"  # 4 <= 2 * 2
    assert collect.verdict(30.0, 1.0, 90.0, 10.0) == "differs: × 3"
    assert collect.verdict(None, None, 30.0, 0.0) == "no ripple"
    assert collect.verdict(30.0, 1.0, None, None) == "no prediction"


def test_prediction_is_finite_only_where_beta_exceeds_two_sigma():
    assert collect.finite_beta({"beta": 1e-15, "beta_err": 1e-3})[0] is None
    assert collect.finite_beta({"beta": -0.02, "beta_err": 1e-3})[0] is None
    lam, err, _ = collect.finite_beta({"beta": 0.05, "beta_total_err": 0.005})
    assert lam == pytest.approx(2 * math.pi / 0.05) and err == pytest.approx(lam * 0.1)


def _fake_summary(seed, lam, err, pattern="f/2", omega=1.0, gamma=3.0, N=10):
    p = D.plan({"rows": [{"row": "f", "omega": omega, "gamma": gamma, "N": N, "seeds": [seed]}]})[0]
    return {"id": p.id, "row": "f", "params": p.params(), "status": "ok", "reason": None,
            "pattern": pattern, "ripple": lam is not None, "lambda_measured": lam,
            "lambda_measured_err": err, "lambda_peak": lam or 50.0,
            "surface": {"prominence": 5.0, "mode": 6, "lambda": lam, "significant": lam is not None},
            "layers": {"beta": 0.02, "beta_err": 0.001}, "predictions": {},
            "cost": {"wall_seconds": 10.0, "nprocs": 1, "bead_steps": 1000}}


def test_seeds_are_pooled_mean_and_spread_with_peak_width():
    rows = [collect.cell_row(_fake_summary(1, 30.0, 1.0)), collect.cell_row(_fake_summary(2, 34.0, 3.0))]
    g = collect.group_rows(rows)
    assert len(g) == 1
    g = g[0]
    spread = np.std([30.0, 34.0], ddof=1)
    assert g["lambda_measured"] == pytest.approx(32.0)
    assert g["lambda_measured_err"] == pytest.approx(math.sqrt(spread ** 2 + (1 + 9) / 2))
    assert g["seeds"] == "1,2" and g["seeds_with_ripple"] == 2
    assert g["verdict_layers"] == collect.verdict(32.0, g["lambda_measured_err"],
                                                   g["lambda_layers"], g["lambda_layers_err"])
    assert g["bead_steps"] == 2000


# ----------------------------------------------------------------------------- figures


def _groups(with_ripple: bool):
    ss = [_fake_summary(1, 30.0 if with_ripple else None, 2.0, omega=w, gamma=G, N=N,
                        pattern="f/2" if with_ripple else "disordered")
          for w, G, N in ((0.8, 3.0, 10), (1.0, 3.0, 10), (1.2, 3.0, 10), (1.0, 3.0, 5),
                          (1.0, 2.0, 10), (1.0, 6.0, 10))]
    return collect.group_rows([collect.cell_row(s) for s in ss])


@pytest.mark.parametrize("with_ripple", [True, False])
def test_study_figures_are_readable(with_ripple):
    g = _groups(with_ripple)
    for fig in (DF.fig_lambda_over_H(g), DF.fig_lambda_vs_N(g), DF.fig_pattern_diagram(g)):
        assert_readable(fig)
    if not with_ripple:
        texts = " ".join(t.get_text() for t in DF.fig_lambda_over_H(g).axes[0].texts)
        assert "no significant ripple" in texts


@pytest.mark.parametrize("significant", [True, False])
def test_structure_factor_figure_band_peak_and_predictions(significant):
    W = 200
    h = _standing(40, n=W, m=8, A=1.0 if significant else 0.0, signs=(1, -1), noise=0.3)
    rec = D.structure_factor_record(h, float(W))
    wl = surf.wavelength(h, float(W))
    assert wl.significant is significant
    fig = F.fig_structure_factor(rec["lambda"], rec["S"], rec["median"], wl.wavelength,
                                 wl.significant, {"quasi-2D layers": 40.0, "1D LAMMPS": 900.0},
                                 "S(q) test", mode=wl.mode)
    assert_readable(fig)
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert any("not significant" in t for t in labels)
    assert any(t.startswith("peak") for t in labels) is significant
    assert any("quasi-2D layers" in t for t in labels)
    assert "1D LAMMPS 900" in fig.axes[0].get_title()  # outside the axis: named in the title


def test_comparison_figure_says_no_significant_ripple():
    rows = [{"lambda_measured": None, "lambda_peak": 50.0, "lambda_1d_reference": 100.0,
             "lambda_1d_reference_err": 5.0, "omega": 1.0, "a": 3.0, "pattern": "disordered"}]
    fig = F.fig_comparison(rows)
    assert_readable(fig)
    assert any("no significant ripple" in t.get_text() for t in fig.axes[0].texts)


def test_spacetime_and_saturation_figures_are_readable():
    assert_readable(F.fig_spacetime(_standing(20, signs=(1, -1)), 120.0, "h(x, t)"))
    assert_readable(DF.fig_saturation(_standing(20, signs=(1, -1), noise=0.2), 120.0, 50.0, "sat"))
    assert_readable(DF.fig_saturation(_standing(20, signs=(1, -1), noise=0.2), 120.0, 50.0, "sat",
                                      mode=6))


# ----------------------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    wd = tmp_path_factory.mktemp("q2d_dispersion")
    cmd = [str(SNAKEMAKE), "quasi2d_dispersion", "--snakefile", str(REPO / "Snakefile"),
           "--directory", str(wd), "--profile", str(REPO / "workflow/profiles/local"), "--cores", "1",
           "--configfile", str(REPO / "config.yaml"),
           str(REPO / "tests/overlays/quasi2d_dispersion_tiny.yaml")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)
    assert out.returncode == 0, out.stderr[-4000:]
    return wd / "results" / "quasi2d_dispersion_tiny"


def test_tiny_study_runs_through_the_workflow_target(tiny_study):
    rows = list(csv.DictReader(line for line in open(tiny_study / "dispersion.csv")
                               if not line.startswith("#")))
    assert len(rows) == 2
    for r in rows:
        assert r["status"] == "ok" and r["narrow"] == "True"  # W = 30 d < 5 x 28.9 d
        assert float(r["wall_seconds"]) > 0 and int(r["ranks"]) == 1 and int(r["bead_steps"]) > 0
        assert r["pattern"] in surf.PATTERNS
    nofric = [r for r in rows if r["changed"] == "mu"][0]
    assert float(nofric["mu"]) == 0
    summary = json.loads((tiny_study / "points" / nofric["id"] / "summary.json").read_text())
    assert "friction" not in [e["name"] for e in summary["scene"]["effects"]]
    assert summary["commit"] and summary["command"].startswith("snakemake")
    assert summary["predictions"]["reference_cluster"]["status"] == "ok"
    strobe = D.load_strobe(tiny_study / "points" / nofric["id"])
    assert strobe["h"].shape == (4, 30)  # measure = 4 periods, 30 slices
    assert (tiny_study / "points" / nofric["id"] / "strobe.npz").stat().st_size < 300_000
    table = (tiny_study / "table.md").read_text()
    assert "(narrow)" in table and table.count("\n") == 4
    for name in ("lambda_over_H_vs_f.png", "lambda_vs_N.png", "pattern_diagram.png"):
        assert (tiny_study / name).stat().st_size > 1000
    assert len(list((tiny_study / "figures").glob("sq_*.png"))) == 2
    assert len(list((tiny_study / "figures").glob("saturation_*.png"))) == 2


def test_report_rebuilds_from_summaries_without_running(tiny_study, tmp_path):
    out = subprocess.run([sys.executable, "-m", "analysis.quasi2d", "dispersion-report",
                          "--points", str(tiny_study / "points"), "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=120, cwd=REPO)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "table.md").read_text() == (tiny_study / "table.md").read_text()


@pytest.mark.parametrize("args, name", [
    (["--seed", "1.5"], "--seed"), (["--width", "0"], "width"), (["--width", "-3"], "width"),
    (["--N", "1"], "N"), (["--points", "1.0:0"], "a"),
])
def test_compare_cli_refuses_bad_input_naming_the_parameter(tmp_path, args, name):
    cmd = [sys.executable, "-m", "analysis.quasi2d", "compare", "--points", "1.0:3.0",
           "--out", str(tmp_path / "out"), "--no-1d"] + args
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=REPO)
    assert out.returncode in (1, 2) and name in out.stderr
    assert len(out.stderr.strip().splitlines()) <= 3  # a short message, no traceback
    assert not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------- robustness verdicts

from analysis.studies.dispersion1 import robustness as R  # noqa: E402


def _robust_section():
    common = {"omega": 1.0, "gamma": 3.0, "seeds": [1]}
    return {"physics": {"transient": 1, "measure": 2, "samples_per_period": 4},
            "rows": [{"row": "f", "width": 120, **common},
                     {"row": "robust", "width": 240, **common},                       # 2W
                     {"row": "robust", "width": 120, "kn": 1.0e5, **common},          # kn x 10
                     {"row": "robust", "width": 120, "dt_fraction": 100, **common},   # dt / 2
                     {"row": "robust", "width": 120, "mu": 0, **common}]}             # no friction


def _point_dir(tmp_path, p, lam, err, amp=2.0, status="ok", K=100):
    """A synthetic committed point: summary.json + strobe.npz of an f/2 standing wave of
    wavelength lam (amplitude amp) with saltating beads; lam None = no ripple."""
    d = tmp_path / p.id
    d.mkdir(parents=True)
    s = _fake_summary(1, lam, err)
    s.update(id=p.id, row=p.row, params=p.params(), status=status,
             reason=None if status == "ok" else "lost atoms: 3 of 1200")
    n = int(p.width)
    if status == "ok":
        m = int(round(p.width / (lam or 12.0)))
        h = _standing(K, n=n, m=m, A=amp if lam else 0.0, signs=(1, -1), noise=0.3, seed=m)
        rng = np.random.default_rng(1)
        fly = rng.random(h.shape) < 0.03
        h[fly] += rng.uniform(5, 30, size=fly.sum())
        blob, _ = D._strobe_bytes({"h": h, "t": np.arange(K, dtype=float)}, 1, 0, None)
        (d / "strobe.npz").write_bytes(blob)
        s["surface"].update(mode=m, flat_amplitude=0.5, corr_min=0.5, lambda_min=3.0)
    (d / "summary.json").write_text(json.dumps(s))
    return d


def _rows(tmp_path, spec):
    """spec: point index in the plan -> (lam, err, amp, status); the rest not committed."""
    pts = D.plan(_robust_section())
    dirs = [_point_dir(tmp_path, pts[i], *v) for i, v in spec.items()]
    cells = [{**collect.cell_row(s), **R.strobe_metrics(s)} for s in collect.load_summaries(dirs)]
    return pts, cells, {r["id"]: r for r in R.robustness_rows(cells, pts)}


def test_robustness_verdicts_on_synthetic_summaries(tmp_path):
    pts, cells, rows = _rows(tmp_path, {0: (20.0, 0.5, 2.0, "ok"), 1: (20.0, 0.5, 2.0, "ok"),
                                        2: (30.0, 0.5, 4.0, "ok"), 3: (20.0, 0.5, 2.0, "failed")})
    base, twice, kn, dt, mu = (p.id for p in pts)
    assert set(rows) == {twice, kn, dt, mu}  # one line per robustness point, the base has none
    assert all(r["base"] == base for r in rows.values())
    w = rows[twice]
    assert w["lambda_verdict"] == "agrees" and (w["mode"], w["mode_base"]) == (12, 6)
    assert w["cell_size_verdict"].startswith("independent of W")
    assert w["peak_verdict"] == "agrees"
    k = rows[kn]
    assert k["lambda_verdict"] == "differs: × 1.5" and "cell_size_verdict" not in k
    assert k["peak_verdict"].startswith("differs: ×")  # S ~ A^2: × 4 up to noise
    assert 3.0 < k["peak"] / k["peak_base"] < 5.0
    assert rows[dt]["status"].startswith("failed") and "lost atoms" in rows[dt]["status"]
    assert rows[mu]["status"] == "not run yet"
    lines = R.robustness_lines(list(rows.values()))
    assert any("not run yet" in ln and mu in ln for ln in lines)
    assert any("μ = 0 vs 0.5" in ln for ln in lines) and any("W = 240 vs 120 d" in ln for ln in lines)
    # rule 2 sees the f/2 wave through the saltating beads of every stored stroboscope
    assert {c["pattern_band"] for c in cells if c["status"] == "ok"} == {"f/2"}
    assert {c["saturation"] for c in cells if c["status"] == "ok"} == {"saturated"}


def test_a_peak_that_follows_the_cell_and_a_base_with_too_few_modes(tmp_path):
    pts, _, rows = _rows(tmp_path / "a", {0: (20.0, 0.5, 2.0, "ok"), 1: (40.0, 0.5, 2.0, "ok")})
    assert rows[pts[1].id]["cell_size_verdict"] == "follows the cell"
    pts, _, rows = _rows(tmp_path / "b", {0: (40.0, 0.5, 2.0, "ok"), 1: (40.0, 0.5, 2.0, "ok")})
    assert rows[pts[1].id]["cell_size_verdict"] == "λ stays, mode < 5"  # mode 3 at W
    pts, _, rows = _rows(tmp_path / "c", {0: (20.0, 0.5, 2.0, "ok"), 1: (None, None, 2.0, "ok")})
    assert rows[pts[1].id]["cell_size_verdict"] == "not tested: no ripple in this cell"


def test_without_a_plan_only_the_robustness_cells_that_ran_are_listed(tmp_path):
    pts, cells, _ = _rows(tmp_path, {0: (20.0, 0.5, 2.0, "ok"), 2: (20.0, 0.5, 2.0, "ok")})
    rows = R.robustness_rows(cells)
    assert [r["id"] for r in rows] == [pts[2].id] and rows[0]["lambda_verdict"] == "agrees"


def test_peak_power_compares_across_widths_and_the_peak_height_does_not():
    """One surface statistics (a peak of finite width in q around lambda = 20 d) in W and 2W: S at
    the peak mode halves (twice as many modes share the peak), the power within 20 % of it does
    not.  That is why the W vs 2W verdict compares peak_power."""
    rng = np.random.default_rng(5)
    out = {}
    for W in (120, 240):
        x = np.arange(W) + 0.5
        n = np.arange(1, W // 2)
        q, q0 = 2 * np.pi * n / W, 2 * np.pi / 20.0
        amp = np.sqrt(2 * np.exp(-0.5 * ((q - q0) / (0.1 * q0)) ** 2) * (2 * np.pi / W))
        phases = rng.uniform(0, 2 * np.pi, size=(100, n.size))
        h = 10 + np.einsum("n,knx->kx", amp, np.cos(2 * np.pi * n[None, :, None] * x / W
                                                     + phases[:, :, None]))
        mode = int(n[np.argmax(amp)])
        out[W] = (R.peak_height(h, mode)[0], R.peak_power(h, mode)[0], mode)
    assert (out[120][2], out[240][2]) == (6, 12)
    assert out[240][0] / out[120][0] == pytest.approx(0.5, rel=0.05)
    assert out[240][1] / out[120][1] == pytest.approx(1.0, abs=0.1)


def test_collapse_names_the_variable_and_says_whether_the_difference_decides():
    pts = ((0.8, 3.0, 10), (1.0, 3.0, 10), (1.2, 3.0, 10), (1.0, 3.0, 5), (1.0, 2.0, 10),
           (1.0, 6.0, 10))

    def line(lam_of):
        ss = [_fake_summary(1, lam_of(G / w), 0.5, omega=w, gamma=G, N=N) for w, G, N in pts]
        return collect.scaling_claims(collect.group_rows([collect.cell_row(s) for s in ss]))[0]

    exact = line(lambda aw: 10.0 + 5.0 * aw)  # lambda exactly linear in a omega
    assert "Smallest: aω; next" in exact and exact.endswith(": aω fits better.")
    flat = line(lambda aw: 30.0)  # every variable fits a constant equally well
    assert flat.endswith(" fit alike.")


def test_a_peak_below_mode_5_is_flagged_and_a_second_collapse_leaves_it_out():
    """A ripple whose peak sits at mode n < 5 has fewer than 5 wavelengths in its cell: the table
    says so, and the collapse is fitted once over every ripple point and once without those."""
    pts = ((0.8, 3.0, 10, 6), (1.0, 3.0, 10, 6), (1.2, 3.0, 10, 7), (1.0, 3.0, 5, 8),
           (1.0, 5.0, 10, 4))
    ss = []
    for w, G, N, mode in pts:
        s = _fake_summary(1, 10.0 + 5.0 * G / w, 0.5, omega=w, gamma=G, N=N)
        s["surface"]["mode"] = mode
        ss.append(s)
    groups = collect.group_rows([collect.cell_row(s) for s in ss])
    assert sorted(g["ripple_min_mode"] for g in groups) == [4, 6, 6, 7, 8]
    table = collect.table_markdown(groups)
    assert table.count("(mode 4 < 5)") == 1 and "(mode 6 < 5)" not in table
    lines = collect.scaling_claims(groups)
    assert lines[0].startswith("Collapse of λ over 5 ripple points")
    assert lines[1].startswith("Collapse of λ over 4 ripple points with the peak at mode ≥ 5")
    for g in groups:  # every peak resolved: no second line
        g["ripple_min_mode"] = 6
    assert not collect.scaling_claims(groups)[1].startswith("Collapse")


def test_the_study_text_is_unicode():
    """table.md, verdicts.md and the generated blocks say ±, χ², ×, aω and f√(H/g), never ASCII."""
    from analysis.studies.dispersion1 import report as SR

    pts = ((0.8, 3.0, 10), (1.0, 3.0, 10), (1.2, 3.0, 10), (1.0, 3.0, 5), (1.0, 2.0, 10))
    ss = [_fake_summary(1, 10.0 + 5.0 * G / w, 0.5, omega=w, gamma=G, N=N) for w, G, N in pts]
    cells = [collect.cell_row(s) for s in ss]
    groups = collect.group_rows(cells)
    out = {"cells": cells, "groups": groups, "claims": collect.scaling_claims(groups)}
    text = "\n".join([collect.table_markdown(groups), *out["claims"], SR.headline_block(out)])
    assert ascii_problems(text) == [] and "χ²/dof" in text and "aω" in text



# --------------------------------------------------------------------------- the statistics of issue 31 (post hoc)


def test_post_hoc_prediction_needs_beta_significant_at_its_dof():
    """β = 2.1 published errors: finite by the pre-registered plain 2σ, not by Student-t at 9 dof
    (2.19); a record with a large dof (beta_total_dof) is finite again."""
    from analysis.inference import k_sigma
    from analysis.studies.dispersion1 import rules as C

    e = {"status": "ok", "beta": 0.021, "beta_total_err": 0.01}
    assert C.finite_beta(e)[2] == "ok"
    lam, err, dof, note = C.finite_beta_post_hoc(e)
    assert (lam, err, dof, note) == (None, None, 9.0, "beta not > 2 sigma (Student-t)")
    assert C.finite_beta_post_hoc({**e, "beta_total_dof": 1e6})[3] == "ok"
    edge = {**e, "beta": 0.01 * k_sigma(2, 9)}
    assert C.finite_beta_post_hoc(edge)[3] != "ok"
    assert C.finite_beta_post_hoc({**edge, "beta": edge["beta"] * (1 + 1e-9)})[3] == "ok"
    assert C.finite_beta_post_hoc(None)[3] == "not run"


def test_measured_dof_is_welch_of_the_block_error_and_the_resolution():
    from analysis.studies.dispersion1 import rules as C

    s = {"surface": {"lambda_stat_err": 1.0, "lambda_res_err": 1.0, "n_strobes": 100}}
    assert C.measured_dof(s) == pytest.approx(4.0 / (1.0 / 9))
    assert C.measured_dof({"surface": {"lambda_stat_err": None, "lambda_res_err": 1.0}}) == math.inf
    assert C.measured_dof({"surface": {"lambda_stat_err": 1.0, "lambda_res_err": 0.0, "n_strobes": 8}}) == 3.0


def test_post_hoc_verdicts_stand_beside_the_preregistered_ones():
    """The first study's N10_w1_G3_W190: two seeds 31.3 ± 3.3 and 28.2 ± 15.0 pooled by the old
    rule (29.8 ± 11) agree with the paper's line 21.7; pooled by inverse variance they do not."""
    from analysis.studies.dispersion1 import rules as C

    g = {"group": "N10_w1_G3_W190", "lambda_measured": 29.8, "lambda_measured_err": 11.1,
         "seeds_with_ripple": 2, "lambda_measured_ph": 31.2, "lambda_measured_ph_err": 3.5,
         "lambda_measured_ph_dof": 9.1, "pool_method_ph": "inverse-variance"}
    for k in C.PREDICTIONS:
        g[f"verdict_{k}"] = g[f"verdict_{k}_ph"] = "no prediction"
    g["verdict_paper"], g["verdict_paper_ph"] = "agrees", C.verdict_post_hoc(31.2, 3.5, 9.1, 21.7, 0.0, math.inf)
    assert g["verdict_paper_ph"].startswith("differs")
    lines = C.post_hoc_lines([g])
    assert lines[0].endswith("1 of 1 points change a verdict:")
    assert "paper's line: differs: × 0.7 (pre-registered: agrees)" in lines[1]
    assert "pre-registered pooling: 29.8 ± 11 d" in lines[1]
    g["verdict_paper_ph"] = "agrees"
    assert C.post_hoc_lines([g])[0].endswith("0 of 1 points change a verdict:")
