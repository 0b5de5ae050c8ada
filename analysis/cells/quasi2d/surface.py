r"""The free surface of a quasi-2D layer: h(x, t), its wavelength and its pattern.

Pure numpy; no LAMMPS, no MDAnalysis.  Everything here works on plain arrays so
that it can be tested on synthetic surfaces with known answers.

Definitions
-----------
**Slices.**  The periodic cell ``0 <= x < W`` is cut into ``n = round(W / s)``
equal vertical slices of width ``W/n`` (``s`` ~ 1 d by default); slice ``j``
covers ``[j W/n, (j+1) W/n)`` and its centre is ``x_j = (j + 1/2) W/n``.

**Surface.**  ``h(x_j, t)`` is the height of the centre of the topmost bead
whose centre lies in slice ``j`` at time ``t`` (:func:`surface_heights`).  A
slice that holds no bead at that instant (a hole, or a bead exactly in flight
elsewhere) is filled by periodic linear interpolation between its nearest
occupied neighbours (:func:`fill_empty`); the number of filled slices is
reported, never hidden.  A saltating bead above the layer *is* the topmost
bead of its slice: ``h`` is the raw definition of the issue, no smoothing.

**Stroboscope.**  The solvers sample ``spp`` times per plate period
(``analysis.run`` sampling contract), so ``h[phase::spp]`` is the surface once
per period at one fixed plate phase and ``h[phase::2*spp]`` once per two
periods.  A standing wave at f/2 is ``A(x) cos(pi t/T + phi)``; a stroboscope
that happens to sit at a temporal node of that wave sees a flat surface.  The
pattern is therefore analysed at the phase of strongest relief
(:func:`best_phase`, the phase index maximising the rms relief over all
``spp`` phases); the plate phase 0 (the paper's stroboscope) is reported too.

**Structure factor.**  ``S(q_n) = < |FFT_x(h - <h>_x)|^2 >_t`` averaged over the
stroboscopic frames, at ``q_n = 2 pi n / W`` (``numpy.fft.rfft``), n >= 1.
The ripple wavelength is ``lambda = W / n_c`` where ``n_c`` is the power-
weighted centroid of the modes ``n*-1, n*, n*+1`` around the peak mode ``n*``
of S (searched over ``lambda >= lambda_min``, default 3 d, which keeps the
grain-scale packing out).  A pure sinusoid of ``m`` whole wavelengths in the
cell puts all its power in mode ``m`` and gives ``lambda = W/m`` exactly.

**Uncertainty of lambda.**  ``lambda_stat_err``: the frames are cut into
``n_blocks`` consecutive blocks, lambda is measured in each, and the standard
error of the block values is taken (batch means, as in :mod:`analysis.stats`).
``lambda_res_err``: the spectral resolution, the width of the mode bin around
``n*`` in wavelength, ``W/(n*-1/2) - W/(n*+1/2)``, divided by sqrt(12) (a
uniform distribution over the bin).  ``lambda_err`` is their quadrature sum.
``mode = n*`` says how many wavelengths fit in the cell; fewer than 5
(``resolved = False``) means the cell is too narrow to trust lambda.

**Significance.**  The maximum of S exists for any surface, noise included: for
white noise averaged over K frames the largest of the searched modes exceeds
their median by about ``1 + sqrt(2 ln n / K)``.  ``prominence`` = S(n*) / median
S over the searched band; the peak is ``significant`` when the prominence is at
least ``PROMINENCE_MIN`` (default 3).  The peak wavelength is always reported
(``lambda``); callers that need a measured ripple wavelength use it only when
``significant`` and the pattern is not ``flat``.

**Pattern classes** (:func:`classify_pattern`) from the stroboscopic relief
``g = h - <h>_x`` at the analysis phase:

* ``A`` = the robust rms of g over x and t (units d): 1.4826 x the median
  absolute deviation (:func:`robust_amplitude`), which equals the rms for
  Gaussian relief but is not pulled up by a few saltating beads far above the
  layer (they are the topmost bead of their slice, and a single one 15 d up
  outweighs a whole ripple in a plain rms).  ``amplitude_rms`` is reported too.
  ``C(p)`` = the mean normalised correlation ``<g(t+pT) . g(t)> / (|g(t+pT)|
  |g(t)|)`` of the relief p periods apart (+1: same relief, -1: inverted).
* ``flat``       A < ``flat_amplitude``: no relief beyond grain-scale roughness.
  The grain-scale roughness is measured, not assumed: a settled packing at
  rest already has A_rest ~ 0.6 d with 1-d slices (slices hold N +- 1 beads),
  so :func:`analyse_surface` takes ``rest_amplitude`` (A of the same surface
  definition on the packing at rest) and then uses ``flat_amplitude =
  FLAT_FACTOR * A_rest`` with FLAT_FACTOR = 2 ("at most twice as rough as at
  rest").  Without a rest amplitude the absolute default 0.5 d applies.
* ``f/2``        C(1) <= -c, C(2) >= c and C(4) >= c: the relief is inverted
  every T and repeats every 2T -- standing waves at half the drive frequency.
* ``f/4``        C(2) <= -c and C(4) >= c: inverted every 2T, repeats every 4T.
* ``f``          C(1), C(2), C(4) >= c: a relief that repeats every period (a
  heap, or a harmonic undulation); not one of the paper's ripples, but named,
  not hidden.
* ``disordered`` anything else: relief without temporal order, including a
  pattern that drifts sideways (a travelling wave fails the C(2), C(4) tests).

with ``c = corr_min`` (default 0.5).  The rules are tried in that order.

**Second pattern rule: the band-passed relief** (:func:`classify_pattern_band`; added *after*
seeing the study's first cells, where the rule above called every cell ``disordered`` although
S(q) had a sharp peak 10-50x its median: saltating beads up to +-30 d above the layer are the
topmost bead of their slice and decorrelate the whole relief).  The relief g of each stroboscopic
frame is band-passed to the modes ``n* - 1 .. n* + 1`` of its rfft (:func:`band_pass`), n* the
peak mode of S over lambda >= lambda_min (the mode of :func:`wavelength`, the same modes whose
centroid gives lambda), and the same C(1), C(2), C(4) with the same threshold c and the same
order of tests are taken on the band-passed relief.  ``flat`` is decided exactly as above, on the
unfiltered relief.  A sparse outlier spreads its power over all modes, so the three modes of the
band keep only a few per cent of it, while a standing wave of mode n* keeps all of its own.
Nothing else changes: pure noise stays ``disordered`` (band-passed noise of independent frames
does not correlate), a travelling wave still fails C(2), C(4).

**Saturation** (:func:`saturation`): the measuring window is cut into its first and second half.
Per half, the relief A (robust rms of each frame) and the height of the S(q) peak (S at the
window's peak mode n*, in blocks of ``block`` frames) are averaged over blocks, with the standard
error of the block means (from the variance of the block means pooled over both halves, a
two-sample test).  A quantity is ``saturated`` when its second-half mean lies within 2 sigma
(sigma: the two standard errors in quadrature) of its first-half mean, or differs from it by at
most 20 % (``SATURATION_TOLERANCE``: with 5 blocks per half a 2-sigma test alone flagged 34 of
200 synthetic stationary cells, with the tolerance none; tests/test_surface.py); otherwise it
``grows`` or ``decays`` by the ratio second/first.  The window is ``saturated`` when both are.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from analysis.inference import t_factor

PATTERNS = ("flat", "f/2", "f/4", "f", "disordered")

#: defaults of the definitions above (units d)
SLICE_WIDTH = 1.0
LAMBDA_MIN = 3.0
FLAT_AMPLITUDE = 0.5
CORR_MIN = 0.5
PROMINENCE_MIN = 3.0
FLAT_FACTOR = 2.0


# --------------------------------------------------------------------------- slices


def n_slices(width: float, slice_width: float = SLICE_WIDTH) -> int:
    """Number of equal slices of width ~slice_width in a cell of width W."""
    if width <= 0 or slice_width <= 0:
        raise ValueError(f"width and slice_width must be > 0, got {width}, {slice_width}")
    return max(1, int(round(width / slice_width)))


def slice_index(x, width: float, n: int) -> np.ndarray:
    """Slice index 0..n-1 of positions x in the periodic cell [0, W)."""
    xw = np.mod(np.asarray(x, dtype=float), width)
    j = np.floor(xw * (n / width)).astype(np.int64)
    return np.clip(j, 0, n - 1)  # x == W after rounding maps to the last slice


def slice_centres(width: float, n: int) -> np.ndarray:
    return (np.arange(n) + 0.5) * (width / n)


def surface_heights(x, z, width: float, n: int) -> np.ndarray:
    """h[j]: the largest z among beads whose x lies in slice j (NaN for an empty slice).

    x and z may be (N,) for one frame or (K, N) for K frames; the result is (n,) or (K, n).
    """
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    if x.shape != z.shape:
        raise ValueError(f"x and z must have one shape, got {x.shape} and {z.shape}")
    single = x.ndim == 1
    if single:
        x, z = x[None], z[None]
    K = x.shape[0]
    j = slice_index(x, width, n) + n * np.arange(K)[:, None]
    h = np.full(K * n, -np.inf)
    np.maximum.at(h, j.ravel(), z.ravel())
    h = h.reshape(K, n)
    h[~np.isfinite(h)] = np.nan
    return h[0] if single else h


def fill_empty(h: np.ndarray) -> tuple[np.ndarray, int]:
    """Fill NaN slices by periodic linear interpolation along x; returns (filled, n_filled).

    A frame with no occupied slice at all stays NaN.
    """
    h = np.array(h, dtype=float, copy=True)
    single = h.ndim == 1
    if single:
        h = h[None]
    n = h.shape[1]
    filled = 0
    xs = np.arange(n)
    for k in range(h.shape[0]):
        bad = np.isnan(h[k])
        nb = int(bad.sum())
        if nb == 0 or nb == n:
            continue
        good = ~bad
        h[k, bad] = np.interp(xs[bad], xs[good], h[k, good], period=n)
        filled += nb
    return (h[0] if single else h), filled


# --------------------------------------------------------------------------- spectra


def relief(h: np.ndarray) -> np.ndarray:
    """g = h - <h>_x per frame."""
    h = np.asarray(h, dtype=float)
    return h - h.mean(axis=-1, keepdims=True)


def structure_factor(h: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, S_n): the time-averaged |rfft(h - <h>_x)|^2 / n_slices^2 of frames h[k, j], modes n >= 0.

    Normalised so that h = A cos(2 pi m x / W) gives S_m = A^2/4.
    """
    g = relief(np.atleast_2d(h))
    n = g.shape[1]
    F = np.fft.rfft(g, axis=1) / n
    S = np.mean(np.abs(F) ** 2, axis=0)
    return np.arange(S.size), S


def _peak(S: np.ndarray, width: float, n_slices_: int, lambda_min: float):
    """Peak mode n* over 1 <= n <= min(W/lambda_min, Nyquist), and the centroid n_c."""
    n_hi = min(int(math.floor(width / lambda_min)), S.size - 1)
    if n_hi < 1:
        raise ValueError(f"no mode with lambda >= {lambda_min} fits in a cell of width {width}")
    band = S[1:n_hi + 1]
    if not np.any(band > 0):
        return None, None
    ns = int(np.argmax(band)) + 1
    lo, hi = max(1, ns - 1), min(n_hi, ns + 1)
    w = S[lo:hi + 1]
    nc = float(np.sum(np.arange(lo, hi + 1) * w) / np.sum(w))
    return ns, nc


@dataclass(frozen=True)
class Wavelength:
    """The ripple wavelength from the structure factor, with its uncertainty (units d)."""

    wavelength: float | None
    wavelength_err: float | None
    stat_err: float | None
    res_err: float | None
    mode: int | None  # n*, the number of wavelengths in the cell
    resolved: bool  # at least 5 wavelengths in the cell
    peak_power: float  # S(n*) (units d^2)
    prominence: float  # S(n*) / median S over the searched band
    significant: bool  # prominence >= PROMINENCE_MIN
    n_frames: int
    n_blocks: int

    def as_dict(self) -> dict:
        return asdict(self)


def wavelength(h: np.ndarray, width: float, lambda_min: float = LAMBDA_MIN,
               n_blocks: int = 10) -> Wavelength:
    """The ripple wavelength of stroboscopic frames h[k, j] (see the module docstring)."""
    h = np.atleast_2d(np.asarray(h, dtype=float))
    h = h[np.all(np.isfinite(h), axis=1)]
    K, n = h.shape
    if K == 0:
        raise ValueError("no finite surface frame to measure a wavelength from")
    _, S = structure_factor(h, width)
    ns, nc = _peak(S, width, n, lambda_min)
    if ns is None:  # perfectly flat: no power at any mode
        return Wavelength(None, None, None, None, None, False, 0.0, 0.0, False, K, 0)
    lam = width / nc
    n_hi = min(int(math.floor(width / lambda_min)), S.size - 1)
    band = S[1:n_hi + 1]
    med = float(np.median(band))
    prom = float(S[ns] / med) if med > 0 else math.inf
    bin_w = width / (ns - 0.5) - width / (ns + 0.5)
    res = bin_w / math.sqrt(12.0)
    nb = min(n_blocks, K // 2)
    stat = None
    if nb >= 2:
        m = K // nb
        vals = []
        for b in range(nb):
            _, Sb = structure_factor(h[b * m:(b + 1) * m], width)
            _, ncb = _peak(Sb, width, n, lambda_min)
            if ncb is not None:
                vals.append(width / ncb)
        if len(vals) >= 2:
            stat = float(np.std(vals, ddof=1) / math.sqrt(len(vals)))
    else:
        nb = 0
    err = math.hypot(res, stat) if stat is not None else res
    return Wavelength(float(lam), float(err), stat, float(res), int(ns), bool(ns >= 5),
                      float(S[ns]), prom, bool(prom >= PROMINENCE_MIN), int(K), int(nb))


# --------------------------------------------------------------------------- pattern


def lag_correlation(g: np.ndarray, lag: int) -> float:
    """Mean normalised correlation of relief frames g[k] and g[k+lag] (NaN if undefined)."""
    g = np.asarray(g, dtype=float)
    if lag < 1 or g.shape[0] <= lag:
        return math.nan
    a, b = g[lag:], g[:-lag]
    na = np.sqrt(np.sum(a * a, axis=1))
    nb = np.sqrt(np.sum(b * b, axis=1))
    ok = (na > 0) & (nb > 0)
    if not np.any(ok):
        return math.nan
    return float(np.mean(np.sum(a * b, axis=1)[ok] / (na[ok] * nb[ok])))


def best_phase(h: np.ndarray, spp: int) -> int:
    """Phase index 0..spp-1 whose once-per-period stroboscope shows the largest rms relief."""
    h = np.asarray(h, dtype=float)
    K = h.shape[0] // spp * spp
    if K == 0:
        return 0
    g = relief(h[:K]).reshape(K // spp, spp, -1)
    amp = np.array([robust_amplitude(g[:, p]) for p in range(spp)])
    return int(np.nanargmax(amp)) if np.any(np.isfinite(amp)) else 0


def robust_amplitude(g) -> float:
    """1.4826 * median |g - median g| over the finite values: the rms of Gaussian relief, robust
    to a few outliers (saltating beads).  NaN for no finite value."""
    v = np.asarray(g, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan
    return float(1.482602218505602 * np.median(np.abs(v - np.median(v))))


def rest_amplitude(h_rest) -> float:
    """A of a surface at rest (e.g. the settled packing): robust_amplitude of its relief."""
    return robust_amplitude(relief(np.atleast_2d(np.asarray(h_rest, dtype=float))))


@dataclass(frozen=True)
class Pattern:
    pattern: str
    amplitude: float  # robust rms relief A (units d)
    amplitude_rms: float  # plain rms relief
    corr1: float  # C(1): correlation one period apart
    corr2: float  # C(2)
    corr4: float  # C(4)
    n_frames: int

    def as_dict(self) -> dict:
        return asdict(self)


def _finite_relief(strobe: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The finite frames of a stroboscope, their relief and its robust amplitude."""
    h = np.atleast_2d(np.asarray(strobe, dtype=float))
    h = h[np.all(np.isfinite(h), axis=1)]
    if h.shape[0] == 0:
        raise ValueError("no finite surface frame to classify")
    g = relief(h)
    return h, g, robust_amplitude(g)


def classify_pattern(strobe: np.ndarray, flat_amplitude: float = FLAT_AMPLITUDE,
                     corr_min: float = CORR_MIN) -> Pattern:
    """Pattern class of a once-per-period stroboscope strobe[k, j] (see the module docstring)."""
    h, g, A = _finite_relief(strobe)
    A_rms = float(np.sqrt(np.mean(g * g)))
    c1, c2, c4 = (lag_correlation(g, p) for p in (1, 2, 4))
    name = classify_correlations(A, c1, c2, c4, flat_amplitude, corr_min)
    return Pattern(name, A, A_rms, c1, c2, c4, int(h.shape[0]))


def band_pass(g: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """Frames g[k, j] keeping only their rfft modes lo..hi along x (periodic, exact)."""
    g = np.atleast_2d(np.asarray(g, dtype=float))
    F = np.fft.rfft(g, axis=1)
    keep = np.zeros(F.shape[1], dtype=bool)
    keep[max(lo, 0):max(hi, -1) + 1] = True
    return np.fft.irfft(F * keep, n=g.shape[1], axis=1)


@dataclass(frozen=True)
class BandPattern:
    """The second pattern rule (band-passed relief; see the module docstring)."""

    pattern: str
    mode: int | None  # n*, the S(q) peak mode the band is centred on
    band_lo: int | None
    band_hi: int | None
    amplitude: float  # robust rms of the unfiltered relief (the flat test)
    amplitude_band: float  # rms of the band-passed relief
    corr1: float
    corr2: float
    corr4: float
    n_frames: int

    def as_dict(self) -> dict:
        return asdict(self)


BAND_HALF_WIDTH = 1


def classify_pattern_band(strobe: np.ndarray, width: float, flat_amplitude: float = FLAT_AMPLITUDE,
                          corr_min: float = CORR_MIN, lambda_min: float = LAMBDA_MIN,
                          half_width: int = BAND_HALF_WIDTH) -> BandPattern:
    """Pattern class of a once-per-period stroboscope by the second rule (band-passed relief)."""
    h, g, A = _finite_relief(strobe)
    _, S = structure_factor(h, width)
    ns, _ = _peak(S, width, h.shape[1], lambda_min)
    if ns is None:  # no power at any mode: nothing to band-pass
        nan = math.nan
        return BandPattern("flat", None, None, None, A, 0.0, nan, nan, nan, int(h.shape[0]))
    lo, hi = max(1, ns - half_width), ns + half_width
    gb = band_pass(g, lo, hi)
    c1, c2, c4 = (lag_correlation(gb, p) for p in (1, 2, 4))
    name = classify_correlations(A, c1, c2, c4, flat_amplitude, corr_min)
    return BandPattern(name, int(ns), int(lo), int(hi), A, float(np.sqrt(np.mean(gb * gb))),
                       c1, c2, c4, int(h.shape[0]))


def classify_correlations(A: float, c1: float, c2: float, c4: float,
                          flat_amplitude: float = FLAT_AMPLITUDE, corr_min: float = CORR_MIN) -> str:
    """The pattern name from the relief A and C(1), C(2), C(4): the tests of the module
    docstring in their order (the same tests as :func:`classify_pattern`)."""

    def ge(c):
        return math.isfinite(c) and c >= corr_min

    def le(c):
        return math.isfinite(c) and c <= -corr_min

    if A < flat_amplitude:
        return "flat"
    if le(c1) and ge(c2) and ge(c4):
        return "f/2"
    if le(c2) and ge(c4):
        return "f/4"
    if ge(c1) and ge(c2) and ge(c4):
        return "f"
    return "disordered"


# --------------------------------------------------------------------------- saturation


SATURATION_SIGMAS = 2.0
SATURATION_TOLERANCE = 0.2  # a change of at most 20 % between the halves counts as saturated


def _trend(first: np.ndarray, second: np.ndarray) -> dict:
    """Means of the block values of the two halves, the standard error of each (from the pooled
    variance of the block means of both halves: a two-sample test with 2 (n_b - 1) dof), ratio
    second/first and the verdict of the module docstring."""
    a, b = (np.asarray(v, dtype=float) for v in (first, second))
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    out = {"first": float(a.mean()) if a.size else math.nan,
           "second": float(b.mean()) if b.size else math.nan, "first_err": None, "second_err": None}
    m1, m2 = out["first"], out["second"]
    out["ratio"] = m2 / m1 if math.isfinite(m1) and m1 != 0 else math.nan
    dof = a.size + b.size - 2
    if not (math.isfinite(m1) and math.isfinite(m2)) or dof < 1 or a.size < 2 or b.size < 2:
        out["verdict"] = "undetermined"
        return out
    var = (np.sum((a - m1) ** 2) + np.sum((b - m2) ** 2)) / dof
    out["first_err"], out["second_err"] = math.sqrt(var / a.size), math.sqrt(var / b.size)
    sig = math.hypot(out["first_err"], out["second_err"])
    out["dof"] = float(dof)
    # the pre-registered rule: a plain 2 sigma; beside it (post hoc, issue 31) the same two-sample
    # test at its Student-t quantile of a.size + b.size - 2 dof (analysis.inference.t_factor)
    for key, k in (("verdict", SATURATION_SIGMAS), ("verdict_t", t_factor(dof, SATURATION_SIGMAS))):
        if abs(m2 - m1) <= k * sig or abs(out["ratio"] - 1.0) <= SATURATION_TOLERANCE:
            out[key] = "saturated"
        else:
            out[key] = "grows" if m2 > m1 else "decays"
    return out


def saturation(strobe: np.ndarray, width: float, mode: int | None = None, block: int = 10,
               lambda_min: float = LAMBDA_MIN) -> dict:
    """Relief and S(q) peak height in the first vs the second half of the window (module
    docstring).  ``mode`` defaults to the window's S(q) peak mode.  Returns a JSON-able dict."""
    h = np.atleast_2d(np.asarray(strobe, dtype=float))
    h = h[np.all(np.isfinite(h), axis=1)]
    K = h.shape[0]
    if mode is None:
        _, S = structure_factor(h, width)
        mode, _ = _peak(S, width, h.shape[1], lambda_min)
    half = K // 2
    block = max(1, min(block, half // 2)) if half >= 2 else 1
    out = {"mode": mode, "block": block, "n_frames": K}
    if half < 2 or mode is None:
        out.update(verdict="undetermined", relief_verdict="undetermined",
                   peak_verdict="undetermined")
        return out
    g = relief(h)
    amp = np.array([robust_amplitude(g[k]) for k in range(K)])
    F = np.fft.rfft(g, axis=1) / g.shape[1]
    peak = np.abs(F[:, mode]) ** 2
    res = {}
    for key, v in (("relief", amp), ("peak", peak)):
        blocks = []
        for part in (v[:half], v[half:2 * half]):
            nb = part.size // block
            blocks.append(part[:nb * block].reshape(nb, block).mean(axis=1))
        tr = _trend(*blocks)
        res[key] = tr["verdict"]
        res[key + "_t"] = tr.get("verdict_t", tr["verdict"])
        out.update({f"{key}_{k}": v for k, v in tr.items()})
    for name, keys in (("verdict", ("relief", "peak")), ("verdict_t", ("relief_t", "peak_t"))):
        both = {res[k] for k in keys}
        out[name] = ("saturated" if both == {"saturated"} else "undetermined"
                     if "undetermined" in both else "not saturated")
    return out


# --------------------------------------------------------------------------- all of it


def analyse_surface(h: np.ndarray, width: float, spp: int, phase: int | None = None,
                    lambda_min: float = LAMBDA_MIN, flat_amplitude: float | None = None,
                    corr_min: float = CORR_MIN, n_blocks: int = 10,
                    rest_amplitude: float | None = None) -> dict:
    """Wavelength and pattern of surface samples h[k, j] taken spp times per period.

    ``phase`` is the phase index (0..spp-1) of the stroboscope; ``None`` picks the
    phase of strongest relief (:func:`best_phase`).  Returns a JSON-able dict:
    ``lambda, lambda_err, lambda_stat_err, lambda_res_err, mode, resolved,
    prominence, pattern, amplitude, corr1, corr2, corr4, phase, amplitude_phase0,
    pattern_phase0, lambda_2T`` (the wavelength from the once-per-2-periods
    stroboscope) and the counts.  ``flat_amplitude`` defaults to FLAT_FACTOR x
    ``rest_amplitude`` when that is given, else to FLAT_AMPLITUDE.
    """
    if flat_amplitude is None:
        flat_amplitude = (FLAT_FACTOR * rest_amplitude if rest_amplitude is not None
                          and math.isfinite(rest_amplitude) and rest_amplitude > 0 else FLAT_AMPLITUDE)
    h = np.atleast_2d(np.asarray(h, dtype=float))
    if spp < 1:
        raise ValueError(f"spp must be >= 1, got {spp}")
    ph = best_phase(h, spp) if phase is None else int(phase)
    if not 0 <= ph < spp:
        raise ValueError(f"phase index must be in 0..{spp - 1}, got {ph}")
    s1 = h[ph::spp]
    s2 = h[ph::2 * spp]
    wl = wavelength(s1, width, lambda_min, n_blocks)
    pat = classify_pattern(s1, flat_amplitude, corr_min)
    p0 = classify_pattern(h[0::spp], flat_amplitude, corr_min)
    wl2 = wavelength(s2, width, lambda_min, n_blocks) if s2.shape[0] else None
    return {
        "lambda": wl.wavelength,
        "lambda_err": wl.wavelength_err,
        "lambda_stat_err": wl.stat_err,
        "lambda_res_err": wl.res_err,
        "mode": wl.mode,
        "resolved": wl.resolved,
        "peak_power": wl.peak_power,
        "prominence": wl.prominence,
        "significant": wl.significant,
        "lambda_2T": None if wl2 is None else wl2.wavelength,
        "lambda_2T_err": None if wl2 is None else wl2.wavelength_err,
        "pattern": pat.pattern,
        "amplitude": pat.amplitude,
        "amplitude_rms": pat.amplitude_rms,
        "corr1": pat.corr1,
        "corr2": pat.corr2,
        "corr4": pat.corr4,
        "phase": ph,
        "pattern_phase0": p0.pattern,
        "amplitude_phase0": p0.amplitude,
        "n_strobes": int(s1.shape[0]),
        "n_strobes_2T": int(s2.shape[0]),
        "width": float(width),
        "n_slices": int(h.shape[1]),
        "lambda_min": float(lambda_min),
        "flat_amplitude": float(flat_amplitude),
        "rest_amplitude": None if rest_amplitude is None else float(rest_amplitude),
        "corr_min": float(corr_min),
    }
