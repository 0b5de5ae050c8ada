"""Issue 35's phase-resolved β and two-part column (analysis.studies.readings.phase_resolved,
analysis.studies.readings.two_part): the rules on constructed signals, profiles and columns."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from analysis import maps as M
from analysis.studies.readings import two_part as TP


# --------------------------------------------------------------------------- the two-part test (fixed before the grid)


def test_threshold_rule_finds_the_cut_and_counts_its_misses():
    x = np.array([0.3, 0.5, 1.0, 1.5, 2.0, 3.0])
    assert TP.threshold_rule(x, x >= 1.5) == (0, 1.25, "≥")
    assert TP.threshold_rule(x, x <= 0.5) == (0, 0.75, "≤")
    f = x >= 1.5
    f[0] = True  # one stray yes at small x: one miss, whatever the cut
    assert TP.threshold_rule(x, f)[0] == 1
    with pytest.raises(ValueError, match="1-d arrays of one length"):
        TP.threshold_rule(x, f[:3])


def test_isotonic_is_the_pool_adjacent_violators_fit():
    x = np.array([4.0, 1.0, 2.0, 3.0])
    y = np.array([4.0, 1.0, 3.0, 2.0])
    np.testing.assert_allclose(TP.isotonic(x, y), [4.0, 1.0, 2.5, 2.5])
    np.testing.assert_allclose(TP.isotonic(x, -y, increasing=False), [-4.0, -1.0, -2.5, -2.5])
    # ties in x take one value: their mean
    np.testing.assert_allclose(TP.isotonic([1, 1, 2], [2.0, 0.0, 3.0]), [1.0, 1.0, 3.0])
    assert TP.monotone_rms([1, 2, 3], [0.0, 0.5, 1.0]) == 0.0
    assert TP.monotone_rms([1, 2, 3], [0.0, 1.0, 0.0]) == pytest.approx(math.sqrt(1 / 6))


def _profile(N, n_solid, solid_gap=0.1, upper_gap=0.9):
    """Mean heights of a constructed column: bead 1, n_solid beads packed (gap solid_gap) above it,
    the rest dilated (gap upper_gap)."""
    gaps = [0.5] + [solid_gap] * (n_solid - 1) + [upper_gap] * (N - n_solid - 1)
    return 0.5 + np.concatenate([[0.0], np.cumsum(1.0 + np.array(gaps[: N - 1]))])


def _rows(flag_of, e_wall_flip=False):
    rows = []
    for e in TP.E_VALUES:
        for ew in TP.E_WALL_VALUES:
            for N in TP.N_VALUES:
                x = N * (1 - e)
                yes = flag_of(e, N, x) != (e_wall_flip and ew == TP.E_WALL_VALUES[-1])
                ns = max(3, N // 2) if yes else 0
                tp = M.two_part_profile(_profile(N, ns) if yes else 0.5 + np.arange(N) * 1.8)
                rows.append(dict(point="P", N=N, e=e, e_wall=ew, x=x, status="ok", two_part=tp.two_part,
                                 solid_fraction=tp.solid_fraction))
    return pd.DataFrame(rows)


def test_the_constructed_columns_are_judged_by_the_projects_criterion():
    assert M.two_part_profile(_profile(10, 5)).two_part
    assert M.two_part_profile(_profile(10, 5)).n_solid == 5
    assert not M.two_part_profile(0.5 + np.arange(10) * 1.8).two_part


def test_a_two_part_column_set_by_n_1_minus_e_is_decided_by_it_alone():
    d = TP.decide_point(_rows(lambda e, N, x: x >= 1.45))
    assert d["verdict"] == TP.DECIDES and d["n_x"] == 0 and d["direction"] == "≥"
    assert d["n_N"] > 0.1 * d["n"] and d["n_e"] > 0.1 * d["n"]
    assert not d["wall_matters"]


def test_a_two_part_column_set_by_n_alone_is_not_n_1_minus_e():
    d = TP.decide_point(_rows(lambda e, N, x: N in (8, 10)))  # no threshold in N(1-e) reproduces this
    assert d["verdict"] == TP.NOT_X and d["n_x"] > 0.1 * d["n"]


def test_a_factor_alone_that_decides_too_is_said():
    d = TP.decide_point(_rows(lambda e, N, x: e <= 0.8 and N >= 14))  # x >= 2.8: e = 0.8 at 14, 20; 0.7 at 14, 20
    assert d["verdict"] == TP.DECIDES and d["n_x"] == 3  # e = 0.7, N = 10 (x = 3.0) stays single: 3 runs
    d2 = TP.decide_point(_rows(lambda e, N, x: N >= 14))
    assert d2["verdict"] != TP.DECIDES  # N decides alone: never credited to N(1 - e) alone


def test_no_two_part_column_decides_nothing_and_e_wall_is_reported():
    assert TP.decide_point(_rows(lambda e, N, x: False))["verdict"] == TP.NONE
    d = TP.decide_point(_rows(lambda e, N, x: x >= 1.45, e_wall_flip=True))
    assert d["wall_matters"] and d["wall_diff"] == d["wall_pairs"]
    assert d["verdict"] == TP.NOT_X  # a third of the runs flipped by e' alone


def test_the_solid_fraction_collapse_is_measured_about_a_monotone_curve():
    d = TP.decide_point(_rows(lambda e, N, x: x >= 1.45))
    assert d["collapses"] and d["rms_x"] <= TP.COLLAPSE_RMS
    d2 = TP.decide_point(_rows(lambda e, N, x: N in (8, 10)))
    assert d2["rms_x"] > d2["rms_N"]


# --------------------------------------------------------------------------- β(φ) and its maximum over φ

from analysis.studies.readings import phase_resolved as PH  # noqa: E402
from analysis.studies.readings.plan import beta_of_phase  # noqa: E402


def _constructed(betas, P=400, N=10, seed=1, omega=0.9):
    """Samples of a column whose bead i at phase bin j has mean height 1.3 i + 0.2 sin(φ_j) and
    Gaussian spread 0.05 exp(β_j zbar_i): β(φ_j) = betas[j] exactly."""
    spp = len(betas)
    rng = np.random.default_rng(seed)
    T = 2 * np.pi / omega
    t = 7 * T + np.arange(P * spp) * (T / spp)
    phi = 2 * np.pi * (np.arange(P * spp) % spp) / spp
    zbar = 1.3 * np.arange(1, N + 1)[None, :] + 0.2 * np.sin(phi)[:, None]
    sig = 0.05 * np.exp(np.asarray(betas)[np.arange(P * spp) % spp][:, None] * zbar)
    return t, zbar + sig * rng.standard_normal(zbar.shape)


def test_beta_of_phase_recovers_a_constructed_profile_within_its_errors():
    betas = 0.05 + 0.04 * np.sin(2 * np.pi * np.arange(16) / 16)
    t, z = _constructed(betas)
    pb = PH.phase_beta(z, t, 0.9, 16, n_boot=300)
    assert pb.dof == 39  # 400 periods in blocks of 10
    pull = (pb.beta - betas) / pb.err
    assert np.all(np.abs(pull) < 3.5)
    assert 0.4 <= np.mean(np.abs(pull) < 1) <= 0.95  # a 1σ interval covers about 68 %
    # the error is the sampling error of the slope: sd(ln s) ~ 1/sqrt(2 P) per bead
    zfit = 1.3 * np.arange(3, 9)
    se = 1 / np.sqrt(2 * 400) / np.sqrt(np.sum((zfit - zfit.mean()) ** 2))
    assert np.median(pb.err) == pytest.approx(se, rel=0.25)


def test_the_vectorized_beta_of_phase_is_the_readings_fit_of_each_phase():
    betas = 0.03 + 0.02 * np.cos(2 * np.pi * np.arange(20) / 20)
    t, z = _constructed(betas, P=50, N=12, omega=1.15)
    _, ref = beta_of_phase(z, t, 1.15, 20, 3, 2)
    mine = PH.weighted_beta_phi(PH.period_stack(z, t, 1.15, 20))
    np.testing.assert_allclose(mine, ref, rtol=1e-10, atol=1e-13)
    # bootstrap weights of one each reproduce the plain estimate
    ones = np.ones((1, 5))
    np.testing.assert_allclose(PH.weighted_beta_phi(PH.period_stack(z, t, 1.15, 20), ones, 10)[0], ref,
                               rtol=1e-8, atol=1e-12)


def test_samples_off_the_phase_grid_are_refused():
    t, z = _constructed(np.full(8, 0.05), P=10)
    with pytest.raises(ValueError, match="not 8 per period"):
        PH.period_stack(z, t + 0.1, 0.9, 8)
    with pytest.raises(ValueError, match="at least 2 blocks"):
        PH.block_counts(15, 10, 5)


def _max_of_means(mu, s, P=200, trials=60, K=None):
    """Naive and bias-corrected maxima over phases of means of P noisy samples per phase (true means mu,
    noise sd s), bootstrap over periods (blocks of 1): arrays over trials."""
    rng = np.random.default_rng(7)
    naive, corr, err, bias = [], [], [], []
    counts = PH.block_counts(P, 1, 400, seed=3)
    for _ in range(trials):
        x = np.asarray(mu)[None, :] + s * rng.standard_normal((P, len(mu)))
        est = x.mean(axis=0)
        boot = counts @ x / P
        m = PH.max_over_phase(est, boot, np.arange(len(mu)), dof=P - 1)
        naive.append(m.value)
        corr.append(m.corrected)
        err.append(m.err)
        bias.append(m.bias)
    return np.array(naive), np.array(corr), np.array(err), np.array(bias)


def test_the_bootstrap_bias_of_a_max_over_flat_noisy_phases_is_positive_and_corrects_toward_the_truth():
    K, s, P = 16, 1.0, 200
    se = s / np.sqrt(P)
    naive, corr, err, bias = _max_of_means(np.zeros(K), s, P)
    # exact: E[max of 16 standard normals] = 1.766, so the naive max is biased by 1.766 se
    from scipy import integrate, stats

    e_max = integrate.quad(lambda u: u * K * stats.norm.pdf(u) * stats.norm.cdf(u) ** (K - 1), -10, 10)[0]
    assert e_max == pytest.approx(1.766, abs=1e-3)
    assert naive.mean() == pytest.approx(e_max * se, rel=0.15)
    assert np.all(bias > 0)
    assert 0.2 * e_max * se < bias.mean() < e_max * se  # the bootstrap sees part of the bias
    assert abs(corr.mean()) < abs(naive.mean())  # the correction moves the maximum toward the truth


def test_a_max_over_one_clear_peak_has_no_bias_and_the_error_of_that_phase():
    K, s, P = 16, 1.0, 200
    se = s / np.sqrt(P)
    mu = np.zeros(K)
    mu[5] = 20 * se  # far above the others
    naive, corr, err, bias = _max_of_means(mu, s, P)
    assert abs(bias.mean()) < 0.05 * se
    assert np.median(err) == pytest.approx(se, rel=0.15)
    assert naive.mean() == pytest.approx(20 * se, abs=0.5 * se)
    assert np.std(naive) == pytest.approx(se, rel=0.3)


def test_a_max_over_phases_without_any_beta_is_nan():
    m = PH.max_over_phase(np.full(4, np.nan), np.full((10, 4), np.nan), np.arange(4), 9)
    assert math.isnan(m.value) and math.isnan(m.bias) and not m.significant


def test_a_phase_where_the_column_repeats_itself_has_no_beta():
    betas = np.full(10, 0.05)
    t, z = _constructed(betas, P=40)
    stack = PH.period_stack(z, t, 0.9, 10).copy()
    stack[:, 3, :] = stack[:, 3, :].mean(axis=0) + 1e-4 * (stack[:, 3, :] - stack[:, 3, :].mean(axis=0))
    b = PH.weighted_beta_phi(stack)
    assert np.isnan(b[3]) and np.all(np.isfinite(np.delete(b, 3)))
    boot = PH.weighted_beta_phi(stack, PH.block_counts(40, 10, 20), 10)
    assert np.all(np.isnan(boot[:, 3]))


def test_beta_over_all_phases_is_the_fit_of_the_whole_window():
    from analysis.beta import fit_beta

    t, z = _constructed(0.04 + 0.01 * np.arange(8) / 8, P=60)
    pb = PH.phase_beta(z, t, 0.9, 8, n_boot=50)
    assert pb.all_beta == pytest.approx(fit_beta(z.mean(axis=0), z.std(axis=0)).beta, rel=1e-10)
    assert 0 < pb.all_err < 0.02


def test_run_one_gives_a_row_and_a_curve_of_every_phase():
    from analysis.studies.readings.plan import settings

    base = {"geometry": "column1d", "plate_law": "sin", "seed": 1, "initial": "touching", "solver": "reference",
            "reference": {"method": "exact", "regularization": "cluster", "v_stick": 1e-4, "tc": 1e-4,
                          "max_events_per_period": 1000000}}
    st = settings(dict(readings=["default"], N=[10], omega=[1.15], a=[2.0], transient=10, measure=40,
                       samples_per_period=16, dt=1e-3, phase=0.0, fit={"first": 3, "last_from_top": 2},
                       points=[], batches=1), base)
    row, curve = PH.run_one(dict(e=0.95, grid="maps", N=10, omega=1.15, a=2.0), st)
    assert row["status"] == "ok" and set(row) == set(PH.ROW_KEYS)
    assert len(curve) == 16 and {c["phase"] for c in curve} == {2 * np.pi * j / 16 for j in range(16)}
    finite = [c["beta"] for c in curve if np.isfinite(c["beta"])]
    assert row["beta_max"] == max(finite) and row["beta_min"] == min(finite)
    assert row["beta_max_dof"] == 3  # 40 periods in blocks of 10


# --------------------------------------------------------------------------- the page's block


def _tables(root, bump=0.0):
    from analysis.io import write_csv_atomic

    rows, curves = [], []
    for e in PH.E_VALUES:
        for N in (10, 12):
            for w in (0.9, 1.0, 1.1):
                for a in (2.0, 2.5, 3.0):
                    b = 0.1 + 0.05 * (w == 1.0) * (a == 2.5) + bump
                    rows.append(dict(e=e, grid="maps", N=N, omega=w, a=a, status="ok", regime="irregular", beta_all=b / 4,
                                     beta_all_err=0.001, beta_max=b, beta_max_phase=0.3, beta_max_err=0.01, beta_max_dof=14,
                                     beta_max_bias=0.001, beta_max_corrected=b - 0.001, beta_max_of_means=b,
                                     beta_max_significant=True, beta_max_sigma_min=0.05, beta_min=0.01, error=None))
                    curves += [dict(e=e, grid="maps", N=N, omega=w, a=a, phase=p, beta=b, beta_err=0.01, dof=14)
                               for p in (0.0, 3.0)]
    write_csv_atomic(root / "rows.csv", pd.DataFrame(rows, columns=list(PH.ROW_KEYS)))
    write_csv_atomic(root / "curves.csv", pd.DataFrame(curves, columns=list(PH.CURVE_KEYS)))
    tp = [dict(point=p, regularization="cluster", N=N, e=e, e_wall=e, omega=w, a=a, x=N * (1 - e), status="ok", regime="irregular", n_solid=0,
               solid_fraction=0.0, solid_gap_mean=0.5, upper_gap_mean=0.8, two_part=N * (1 - e) >= 1.45, error=None)
          for p, w, a in TP.POINTS for e in TP.E_VALUES for N in TP.N_VALUES]
    write_csv_atomic(root / "two_part.csv", pd.DataFrame(tp, columns=list(TP.ROW_KEYS)))


def test_the_phase_block_is_written_and_the_check_finds_a_stale_page(tmp_path, capsys):
    from pathlib import Path

    from analysis.studies.readings import phase_report as REP

    cfg = str(Path(__file__).resolve().parent.parent / "config.yaml")
    _tables(tmp_path)
    page = tmp_path / "readings.md"
    page.write_text("# page\n\n<!-- readings-phase: begin (generated by python -m analysis.report readme; do not edit) -->\n"
                    "STALE-TEXT\n<!-- readings-phase: end -->\n", encoding="utf-8")
    args = ["--results", str(tmp_path), "--doc", str(page), "--config", cfg]
    assert REP.main(args + ["--check"]) == 1  # STALE-TEXT is stale
    assert REP.main(args) == 0
    text = page.read_text(encoding="utf-8")
    assert "STALE-TEXT" not in text and "(1.0, 2.5): 0.150 ± 0.010 (0.001); 0.0375 ± 0.0010" in text  # the one map maximum, N = 10 and 12
    assert "cluster regularization" in text and "Verdict: **N(1−e)**" in text
    assert REP.main(args + ["--check"]) == 0
    _tables(tmp_path, bump=0.02)  # new results: the page is stale again
    assert REP.main(args + ["--check"]) == 1
    page.write_text("# no markers\n", encoding="utf-8")
    assert REP.main(args) == 2
    assert "no generated block" in capsys.readouterr().err


def test_each_regularization_is_judged_apart():
    a = _rows(lambda e, N, x: x >= 1.45).assign(regularization="cluster")
    b = _rows(lambda e, N, x: False).assign(regularization="tc")
    assert TP.decide(pd.concat([a, b], ignore_index=True)) == {}  # point "P" is not one of POINTS
    rows = pd.concat([a.assign(point="Fig. 3(b)"), b.assign(point="Fig. 3(b)")], ignore_index=True)
    d = TP.decide(rows)
    assert d[("Fig. 3(b)", "cluster")]["verdict"] == TP.DECIDES and d[("Fig. 3(b)", "tc")]["verdict"] == TP.NONE
    assert {t["regularization"] for t in TP.tasks()} == set(TP.REGULARIZATIONS)
