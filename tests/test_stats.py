"""The one statistics code path: profile, block errors, beta, regime -- on synthetic data with known answers."""

import math

import numpy as np
import pytest

from analysis.beta import fit_beta
from analysis.stats import classify_regime, summarize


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
