"""beta = slope of ln(sigma_i) against zbar_i over beads 3..N-2; lambda = 2 pi / beta."""

import math

import numpy as np
import pytest

from analysis import beta as B
from analysis.beta import fit_beta, fit_range
from analysis.errors import FitError


def profile(N, beta, c=0.05, seed=None, noise=0.0):
    rng = np.random.default_rng(seed)
    zbar = np.arange(N) + 0.5 + (0.3 * rng.random(N) if seed is not None else 0.0)
    sigma = c * np.exp(beta * zbar) * np.exp(noise * rng.standard_normal(N) if noise else 0.0)
    return zbar, sigma


@pytest.mark.parametrize("N", [6, 10, 14, 40])
@pytest.mark.parametrize("beta", [-0.2, 0.05, 0.35, 1.3])
def test_exact_exponential_is_recovered_exactly(N, beta):
    zbar, sigma = profile(N, beta, c=0.07, seed=N)
    fit = fit_beta(zbar, sigma)
    assert fit.beta == pytest.approx(beta, abs=1e-12)
    assert fit.intercept == pytest.approx(math.log(0.07), abs=1e-11)
    assert fit.beta_err < 1e-12
    assert fit.n == N - 4
    assert fit.wavelength == pytest.approx(2 * math.pi / beta, rel=1e-12)


def test_only_beads_3_to_N_minus_2_enter():
    zbar, sigma = profile(10, 0.3)
    ref = fit_beta(zbar, sigma)
    s = sigma.copy()
    s[[0, 1, 8, 9]] = [9.0, 1e-6, 3.0, 7.0]  # beads 1, 2, N-1, N: anything
    assert fit_beta(zbar, s).beta == ref.beta
    s = sigma.copy()
    s[2] *= 1.5  # bead 3 is in the fit
    assert fit_beta(zbar, s).beta != ref.beta
    assert fit_range(10) == slice(2, 8)


def test_slope_error_is_the_least_squares_standard_error():
    zbar, sigma = profile(14, 0.4, seed=3, noise=0.05)
    fit = fit_beta(zbar, sigma)
    z, y = zbar[2:12], np.log(sigma[2:12])
    (slope, icpt), cov = np.polyfit(z, y, 1, cov=True)
    assert fit.beta == pytest.approx(slope, rel=1e-12)
    assert fit.beta_err == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-9)
    assert fit.wavelength_err == pytest.approx(2 * math.pi * fit.beta_err / fit.beta**2)


@pytest.mark.parametrize("N", [1, 4, 5])
def test_fewer_than_two_beads_in_range_is_an_error(N):
    zbar, sigma = profile(N, 0.3)
    with pytest.raises(FitError, match="at least two beads"):
        fit_beta(zbar, sigma)


def test_two_beads_are_enough():
    zbar, sigma = profile(6, 0.3)
    fit = fit_beta(zbar, sigma)
    assert fit.n == 2 and fit.beta == pytest.approx(0.3, abs=1e-12) and fit.beta_err == 0.0


def test_sigma_zero_in_range_is_an_error_naming_the_bead():
    zbar, sigma = profile(10, 0.3)
    sigma[4] = 0.0
    with pytest.raises(FitError, match=r"bead\(s\) \[5\]"):
        fit_beta(zbar, sigma)
    sigma = profile(10, 0.3)[1]
    sigma[0] = 0.0  # outside the range: fine
    fit_beta(zbar, sigma)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -1.0])
def test_non_finite_or_negative_sigma_is_an_error(bad):
    zbar, sigma = profile(10, 0.3)
    sigma[5] = bad
    with pytest.raises(FitError):
        fit_beta(zbar, sigma)


def test_shape_mismatch_and_degenerate_heights_are_errors():
    zbar, sigma = profile(10, 0.3)
    with pytest.raises(FitError, match="one length"):
        fit_beta(zbar[:-1], sigma)
    with pytest.raises(FitError, match="equal"):
        fit_beta(np.ones(10), sigma)


def test_zero_slope_has_infinite_wavelength():
    zbar = np.arange(10) + 0.5
    fit = fit_beta(zbar, np.full(10, 0.2))
    assert fit.beta == 0.0 and math.isinf(fit.wavelength)


# ------------------------------------------------------------------ against scipy, and coverage

from scipy import stats as _st  # noqa: E402


@pytest.mark.parametrize("N,seed", [(7, 1), (10, 2), (14, 3), (40, 4)])
def test_slope_intercept_and_error_are_scipy_linregress(N, seed):
    zbar, sigma = profile(N, 0.25, c=0.03, seed=seed, noise=0.1)
    fit = fit_beta(zbar, sigma)
    r = _st.linregress(zbar[2:N - 2], np.log(sigma[2:N - 2]))
    assert fit.beta == pytest.approx(r.slope, rel=1e-11)
    assert fit.intercept == pytest.approx(r.intercept, rel=1e-11)
    assert fit.beta_err == pytest.approx(r.stderr, rel=1e-9)
    assert fit.n == N - 4
    assert fit.wavelength == pytest.approx(2 * math.pi / r.slope, rel=1e-11)
    assert fit.wavelength_err == pytest.approx(2 * math.pi * r.stderr / r.slope**2, rel=1e-9)


@pytest.mark.parametrize("first,last,sl", [(1, 0, slice(0, 10)), (2, 3, slice(1, 7)), (4, 1, slice(3, 9))])
def test_fit_range_is_a_parameter(first, last, sl):
    zbar, sigma = profile(10, 0.3, seed=1, noise=0.2)
    assert fit_range(10, first, last) == sl
    fit = fit_beta(zbar, sigma, first=first, last_from_top=last)
    r = _st.linregress(zbar[sl], np.log(sigma[sl]))
    assert fit.n == sl.stop - sl.start
    assert fit.beta == pytest.approx(r.slope, rel=1e-11)
    assert fit.beta_err == pytest.approx(r.stderr, rel=1e-9)


def test_zero_slope_has_infinite_wavelength_error():
    fit = fit_beta(np.arange(10) + 0.5, np.full(10, 0.2))
    assert math.isinf(fit.wavelength_err)


def test_error_messages_name_the_problem():
    zbar, sigma = profile(10, 0.3)
    with pytest.raises(FitError) as exc:
        fit_beta(zbar[:-1], sigma)
    assert str(exc.value) == "zbar and sigma must be 1-d arrays of one length, got (9,) and (10,)"
    with pytest.raises(FitError) as exc:
        fit_beta(zbar[:5], sigma[:5])
    assert str(exc.value) == "beta needs at least two beads in i = 3..N-2; N = 5 gives 1"
    s = sigma.copy()
    s[[3, 6]] = 0.0
    with pytest.raises(FitError) as exc:
        fit_beta(zbar, s)
    assert str(exc.value) == "sigma is 0 for bead(s) [4, 7]: ln sigma is undefined, beta cannot be fitted"
    z = zbar.copy()
    z[4] = np.nan
    with pytest.raises(FitError) as exc:
        fit_beta(z, sigma)
    assert str(exc.value) == "sigma and zbar must be finite to fit beta"
    with pytest.raises(FitError) as exc:
        fit_beta(np.ones(10), sigma)
    assert str(exc.value) == "all mean heights in the fit range are equal; beta is undefined"
    with pytest.raises(FitError, match="one length"):
        fit_beta(np.ones((2, 5)), np.ones((2, 5)))  # one shape, but not 1-d


def test_non_finite_outside_the_range_is_ignored():
    zbar, sigma = profile(10, 0.3)
    sigma[[0, 9]] = np.nan
    zbar = zbar.copy()
    zbar[1] = np.inf
    assert fit_beta(zbar, sigma).beta == pytest.approx(0.3, abs=1e-12)


def test_beta_err_covers_the_true_slope():
    """Exponential profiles with independent Gaussian scatter of ln sigma (0.1): the residual
    error of the slope is Student-t with n - 2 = 6 degrees of freedom, so the 1-sigma interval
    holds the true beta in P(|t_6| < 1) = 64.4 % of 2000 runs (binomial sd 1.1 %); an error off
    by 2 would give 35 % or 90 %."""
    hits = []
    for seed in range(2000):
        rng = np.random.default_rng(seed)
        zbar = np.arange(10) + 0.5 + 0.3 * rng.random(10)
        sigma = 0.05 * np.exp(0.3 * zbar + 0.1 * rng.standard_normal(10))
        fit = fit_beta(zbar, sigma)
        hits.append(abs(fit.beta - 0.3) < fit.beta_err)
    assert np.mean(hits) == pytest.approx(2 * _st.t.cdf(1.0, 6) - 1, abs=0.04)


def test_float32_profiles_are_fitted_in_float64():
    """Profiles from float32 frames (MDAnalysis) give the float64 fit of the same values."""
    zbar, sigma = profile(14, 0.3, seed=5, noise=0.1)
    z32, s32 = (zbar + 30.0).astype(np.float32), sigma.astype(np.float32)
    fit, ref = fit_beta(z32, s32), fit_beta(z32.astype(np.float64), s32.astype(np.float64))
    assert (fit.beta, fit.beta_err, fit.intercept) == (ref.beta, ref.beta_err, ref.intercept)


# --------------------------------------------------------------------------- wavelength


def test_wavelength_where_beta_is_significantly_positive():
    assert B.LAMBDA_N_SIGMA == 2.0
    lam, err, status = B.wavelength(0.02, 0.003)
    assert (lam, err, status) == (2 * math.pi / 0.02, 2 * math.pi * 0.003 / 0.02**2, B.LAMBDA_OK)
    assert B.wavelength(0.02, None) == (2 * math.pi / 0.02, 0.0, B.LAMBDA_OK)  # no error: 0
    assert B.wavelength(0.02, math.nan) == (2 * math.pi / 0.02, 0.0, B.LAMBDA_OK)
    assert B.wavelength(np.float64(0.5), np.float64(0.1))[2] == B.LAMBDA_OK


K2 = _st.t.ppf(_st.norm.cdf(2.0), 9) / _st.t.ppf(_st.norm.cdf(1.0), 9)  # 2.191: 2 sigma in published errors
K5 = _st.t.ppf(_st.norm.cdf(5.0), 9) / _st.t.ppf(_st.norm.cdf(1.0), 9)
K3 = _st.t.ppf(_st.norm.cdf(3.0), 9) / _st.t.ppf(_st.norm.cdf(1.0), 9)


@pytest.mark.parametrize("beta,err,n_sigma,status", [
    (0.01 * K2, 0.01, 2.0, B.LAMBDA_ZERO),     # exactly 2 sigma (k_sigma(2) published errors): not significant
    (0.01 * K2 * (1 + 1e-9), 0.01, 2.0, B.LAMBDA_OK),
    (0.0201, 0.01, 2.0, B.LAMBDA_ZERO),        # above 2 errors, but a Student-t error of 9 dof: 2 sigma is 2.19
    (0.005 * K5, 0.005, 5.0, B.LAMBDA_ZERO),   # n_sigma is a parameter
    (0.005 * K3 * 1.001, 0.005, 3.0, B.LAMBDA_OK),
    (0.0, 0.0, 2.0, B.LAMBDA_ZERO),            # exactly flat, no error
    (-0.01 * K2, 0.01, 2.0, B.LAMBDA_ZERO),    # exactly -2 sigma: consistent with 0
    (-0.01 * K2 * (1 + 1e-9), 0.01, 2.0, B.LAMBDA_NEGATIVE),
    (-1e-9, 0.0, 2.0, B.LAMBDA_NEGATIVE),
    (None, 0.01, 2.0, B.LAMBDA_NO_BETA), (math.nan, 0.01, 2.0, B.LAMBDA_NO_BETA),
    (math.inf, 0.01, 2.0, B.LAMBDA_NO_BETA),
])
def test_wavelength_status(beta, err, n_sigma, status):
    lam, lam_err, st_ = B.wavelength(beta, err, n_sigma)
    assert st_ == status
    if status == B.LAMBDA_OK:
        assert lam == 2 * math.pi / beta and lam_err == 2 * math.pi * err / beta**2
    elif status == B.LAMBDA_ZERO:
        assert lam == math.inf and math.isnan(lam_err)
    else:
        assert math.isnan(lam) and math.isnan(lam_err)


def test_wavelength_of_gaussian_errors_is_the_plain_k_sigma_rule():
    """dof = inf: the published error is a Gaussian standard error, 2 sigma is 2 errors exactly."""
    assert B.wavelength(0.02, 0.01, 2.0, dof=math.inf)[2] == B.LAMBDA_ZERO
    assert B.wavelength(0.0201, 0.01, 2.0, dof=math.inf)[2] == B.LAMBDA_OK
    assert B.wavelength(-0.0201, 0.01, 2.0, dof=math.inf)[2] == B.LAMBDA_NEGATIVE


@pytest.mark.parametrize("dof", [1, 4, 9, 30.5])
@pytest.mark.parametrize("k", [1.0, 2.0, 3.0])
def test_t_factor_and_k_sigma_are_student_t_quantiles(dof, k):
    """t_factor(dof, k) is the t quantile whose interval covers what a Gaussian k-sigma covers."""
    t = B.t_factor(dof, k)
    assert 2 * _st.t.cdf(t, dof) - 1 == pytest.approx(math.erf(k / math.sqrt(2)), abs=1e-12)
    assert B.k_sigma(k, dof) == pytest.approx(t / _st.t.ppf(_st.norm.cdf(1.0), dof), rel=1e-12)
    assert B.t_factor(math.inf, k) == k and B.k_sigma(k, math.inf) == k
    assert B.k_sigma(-k, dof) == -B.k_sigma(k, dof) and B.k_sigma(0.0, dof) == 0.0
    assert B.t_factor(9) == pytest.approx(1.0587276657, rel=1e-9) and B.BLOCK_DOF == 9


@pytest.mark.parametrize("dof", [0, -1, math.nan])
def test_t_factor_refuses_no_degrees_of_freedom(dof):
    with pytest.raises(ValueError, match="degrees of freedom must be positive"):
        B.t_factor(dof)


def test_wavelength_above_lambda_max_is_infinite_and_just_below_it_a_number():
    b_edge = 2 * math.pi / B.LAMBDA_MAX  # lambda = LAMBDA_MAX to the last bit (999999.9999999999)
    assert B.wavelength(b_edge, 0.0) == (2 * math.pi / b_edge, 0.0, B.LAMBDA_OK)
    lam, err, status = B.wavelength(b_edge * (1 - 1e-9), 0.0)
    assert (lam, status) == (math.inf, B.LAMBDA_HUGE) and math.isnan(err)
    assert B.LAMBDA_MAX == 1e6
