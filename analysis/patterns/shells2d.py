r"""The 3D layer's pattern detector (issue 32), fixed before any cell of issue 33 ran.

Pure numpy/scipy on plain arrays: h[frame, iy, ix], the surface of :mod:`.surface2d` sampled at
``spp`` plate phases per period (frame f = spp * period + phase), in a periodic box Lx x Ly.
Units: d (lengths), periods T (time).  What it shares with the quasi-2D detector
(:mod:`.modes1d`) it takes from :mod:`.spectra`: the fields, the continuum, the p-values, the
family-wise threshold and the Gaussian peak fit.

**Fields** per stroboscope (one phase, one frame per period, the relief g_k = h_k - <h_k>_xy),
over windows of ``WINDOW`` = 8 periods (a multiple of 4, as in the quasi-2D detector):
A1 = <g_k>, A2 = <(-1)^k g_k> (f/2), A4 = the two quadratures of the f/4 component
(:func:`.modes1d.fields`, applied to 2D fields): exactly orthogonal over a window.

**Shells.**  The allowed wave vectors of the periodic box are k = (mx / Lx, my / Ly) (cycles per
d, mx, my integers); shell n holds the k with round(|k| L) = n, L = sqrt(Lx Ly).  A box
resolves only lambda = L / |m|: a 100 d box gives lambda = 100, 50, 33.3, 25, 20, 16.7, ... d in
the shells n = 1, 2, 3, 4, 5, 6 (off-axis vectors fall between: |(1, 3)| = 3.16 is in shell 3).
The **radial spectrum** P_c(n) = the mean over windows and over the k of shell n of
|FFT2(A_c)(k) / (nx ny)|^2 (summed over A4's quadratures): the azimuthal average, whose
expectation is smooth in n for a continuum (a sum over the shell would jump with its number
of vectors N_n).  Under the null, each window's shell mean is Gamma-distributed with shape
q N_n / 2 (N_n / 2 independent conjugate pairs, q = 2 quadratures for A4, else 1).

**Independent windows** (:func:`effective_windows`): windows correlated in time are fewer
independent windows.  From the windows' Fourier coefficients, the lag-j correlation rho_j per
shell (real part), its median over the fitted shells (a steady pattern correlates only its
own few shells; the median ignores them; the time mean is not removed: that would bias
rho_j by -1/(M - 1), -1/3 for 4 windows, and a relief frozen in time is indeed one sample of
its spectrum, not M), and
M_eff = M / (1 + 2 sum_{j=1}^{M//4} (1 - j/M) rho_j^2) (the power of a complex Gaussian
coefficient correlates as |rho|^2), within [1, M].  The Gamma shape of shell n is
nu_n = M_eff q N_n / 2.  The frames themselves (S, one window per frame) are treated alike.

**Significance**: continuum ln C(n) = quadratic in ln n, fitted by the Gamma likelihood with the
nu_n as weights over the shells ``FIT_SHELL_MIN`` = 1 .. n_hi (n_hi = min(L / ``LAMBDA_MIN``,
below the grid's Nyquist shell), ``LAMBDA_MIN`` = 6 d, refitted without significant shells,
:func:`.spectra.search_peaks`); p(n) = Q(nu_n, nu_n P/C); a shell is a **significant peak** when
it is a local maximum of P/C, n >= ``SHELL_MIN`` = 2 (two wavelengths in the box; Bizon's
squares are n = 3 in 100 d) and p < ``ALPHA`` / (shells searched x 4 components x phases
searched): ``ALPHA`` = 0.01 family-wise over every shell, component and phase of a cell.

**Temporal period** (as the quasi-2D verdict): f/2 (f/4) when A2 (A4) has a significant peak
that is coherent (its excess P - C at least ``COHERENT_MIN`` = 1/2 of the frames' S excess at
the same shell, twice it for A4) and, for A4, standing (``standing_ratio`` >= ``STANDING_MIN`` =
0.5: the quadratures in phase, not in quadrature as for a travelling wave); both: the larger
excess.  Else f when A1 has a coherent peak; else ``None`` (only S: a pattern that drifts,
travels or changes within a window: class ``disordered``); no peak at all: class ``flat``.

**lambda** (:func:`peak_lambda`): the radial spectrum over the shells n* +- 3 fitted by
mu(x) = C + A exp(-(x - x0)^2 / (2 s^2)) with the Gamma likelihood weighted by nu_n
(:func:`.spectra.gaussian_peak`), x the mean |m| L / sqrt(Lx Ly) of the vectors of each shell;
lambda = L / x0, sigma_lambda = L sigma_x / x0^2 from the Fisher information.  A peak narrower
than half a shell (s < ``NARROW_S``) is not resolved within its shell (its Fisher error then
says nothing: the fit's centre moves freely between shells): x0 is then the power-weighted
|k| L of its dominant vectors (below) and sigma_x the bin of the box, 1/sqrt(12) shell: a box
holds whole wavelengths, a sharp peak says only that the preferred wavelength lies in that bin.
``dof``: the independent windows less one for a fitted error, None (infinite) for the bin.  The strongest single vector of the peak shell and its
lambda_lattice = 1/|k| are given beside it.

**Class** (:func:`classify`): from the dominant vectors of the peak band (shells n* - 1 .. n* +
1): their weight is the excess of the window-mean power over ``q_k`` C(n), q_k the Gamma quantile
that on average one noise pair of the band exceeds; the angular harmonics
Q_m = |sum w exp(i m theta)| / sum w, m = 2, 4, 6 (theta the angle of k).  Stripes (one
direction: Q2 = Q4 = Q6 = 1), squares (two at 90 degrees: Q2 = Q6 = 0, Q4 = 1), hexagons (three at
60: Q2 = Q4 = 0, Q6 = 1).  Rules, in order: ``stripes`` if Q2 >= ``Q_MIN`` = 0.6; ``squares`` if
Q4 >= Q_MIN and Q4 >= Q6; ``hexagons`` if Q6 >= Q_MIN; else ``disordered`` (also when no vector
is dominant).  *Why 0.6*: two perpendicular stripe sets whose powers differ by 4 (amplitudes by
2) give Q2 = 0.6, the boundary of squares and stripes; a hexagon that the square box distorts
(vectors at 112.6 and 123.7 degrees) keeps Q6 = 0.95.  **Alternating hexagons** (the f/2 state of
Bizon's case c/d, whose peaks in one period are its holes in the next): class hexagons at f/2
whose A2, band-passed to its dominant vectors, has |skewness| >= ``SKEW_MIN`` = 0.3 (its sign
says peaks or holes: equal-amplitude hexagons have 0.82, the same triad with its phase at
pi/2, "triangles", which look the same in each period, 0).

**Bad input** (:class:`DetectorError`, one line naming the parameter): a window that is not a
multiple of 4 or leaves fewer than 2 windows, alpha outside (0, 1), a band outside the
spectrum, non-finite heights, spp < 1, a shape that is not (frames, ny, nx).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy import special

from . import modes1d, spectra

WINDOW = 8
LAMBDA_MIN = 6.0
SHELL_MIN = 2
FIT_SHELL_MIN = 1
ALPHA = 0.01
CONTINUUM_DEGREE = 2
FIT_ROUNDS = 3
PEAK_HALF = 3
S_MIN, S_MAX = 0.2, 4.0
NARROW_S = 0.5
QUANT_ERR = 1.0 / math.sqrt(12.0)
STANDING_MIN = 0.5
COHERENT_MIN = 0.5
Q_MIN = 0.6
SKEW_MIN = 0.3
COMPONENTS = ("f2", "f4", "f1", "S")
CLASSES = ("stripes", "squares", "hexagons", "alternating hexagons", "disordered", "flat")
PERIODS = ("f/2", "f/4", "f")
_QUADS = {"f1": 1, "f2": 1, "f4": 2, "S": 1}


class DetectorError(ValueError):
    """A detector input or parameter out of range; the message names it."""

    def __init__(self, name: str, value, allowed: str):
        self.name = name
        super().__init__(f"shells2d: {name} = {value!r} is out of range: {allowed}")


@dataclass(frozen=True)
class Params:
    window: int = WINDOW
    lambda_min: float = LAMBDA_MIN
    shell_min: int = SHELL_MIN
    fit_shell_min: int = FIT_SHELL_MIN
    alpha: float = ALPHA
    degree: int = CONTINUUM_DEGREE

    def as_dict(self) -> dict:
        return asdict(self)


def with_params(**changes) -> Params:
    return replace(Params(), **changes)


# --------------------------------------------------------------------------- the box's lattice


@dataclass(frozen=True)
class Lattice:
    """The box's wave vectors on the FFT grid and their shells."""

    Lx: float
    Ly: float
    L: float
    kx: np.ndarray
    ky: np.ndarray
    shell: np.ndarray  # (ny, nx) int
    theta: np.ndarray
    n_hi: int
    counts: np.ndarray  # vectors per shell, index 0..n_hi
    x: np.ndarray  # mean |k| L per shell

    def shell_lambdas(self) -> list[float]:
        return [self.L / n for n in range(1, self.n_hi + 1)]


def lattice(ny: int, nx: int, Lx: float, Ly: float, lambda_min: float) -> Lattice:
    mx = np.fft.fftfreq(nx, 1.0 / nx)
    my = np.fft.fftfreq(ny, 1.0 / ny)
    MX, MY = np.meshgrid(mx, my)
    kx, ky = MX / Lx, MY / Ly
    L = math.sqrt(Lx * Ly)
    kap = np.hypot(kx, ky) * L
    shell = np.rint(kap).astype(int)
    nyq = min(nx // 2 * L / Lx, ny // 2 * L / Ly)
    n_hi = int(min(math.floor(L / lambda_min + 1e-9), math.floor(nyq) - 1))
    shell = np.where(shell <= max(n_hi, 0), shell, -1)
    counts = np.bincount(shell[shell >= 0], minlength=max(n_hi, 0) + 1)
    xs = np.bincount(shell[shell >= 0], weights=kap[shell >= 0], minlength=max(n_hi, 0) + 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        xm = np.where(counts > 0, xs / np.maximum(counts, 1), np.arange(counts.size))
    return Lattice(float(Lx), float(Ly), L, kx, ky, shell, np.arctan2(ky, kx), n_hi, counts, xm)


def check(h: np.ndarray, spp: int, Lx: float, Ly: float, p: Params) -> Lattice:
    """Refuse bad input, naming it; return the box's lattice."""
    if h.ndim != 3:
        raise DetectorError("h", h.shape, "(frames, ny, nx)")
    if not (isinstance(spp, (int, np.integer)) and spp >= 1):
        raise DetectorError("spp", spp, "an integer >= 1 (samples per period)")
    if not np.all(np.isfinite(h)):
        raise DetectorError("h", "non-finite values", "finite heights")
    for name, v in (("Lx", Lx), ("Ly", Ly), ("lambda_min", p.lambda_min)):
        if not (math.isfinite(v) and v > 0):
            raise DetectorError(name, v, "> 0")
    K = h.shape[0] // spp
    if not (isinstance(p.window, (int, np.integer)) and p.window >= 4 and p.window % 4 == 0):
        raise DetectorError("window", p.window, "a multiple of 4 periods (A1, A2, A4 orthogonal)")
    if p.window * 2 > K:
        raise DetectorError("window", p.window, f"at most half the run ({K} periods): "
                            "two windows at least")
    if not 0.0 < p.alpha < 1.0:
        raise DetectorError("alpha", p.alpha, "0 < alpha < 1")
    if not (isinstance(p.degree, (int, np.integer)) and 0 <= p.degree <= 3):
        raise DetectorError("degree", p.degree, "0..3")
    lat = lattice(h.shape[1], h.shape[2], Lx, Ly, p.lambda_min)
    if not 1 <= p.fit_shell_min < p.shell_min:
        raise DetectorError("fit_shell_min", p.fit_shell_min, f"1 <= fit_shell_min < shell_min "
                            f"= {p.shell_min}")
    if p.shell_min + 2 > lat.n_hi:
        raise DetectorError("shell_min", p.shell_min, f"band outside the spectrum: the searched "
                            f"shells end at n_hi = {lat.n_hi} (L = {lat.L:g}, lambda_min = "
                            f"{p.lambda_min:g}, grid {h.shape[1]} x {h.shape[2]})")
    if lat.n_hi - p.fit_shell_min + 1 < p.degree + 4:
        raise DetectorError("lambda_min", p.lambda_min, "too few shells to fit the continuum")
    return lat


# --------------------------------------------------------------------------- spectra per shell


def coefficients(a: np.ndarray) -> np.ndarray:
    """FFT2(a) / (nx ny) over the last two axes."""
    return np.fft.fft2(a, axes=(-2, -1)) / (a.shape[-1] * a.shape[-2])


def shell_means(p: np.ndarray, lat: Lattice) -> np.ndarray:
    """Mean of p[..., iy, ix] over the vectors of each shell 0..n_hi: (..., n_hi + 1)."""
    flat = p.reshape(p.shape[:-2] + (-1,))
    sh = lat.shell.ravel()
    ok = sh >= 0
    A = np.zeros((sh.size, lat.n_hi + 1))
    A[np.flatnonzero(ok), sh[ok]] = 1.0
    return (flat @ A) / np.maximum(lat.counts, 1)


def effective_windows(F: np.ndarray, lat: Lattice, shells: np.ndarray) -> float:
    """M_eff from the lag correlations of the windows' coefficients (module docstring).

    F: (M, ny, nx) or (M, q, ny, nx) coefficients; ``shells``: the shell numbers used."""
    M = F.shape[0]
    if M < 4:
        return float(M)
    sel = np.isin(lat.shell, shells)
    X = F[..., sel].reshape(M, -1)
    sh = np.broadcast_to(lat.shell[sel], F.shape[1:-2] + (int(sel.sum()),)).ravel()
    d = X
    den = np.bincount(sh, weights=np.sum(np.abs(d) ** 2, axis=0), minlength=lat.n_hi + 1)
    use = np.isin(np.arange(lat.n_hi + 1), shells) & (den > 0)
    tau = 1.0
    for j in range(1, M // 4 + 1):
        num = np.bincount(sh, weights=np.real(np.sum(d[:-j] * np.conj(d[j:]), axis=0)),
                          minlength=lat.n_hi + 1)
        rho = float(np.median(num[use] / (den[use] * (M - j) / M))) if use.any() else 0.0
        tau += 2.0 * (1.0 - j / M) * rho * rho
    return float(min(M, max(1.0, M / tau)))


@dataclass(frozen=True)
class Component:
    """One component's radial spectrum, continuum, Gamma shapes and peaks (shells 1..n_hi)."""

    name: str
    F: np.ndarray  # per-window coefficients
    Pk: np.ndarray  # window-mean power per vector (ny, nx)
    shells: np.ndarray
    P: np.ndarray
    C: np.ndarray
    nu: np.ndarray
    m_eff: float
    n_windows: int
    p: np.ndarray
    threshold_p: float
    peaks: tuple


def analyse_component(name: str, a: np.ndarray, lat: Lattice, params: Params, n_tests: int
                      ) -> Component:
    """The radial spectrum of the windows' fields a[(M, [q,] ny, nx)] and its significant peaks."""
    F = coefficients(a)
    pk = np.abs(F) ** 2
    if pk.ndim == 4:
        pk = pk.sum(axis=1)
    Pk = pk.mean(axis=0)
    shells = np.arange(1, lat.n_hi + 1)
    P = shell_means(Pk, lat)[1:]
    fit = shells >= params.fit_shell_min
    search = shells >= params.shell_min
    m_eff = effective_windows(F, lat, shells[fit])
    nu = m_eff * _QUADS[name] * lat.counts[1:] / 2.0
    thr = spectra.family_threshold(params.alpha, int(search.sum()) * max(1, n_tests))
    with np.errstate(divide="ignore", invalid="ignore"):
        C, _, p, peaks = spectra.search_peaks(P, shells, fit, search, nu, thr, params.degree,
                                              FIT_ROUNDS, iqr=False)
    return Component(name, F, Pk, shells, P, C, nu, m_eff, a.shape[0], p, float(thr), peaks)


def peak_lambda(c: Component, lat: Lattice, shell: int) -> dict:
    """lambda and its error from the peak fit across shells (module docstring)."""
    others = np.zeros(lat.n_hi, dtype=bool)
    for n in c.peaks:
        if n != shell:
            others[max(0, n - 2):n + 1] = True
    use = (c.shells >= FIT_SHELL_MIN) & ~others
    fit = spectra.joint_peak(c.shells, lat.x[1:], c.P, c.nu, c.C, use, shell - 1,
                             CONTINUUM_DEGREE, S_MIN, S_MAX, PEAK_HALF)
    x0, s, fisher = fit["n0"], fit["s"], fit["fisher"]
    narrow = s < NARROW_S
    if narrow:  # unresolved within a shell: the vectors that carry it, and the shell's bin
        w = dominant(c, lat, shell)
        kap = np.hypot(lat.kx, lat.ky) * lat.L
        x0 = float(np.sum(w * kap) / np.sum(w)) if np.sum(w) > 0 else float(lat.x[shell])
        err = QUANT_ERR
    else:
        err = fisher if math.isfinite(fisher) else 1.0
    lam = lat.L / x0
    lam_err = lat.L * err / x0 ** 2
    in_shell = lat.shell == shell
    iy, ix = np.unravel_index(np.argmax(np.where(in_shell, c.Pk, -np.inf)), c.Pk.shape)
    k = math.hypot(float(lat.kx[iy, ix]), float(lat.ky[iy, ix]))
    return {"n_hat": x0, "n_err": err, "fisher_err": fisher, "peak_width": s, "narrow": bool(narrow),
            "lambda": lam, "lambda_err": lam_err, "resolution": lam_err / lam,
            "k_peak": [float(lat.kx[iy, ix]), float(lat.ky[iy, ix])],
            "lambda_lattice": 1.0 / k if k > 0 else math.inf}


# --------------------------------------------------------------------------- the pattern class


def dominant(c: Component, lat: Lattice, shell: int) -> np.ndarray:
    """Weights w(k) of the dominant vectors of the peak band (module docstring), (ny, nx)."""
    band = (lat.shell >= max(1, shell - 1)) & (lat.shell <= min(lat.n_hi, shell + 1))
    pairs = max(1.0, band.sum() / 2.0)
    nu_k = c.m_eff * _QUADS[c.name]
    q = float(special.gammaincinv(nu_k, 1.0 - 1.0 / (pairs + 1.0))) / nu_k
    Cn = np.concatenate([[0.0], c.C])[np.clip(lat.shell, 0, lat.n_hi)]
    return np.where(band, np.maximum(c.Pk - q * Cn, 0.0), 0.0)


def harmonics(w: np.ndarray, theta: np.ndarray) -> dict:
    tot = float(w.sum())
    if not tot > 0:
        return {"Q2": 0.0, "Q4": 0.0, "Q6": 0.0, "n_dominant": 0}
    out = {f"Q{m}": float(abs(np.sum(w * np.exp(1j * m * theta))) / tot) for m in (2, 4, 6)}
    out["n_dominant"] = int(np.count_nonzero(w))
    return out


def band_skewness(F: np.ndarray, w: np.ndarray) -> float:
    """Mean over windows of the skewness of the field band-passed to the vectors w > 0."""
    mask = w > 0
    if not mask.any() or F.ndim != 3:
        return 0.0
    a = np.real(np.fft.ifft2(np.where(mask, F, 0.0), axes=(-2, -1)))
    m2 = np.mean(a * a, axis=(-2, -1))
    m3 = np.mean(a ** 3, axis=(-2, -1))
    ok = m2 > 0
    return float(np.mean(m3[ok] / m2[ok] ** 1.5)) if ok.any() else 0.0


def classify(Q: dict, period: str | None, skew: float) -> str:
    """The class from the angular harmonics (rules in the module docstring)."""
    if Q["Q2"] >= Q_MIN:
        return "stripes"
    if Q["Q4"] >= Q_MIN and Q["Q4"] >= Q["Q6"]:
        return "squares"
    if Q["Q6"] >= Q_MIN:
        return "alternating hexagons" if period == "f/2" and abs(skew) >= SKEW_MIN else "hexagons"
    return "disordered"


def standing_ratio(F4: np.ndarray, lat: Lattice, w: np.ndarray) -> float:
    """1 when A4's two quadratures are in phase on the dominant vectors (standing), 0 in
    quadrature (travelling); over the half plane of k (the other half is its conjugate)."""
    half = (lat.kx > 0) | ((lat.kx == 0) & (lat.ky > 0))
    sel = half & (w > 0)
    if not sel.any():
        return 0.0
    fc, fs = F4[:, 0][:, sel], F4[:, 1][:, sel]
    den = float(np.sum(np.abs(fc) ** 2 + np.abs(fs) ** 2))
    return 1.0 - 2.0 * abs(float(np.sum(np.imag(fc * np.conj(fs))))) / den if den > 0 else 0.0


# --------------------------------------------------------------------------- one stroboscope


def _component_record(c: Component, lat: Lattice) -> dict:
    rec = {"n_windows": c.n_windows, "m_eff": c.m_eff, "threshold_p": c.threshold_p,
           "peaks": list(c.peaks), "significant": bool(c.peaks)}
    if c.peaks:
        n = c.peaks[0]
        rec.update(shell=n, p=float(c.p[n - 1]), ratio=float(c.P[n - 1] / c.C[n - 1]),
                   excess=float(c.P[n - 1] - c.C[n - 1]), **peak_lambda(c, lat, n))
        # the bin of the box is a known spread (dof None: infinite); a fitted error has the
        # independent windows' dof
        rec["dof"] = None if rec["narrow"] else max(1.0, c.m_eff - 1.0)
    return rec


def _period(recs: dict) -> tuple[str | None, str | None]:
    """(period, component) by the quasi-2D verdict's rules (module docstring)."""
    sub = [c for c in ("f2", "f4") if recs[c]["significant"]
           and recs[c].get("standing", 1.0) >= STANDING_MIN
           and recs[c]["coherent_fraction"] >= COHERENT_MIN]
    if sub:
        best = max(sub, key=lambda c: recs[c]["excess"])
        return {"f2": "f/2", "f4": "f/4"}[best], best
    if recs["f1"]["significant"] and recs["f1"]["coherent_fraction"] >= COHERENT_MIN:
        return "f", "f1"
    if recs["S"]["significant"]:
        return None, "S"
    return None, None


def detect_strobe(g: np.ndarray, lat: Lattice, params: Params, n_tests: int) -> dict:
    """The detector on one stroboscope g[k, iy, ix] (relief, one frame per period)."""
    W = params.window
    K = (g.shape[0] // W) * W
    F = modes1d.fields(g[:K], W)
    fields = {"f1": F["f1"], "f2": F["f2"], "f4": F["f4"], "S": g[:K]}
    comps = {c: analyse_component(c, fields[c], lat, params, n_tests) for c in COMPONENTS}
    recs = {c: _component_record(comps[c], lat) for c in COMPONENTS}
    for c, norm in (("f2", 1.0), ("f4", 2.0), ("f1", 1.0)):
        if recs[c]["significant"]:
            n = recs[c]["shell"]
            es = comps["S"].P[n - 1] - comps["S"].C[n - 1]
            recs[c]["coherent_fraction"] = (float(recs[c]["excess"] / (norm * es))
                                            if es > 0 else math.inf)
    if recs["f4"]["significant"]:
        w4 = dominant(comps["f4"], lat, recs["f4"]["shell"])
        recs["f4"]["standing"] = standing_ratio(comps["f4"].F, lat, w4)
    period, best = _period(recs)
    out = {"period": period, "component": best, "components": recs,
           "spectra": {c: {"P": comps[c].P.tolist(), "C": comps[c].C.tolist()}
                       for c in COMPONENTS}}
    if best is None:
        out.update(pattern="flat", Q2=None, Q4=None, Q6=None, skewness=None, n_dominant=0)
        return out
    shell = recs[best]["shell"]
    w = dominant(comps[best], lat, shell)
    Q = harmonics(w, lat.theta)
    skew = band_skewness(comps[best].F, w) if best == "f2" else 0.0
    pattern = classify(Q, period, skew) if period is not None else "disordered"
    out.update(pattern=pattern, skewness=skew, **Q)
    return out


def _excess(r: dict) -> float:
    return r["components"][r["component"]]["excess"] if r["component"] else 0.0


def detect(h, spp: int, Lx: float, Ly: float, params: Params | None = None,
           phases=None) -> dict:
    """The detector on h[frame, iy, ix] sampled at ``spp`` phases per period (module docstring).

    ``phases``: the phases searched (default all spp); alpha is divided among them.  The cell's
    record is that of the phase with a temporal period f/2 or f/4 (else f, else any peak) and
    the largest excess power; every phase's class, period and lambda are listed beside it."""
    params = params or Params()
    h = np.asarray(h, dtype=float)
    lat = check(h, spp, Lx, Ly, params)
    K = h.shape[0] // spp
    phases = list(range(spp)) if phases is None else [int(p) for p in phases]
    if not phases or any(not 0 <= p < spp for p in phases):
        raise DetectorError("phases", phases, f"a non-empty list within 0..{spp - 1}")
    n_tests = len(phases) * len(COMPONENTS)
    res = {}
    for ph in phases:
        s = h[ph::spp][:K]
        g = s - s.mean(axis=(1, 2), keepdims=True)
        res[ph] = detect_strobe(g, lat, params, n_tests)
    rank = {"f/2": 3, "f/4": 3, "f": 2, None: 0}

    def key(ph):
        r = res[ph]
        return (rank[r["period"]], r["component"] is not None, _excess(r))

    best = max(phases, key=key)
    out = dict(res[best])
    r = out["components"][out["component"]] if out["component"] else {}
    ripple = out["period"] in ("f/2", "f/4")
    out.update(
        phase=best, ripple=ripple, shell=r.get("shell"),
        **{"lambda": r.get("lambda") if ripple else None},
        lambda_err=r.get("lambda_err") if ripple else None,
        resolution=r.get("resolution") if ripple else None,
        dof=r.get("dof") if ripple else None,
        params=params.as_dict(), box=[lat.Lx, lat.Ly], grid=[int(h.shape[1]), int(h.shape[2])],
        spp=int(spp), n_periods=int(K), n_windows=int(K // params.window), n_hi=lat.n_hi,
        n_tests=n_tests, shell_lambdas=lat.shell_lambdas(),
        phases={str(ph): {"pattern": x["pattern"], "period": x["period"],
                          "shell": (x["components"][x["component"]]["shell"]
                                    if x["component"] else None)}
                for ph, x in res.items()})
    return out
