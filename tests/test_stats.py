"""The one statistics code path: profile, block errors, beta, regime -- on synthetic data with known answers."""

import functools
import math

import numpy as np
import pytest

from analysis.beta import fit_beta
from analysis.stats import classify_regime, summarize

# the ensembles (a module-scoped fixture, a cached one) are built once: under --dist loadgroup the
# file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_stats")


def synthetic_column(beta, N=10, K=20000, spp=50, seed=0):
    """Independent Gaussian heights with sigma_i = s0*exp(beta*zbar_i): the answer is known."""
    rng = np.random.default_rng(seed)
    zbar = np.arange(N) + 0.5
    sig = 0.01 * np.exp(beta * zbar)
    return zbar, sig, zbar + sig * rng.standard_normal((K, N))


@pytest.mark.parametrize("beta", [0.1, 0.35, 0.7])
def test_beta_recovered_within_its_statistical_error(beta):
    zbar, sig, z = synthetic_column(beta)
    res = summarize(z, 50)
    assert res["fit_error"] is None
    err = res["beta_total_err"]
    assert err > 0
    assert abs(res["beta"] - beta) < 5 * err
    # sigma profile: each within 5 sigma_err of the truth
    s, se = np.array(res["sigma"]), np.array(res["sigma_err"])
    assert np.all(np.abs(s - sig) < 5 * se)
    assert res["lambda"] == pytest.approx(2 * math.pi / res["beta"])


def test_block_error_matches_the_spread_of_independent_ensembles():
    ests = []
    for seed in range(20):
        _, _, z = synthetic_column(0.3, K=4000, seed=seed)
        ests.append(summarize(z, 50)["beta"])
    spread = np.std(ests, ddof=1)
    _, _, z = synthetic_column(0.3, K=4000, seed=99)
    est_err = summarize(z, 50)["beta_stat_err"]
    assert 0.4 < est_err / spread < 2.5


def test_sigma_zero_gives_fit_error_not_garbage():
    z = np.tile(np.arange(10, dtype=float), (100, 1))
    res = summarize(z, 10)
    assert res["beta"] is None and "sigma is 0" in res["fit_error"]


def test_exact_exponential_profile():
    zbar = np.arange(12) + 0.5
    fit = fit_beta(zbar, 0.02 * np.exp(0.4 * zbar))
    assert fit.beta == pytest.approx(0.4, rel=1e-12)
    assert fit.beta_err < 1e-12
    assert fit.n == 12 - 4


@pytest.mark.parametrize("period,name", [(1, "T"), (2, "2T"), (4, "4T")])
def test_regime_of_periodic_stroboscope(period, name):
    rng = np.random.default_rng(period)
    base = rng.uniform(0, 1, size=(period, 10))
    strobe = np.concatenate([base] * 50)
    assert classify_regime(strobe) == name


def test_regime_irregular_for_noise():
    rng = np.random.default_rng(3)
    assert classify_regime(rng.uniform(0, 1, size=(200, 10))) == "irregular"


# ------------------------------------------------------------------ every published error bar,
# against an independent computation (numpy for the blocks, scipy.stats.linregress for slopes)

from scipy import stats as _st  # noqa: E402

from analysis.stats import REGIME_TOL, block_means, profile  # noqa: E402


def blocks_of(z, nb):
    """z[k, i] cut into nb equal consecutive blocks (the tail that does not fill a block dropped)."""
    K = z.shape[0] // nb * nb
    return z[:K].reshape(nb, K // nb, z.shape[1])


def slope_and_stderr(zbar, sigma):
    """Slope of ln sigma on zbar over beads 3..N-2 and its standard error, by scipy."""
    N = len(zbar)
    r = _st.linregress(np.asarray(zbar)[2:N - 2], np.log(np.asarray(sigma)[2:N - 2]))
    return r.slope, r.stderr


def T(dof):
    """The published error's multiple of a standard error of dof degrees of freedom (scipy)."""
    return _st.t.ppf(_st.norm.cdf(1.0), dof)


def expected_total(z, stat_se, nb=10):
    """beta_total_err by the rule of analysis.stats, computed here with numpy and scipy: the block
    error plus the residuals the blocks' noise does not explain (F test at 1 %), Welch-Satterthwaite
    degrees of freedom, Student's t."""
    N = z.shape[1]
    zb, sb = z.mean(axis=0)[2:N - 2], z.std(axis=0)[2:N - 2]
    n = zb.size
    r = _st.linregress(zb, np.log(sb))
    rss = float(np.sum((np.log(sb) - r.intercept - r.slope * zb) ** 2))
    blocks = blocks_of(z, nb).std(axis=1)[:, 2:N - 2]
    res_b = [np.log(b) - np.polyval(np.polyfit(zb, np.log(b), 1), zb) for b in blocks]
    rss_noise = float(np.sum(np.var(res_b, axis=0, ddof=1))) / nb
    sxx = float(np.sum((zb - zb.mean()) ** 2))
    mis = (rss - rss_noise) / (n - 2) / sxx if rss > _st.f.ppf(0.99, n - 2, (nb - 1) * (n - 2)) * rss_noise else 0.0
    var = stat_se**2 + mis
    dof = var**2 / (stat_se**4 / (nb - 1) + (mis**2 / (n - 2) if mis > 0 else 0.0))
    return T(dof) * math.sqrt(var)


@pytest.mark.parametrize("K,nb", [(2000, 10), (2017, 10), (40, 4), (4, 2)])
def test_block_errors_are_the_batch_means_formulas(K, nb):
    _, _, z = synthetic_column(0.3, K=K, seed=K + nb)
    z = z - np.arange(z.shape[1]) * 0.5  # not just the mean: offsets differ per bead
    prof = profile(z, nb)
    b = blocks_of(z, nb)
    assert prof["n_blocks"] == nb and prof["n_samples"] == K
    np.testing.assert_allclose(prof["block_zbar"], b.mean(axis=1), rtol=1e-13)
    np.testing.assert_allclose(prof["block_sigma"], b.std(axis=1), rtol=1e-9)
    np.testing.assert_allclose(prof["zbar_err"], T(nb - 1) * b.mean(axis=1).std(axis=0, ddof=1) / np.sqrt(nb),
                               rtol=1e-12)
    np.testing.assert_allclose(prof["sigma_err"], T(nb - 1) * b.std(axis=1).std(axis=0, ddof=1) / np.sqrt(nb),
                               rtol=1e-8)
    # the profile itself: the whole window (the tail too), population standard deviation
    np.testing.assert_allclose(prof["zbar"], z.mean(axis=0), rtol=1e-14)
    np.testing.assert_allclose(prof["sigma"], np.sqrt(((z - z.mean(axis=0)) ** 2).mean(axis=0)), rtol=1e-12)


def test_sigma_is_the_population_standard_deviation_exactly():
    z = np.array([[0.0, 1.0], [1.0, 5.0]] * 2)  # each bead: two values, each twice
    prof = profile(z, n_blocks=10)  # too few samples for blocks
    np.testing.assert_array_equal(prof["zbar"], [0.5, 3.0])
    np.testing.assert_array_equal(prof["sigma"], [0.5, 2.0])  # ddof = 0 (ddof = 1 would give 0.577, 2.31)


def test_block_means_drop_the_incomplete_tail():
    x = np.arange(23, dtype=float)[:, None] * np.array([1.0, 2.0])
    m = block_means(x, 4)  # blocks of 5: 0..4, 5..9, 10..14, 15..19; 20..22 dropped
    np.testing.assert_array_equal(m, [[2.0, 4.0], [7.0, 14.0], [12.0, 24.0], [17.0, 34.0]])


@pytest.mark.parametrize("K,nb,expect", [(19, 10, 0), (20, 10, 10), (4, 2, 2), (3, 2, 0), (100, 1, 1)])
def test_blocks_need_two_samples_each_and_two_blocks(K, nb, expect):
    """Blocks only when every block has >= 2 samples (K >= 2 nb), errors only from >= 2 blocks."""
    z = np.random.default_rng(K).standard_normal((K, 6)) + np.arange(6)
    prof = profile(z, nb)
    assert prof["n_blocks"] == expect
    if expect >= 2:
        assert np.all(np.isfinite(prof["zbar_err"])) and np.all(np.isfinite(prof["sigma_err"]))
    else:
        assert np.all(np.isnan(prof["zbar_err"])) and np.all(np.isnan(prof["sigma_err"]))
        assert "block_zbar" not in prof and "block_sigma" not in prof
        res = summarize(z, 1, nb)
        assert res["n_blocks"] == expect and res["beta_stat_err"] is None
        assert res["beta_err"] == 0 and res["beta_total_err"] == 0  # N = 6: two beads in the fit, no blocks


@pytest.mark.parametrize("N,K,seed", [(10, 2000, 1), (14, 3001, 2), (6, 500, 3)])
def test_beta_and_its_three_errors_against_scipy(N, K, seed):
    _, _, z = synthetic_column(0.3, N=N, K=K, seed=seed)
    res = summarize(z, 50)
    nb = 10
    b = blocks_of(z, nb)
    slope, stderr = slope_and_stderr(z.mean(axis=0), z.std(axis=0))
    assert res["beta"] == pytest.approx(slope, rel=1e-10)
    assert res["beta_err"] == pytest.approx(stderr, rel=1e-8, abs=1e-300)
    block_slopes = [slope_and_stderr(bz, bs)[0] for bz, bs in zip(b.mean(axis=1), b.std(axis=1))]
    stat_se = np.std(block_slopes, ddof=1) / np.sqrt(nb)
    assert res["beta_stat_err"] == pytest.approx(T(nb - 1) * stat_se, rel=1e-8)
    if N > 6:
        assert res["beta_total_err"] == pytest.approx(expected_total(z, stat_se), rel=1e-8)
    else:  # two beads in the fit: no residuals, the block error alone
        assert res["beta_err"] == 0 and res["beta_total_err"] == pytest.approx(res["beta_stat_err"], rel=1e-12)
    assert res["lambda"] == pytest.approx(2 * math.pi / res["beta"], rel=1e-15)
    assert res["lambda_err"] == pytest.approx(2 * math.pi * res["beta_total_err"] / res["beta"] ** 2, rel=1e-15)
    np.testing.assert_allclose(res["zbar_err"], T(nb - 1) * b.mean(axis=1).std(axis=0, ddof=1) / np.sqrt(nb),
                               rtol=1e-12)
    np.testing.assert_allclose(res["sigma_err"], T(nb - 1) * b.std(axis=1).std(axis=0, ddof=1) / np.sqrt(nb),
                               rtol=1e-8)
    assert res["n_samples"] == K and res["n_blocks"] == nb and res["fit_error"] is None


def test_summary_is_plain_json_with_every_key():
    _, _, z = synthetic_column(0.3, K=400)
    res = summarize(z, 50)
    assert set(res) == {"zbar", "sigma", "zbar_err", "sigma_err", "n_samples", "n_blocks", "regime",
                        "beta", "beta_err", "beta_stat_err", "beta_total_err", "beta_total_dof", "lambda",
                        "lambda_err", "lambda_status", "fit_error"}
    assert res["lambda_status"] == "ok"
    for key in ("zbar", "sigma", "zbar_err", "sigma_err"):
        assert type(res[key]) is list and len(res[key]) == 10 and type(res[key][0]) is float
    for key in ("n_samples", "n_blocks"):
        assert type(res[key]) is int
    for key in ("beta", "beta_err", "beta_stat_err", "beta_total_err", "beta_total_dof", "lambda", "lambda_err"):
        assert type(res[key]) is float


def test_the_total_errors_dof_travels_into_the_record_and_decides_lambda(monkeypatch):
    """Issue 31: the Welch–Satterthwaite dof of beta_total_err is kept (beta_total_dof), and the
    "beta > 2 sigma" rule of lambda uses it, not 9.  A dof of 2 (k_sigma(2, 2) = 3.1 errors) turns a
    beta of 2.5 errors from a wavelength into none."""
    import analysis.stats as S
    from analysis.beta import LAMBDA_OK, LAMBDA_ZERO, k_sigma

    _, _, z = synthetic_column(0.3, K=400)
    res = summarize(z, 50)
    assert res["beta_total_dof"] > 0
    assert res["lambda_status"] == S.wavelength(res["beta"], res["beta_total_err"], dof=res["beta_total_dof"])[2]
    beta = res["beta"]
    monkeypatch.setattr(S, "combine_errors", lambda *a: (beta / 2.5, 2.0))
    low = summarize(z, 50)
    assert low["beta_total_dof"] == 2.0 and k_sigma(2, 9) < 2.5 < k_sigma(2, 2.0)
    assert low["lambda_status"] == LAMBDA_ZERO and low["lambda"] is None
    monkeypatch.setattr(S, "combine_errors", lambda *a: (beta / 2.5, 9.0))
    assert summarize(z, 50)["lambda_status"] == LAMBDA_OK


def test_record_dof_reads_old_and_new_records():
    from analysis.beta import BLOCK_DOF, record_dof

    assert record_dof({"beta_total_dof": 4.5}) == 4.5
    assert record_dof({}) == BLOCK_DOF and record_dof({"beta_total_dof": None}) == BLOCK_DOF
    assert record_dof({"beta_total_dof": float("nan")}) == BLOCK_DOF and record_dof(None) == BLOCK_DOF


def test_a_block_without_a_fit_is_left_out_of_the_block_error():
    """A bead that stands still in one block: that block has no beta; the others give the error."""
    _, _, z = synthetic_column(0.3, K=1000, seed=5)
    z[:100, 4] = 4.5  # block 1: bead 5 (inside the fit range) has sigma 0
    res = summarize(z, 50)
    b = blocks_of(z, 10)
    slopes = [slope_and_stderr(bz, bs)[0] for bz, bs in zip(b.mean(axis=1)[1:], b.std(axis=1)[1:])]
    assert res["beta_stat_err"] == pytest.approx(T(8) * np.std(slopes, ddof=1) / 3.0, rel=1e-8)  # 9 blocks


@pytest.mark.parametrize("n_fit,stat_defined", [(1, False), (2, True)])
def test_two_block_fits_are_enough_for_a_block_error(n_fit, stat_defined):
    _, _, z = synthetic_column(0.3, K=1000, seed=6)
    for blk in range(n_fit, 10):  # all blocks but the first n_fit lose their fit
        z[100 * blk:100 * (blk + 1), 4] = 4.5
    res = summarize(z, 50)
    assert res["beta"] is not None
    if stat_defined:
        b = blocks_of(z, 10)[:2]
        s = [slope_and_stderr(bz, bs)[0] for bz, bs in zip(b.mean(axis=1), b.std(axis=1))]
        se = np.std(s, ddof=1) / math.sqrt(2)
        assert res["beta_stat_err"] == pytest.approx(T(1) * se, rel=1e-8)
        # the misfit cannot be told (a block sigma is 0): the two combined in quadrature, Welch-Satterthwaite
        fe = res["beta_err"]
        dof = (se**2 + fe**2) ** 2 / (se**4 / 1 + fe**4 / 4)  # 2 blocks, 6 beads in the fit
        assert res["beta_total_err"] == pytest.approx(T(dof) * math.hypot(fe, se), rel=1e-8)
    else:  # no block error: the fit error, Student-t with n - 2 = 4 degrees of freedom
        assert res["beta_stat_err"] is None and res["beta_total_err"] == pytest.approx(T(4) * res["beta_err"], rel=1e-12)


def test_flat_profile_has_no_wavelength():
    """sigma equal for every bead, exactly (binary fractions): beta = 0, lambda and its error None."""
    g = np.tile([0.25, -0.25], 50)
    z = (np.arange(10) + 0.5)[None, :] + g[:, None]
    res = summarize(z, 10)
    assert res["beta"] == 0.0 and res["fit_error"] is None
    assert res["lambda"] is None and res["lambda_err"] is None
    assert res["beta_stat_err"] == 0.0 and res["beta_total_err"] == 0.0


def test_fit_error_leaves_every_beta_key_none():
    z = np.tile(np.arange(10, dtype=float), (100, 1))
    res = summarize(z, 10)
    assert res["fit_error"].startswith("sigma is 0 for bead(s) [3, 4, 5, 6, 7, 8]")
    assert all(res[k] is None for k in ("beta", "beta_err", "beta_stat_err", "beta_total_err",
                                        "lambda", "lambda_err"))
    assert res["zbar"] == list(np.arange(10, dtype=float)) and res["regime"] == "T"


# ------------------------------------------------------------------ the regime

def test_regime_looks_only_at_the_stroboscope():
    """Periodic at the stroboscopic phase (every spp-th sample), noise in between: period T."""
    spp, K = 5, 500
    z = np.random.default_rng(0).uniform(0, 1, size=(K, 6))
    z[::spp] = np.linspace(0, 1, 6)
    assert summarize(z, spp)["regime"] == "T"
    assert summarize(z, spp + 1)["regime"] == "irregular"


def test_regime_uses_only_the_last_half():
    rng = np.random.default_rng(1)
    settled = np.concatenate([rng.uniform(0, 1, size=(50, 6)), np.tile(rng.uniform(0, 1, 6), (50, 1))])
    assert classify_regime(settled) == "T"  # transient in the first half does not count
    late = np.concatenate([np.tile(rng.uniform(0, 1, 6), (48, 1)), rng.uniform(0, 1, size=(52, 6))])
    assert classify_regime(late) == "irregular"  # 2 noisy samples in the last half are enough


def test_regime_tolerance_is_strict_and_a_parameter():
    strobe = np.zeros((40, 6))
    strobe[1::2] = 0.01  # returns within exactly REGIME_TOL after one period, exactly after two
    assert REGIME_TOL == 0.01
    assert classify_regime(strobe) == "2T"  # the deviation must be below the tolerance
    assert classify_regime(strobe, tol=0.0100001) == "T"
    assert classify_regime(np.zeros((40, 6)), tol=0.0) == "irregular"


def test_regime_needs_more_than_p_samples_in_the_tail():
    """The tail of a stroboscope of K samples has K - K//2 samples; period p needs more than p."""
    def cycle(period, K):
        return np.tile(np.arange(period, dtype=float)[:, None], (K // period + 1, 6))[:K]

    assert classify_regime(cycle(2, 4)) == "irregular"  # tail of 2: 2T cannot be seen
    assert classify_regime(cycle(2, 5)) == "2T"  # tail of 3
    assert classify_regime(cycle(4, 8)) == "irregular"  # tail of 4
    assert classify_regime(cycle(4, 9)) == "4T"  # tail of 5
    assert classify_regime(cycle(1, 2)) == "irregular"  # tail of 1
    assert classify_regime(cycle(1, 3)) == "T"  # tail of 2


# ------------------------------------------------------------------ coverage of the 1-sigma intervals
#
# Ensembles of independent synthetic runs with a known truth: a published 1-sigma error bar must
# hold the truth in 68.27 % of the runs.  A batch-means standard error of 10 blocks is Student-t with
# 9 degrees of freedom (its interval covers P(|t_9| < 1) = 65.7 %), so the published errors are
# t-scaled (analysis.beta.t_factor).  The tolerance is the ensemble's own sampling error: 3 binomial
# standard deviations of the number of hits (R_RUNS runs for beta, R_RUNS x N beads for zbar and
# sigma, whose beads are independent here), so an error bar off by the t factor (65.7 %) is told
# from the nominal one for zbar and sigma, and the old total of issue 25 (84 %) everywhere.
# These coverage simulations (2000 runs each) are slow: `make test-slow` runs them (docs/testing.md).

R_RUNS = 2000
NOMINAL = math.erf(1 / math.sqrt(2))  # 68.27 %


def tol(n_hits):
    return 3 * math.sqrt(NOMINAL * (1 - NOMINAL) / n_hits)


def t_coverage(dof):
    return 2 * _st.t.cdf(1.0, dof) - 1


def covered(estimate, err, truth):
    return np.abs(np.asarray(estimate, dtype=float) - truth) < np.asarray(err, dtype=float)


T9 = _st.t.ppf(_st.norm.cdf(1.0), 9)  # 1.0587, computed here independently of analysis.beta


@pytest.fixture(scope="module")
def iid_ensemble():
    """R_RUNS independent columns, N = 10, K = 2000 independent Gaussian samples (blocks of 200: with blocks of
    40 samples the batch means of the nonlinear beta overestimate its error by ~9 %),
    sigma_i = 0.01 exp(0.3 mu_i): the sampling errors of ln sigma_i are independent between beads."""
    out = []
    for seed in range(R_RUNS):
        mu, sig, z = synthetic_column(0.3, K=2000, seed=1000 + seed)
        out.append((mu, sig, summarize(z, 50)))
    return out


@pytest.mark.slow
def test_zbar_err_covers_the_true_mean(iid_ensemble):
    hits = np.array([covered(r["zbar"], r["zbar_err"], mu) for mu, _, r in iid_ensemble])
    assert hits.mean() == pytest.approx(NOMINAL, abs=tol(hits.size))
    # the standard error alone (the published error / t factor) covers 65.7 %: told apart
    raw = np.array([covered(r["zbar"], np.array(r["zbar_err"]) / T9, mu) for mu, _, r in iid_ensemble])
    assert raw.mean() == pytest.approx(t_coverage(9), abs=tol(hits.size))
    assert abs(raw.mean() - NOMINAL) > tol(hits.size)


@pytest.mark.slow
def test_zbar_err_is_t_times_sigma_over_sqrt_K_for_independent_samples(iid_ensemble):
    """For independent samples the batch-means error estimates sigma/sqrt(K), published times t_9."""
    ratio = np.array([np.array(r["zbar_err"]) / (sig / math.sqrt(2000)) for _, sig, r in iid_ensemble])
    # the mean of s/sigma over 9 degrees of freedom is c4(10) = 0.9727
    assert ratio.mean() == pytest.approx(0.9727 * T9, abs=0.01)


@pytest.mark.slow
def test_sigma_err_covers_the_true_spread(iid_ensemble):
    hits = np.array([covered(r["sigma"], r["sigma_err"], sig) for _, sig, r in iid_ensemble])
    assert hits.mean() == pytest.approx(NOMINAL, abs=tol(hits.size))


@pytest.mark.slow
def test_beta_stat_err_covers_the_true_beta(iid_ensemble):
    hits = [covered(r["beta"], r["beta_stat_err"], 0.3) for _, _, r in iid_ensemble]
    assert np.mean(hits) == pytest.approx(NOMINAL, abs=tol(len(hits)))


@pytest.mark.slow
def test_total_error_counts_independent_sampling_noise_once(iid_ensemble):
    """On independent samples the fit residuals ARE the sampling noise: beta_err and beta_stat_err
    estimate the same error, and sqrt(beta_err^2 + beta_stat_err^2) (the rule before issue 25)
    covered P(|Z| < sqrt 2) = 84 %.  The published total covers 68.27 %."""
    ratio = np.median([r["beta_err"] / r["beta_stat_err"] for _, _, r in iid_ensemble])
    assert ratio == pytest.approx(1.0 / T9, abs=0.15)
    n = len(iid_ensemble)
    hits = [covered(r["beta"], r["beta_total_err"], 0.3) for _, _, r in iid_ensemble]
    assert np.mean(hits) == pytest.approx(NOMINAL, abs=tol(n))
    old = [covered(r["beta"], math.hypot(r["beta_err"], r["beta_stat_err"] / T9), 0.3) for _, _, r in iid_ensemble]
    assert np.mean(old) > NOMINAL + tol(n)
    lam = [covered(r["lambda"], r["lambda_err"], 2 * math.pi / 0.3) for _, _, r in iid_ensemble]
    assert np.mean(lam) == pytest.approx(NOMINAL, abs=tol(n))


@functools.lru_cache(maxsize=None)  # built once per process and size: two tests read it
def correlated_ensemble(runs=R_RUNS):
    """N = 10, K = 2000: every bead's noise correlated with its neighbour's (rho = 0.9 along the
    column) and in time (AR(1), phi = 0.8).  The sampling errors of ln sigma_i are correlated
    between beads, so the residuals of the fit see about half of them (beta_err ~ 0.45 beta_stat_err)."""
    from scipy.signal import lfilter

    out = []
    for seed in range(runs):  # the first runs of the full ensemble for fewer
        rng = np.random.default_rng(7000 + seed)
        mu = np.arange(10) + 0.5
        x = rng.standard_normal((2000, 10))
        e = np.empty_like(x)
        e[:, 0] = x[:, 0]
        for i in range(1, 10):  # along the column: unit variance, correlation 0.9 between neighbours
            e[:, i] = 0.9 * e[:, i - 1] + math.sqrt(1 - 0.81) * x[:, i]
        y, _ = lfilter([0.6], [1, -0.8], e, axis=0, zi=0.4 * e[:1])  # in time: stationary AR(1), unit variance
        out.append(summarize(mu + 0.01 * np.exp(0.3 * mu) * y, 50))
    return out


def two_bead_fit_ensemble():
    """N = 6: beta from beads 3 and 4 only, so beta_err = 0 and the total is the block error."""
    out = []
    for seed in range(R_RUNS):
        _, _, z = synthetic_column(0.3, N=6, K=2000, seed=2000 + seed)
        out.append(summarize(z, 50))
    return out


def scattered_profile_ensemble():
    """N = 14, ln sigma_i scattered by 0.05 around the exponential in every run (a profile that is
    not an exact exponential), K = 2000 samples: the residual error dominates the total."""
    out = []
    for seed in range(R_RUNS):
        rng = np.random.default_rng(3000 + seed)
        mu = np.arange(14) + 0.5
        sig = 0.05 * np.exp(0.3 * mu + 0.05 * rng.standard_normal(14))
        out.append(summarize(mu + sig * rng.standard_normal((2000, 14)), 50))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("ensemble", [correlated_ensemble, two_bead_fit_ensemble, scattered_profile_ensemble],
                         ids=["correlated", "block-error-only", "residual-error-dominates"])
def test_total_and_lambda_errors_cover_the_truth(ensemble):
    """The published total error of beta and lambda covers 68.27 % (and its 2-sigma rule, k_sigma(2)
    published errors, 95.45 %) where the noise is correlated between beads and in time, where only
    the blocks can tell the error, and where the profile is not an exponential."""
    from analysis.beta import BLOCK_DOF, k_sigma

    runs = ensemble()
    n = len(runs)
    assert np.mean([covered(r["beta"], r["beta_total_err"], 0.3) for r in runs]) == \
        pytest.approx(NOMINAL, abs=tol(n))
    assert np.mean([covered(r["lambda"], r["lambda_err"], 2 * math.pi / 0.3) for r in runs]) == \
        pytest.approx(NOMINAL, abs=tol(n))
    two = math.erf(2 / math.sqrt(2))
    assert np.mean([covered(r["beta"], k_sigma(2, BLOCK_DOF) * r["beta_total_err"], 0.3) for r in runs]) == \
        pytest.approx(two, abs=3 * math.sqrt(two * (1 - two) / n))


def test_correlated_noise_is_what_the_fit_residuals_miss():
    """Why the total is not the fit error alone: with noise correlated between beads the residual
    error is about half the block error, and alone it would cover far less than 68 %."""
    runs = correlated_ensemble(400)  # the first 400 runs of the full ensemble (not built for this)
    assert np.median([r["beta_err"] / r["beta_stat_err"] for r in runs]) < 0.6
    assert np.mean([covered(r["beta"], r["beta_err"], 0.3) for r in runs]) < NOMINAL - tol(400)


# ------------------------------------------------------------------ defaults and input types


def test_ten_blocks_by_default():
    _, _, z = synthetic_column(0.3, K=1000, seed=7)
    assert profile(z)["n_blocks"] == 10 and summarize(z, 50)["n_blocks"] == 10
    np.testing.assert_array_equal(profile(z)["zbar_err"], profile(z, 10)["zbar_err"])


def test_two_blocks_give_a_block_error_of_beta():
    _, _, z = synthetic_column(0.3, K=400, seed=8)
    res = summarize(z, 50, n_blocks=2)
    b = blocks_of(z, 2)
    s = [slope_and_stderr(bz, bs)[0] for bz, bs in zip(b.mean(axis=1), b.std(axis=1))]
    assert res["n_blocks"] == 2
    assert res["beta_stat_err"] == pytest.approx(T(1) * abs(s[0] - s[1]) / 2, rel=1e-8)  # std(ddof=1)/sqrt 2


def test_integer_heights_are_promoted_before_squaring():
    """int16 heights near 200: z*z overflows int16, so the profile must work in float64."""
    rng = np.random.default_rng(9)
    z = (200 + np.arange(8) * 10 + rng.integers(-5, 6, size=(400, 8))).astype(np.int16)
    prof = profile(z, 10)
    ref = profile(z.astype(np.float64), 10)
    for key in ("zbar", "sigma", "zbar_err", "sigma_err"):
        np.testing.assert_array_equal(prof[key], ref[key])


def test_unsigned_stroboscope_is_compared_as_floats():
    """uint8 samples 10, 11, 10, 11 ...: within tol = 2 after one period (no unsigned wrap-around)."""
    strobe = np.tile(np.array([[10], [11]], dtype=np.uint8), (20, 6))
    assert classify_regime(strobe, tol=2.0) == "T"
    assert classify_regime(strobe, tol=0.5) == "2T"


def test_float32_frames_are_analysed_in_float64():
    """MDAnalysis hands heights over as float32: the profile of those values is computed in float64."""
    _, _, z = synthetic_column(0.3, K=1000, seed=10)
    z32 = (z + 7.0).astype(np.float32)
    prof, ref = profile(z32), profile(z32.astype(np.float64))
    for key in ("zbar", "sigma", "zbar_err", "sigma_err"):
        assert prof[key].dtype == np.float64
        np.testing.assert_array_equal(prof[key], ref[key])


def test_lambda_is_no_round_off_number_where_beta_is_not_significant():
    """sigma equal for all beads up to round-off: beta ~ 1e-16, never lambda ~ 1e16 (issue 16)."""
    from analysis.beta import LAMBDA_OK, wavelength

    rng = np.random.default_rng(5)
    base = rng.normal(0.0, 1.0, size=(400, 1))
    z = base + np.arange(10)[None, :] * 1.5 + rng.normal(0.0, 1e-13, size=(400, 10))
    res = summarize(z, 50)
    assert abs(res["beta"]) < 1e-9
    assert res["lambda"] is None and res["lambda_err"] is None
    assert res["lambda_status"] != LAMBDA_OK
    # and where beta is significant, lambda is exactly the rule's
    _, _, z = synthetic_column(0.3, K=400)
    res = summarize(z, 50)
    lam, err, status = wavelength(res["beta"], res["beta_total_err"])
    assert status == LAMBDA_OK and res["lambda"] == lam and res["lambda_err"] == err
