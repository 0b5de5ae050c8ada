"""Maps over the (omega, a) plane, local maxima of beta, line fits, and the regime atlas.

Pure numerics on campaign tables (pandas DataFrames with the columns of
``results/<campaign>/campaign.csv``); no plotting and no Snakemake here.

Local maxima (paper Fig. 9)
---------------------------
On a regular (omega, a) grid, a cell is a local maximum of beta when it stands
above *every* neighbour by the error bars: with E the total error of beta
(``beta_total_err``) and k = ``n_sigma``,

    beta_c - k E_c  >  max over neighbours j of (beta_j + k E_j).

The neighbourhood maximum is taken with :func:`scipy.ndimage.maximum_filter`
and a ``size x size`` footprint without its centre.  A neighbour with no beta
(failed scene, no fit) counts as +inf: a maximum next to an unknown cell cannot
be confirmed.  Cells outside the grid do not count, so a maximum can sit on the
grid's edge; those are flagged (``on_edge``) and left out unless asked for.

Each maximum is assigned to a branch by the motion regime of the nearest
regular cell (period T or 2T/4T, by Euclidean distance on the grid, via
:func:`scipy.ndimage.distance_transform_edt`): ``f/2`` next to period-T motion,
``f/4`` next to period-2T (or 4T) motion, the paper's two groups.

Regime atlas: "solid-like below, dilated above"
-----------------------------------------------
From the per-layer profile of one scene (zbar_i, sigma_i; i = 1 lowest), with
the mean free gap between neighbours

    delta_i = zbar_{i+1} - zbar_i - d        (i = 1 .. N-1).

Hard spheres never overlap, so delta_i >= 0 at every instant: a small *mean*
gap means the pair keeps its distance at all times to within about delta_i --
the two beads move as one solid block.  A large mean gap is dilation.

* the *solid-like lower part* is the longest run of consecutive pairs with
  delta_i <= ``solid_gap`` starting just above the ``skip_bottom`` lowest beads
  (bead 1 is kicked by the plate; the paper's fit also leaves out the lowest
  beads); ``n_solid`` is the number of beads in that run;
* the *dilated upper part* is everything above it; it is dilated when its mean
  gap is at least ``dilated_gap``;
* the column *has a solid-like lower part with a dilated upper part* when
  n_solid >= ``min_solid``, at least two beads lie above it, and that upper
  part is dilated.

Why not sigma alone: sigma_i contains the collective motion of the whole
column (a block bouncing on the plate has a large, nearly uniform sigma), so a
flat sigma profile cannot tell beads moving together from beads moving
independently with similar amplitude.  The atlas CSV reports the sigma ratio
between the top bead and the solid part next to the criterion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

REGULAR = ("T", "2T", "4T")


# --------------------------------------------------------------------------- grids


@dataclass
class Grid2D:
    """Values of one (N, e, e') slice on the regular grid omegas x amps (index [a, omega])."""

    omegas: np.ndarray
    amps: np.ndarray
    beta: np.ndarray
    err: np.ndarray
    regime: np.ndarray  # object array of strings ('' where no scene)
    status: np.ndarray  # object array: ok / failed / '' (no scene)
    scene_id: np.ndarray


def to_grid(df) -> Grid2D:
    """Arrange a table of scenes of one slice on its (omega, a) grid."""
    omegas = np.array(sorted(set(df["omega"].astype(float))))
    amps = np.array(sorted(set(df["a"].astype(float))))
    shape = (amps.size, omegas.size)
    beta = np.full(shape, np.nan)
    err = np.full(shape, np.nan)
    regime = np.full(shape, "", dtype=object)
    status = np.full(shape, "", dtype=object)
    sid = np.full(shape, "", dtype=object)
    oi = {w: i for i, w in enumerate(omegas)}
    ai = {a: i for i, a in enumerate(amps)}
    for _, r in df.iterrows():
        i, j = ai[float(r["a"])], oi[float(r["omega"])]
        status[i, j] = r["status"]
        sid[i, j] = r["scene_id"]
        if r["status"] == "ok":
            regime[i, j] = r["regime"] if isinstance(r["regime"], str) else ""
            b = r["beta"]
            if b is not None and np.isfinite(b):
                beta[i, j] = float(b)
                e = r.get("beta_total_err")
                err[i, j] = float(e) if e is not None and np.isfinite(e) else 0.0
    return Grid2D(omegas, amps, beta, err, regime, status, sid)


def local_maxima(beta: np.ndarray, err: np.ndarray, size: int = 3, n_sigma: float = 1.0):
    """Boolean mask of local maxima of ``beta`` that stand above their neighbours' error bars,
    and a mask of those on the grid's edge."""
    if size % 2 == 0 or size < 3:
        raise ValueError("size must be an odd integer >= 3")
    beta = np.asarray(beta, dtype=float)
    err = np.nan_to_num(np.asarray(err, dtype=float), nan=0.0)
    lower = np.where(np.isfinite(beta), beta - n_sigma * err, -np.inf)
    neighbour_max = neighbour_upper(beta, err, size, n_sigma)
    is_max = np.isfinite(beta) & (lower > neighbour_max)
    edge = np.zeros_like(is_max)
    h = size // 2
    edge[:h, :] = edge[-h:, :] = True
    edge[:, :h] = edge[:, -h:] = True
    return is_max, is_max & edge


def nearest_regular(regime: np.ndarray) -> np.ndarray:
    """For each cell, the regime of the nearest cell with regular motion (T, 2T, 4T), or ''."""
    from scipy import ndimage

    regular = np.isin(regime.astype(str), REGULAR)
    if not regular.any():
        return np.full(regime.shape, "", dtype=object)
    _, (ii, jj) = ndimage.distance_transform_edt(~regular, return_indices=True)
    return regime[ii, jj]


def branch_of(nearest: str) -> str:
    return {"T": "f/2", "2T": "f/4", "4T": "f/4"}.get(nearest, "unassigned")


def neighbour_upper(beta: np.ndarray, err: np.ndarray, size: int = 3, n_sigma: float = 1.0) -> np.ndarray:
    """For each cell, max over its neighbours j of beta_j + n_sigma E_j (what a maximum must beat;
    +inf next to a cell without beta, -inf where the cell has no neighbour)."""
    from scipy import ndimage

    beta = np.asarray(beta, dtype=float)
    err = np.nan_to_num(np.asarray(err, dtype=float), nan=0.0)
    upper = np.where(np.isfinite(beta), beta + n_sigma * err, np.inf)
    footprint = np.ones((size, size), dtype=bool)
    footprint[size // 2, size // 2] = False
    return ndimage.maximum_filter(upper, footprint=footprint, mode="constant", cval=-np.inf)


# --------------------------------------------------------------------------- wavelength
# The one rule for lambda = 2 pi d / beta lives in analysis.beta (the stats and every table use it).
from .beta import (LAMBDA_HUGE, LAMBDA_MAX, LAMBDA_N_SIGMA, LAMBDA_NEGATIVE,  # noqa: E402,F401
                   LAMBDA_NO_BETA, LAMBDA_OK, LAMBDA_ZERO, wavelength)


# --------------------------------------------------------------------------- exponential premise


@dataclass
class ExpFit:
    """How well sigma_i = exp(intercept + beta zbar_i) describes one profile over beads 3..N-2.

    chi2 is the sum over the fitted beads of ((ln sigma_i - intercept - beta zbar_i) / s_i)^2 with
    s_i = sigma_err_i / sigma_i, the sampling error of ln sigma_i; dof = n - 2; p the chance of a
    chi2 this large if the profile were exactly exponential with independent errors."""

    beta: float
    intercept: float
    n: int
    chi2: float
    dof: int
    p: float

    @property
    def chi2_red(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else math.nan


#: The exponential describes a profile when the chi2 test of ExpFit gives p >= EXP_P_MIN.
EXP_P_MIN = 0.01


def exp_chi2_tested(cells):
    """The χ² test of σᵢ ∝ exp(βz) over map cells: the one definition the figures, the verdict table
    and the README's text all count with.  A cell is tested when its scene ran (``status`` ok), its
    test has a p-value (``exp_p`` finite) and it is not a rigid block (``rigid``: a flat profile has
    no growth to test); it accepts the exponential when ``p >= EXP_P_MIN``.

    Returns ``(tested, accepted, n_rigid)``: the tested rows of ``cells`` (a DataFrame of map cells,
    analysis.map_tables.MAP_COLUMNS), a boolean Series over them, and the number of rigid-block cells
    left out."""
    ok = cells[(cells["status"] == "ok") & np.isfinite(cells["exp_p"].astype(float))]
    rigid = ok["rigid"].astype("boolean").fillna(False).astype(bool) if "rigid" in ok else np.zeros(len(ok), bool)
    tested = ok[~np.asarray(rigid)]
    return tested, tested["exp_p"].astype(float) >= EXP_P_MIN, int(np.sum(rigid))


def exp_fit(zbar, sigma, sigma_err, first: int = 3, last_from_top: int = 2) -> ExpFit:
    """The fit of analysis.beta.fit_beta and its chi2 against the sampling errors (see ExpFit).
    Raises analysis.errors.FitError where beta cannot be fitted."""
    from scipy import stats

    from .beta import fit_beta, fit_range

    fit = fit_beta(zbar, sigma, first, last_from_top)
    sl = fit_range(len(sigma), first, last_from_top)
    z = np.asarray(zbar, dtype=float)[sl]
    s = np.asarray(sigma, dtype=float)[sl]
    se = np.asarray(sigma_err, dtype=float)[sl]
    dof = fit.n - 2
    if dof < 1 or not np.all(np.isfinite(se)) or np.any(se <= 0):
        return ExpFit(fit.beta, fit.intercept, fit.n, math.nan, dof, math.nan)
    r = (np.log(s) - fit.intercept - fit.beta * z) / (se / s)
    chi2 = float(np.sum(r * r))
    return ExpFit(fit.beta, fit.intercept, fit.n, chi2, dof, float(stats.chi2.sf(chi2, dof)))


#: Model comparison of the exponential premise (issue 25), per profile over beads 3..N-2:
EXP_PREFERRED = "exponential"   # ln sigma linear in z preferred by AIC (delta chi2 <= 2)
EXP_CURVED = "curved"           # the quadratic preferred by AIC, not decisively (2 < delta chi2 <= 6.63)
EXP_REJECTED = "rejected"       # the data reject the exponential: delta chi2 > chi2_1(99 %) = 6.63
EXP_RIGID = "rigid"             # sigma_i equal to round-off (a rigid block): neither exponential nor rejected
EXP_NONE = ""                   # no comparison (no fit, fewer than 4 beads, no sampling errors)
EXP_MODELS = (EXP_PREFERRED, EXP_CURVED, EXP_REJECTED, EXP_RIGID, EXP_NONE)
#: ln sigma_i spread below this over the fitted beads: a rigid block (beta ~ 1e-16, lambda none).
RIGID_LN_SPREAD = 1e-9
#: delta chi2 beyond which the data reject the exponential: the 99 % quantile of chi2 with 1 dof.
REJECT_DCHI2 = 6.634896601021214


@dataclass
class ModelComparison:
    """ln sigma_i = b0 + beta z_i (the exponential) against b0 + b1 z_i + b2 z_i^2 (a curved profile),
    both weighted by the sampling errors s_i = sigma_err_i / sigma_i of ln sigma_i.  delta_chi2 =
    chi2_lin - chi2_quad >= 0; delta AIC = delta_chi2 - 2 (one parameter more); curvature b2 < 0
    where the growth of the spread slows with height."""

    status: str
    chi2_lin: float
    chi2_quad: float
    delta_chi2: float
    curvature: float
    n: int

    @property
    def delta_aic(self) -> float:
        return self.delta_chi2 - 2.0


def compare_models(zbar, sigma, sigma_err, first: int = 3, last_from_top: int = 2) -> ModelComparison:
    """The model comparison of one profile (ModelComparison; status one of EXP_MODELS)."""
    from .beta import fit_range

    nan = math.nan
    sl = fit_range(len(sigma), first, last_from_top)
    z = np.asarray(zbar, dtype=float)[sl]
    s = np.asarray(sigma, dtype=float)[sl]
    se = np.asarray(sigma_err, dtype=float)[sl]
    n = z.size
    if n < 2 or not np.all(np.isfinite(s) & np.isfinite(z)) or np.any(s <= 0):
        return ModelComparison(EXP_NONE, nan, nan, nan, nan, n)
    y = np.log(s)
    if np.ptp(y) <= RIGID_LN_SPREAD:
        return ModelComparison(EXP_RIGID, nan, nan, nan, nan, n)
    if n < 4 or not np.all(np.isfinite(se)) or np.any(se <= 0):
        return ModelComparison(EXP_NONE, nan, nan, nan, nan, n)
    w = (s / se) ** 2
    x = z - z.mean()

    def chi2(deg):
        A = np.vander(x, deg + 1)
        coef = np.linalg.lstsq(A * np.sqrt(w)[:, None], y * np.sqrt(w), rcond=None)[0]
        return float(np.sum(w * (y - A @ coef) ** 2)), coef

    c1, _ = chi2(1)
    c2, coef = chi2(2)
    d = max(c1 - c2, 0.0)
    status = EXP_REJECTED if d > REJECT_DCHI2 else (EXP_CURVED if d > 2.0 else EXP_PREFERRED)
    return ModelComparison(status, c1, c2, d, float(coef[0]), n)


def half_slopes(zbar, sigma, first: int = 3, last_from_top: int = 2) -> tuple[float, float]:
    """(beta_lower, beta_upper): least-squares slopes of ln sigma_i against zbar_i over the lower and
    the upper half of beads first..N-last_from_top (the middle bead in both when their number is
    odd).  Equal for an exact exponential; beta_upper < beta_lower where the growth of the spread
    slows with height.  NaN where a half has fewer than two beads or a sigma is not positive."""
    from .beta import fit_range

    sl = fit_range(len(sigma), first, last_from_top)
    z = np.asarray(zbar, dtype=float)[sl]
    s = np.asarray(sigma, dtype=float)[sl]
    n, h = z.size, (z.size + 1) // 2
    if h < 2 or np.any(s <= 0) or not np.all(np.isfinite(s) & np.isfinite(z)):
        return math.nan, math.nan
    y = np.log(s)
    return float(np.polyfit(z[:h], y[:h], 1)[0]), float(np.polyfit(z[n - h:], y[n - h:], 1)[0])


@dataclass
class ProfileChi2:
    """Two sigma profiles of one scene (two solvers) compared bead by bead over every bead."""

    chi2: float
    dof: int
    p: float
    worst_bead: int  # 1-based bead with the largest |z|
    worst_z: float


def profile_chi2(sigma_a, err_a, sigma_b, err_b) -> ProfileChi2:
    """chi2 = sum_i (sigma_a,i - sigma_b,i)^2 / (err_a,i^2 + err_b,i^2) over all beads, dof = N,
    p = P(chi2_N >= chi2): the chance of a difference this large if the two profiles were equal."""
    from scipy import stats

    a, b = np.asarray(sigma_a, dtype=float), np.asarray(sigma_b, dtype=float)
    ea, eb = np.asarray(err_a, dtype=float), np.asarray(err_b, dtype=float)
    if a.shape != b.shape or a.size == 0:
        raise ValueError(f"profiles of different lengths: {a.size} and {b.size} beads")
    s = np.hypot(ea, eb)
    if not np.all(np.isfinite(s)) or np.any(s <= 0) or not np.all(np.isfinite(a - b)):
        return ProfileChi2(math.nan, a.size, math.nan, 0, math.nan)
    z = (a - b) / s
    k = int(np.argmax(np.abs(z)))
    chi2 = float(np.sum(z * z))
    return ProfileChi2(chi2, int(a.size), float(stats.chi2.sf(chi2, a.size)), k + 1, float(z[k]))


# --------------------------------------------------------------------------- line fits


@dataclass
class LineFit:
    slope: float
    slope_err: float
    intercept: float
    intercept_err: float
    cov: float  # covariance of slope and intercept
    n: int
    chi2_red: float
    weighted: bool

    @property
    def x_intercept(self) -> float:
        """x where the line crosses y = 0 (the paper's (a omega)_c)."""
        return -self.intercept / self.slope if self.slope else math.nan

    @property
    def x_intercept_err(self) -> float:
        """Delta-method error of -b/m from the covariance of (m, b)."""
        m, b = self.slope, self.intercept
        if not m:
            return math.nan
        x0 = -b / m
        var = (self.intercept_err**2 / m**2 + (b**2 / m**4) * self.slope_err**2
               - 2 * b / m**3 * self.cov)
        return math.sqrt(var) if var > 0 else abs(x0) * 0.0

    def predict(self, x):
        return self.slope * np.asarray(x) + self.intercept

    def band(self, x):
        """1-sigma uncertainty of the fitted line at x."""
        x = np.asarray(x, dtype=float)
        var = x**2 * self.slope_err**2 + self.intercept_err**2 + 2 * x * self.cov
        return np.sqrt(np.maximum(var, 0.0))


def fit_line(x, y, yerr=None) -> LineFit:
    """Least-squares line y = m x + b, weighted by 1/yerr^2 when every error is positive.

    Parameter errors come from the covariance; with weights they are scaled by
    sqrt(chi2_red) when the scatter exceeds the error bars (chi2_red > 1), so
    they are never smaller than the points' own scatter warrants.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = x.size
    if n < 2 or np.ptp(x) == 0:
        raise ValueError("a line needs at least two points with distinct x")
    weighted = yerr is not None and np.all(np.isfinite(yerr)) and np.all(np.asarray(yerr) > 0)
    w = 1.0 / np.asarray(yerr, dtype=float) ** 2 if weighted else np.ones(n)
    A = np.vstack([x, np.ones(n)]).T
    Aw = A * w[:, None]
    cov = np.linalg.inv(A.T @ Aw)
    m, b = cov @ (Aw.T @ y)
    resid = y - (m * x + b)
    dof = max(n - 2, 1)
    chi2_red = float(np.sum(w * resid**2) / dof) if n > 2 else math.nan
    if weighted:
        scale = max(chi2_red, 1.0) if n > 2 else 1.0
    else:
        scale = chi2_red if n > 2 else 0.0
    cov = cov * scale
    return LineFit(float(m), float(math.sqrt(cov[0, 0])), float(b), float(math.sqrt(cov[1, 1])),
                   float(cov[0, 1]), int(n), chi2_red, bool(weighted))


# --------------------------------------------------------------------------- atlas


@dataclass
class TwoPart:
    n_solid: int
    solid_fraction: float
    solid_gap_mean: float  # mean gap inside the solid-like part (units d)
    upper_gap_mean: float  # mean gap above it (units d)
    sigma_ratio: float  # sigma_N / mean sigma of the solid-like part
    two_part: bool


def two_part_profile(zbar, sigma=None, solid_gap: float = 0.35, dilated_gap: float = 0.5,
                     min_solid: int = 3, skip_bottom: int = 1) -> TwoPart:
    """Does the column have a solid-like lower part under a dilated upper part?
    (criterion in the module docstring)."""
    z = np.asarray(zbar, dtype=float)
    N = z.size
    nan = math.nan
    if N < 2 or not np.all(np.isfinite(z)):
        return TwoPart(0, 0.0, nan, nan, nan, False)
    gaps = np.diff(z) - 1.0
    start = min(max(int(skip_bottom), 0), N - 1)  # first pair (0-based) of the run
    k = start
    while k < N - 1 and gaps[k] <= solid_gap:
        k += 1
    n_pairs = k - start
    n_solid = n_pairs + 1 if n_pairs > 0 else 0
    top = start + n_solid  # 0-based index of the first bead above the solid part
    solid_mean = float(np.mean(gaps[start:k])) if n_pairs else nan
    upper = gaps[k:]
    upper_mean = float(np.mean(upper)) if upper.size else nan
    ratio = nan
    if sigma is not None and n_solid:
        sg = np.asarray(sigma, dtype=float)
        m = float(np.mean(sg[start:top]))
        ratio = float(sg[-1] / m) if m > 0 else nan
    two = bool(n_solid >= min_solid and N - top >= 2 and upper.size and upper_mean >= dilated_gap)
    return TwoPart(n_solid, n_solid / N, solid_mean, upper_mean, ratio, two)


def onset(x, flag):
    """Where a yes/no property switches on along x.

    Returns (x_yes, x_no, clean, threshold): the smallest x with flag True; the
    largest x below it with flag False; whether no False lies above x_yes (a
    clean threshold); and the threshold estimate, the midpoint of x_no and x_yes
    (x_yes itself when nothing lies below).  All NaN/False when flag is never True.
    """
    x = np.asarray(x, dtype=float)
    f = np.asarray(flag, dtype=bool)
    if not f.any():
        return math.nan, math.nan, False, math.nan
    x_yes = x[f].min()
    below = x[~f & (x < x_yes)]
    x_no = below.max() if below.size else math.nan
    clean = bool(not np.any(~f & (x > x_yes)))
    mid = 0.5 * (x_yes + x_no) if np.isfinite(x_no) else x_yes
    return float(x_yes), float(x_no), clean, float(mid)
