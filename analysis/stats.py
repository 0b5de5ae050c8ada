"""Per-layer statistics, error bars and the motion regime: one code path for every solver.

Every solver (reference, stepped, LAMMPS via MDAnalysis) produces the same
thing: heights z[k, i] of layer i at sample times t_k = t_0 + k*T/spp, k = 0 ..
K-1, with spp samples per plate period T, after the transient.  From it:

* ``zbar_i``, ``sigma_i``: mean and standard deviation over the window;
* block statistics: the window is cut into ``n_blocks`` equal blocks; the
  standard error of a quantity is std(block values, ddof=1)/sqrt(n_blocks),
  the usual batch-means estimate.  beta is fitted per block too, so
  ``beta_stat_err`` is the sampling error of beta;
* the regime, from the stroboscopic samples z[::spp] (all at one plate phase).

What a published error means (issue 25)
---------------------------------------
A batch-means standard error of nb blocks is Student-t with nb - 1 degrees of freedom: its
1-sigma interval covers P(|t_9| < 1) = 65.7 % of the truth for 10 blocks, not 68.3 %.  Every
published error (``zbar_err``, ``sigma_err``, ``beta_stat_err``, ``beta_total_err``, hence
``lambda_err``) is therefore the standard error times :func:`analysis.beta.t_factor` (1.0587 for
9 degrees of freedom): its 1-sigma interval covers 68.27 %, and a "within k sigma" rule is
"within :func:`analysis.beta.k_sigma` (k) published errors" (2.19 for k = 2).

``beta_total_err``: the residuals of the fit and the block errors measure the *same* noise where
the sampling errors of ln sigma_i are independent from bead to bead (there, sqrt(beta_err^2 +
beta_stat_err^2) is sqrt 2 too large); where they are correlated between beads the residuals
miss part of it (beta_err too small); only a profile that is not an exponential gives residuals
the blocks do not see.  So the total is the block error plus the part of the residuals that the
sampling noise does not explain (:func:`misfit_variance`):

    total^2 = stat^2 + max(0, RSS - RSS_noise) / ((n - 2) Sxx)   where the residuals exceed the
                                                                 noise (F test at 1 %), else stat^2,

with RSS the residual sum of squares of ln sigma_i about the fitted line, RSS_noise its expectation
from sampling noise alone (the spread of the blocks' residual vectors about the same line), and the
degrees of freedom of the combination by Welch-Satterthwaite.  tests/test_stats.py shows the
1-sigma coverage at 68.3 % within the ensembles' own sampling error for independent, correlated
and non-exponential profiles.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .beta import BLOCK_DOF, N_BLOCKS, fit_beta, fit_range, k_sigma, t_factor, wavelength  # noqa: F401
from .errors import FitError

#: stroboscopic tolerance (units d) under which the column repeats itself.
REGIME_TOL = 1e-2
REGIMES = ("T", "2T", "4T", "irregular")


def block_means(x: np.ndarray, n_blocks: int) -> np.ndarray:
    """Means of x[k, ...] over n_blocks equal consecutive blocks along axis 0."""
    K = x.shape[0] // n_blocks * n_blocks
    return x[:K].reshape(n_blocks, -1, *x.shape[1:]).mean(axis=1)


def classify_regime(strobe: np.ndarray, tol: float = REGIME_TOL) -> str:
    """Period of the column from stroboscopic samples strobe[k, i] (one per plate period).

    The column has period pT (p = 1, 2, 4) if, over the last half of the
    stroboscope, every bead returns within ``tol`` of where it was p periods
    before.  Anything else is ``irregular``.
    """
    strobe = np.asarray(strobe, dtype=float)
    K = strobe.shape[0]
    tail = strobe[K // 2:]
    for p, name in ((1, "T"), (2, "2T"), (4, "4T")):
        if tail.shape[0] <= p:
            break
        dev = np.max(np.abs(tail[p:] - tail[:-p]))
        if dev < tol:
            return name
    return "irregular"


def profile(z: np.ndarray, n_blocks: int = N_BLOCKS) -> dict:
    """zbar, sigma and their published block errors (standard errors times t_factor(nb - 1): 1-sigma
    intervals of 68.27 %) from samples z[k, i]."""
    z = np.asarray(z, dtype=float)
    K, N = z.shape
    zbar = z.mean(axis=0)
    sigma = z.std(axis=0)
    out = {"zbar": zbar, "sigma": sigma, "n_samples": K}
    nb = n_blocks if K >= 2 * n_blocks else 0
    if nb >= 2:
        m1 = block_means(z, nb)
        m2 = block_means(z * z, nb)
        bsig = np.sqrt(np.maximum(m2 - m1 * m1, 0.0))
        tf = t_factor(nb - 1)
        out["zbar_err"] = tf * m1.std(axis=0, ddof=1) / math.sqrt(nb)
        out["sigma_err"] = tf * bsig.std(axis=0, ddof=1) / math.sqrt(nb)
        out["block_zbar"] = m1
        out["block_sigma"] = bsig
    else:
        out["zbar_err"] = np.full(N, np.nan)
        out["sigma_err"] = np.full(N, np.nan)
    out["n_blocks"] = nb
    return out


#: The residuals exceed the sampling noise when RSS / RSS_noise exceeds this quantile of F.
MISFIT_Q = 0.99
#: Residuals of ln sigma below this (per bead) are round-off, not a misfit (a flat profile).
ROUND_OFF = 1e-12


@lru_cache(maxsize=None)
def _f_quantile(d1: int, d2: int) -> float:
    from scipy import stats as _st

    return float(_st.f.ppf(MISFIT_Q, d1, d2))


def misfit_variance(zbar, sigma, block_sigma, first: int = 3, last_from_top: int = 2) -> float:
    """The variance of the fitted slope that the profile's departure from an exponential adds to the
    sampling noise (module docstring): max(0, RSS - RSS_noise) / ((n - 2) Sxx) where RSS exceeds
    RSS_noise by the F test at MISFIT_Q, else 0.  RSS_noise = sum_i var_b(r_b,i) / nb, r_b the
    residuals of block b's ln sigma about a line over the full window's zbar.  NaN where it cannot
    be told (fewer than 3 beads, a sigma not positive, fewer than 2 blocks)."""
    sl = fit_range(len(sigma), first, last_from_top)
    z = np.asarray(zbar, dtype=float)[sl]
    s = np.asarray(sigma, dtype=float)[sl]
    bs = np.asarray(block_sigma, dtype=float)
    n, nb = z.size, (bs.shape[0] if bs.ndim == 2 else 0)
    if n < 3 or nb < 2 or np.any(s <= 0) or np.any(bs[:, sl] <= 0) or not np.all(np.isfinite(bs[:, sl])):
        return math.nan
    A = np.vstack([np.ones(n), z - z.mean()]).T
    R = np.eye(n) - A @ np.linalg.pinv(A)
    rss = float(np.sum((R @ np.log(s)) ** 2))
    rb = np.log(bs[:, sl]) @ R.T
    rss_noise = float(np.sum(rb.var(axis=0, ddof=1))) / nb
    sxx = float(np.sum((z - z.mean()) ** 2))
    if sxx == 0:
        return math.nan
    if rss <= _f_quantile(n - 2, (nb - 1) * (n - 2)) * rss_noise or rss <= n * ROUND_OFF**2:
        return 0.0
    return max(0.0, rss - rss_noise) / ((n - 2) * sxx)


def combine_errors(stat_se: float, nb: int, misfit_var: float, n_fit: int, fit_se: float) -> tuple[float, float]:
    """(published total error, its degrees of freedom) of beta from the block standard error
    ``stat_se`` (nb blocks), the misfit variance and the fit's standard error (module docstring).
    Without a block error: the fit's error (n_fit - 2 degrees of freedom).  Where the misfit cannot
    be told (NaN): the two combined in quadrature, the cautious old rule."""
    if not math.isfinite(stat_se):
        dof = max(n_fit - 2, 1)
        return (t_factor(dof) * fit_se if n_fit > 2 else fit_se), float(dof)
    if not math.isfinite(misfit_var):
        misfit_var = fit_se**2
    var = stat_se**2 + misfit_var
    den = stat_se**4 / (nb - 1) + (misfit_var**2 / max(n_fit - 2, 1) if misfit_var > 0 else 0.0)
    dof = var**2 / den if den > 0 else float(nb - 1)
    return t_factor(dof) * math.sqrt(var), float(dof)


def summarize(z: np.ndarray, samples_per_period: int, n_blocks: int = N_BLOCKS, first: int = 3,
              last_from_top: int = 2) -> dict:
    """Everything the project reports about a sampled column, as plain JSON-able values.

    Keys: zbar, sigma, zbar_err, sigma_err (lists), beta, beta_err (the fit's standard error from
    its residuals, not an interval), beta_stat_err (block error), beta_total_err (module
    docstring), beta_total_dof (its Welch–Satterthwaite degrees of freedom; absent from records
    written before issue 31, which mean :data:`~analysis.beta.BLOCK_DOF`), lambda, lambda_err,
    regime, n_samples, n_blocks, fit_error (message or None).
    The published errors are 1-sigma intervals of 68.27 % (Student's t, module docstring).
    beta is fitted over beads first .. N - last_from_top (the paper's 3 .. N - 2 by default).
    """
    prof = profile(z, n_blocks)
    res = {
        "zbar": prof["zbar"].tolist(),
        "sigma": prof["sigma"].tolist(),
        "zbar_err": prof["zbar_err"].tolist(),
        "sigma_err": prof["sigma_err"].tolist(),
        "n_samples": int(prof["n_samples"]),
        "n_blocks": int(prof["n_blocks"]),
        "regime": classify_regime(np.asarray(z)[::samples_per_period]),
        "beta": None, "beta_err": None, "beta_stat_err": None, "beta_total_err": None, "beta_total_dof": None,
        "lambda": None, "lambda_err": None, "fit_error": None,
    }
    try:
        fit = fit_beta(prof["zbar"], prof["sigma"], first, last_from_top)
    except FitError as exc:
        res["fit_error"] = str(exc)
        return res
    stat_se, nbb, mis = math.nan, 0, math.nan
    if prof["n_blocks"] >= 2:
        bb = []
        for zb, sb in zip(prof["block_zbar"], prof["block_sigma"]):
            try:
                bb.append(fit_beta(zb, sb, first, last_from_top).beta)
            except FitError:
                pass
        if len(bb) >= 2:
            nbb = len(bb)
            stat_se = float(np.std(bb, ddof=1) / math.sqrt(nbb))
            mis = misfit_variance(prof["zbar"], prof["sigma"], prof["block_sigma"], first, last_from_top)
    stat = t_factor(nbb - 1) * stat_se if math.isfinite(stat_se) else math.nan
    total, total_dof = combine_errors(stat_se, nbb, mis, fit.n, fit.beta_err)
    # lambda is a number only where beta is significantly positive (analysis.beta.wavelength) at the
    # total error's own degrees of freedom (issue 31: they travel into the record as
    # beta_total_dof); otherwise None, and lambda_status says why (never a round-off number like 1e32).
    lam, lam_err, lam_status = wavelength(fit.beta, total, dof=total_dof)
    res.update(
        beta=fit.beta,
        beta_err=fit.beta_err,
        beta_stat_err=stat if math.isfinite(stat) else None,
        beta_total_err=total,
        beta_total_dof=total_dof,
        **{"lambda": lam if math.isfinite(lam) else None,
           "lambda_err": lam_err if math.isfinite(lam_err) else None,
           "lambda_status": lam_status},
    )
    return res
