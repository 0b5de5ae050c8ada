r"""The growth rate beta of the height spread, and the ripple wavelength.

The paper (Sano 2014, Sec. 2) assumes the density-wave speed varies as
v ∝ exp(-beta z / 2d) and, with K* ∝ 1/Delta, that the spread grows as
Delta ∝ exp(beta z).  Here Delta_i = sigma_i is the standard deviation of bead
i's height over the measured window, and beta is the least-squares slope of
ln(sigma_i) against the mean height zbar_i over beads i = 3 .. N-2 (1-based;
the paper omits a few beads at both ends).  The wavelength is lambda = 2 pi d /
beta (Eq. 2).

``beta_err`` is the standard error of the least-squares slope from the
residuals.  It measures how well the profile is an exponential; it says nothing
about sampling noise.  The sampling (statistical) error is estimated separately
from blocks of the measured window, see :mod:`analysis.stats`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import FitError
from .inference import ONE_SIGMA, k_sigma, t_factor  # noqa: F401
from .inference import significant as _significant


@dataclass(frozen=True)
class BetaFit:
    beta: float
    beta_err: float  # standard error of the slope (from residuals)
    intercept: float
    n: int  # number of beads in the fit

    @property
    def wavelength(self) -> float:
        return 2.0 * math.pi / self.beta if self.beta != 0 else math.inf

    @property
    def wavelength_err(self) -> float:
        if self.beta == 0:
            return math.inf
        return 2.0 * math.pi * self.beta_err / self.beta**2


def fit_range(N: int, first: int = 3, last_from_top: int = 2) -> slice:
    """0-based slice of the beads i = first .. N - last_from_top (1-based, inclusive)."""
    return slice(first - 1, N - last_from_top)


def fit_beta(zbar, sigma, first: int = 3, last_from_top: int = 2) -> BetaFit:
    """Least-squares slope of ln sigma_i against zbar_i over beads first..N-last_from_top."""
    zbar = np.asarray(zbar, dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    if zbar.shape != sigma.shape or zbar.ndim != 1:
        raise FitError(f"zbar and sigma must be 1-d arrays of one length, got {zbar.shape} and {sigma.shape}")
    N = zbar.size
    sl = fit_range(N, first, last_from_top)
    z, s = zbar[sl], sigma[sl]
    n = z.size
    if n < 2:
        raise FitError(f"beta needs at least two beads in i = {first}..N-{last_from_top}; N = {N} gives {n}")
    if not np.all(np.isfinite(s)) or not np.all(np.isfinite(z)):
        raise FitError("sigma and zbar must be finite to fit beta")
    if np.any(s <= 0):
        bad = [int(i) + sl.start + 1 for i in np.nonzero(s <= 0)[0]]
        raise FitError(f"sigma is 0 for bead(s) {bad}: ln sigma is undefined, beta cannot be fitted")
    y = np.log(s)
    zm = z.mean()
    sxx = float(np.sum((z - zm) ** 2))
    if sxx == 0:
        raise FitError("all mean heights in the fit range are equal; beta is undefined")
    slope = float(np.sum((z - zm) * (y - y.mean())) / sxx)
    intercept = float(y.mean() - slope * zm)
    if n > 2:
        resid = y - (intercept + slope * z)
        err = math.sqrt(float(np.sum(resid**2)) / (n - 2) / sxx)
    else:
        err = 0.0
    return BetaFit(slope, err, intercept, n)


# --------------------------------------------------------------------------- Student's t: what a published error means

#: Blocks of the measured window (analysis.stats): a block error has N_BLOCKS - 1 degrees of freedom.
N_BLOCKS = 10
BLOCK_DOF = N_BLOCKS - 1
# t_factor, k_sigma and ONE_SIGMA (what a published error means: Student's t at its degrees of
# freedom) live in analysis.inference and are imported above.


# --------------------------------------------------------------------------- wavelength: when 2 pi d / beta is a number

#: beta must exceed LAMBDA_N_SIGMA sigma (k_sigma(2) = 2.19 published total errors of 9 degrees of
#: freedom) for lambda = 2 pi d / beta to be written as a number.
LAMBDA_N_SIGMA = 2.0

LAMBDA_OK = "ok"
LAMBDA_ZERO = "beta consistent with 0 (|beta| <= 2 sigma): no finite wavelength"
LAMBDA_NEGATIVE = "beta < 0 beyond 2 sigma: the spread falls with height, no wavelength"
LAMBDA_NO_BETA = "no beta (scene failed or no fit)"
#: Above this (units d), 2 pi d / beta is no wavelength of any layer: beta < 2 pi 1e-6 / d means
#: sigma is constant over the column to a few parts in 1e5 (a rigid, periodic column).
LAMBDA_MAX = 1e6
LAMBDA_HUGE = "2 pi d / beta > 1e6 d: sigma constant over the column (rigid motion), no wavelength"


def significant(beta, err, n_sigma: float = LAMBDA_N_SIGMA, dof: float = BLOCK_DOF):
    """beta > n_sigma sigma: beta above k_sigma(n_sigma, dof) published errors (arrays allowed;
    the one rule, :func:`analysis.inference.significant`)."""
    return np.asarray(_significant(beta, err, dof, n_sigma))


def record_dof(rec) -> float:
    """The degrees of freedom of a record's (or table row's) ``beta_total_err``: its
    ``beta_total_dof`` (written since issue 31), else BLOCK_DOF (older records)."""
    d = rec.get("beta_total_dof") if hasattr(rec, "get") else None
    try:
        d = float(d)
    except (TypeError, ValueError):
        return float(BLOCK_DOF)
    return d if d > 0 else float(BLOCK_DOF)  # NaN (a table's empty cell) and None: an older record


def wavelength(beta, err, n_sigma: float = LAMBDA_N_SIGMA, dof: float = BLOCK_DOF) -> tuple[float, float, str]:
    """(lambda, lambda_err, status) of lambda = 2 pi d / beta, in units d.

    lambda is a number only where beta is significantly positive, beta > n_sigma sigma, i.e. above
    k = k_sigma(n_sigma, dof) published errors (a Gaussian n_sigma for dof = inf), and
    2 pi / beta <= LAMBDA_MAX; it is +inf where beta is consistent with 0 (the limit of 2 pi / beta
    as beta -> 0+, never a round-off number like 1e32) or so small that lambda would exceed
    LAMBDA_MAX, and NaN where beta is significantly negative or missing.
    lambda_err = 2 pi err / beta^2 (first order), NaN where lambda is not a number."""
    b = float(beta) if beta is not None else math.nan
    e = float(err) if err is not None and np.isfinite(err) else 0.0
    k = k_sigma(n_sigma, dof)
    if not math.isfinite(b):
        return math.nan, math.nan, LAMBDA_NO_BETA
    if b > k * e and b > 0:
        if 2 * math.pi / b > LAMBDA_MAX:
            return math.inf, math.nan, LAMBDA_HUGE
        return 2 * math.pi / b, 2 * math.pi * e / b**2, LAMBDA_OK
    if b < -k * e:
        return math.nan, math.nan, LAMBDA_NEGATIVE
    return math.inf, math.nan, LAMBDA_ZERO
