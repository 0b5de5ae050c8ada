r"""The second dispersion study's pattern detector (issue 24), fixed before any of its cells ran.

Pure numpy/scipy; it works on plain arrays (synthetic surfaces in the tests, the stored
stroboscopes of the cells) and never runs anything.  Units: d (lengths), periods T (time).

**Surface** (:func:`half_density_surface`).  Per slice j and frame k, the height where the
coarse-grained number density of bead centres, scanned upward from inside the bed, first falls
below half the bed's bulk density.  The density is the bead centres smoothed by a Gaussian of
``SIGMA_X`` = 1.5 d across slices (periodic) and ``SIGMA_Z`` = 0.5 d in height; the bulk density
of a frame is the median over slices of the bead count between the 3rd-highest and the deepest
stored bead of the slice divided by the height they span and the slice width.  *Why*: the
topmost bead of a slice (the first study's surface) is a saltating bead whenever one is in flight
above it, 10-30 d up, and such outliers decorrelate the relief (the first study's rule 1 called
every cell disordered).  One isolated bead adds at most 1/(2 pi SIGMA_X SIGMA_Z) = 0.21 d^-2 to
the density, under half the bulk density of a packed bed (about 1.15 d^-2, half = 0.58), so a
bead in flight, or two, never moves this surface; a bead touching the bed raises it by a
fraction of a diameter, as it should.  The k-th highest bead (``rank_surface``; the first study's
"robust" surface, k = 3) is also insensitive to one or two saltating beads but follows the bed's
own grain-scale roughness one bead at a time and is 2 layers deep; the mean height of a "top
layer" needs a layer definition that the density gives anyway.  All three are kept for the
comparison (:func:`surface_candidates`).

**Fields** over windows of ``window`` periods (a multiple of 4, default 8: short against the
drift of a pattern, the windows' A2 are compared, not averaged in phase), from the relief
g_k(x) = h(x, t_k) - <h>_x of one-phase-per-period frames k = 0..K-1:

* A1(x) = <g_k> (the part that repeats every period: heaps, harmonic undulations);
* A2(x) = <(-1)^k g_k> (the f/2 subharmonic; a standing f/2 wave A cos(qx) (-1)^k gives A2 = A
  cos(qx) exactly);
* A4 = the f/4 component from the 2T stroboscope: its two quadratures A4c = <(-1)^m g_{2m}>
  (even frames) and A4s = <(-1)^m g_{2m+1}> (odd frames), each over the window's frames of that
  parity; an f/4 wave A cos(qx) cos(pi k/2 + phi) gives A4c^2 + A4s^2 = A^2 cos^2(qx) whatever
  phi.  Over a window of a multiple of 4 periods A1, A2 and A4 are exactly orthogonal: an f/2
  wave gives no A4, an f/4 wave no A2, a static relief neither.

**Spectra** P_c(n) = mean over windows of |rfft(A_c)/n_slices|^2 (summed over the quadratures
for A4), modes n >= 1, normalised like :func:`analysis.surface.structure_factor` (a sinusoid of
amplitude A gives A^2/4); S(n) of the frames themselves is analysed the same way (each frame a
window).  Under the null (relief without this component), each window's mode is a Gaussian pair
per quadrature, so P_c(n)/C(n) ~ Gamma(nu, 1/nu) with nu = windows x quadratures (K frames for S).

**Continuum** (:func:`continuum`): ln C(n) = a + b ln n + c (ln n)^2, fitted by the Gamma
likelihood (minimising sum ln C + P/C, unbiased for the mean of P) over the modes from
``FIT_MODE_MIN`` = 2 to n_hi = min(W / lambda_min, Nyquist); modes found significant are left
out and the fit redone (3 rounds).  A smooth continuum, not the band median: a peak standing on
a continuum that rises toward the cell scale is measured against the continuum under it.

**Significance**: R(n) = P(n)/C(n); nu_eff = min(nu, nu_IQR), nu_IQR the nu whose Gamma law
gives ln R the interquartile range of ln R over the fitted modes that are not peaks (windows
correlated in time make fewer independent windows: the scatter of R says so; quartiles, not the
variance, so that a strong peak does not inflate it);
p(n) = Q(nu_eff, nu_eff R(n)) (regularised upper incomplete gamma); a mode is a **significant
peak** when it is a local maximum of R, n >= ``MODE_MIN`` = 3 (three wavelengths or more in the
cell) and p(n) < alpha / (number of searched modes x phases) with family-wise ``ALPHA`` = 0.01:
pure noise shows a peak in about 1 % of cells (tests/test_quasi2d_detector.py measures it).

**Verdict** (:func:`detect`): ``f/2`` (``f/4``) when A2 (A4) has a significant peak (both: the
larger excess power P - C at its peak).  An A4 peak counts only if it stands: a wave travelling
at about f/4 also has A4 power, but its two quadratures are in quadrature in x, a standing one's
in phase (:func:`standing_ratio` >= ``STANDING_MIN`` = 0.5).  (A wave travelling by exactly
half a wavelength per period is, once per period, the same frames as a standing f/2 wave: one
phase per period cannot tell them apart.)  And a subharmonic peak counts only if it is
coherent: its excess P - C holds at least ``COHERENT_MIN`` = 1/2 of the excess of S(q) at the
same mode (for A4, of twice it: an f/4 wave of amplitude A has S = A^2/8 and P4 = A^2/4),
``coherent_fraction``.  A standing f/2 wave has 1; a wave travelling at 0.31 wavelengths per
period leaks 5 % of its power into A2, enough for a significant A2 peak in a long run but not
for a ripple.  Else ``f`` when A1 has one (a relief that repeats every
period: not one of the paper's ripples, named); else ``incoherent`` when only S(q) has one (a
travelling or drifting pattern, or one that changes within a window); else ``none``.  **A
ripple** is f/2 or f/4.  **Broadband** power is reported beside it, never counted as a ripple:
the cell-scale fraction (the share of the relief variance, and of the A2 variance, in modes 1 and
2, lambda >= W/2: undulations of the whole cell), the floor (median S over the top quarter of the
band, d^2: saltation and grain noise) and the outlier fraction (relief values more than 5 robust
sigma from the median: saltating beads on the chosen surface).

**lambda and its error** (:func:`peak_estimate`): the mean spectrum over the modes n* - 3 ..
n* + 3 is fitted by the same Gamma likelihood with mu(n) = C(n) + A exp(-(n - n0)^2 / (2 s^2))
(C the continuum, |n0 - n*| <= 1, 0.2 <= s <= 4 modes; started from the vertex of the log-parabola
through the excess P - C at n* - 1, n*, n* + 1), n^ = n0.  Its error: from the expected (Fisher)
information of that likelihood, nu_eff sum (d mu / d theta)^2 / mu^2 (the peak's curvature in
the likelihood), plus, in quadrature, the bin of the periodic cell, 1/sqrt(12) modes, when the
peak is narrower than half a mode (s < 1/2): a periodic cell holds whole wavelengths, so a sharp
peak at n* says only that the preferred wavelength lies in n*'s bin.  lambda = W/n^,
sigma_lambda = W sigma_n / n^2; ``resolution`` = sigma_lambda/lambda (the issue's target: 5 %).
On a seeded ensemble of broad synthetic peaks at non-integer modes the error covers the truth in
68 % of cells at 1 sigma (tests/test_quasi2d_detector.py); the 3-point vertex alone, with a
jackknife over windows, covered it in 47 % (its error was 0.34 modes, not the 0.25 it claimed):
the fit was chosen for that reason, before any cell of the second study ran.

**Bad input** is refused before any work, naming the parameter (:class:`DetectorError`): a
window that is not a multiple of 4 or leaves fewer than 2 windows in the run, alpha outside
(0, 1), a band (lambda_min, mode_min) outside the spectrum.  A stored cell whose stroboscope is
missing or damaged is ``not analysable`` with its reason (:func:`analyse_point`); the others go on.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from . import spectra

#: the rules fixed before the runs (see the module docstring)
WINDOW = 8
LAMBDA_MIN = 3.0
MODE_MIN = 3
FIT_MODE_MIN = 2
CELL_SCALE_MODES = 2
ALPHA = 0.01
CONTINUUM_DEGREE = 2
FIT_ROUNDS = 3
SIGMA_X = 1.5
SIGMA_Z = 0.5
BULK_RANK = 3
OUTLIER_SIGMAS = 5.0
QUANT_ERR = 1.0 / math.sqrt(12.0)
NARROW_S = 0.5
S_MIN, S_MAX = 0.2, 4.0
PEAK_HALF = 3
STANDING_MIN = 0.5
COHERENT_MIN = 0.5
COMPONENTS = ("f2", "f4", "f1", "S")
VERDICTS = ("f/2", "f/4", "f", "incoherent", "none")


class DetectorError(ValueError):
    """A detector parameter out of range; the message names it."""

    def __init__(self, name: str, value, allowed: str):
        self.name = name
        super().__init__(f"detector: {name} = {value!r} is out of range: {allowed}")


@dataclass(frozen=True)
class Params:
    window: int = WINDOW
    lambda_min: float = LAMBDA_MIN
    mode_min: int = MODE_MIN
    fit_mode_min: int = FIT_MODE_MIN
    alpha: float = ALPHA
    degree: int = CONTINUUM_DEGREE

    def as_dict(self) -> dict:
        return asdict(self)


def n_hi(width: float, n_slices: int, lambda_min: float) -> int:
    """The highest searched mode: lambda >= lambda_min and below the Nyquist mode."""
    return min(int(math.floor(width / lambda_min + 1e-9)), n_slices // 2 - 1)


def check_params(p: Params, n_frames: int, n_slices: int, width: float) -> int:
    """Refuse out-of-range parameters (naming them); return n_hi."""
    if not (isinstance(p.window, (int, np.integer)) and p.window >= 4 and p.window % 4 == 0):
        raise DetectorError("window", p.window, "a multiple of 4 periods (A1, A2, A4 orthogonal)")
    if p.window * 2 > n_frames:
        raise DetectorError("window", p.window, f"at most half the run ({n_frames} frames): "
                            "two windows at least")
    if not 0.0 < p.alpha < 1.0:
        raise DetectorError("alpha", p.alpha, "0 < alpha < 1")
    if not (isinstance(p.degree, (int, np.integer)) and 0 <= p.degree <= 3):
        raise DetectorError("degree", p.degree, "0..3")
    if not (width > 0 and math.isfinite(width)):
        raise DetectorError("width", width, "> 0")
    if not (p.lambda_min > 0 and math.isfinite(p.lambda_min)):
        raise DetectorError("lambda_min", p.lambda_min, "> 0")
    hi = n_hi(width, n_slices, p.lambda_min)
    if not 1 <= p.fit_mode_min < p.mode_min:
        raise DetectorError("fit_mode_min", p.fit_mode_min, f"1 <= fit_mode_min < mode_min = "
                            f"{p.mode_min}")
    if p.mode_min + 2 > hi:
        raise DetectorError("mode_min", p.mode_min, f"band outside the spectrum: the searched "
                            f"modes end at n_hi = {hi} (W = {width:g}, lambda_min = "
                            f"{p.lambda_min:g}, {n_slices} slices)")
    if hi - p.fit_mode_min + 1 < p.degree + 4:
        raise DetectorError("lambda_min", p.lambda_min, "too few modes to fit the continuum")
    return hi


# --------------------------------------------------------------------------- surfaces


def rank_surface(zs: np.ndarray, rank: int = 1) -> np.ndarray:
    """h[k, j] = the rank-th highest bead of slice j (zs[k, j, r] sorted descending, NaN-padded)."""
    zs = np.asarray(zs, dtype=float)
    if not 1 <= rank <= zs.shape[-1]:
        raise DetectorError("rank", rank, f"1..{zs.shape[-1]} (stored beads per slice)")
    return zs[..., rank - 1]


def bulk_density(zs: np.ndarray, dx: float) -> np.ndarray:
    """Per frame: median over slices of (beads between rank BULK_RANK and the deepest stored) /
    (their height span x slice width)."""
    K, n, R = zs.shape
    cnt = np.sum(np.isfinite(zs), axis=2)
    deep = np.take_along_axis(zs, np.clip(cnt - 1, 0, R - 1)[..., None], axis=2)[..., 0]
    top = zs[..., BULK_RANK - 1]
    span = top - deep
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = (cnt - BULK_RANK) / (span * dx)
    rho[(cnt - BULK_RANK < 2) | ~(span > 0)] = np.nan
    return np.nanmedian(rho, axis=1)


def half_density_surface(zs: np.ndarray, width: float, sigma_x: float = SIGMA_X,
                         sigma_z: float = SIGMA_Z, dz: float = 0.05) -> np.ndarray:
    """h[k, j]: where the coarse-grained density falls below half the bulk (module docstring).

    zs[k, j, r]: the heights of the highest beads of slice j in frame k, descending, NaN where
    the slice holds fewer (at least BULK_RANK + 2 stored per slice are needed)."""
    zs = np.asarray(zs, dtype=float)
    if zs.ndim != 3 or zs.shape[2] < BULK_RANK + 2:
        raise DetectorError("zs", zs.shape, f"(frames, slices, >= {BULK_RANK + 2} beads)")
    K, n, R = zs.shape
    dx = width / n
    rho_b = bulk_density(zs, dx)
    kx = np.arange(n)
    kx = np.minimum(kx, n - kx) * dx
    wx = np.exp(-0.5 * (kx / sigma_x) ** 2)
    wx_hat = np.fft.rfft(wx / wx.sum())
    gz = 1.0 / (math.sqrt(2 * math.pi) * sigma_z)
    h = np.full((K, n), np.nan)
    for k in range(K):
        z = zs[k]
        ok = np.isfinite(z)
        if not ok.any() or not math.isfinite(rho_b[k]):
            continue
        start = np.nanmedian(z[:, 1:], axis=1)  # inside the bed (2nd stored bead or deeper)
        lo, hi = np.nanmin(z) , np.nanmax(z) + 3 * sigma_z
        grid = np.arange(lo, hi + dz, dz)
        col = np.zeros((n, grid.size))
        for r in range(R):
            zr = z[:, r]
            m = np.isfinite(zr)
            col[m] += gz * np.exp(-0.5 * ((grid[None, :] - zr[m, None]) / sigma_z) ** 2)
        rho = np.fft.irfft(np.fft.rfft(col, axis=0) * wx_hat[:, None], n=n, axis=0) / dx
        below = (rho < 0.5 * rho_b[k]) & (grid[None, :] > np.nan_to_num(start, nan=lo)[:, None])
        idx = np.argmax(below, axis=1)
        found = below[np.arange(n), idx]
        i1 = np.clip(idx, 1, grid.size - 1)
        r0, r1 = rho[np.arange(n), i1 - 1], rho[np.arange(n), i1]
        frac = np.clip((r0 - 0.5 * rho_b[k]) / np.where(r0 - r1 > 0, r0 - r1, 1.0), 0.0, 1.0)
        h[k] = np.where(found, grid[i1 - 1] + frac * dz, np.nan)
    return h


def surface_candidates(zs: np.ndarray, width: float) -> dict[str, np.ndarray]:
    """The surface definitions compared in the docs: top bead, 3rd-highest bead, half density."""
    return {"top": rank_surface(zs, 1), "rank3": rank_surface(zs, 3),
            "half_density": half_density_surface(zs, width)}


# --------------------------------------------------------------------------- fields, spectra


def relief(h: np.ndarray) -> np.ndarray:
    h = np.asarray(h, dtype=float)
    return h - h.mean(axis=-1, keepdims=True)


def fields(g: np.ndarray, window: int) -> dict[str, np.ndarray]:
    """Per window w: A1, A2 (n_windows, n) and A4 (n_windows, 2, n): the module docstring.

    g may be (K, ...) (fields of any shape per frame: the 3D detector's); the results then
    have that shape after (n_windows,) and (n_windows, 2)."""
    if g.ndim > 2:
        rest = g.shape[1:]
        flat = fields(g.reshape(g.shape[0], -1), window)
        return {c: a.reshape(a.shape[:-1] + rest) for c, a in flat.items()}
    K, n = g.shape
    M = K // window
    gw = g[:M * window].reshape(M, window, n)
    k = np.arange(window)
    alt = (-1.0) ** k
    a1 = gw.mean(axis=1)
    a2 = np.einsum("k,wkn->wn", alt, gw) / window
    half = window // 2
    alt2 = (-1.0) ** np.arange(half)
    a4c = np.einsum("m,wmn->wn", alt2, gw[:, 0::2]) / half
    a4s = np.einsum("m,wmn->wn", alt2, gw[:, 1::2]) / half
    return {"f1": a1, "f2": a2, "f4": np.stack([a4c, a4s], axis=1)}


def window_power(a: np.ndarray) -> np.ndarray:
    """|rfft(a)/n|^2 per window (summed over a quadrature axis when a is (W, q, n))."""
    F = np.fft.rfft(a, axis=-1) / a.shape[-1]
    p = np.abs(F) ** 2
    return p.sum(axis=1) if p.ndim == 3 else p


# --------------------------------------------------------------------------- continuum, peaks


def continuum(P: np.ndarray, modes: np.ndarray, keep: np.ndarray, degree: int = CONTINUUM_DEGREE,
              robust: bool = False) -> np.ndarray:
    """C(n) fitted to P over the ``keep`` modes (:func:`analysis.patterns.spectra.continuum`)."""
    return spectra.continuum(P, modes, keep, degree, robust)


nu_from_iqr = spectra.nu_from_iqr


@dataclass(frozen=True)
class Spectrum:
    """One component's spectrum over the searched modes, its continuum and its peaks."""

    component: str
    modes: np.ndarray
    P: np.ndarray
    C: np.ndarray
    nu: float
    nu_eff: float
    p: np.ndarray
    threshold_p: float
    peaks: tuple  # significant peak modes, by excess power, largest first


def analyse_spectrum(component: str, Pw: np.ndarray, nu_per_window: int, hi: int, params: Params,
                     n_tests: int = 1) -> Spectrum:
    """Continuum, nu_eff, p-values and significant peaks of the windows' powers Pw (M, n_modes)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return _analyse_spectrum(component, Pw, nu_per_window, hi, params, n_tests)


def _analyse_spectrum(component, Pw, nu_per_window, hi, params, n_tests) -> Spectrum:
    M = Pw.shape[0]
    modes = np.arange(1, hi + 1)
    P = Pw[:, 1:hi + 1].mean(axis=0)
    nu = float(M * nu_per_window)
    fit = modes >= params.fit_mode_min
    search = modes >= params.mode_min
    thr = spectra.family_threshold(params.alpha, int(search.sum()) * max(1, n_tests))
    C, nu_eff, p, peaks = spectra.search_peaks(P, modes, fit, search, nu, thr, params.degree,
                                               FIT_ROUNDS, iqr=True)
    return Spectrum(component, modes, P, C, nu, float(nu_eff), p, float(thr), peaks)


def peak_estimate(P: np.ndarray, C: np.ndarray, mode: int, nu: float, hi: int) -> dict:
    """n^ and its error for the peak at ``mode`` (P[i], C[i]: mode i + 1; nu: the Gamma shape).

    The mean spectrum over the modes mode-PEAK_HALF..mode+PEAK_HALF is fitted by the Gamma
    likelihood with mu(n) = C(n) + A exp(-(n - n0)^2 / (2 s^2)) (s >= S_MIN, |n0 - mode| <= 1);
    sigma_n0 from the expected (Fisher) information nu sum (d mu/d theta)^2 / mu^2, plus the
    bin of the cell, 1/sqrt(12), in quadrature when the peak is narrower than NARROW_S."""
    lo, top = max(1, mode - PEAK_HALF), min(hi, mode + PEAK_HALF)
    n = np.arange(lo, top + 1, dtype=float)
    y, c = P[lo - 1:top], C[lo - 1:top]
    E = np.array([P[i - 1] - C[i - 1] if 1 <= i <= hi else 0.0 for i in (mode - 1, mode, mode + 1)])
    fit = spectra.gaussian_peak(n, y, c, mode, E, nu, S_MIN, S_MAX)
    n0, sw, A, fisher = fit["n0"], fit["s"], fit["A"], fit["fisher"]
    narrow = sw < NARROW_S
    err = math.hypot(fisher, QUANT_ERR) if narrow else fisher
    if not math.isfinite(err):
        err = QUANT_ERR if narrow else 1.0
    return {"n_hat": n0, "n_err": err, "fisher_err": fisher, "peak_width": sw,
            "peak_amplitude": A, "narrow": bool(narrow)}


# --------------------------------------------------------------------------- one stroboscope


def _broadband(g: np.ndarray, S: np.ndarray, P2: np.ndarray, hi: int) -> dict:
    tot = float(S[1:].sum())
    tot2 = float(P2[1:].sum())
    q = max(1, hi // 4)
    v = g.ravel()
    med = float(np.median(v))
    rs = 1.482602218505602 * float(np.median(np.abs(v - med)))
    out = float(np.mean(np.abs(v - med) > OUTLIER_SIGMAS * rs)) if rs > 0 else 0.0
    return {"cell_scale_fraction": float(S[1:CELL_SCALE_MODES + 1].sum() / tot) if tot > 0 else 0.0,
            "cell_scale_fraction_f2": float(P2[1:CELL_SCALE_MODES + 1].sum() / tot2)
            if tot2 > 0 else 0.0,
            "floor": float(np.median(S[hi - q + 1:hi + 1])), "outlier_fraction": out,
            "relief_rms": float(np.sqrt(np.mean(g * g)))}


def _component_record(sp: Spectrum, width: float, hi: int) -> dict:
    rec = {"nu": sp.nu, "nu_eff": sp.nu_eff, "threshold_p": sp.threshold_p,
           "peaks": list(sp.peaks), "significant": bool(sp.peaks)}
    if sp.peaks:
        m = sp.peaks[0]
        est = peak_estimate(sp.P, sp.C, m, sp.nu_eff, hi)
        n_hat, n_err = est["n_hat"], est["n_err"]
        lam = width / n_hat
        lam_err = width * n_err / n_hat ** 2
        rec.update(mode=m, p=float(sp.p[m - 1]), ratio=float(sp.P[m - 1] / sp.C[m - 1]),
                   excess=float(sp.P[m - 1] - sp.C[m - 1]), n_hat=n_hat, n_err=n_err,
                   fisher_err=est["fisher_err"], peak_width=est["peak_width"],
                   narrow=est["narrow"], **{"lambda": lam}, lambda_err=lam_err,
                   resolution=lam_err / lam)
    return rec


def detect(strobe: np.ndarray, width: float, params: Params | None = None, n_tests: int = 1
           ) -> dict:
    """The detector on one once-per-period stroboscope strobe[k, j] (module docstring).

    ``n_tests``: how many stroboscopes (phases) of one cell are searched (alpha is divided)."""
    params = params or Params()
    h = np.atleast_2d(np.asarray(strobe, dtype=float))
    if h.ndim != 2:
        raise DetectorError("strobe", h.shape, "(frames, slices)")
    if not np.all(np.isfinite(h)):
        raise DetectorError("strobe", "non-finite values", "finite heights (fill empty slices)")
    K, n = h.shape
    hi = check_params(params, K, n, width)
    g = relief(h)
    F = fields(g, params.window)
    Pw = {"f1": window_power(F["f1"]), "f2": window_power(F["f2"]),
          "f4": window_power(F["f4"]), "S": window_power(g)}
    nu_w = {"f1": 1, "f2": 1, "f4": 2, "S": 1}
    spectra = {c: analyse_spectrum(c, Pw[c], nu_w[c], hi, params, n_tests) for c in COMPONENTS}
    comps = {c: _component_record(spectra[c], width, hi) for c in COMPONENTS}
    if comps["f4"]["significant"]:
        comps["f4"]["standing"] = standing_ratio(F["f4"], comps["f4"]["mode"])
    for c, norm in (("f2", 1.0), ("f4", 2.0), ("f1", 1.0)):
        if comps[c]["significant"]:
            m = comps[c]["mode"]
            es = spectra["S"].P[m - 1] - spectra["S"].C[m - 1]
            comps[c]["coherent_fraction"] = (float(comps[c]["excess"] / (norm * es))
                                             if es > 0 else math.inf)
    S = Pw["S"].mean(axis=0)
    P2 = Pw["f2"].mean(axis=0)
    out = {"params": params.as_dict(), "width": float(width), "n_frames": K, "n_slices": n,
           "n_windows": K // params.window, "n_hi": hi, "n_tests": n_tests,
           "components": comps, "broadband": _broadband(g, S, P2, hi),
           "spectra": {c: {"P": spectra[c].P.tolist(), "C": spectra[c].C.tolist()}
                       for c in COMPONENTS}}
    out.update(_verdict(comps))
    return out


def standing_ratio(a4: np.ndarray, mode: int) -> float:
    """1 for a standing f/4 wave (its two quadratures A4c, A4s in phase in x), 0 for a
    travelling one (in quadrature), over the modes mode-1..mode+1 of all windows."""
    F = np.fft.rfft(a4, axis=-1)[..., max(1, mode - 1):mode + 2]
    fc, fs = F[:, 0], F[:, 1]
    den = float(np.sum(np.abs(fc) ** 2 + np.abs(fs) ** 2))
    return 1.0 - 2.0 * abs(float(np.sum(np.imag(fc * np.conj(fs))))) / den if den > 0 else 0.0


def _verdict(comps: dict) -> dict:
    sub = [c for c in ("f2", "f4") if comps[c]["significant"]
           and comps[c].get("standing", 1.0) >= STANDING_MIN
           and comps[c]["coherent_fraction"] >= COHERENT_MIN]
    if sub:
        best = max(sub, key=lambda c: comps[c]["excess"])
        v = {"f2": "f/2", "f4": "f/4"}[best]
    elif comps["f1"]["significant"] and comps["f1"]["coherent_fraction"] >= COHERENT_MIN:
        best, v = "f1", "f"
    elif comps["S"]["significant"]:
        best, v = "S", "incoherent"
    else:
        return {"verdict": "none", "ripple": False, "component": None, "lambda": None,
                "lambda_err": None, "mode": None, "resolution": None}
    c = comps[best]
    ripple = v in ("f/2", "f/4")
    return {"verdict": v, "ripple": ripple, "component": best,
            "lambda": c["lambda"] if ripple else None,
            "lambda_err": c["lambda_err"] if ripple else None, "mode": c["mode"],
            "resolution": c["resolution"] if ripple else None}


#: public names of the record and verdict steps (reused by analysis.patterns.modes1d_v2)
component_record = _component_record
verdict_of = _verdict


def detect_phases(strobes: dict, width: float, params: Params | None = None, detector=None
                  ) -> dict:
    """The detector over several stroboscopes of one cell (phase -> strobe[k, j]): each is
    searched at alpha / (number of phases); the cell's verdict is that of the phase whose ripple
    (else any peak) has the largest excess power.  ``detector``: the function called per phase
    (:func:`detect` when None; :mod:`analysis.patterns.modes1d_v2` passes its own)."""
    params = params or Params()
    run = detector or detect
    res = {ph: run(s, width, params, n_tests=len(strobes)) for ph, s in strobes.items()}
    rank = {"f/2": 3, "f/4": 3, "f": 2, "incoherent": 1, "none": 0}

    def key(ph):
        r = res[ph]
        exc = r["components"][r["component"]]["excess"] if r["component"] else 0.0
        return (rank[r["verdict"]], exc)

    best = max(res, key=key)
    out = {k: v for k, v in res[best].items()}
    out["phase"] = best
    out["phases"] = {str(ph): {"verdict": r["verdict"], "lambda": r["lambda"],
                               "lambda_err": r["lambda_err"], "mode": r["mode"]}
                     for ph, r in res.items()}
    return out


# --------------------------------------------------------------------------- stored cells


def load_strobes(point_dir: str | Path) -> dict:
    """The stroboscopes of a stored cell: {surface name: (phase, strobe[k, j] in d)}.

    First-study cells (strobe.npz): ``top`` (topmost bead) and ``rank3`` (3rd-highest bead),
    each at its own stored phase.  Raises FileNotFoundError or ValueError for a missing or
    damaged file."""
    from analysis.studyfiles import StudyFileError, read_strobe

    path = Path(point_dir) / "strobe.npz"
    if not path.exists():
        raise FileNotFoundError(f"no strobe.npz in {point_dir}")
    try:  # bounded and checked (analysis.studyfiles)
        f = read_strobe(path)
        scale = float(f["scale"])
        out = {"top": (int(f["phase"]), f["h_centi_d"].astype(float) / scale)}
        if "h_robust_centi_d" in f:
            out["rank3"] = (int(f["phase_robust"]), f["h_robust_centi_d"].astype(float) / scale)
    except StudyFileError as exc:
        raise ValueError(f"damaged strobe.npz in {point_dir}: {exc.reason}") from exc
    for name, (_, h) in out.items():
        if h.ndim != 2 or h.shape[0] < 1:
            raise ValueError(f"damaged strobe.npz in {point_dir}: {name} has shape {h.shape}")
    return out


def analyse_point(point_dir: str | Path, width: float, surface: str = "top",
                  params: Params | None = None) -> dict:
    """The detector on one stored cell's stroboscope; never raises for a bad file: the result
    is then ``{"status": "not analysable", "reason": ...}``.  Bad parameters still raise."""
    try:
        strobes = load_strobes(point_dir)
    except (OSError, ValueError) as exc:
        return {"status": "not analysable", "reason": str(exc)}
    if surface not in strobes:
        return {"status": "not analysable", "reason": f"no {surface} surface stored in {point_dir}"}
    phase, h = strobes[surface]
    if not np.all(np.isfinite(h)):
        return {"status": "not analysable", "reason": f"non-finite heights in {point_dir}"}
    res = detect(h, width, params)
    res.update(status="ok", reason=None, surface=surface, phase=phase)
    return res


def with_params(**changes) -> Params:
    """Params with some fields changed (validated when used)."""
    return replace(Params(), **changes)
