r"""The quasi-2D pattern detector, second version: **post hoc (after the re-detection of issue 31)**.

The pre-registered detector (:mod:`analysis.patterns.modes1d`) stays as it is and its verdicts
stay reported; this version was written after an independent re-detection of the second
dispersion study's stored cells (issue 31) found three things it gets wrong, and changes only
those.  Everything else (surface, fields A1/A2/A4, spectra, nu_eff from the IQR, the standing
and coherence tests, the peak fit, the verdict order) is the pre-registered detector's own code,
called, not copied.

1. **A continuum that cannot swallow the lowest modes.**  The pre-registered continuum is fitted
   from mode ``FIT_MODE_MIN`` = 2 upward; a log-quadratic fitted there is free to bend upward at
   the cell scale, and at omega = 1, Gamma = 6 it put C(1) near 640 (and C(2), C(3) above a
   standing f/4 wave at mode 3) where the power at mode 1 is 0.5.  Here (a) the fit starts at
   mode ``FIT_MODE_MIN`` = 1, so the cell's longest mode anchors the curve's end, and (b) the
   fit is constrained: at the lowest modes n <= ``CAP_MODES`` = 3 (lambda >= W/3, the end of the
   ln n range, where a quadratic's curvature has the least leverage) C(n) may not exceed
   ``CAP_MULTIPLE`` = 10 times the largest power around it, max(P(n - 1), P(n), P(n + 1))
   (mode 0, the mean, is no neighbour).  *Why*: a continuum above 10x every power around it is
   an extrapolation, not a fit of those powers.  *Why 10, and n's own power in it*: under the
   null each power is Gamma(nu, 1/nu) about C; on a continuum falling steeply from mode 1
   (n^-2: P(2) ~ C(1)/4) the cap at mode 1 binds only when P(1) < C(1)/10, probability
   1.7e-4 at nu = 5 (a 20-period window over 100 periods), 1e-9 at nu = 12 (8 periods), so an
   honest continuum almost never meets it (a cap of 3 x the neighbours alone bound 3 % of
   such spectra at nu = 5: the test that says so failed), while the fits it is for sat 28-170x
   above the powers at mode 1 (below).  A capped
   mode is never a peak (there R(n) <= 1/10); what the cap changes is the curve around it:
   the constraint is linear in the coefficients of ln C and the Gamma likelihood is convex in
   them, so the constrained fit (SLSQP) is one well-defined optimum, and it no longer bends up
   over the lowest modes.  At omega = 1, Gamma = 6 the unconstrained fit from mode 2 had C(1)
   = 640 and C(2) = 16 against powers 0.5, 3.7, 4.2 at modes 1-3.
2. **f/4 found at low modes**: the searched band is unchanged (n >= ``MODE_MIN`` = 3, three
   wavelengths in the cell); what hid the mode-3 f/4 wave was the continuum, fixed by 1.  The
   tests plant a standing f/4 wave at mode 3, a weaker one at mode 2, in white noise: the
   pre-registered detector misses it in half the seeds, this version in none.
3. **alpha controlled across all the components it tests.**  The pre-registered detector
   divides alpha over the searched modes (and phases) within each of its four spectra (A2, A4,
   A1, S), so "anything but none" runs at up to 4 alpha.  Here each spectrum is searched at
   alpha / (searched modes x ``len(COMPONENTS)`` = 4 x phases): Bonferroni over every test it
   makes, so the family-wise rate of any peak in pure noise is <= ``ALPHA`` = 0.01.

The record of :func:`detect` has the pre-registered detector's form, with ``"version": 2``,
``"post_hoc": True`` and, per component, ``capped`` (the modes where the cap binds).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy import optimize

from . import modes1d as v1
from . import spectra

VERSION = 2
POST_HOC = "post hoc (after the re-detection of issue 31)"
#: the fit's lowest mode: 1, the cell's longest mode anchors the continuum (point 1)
FIT_MODE_MIN = 1
#: the continuum at the modes up to CAP_MODES is capped at this many times the largest power of
#: the mode and its two neighbours (point 1 of the module docstring says why 10 and 3)
CAP_MULTIPLE = 10.0
CAP_MODES = 3
#: family-wise alpha over every component, mode and phase (point 3)
ALPHA = v1.ALPHA
MODE_MIN = v1.MODE_MIN
COMPONENTS = v1.COMPONENTS
Params = v1.Params
DetectorError = v1.DetectorError


def params(**changes) -> v1.Params:
    """The second version's parameters (fit from mode 1), with some fields changed."""
    return replace(v1.Params(fit_mode_min=FIT_MODE_MIN), **changes)


def caps(P: np.ndarray, modes: np.ndarray, cap_modes: int = CAP_MODES,
         multiple: float = CAP_MULTIPLE) -> np.ndarray:
    """The upper bound of C per mode: multiple x max(P(n - 1), P(n), P(n + 1)) at
    n <= cap_modes, inf elsewhere (P[i] is mode modes[i]; consecutive modes from 1)."""
    P = np.asarray(P, dtype=float)
    left = np.concatenate([[-np.inf], P[:-1]])
    right = np.concatenate([P[1:], [-np.inf]])
    nb = np.maximum(np.maximum(left, right), P)
    out = np.full(P.shape, np.inf)
    low = (modes <= cap_modes) & (nb > 0)
    out[low] = multiple * nb[low]
    return out


def capped_continuum(P: np.ndarray, modes: np.ndarray, keep: np.ndarray, degree: int,
                     robust: bool, cap: np.ndarray) -> np.ndarray:
    """The pre-registered continuum (:func:`analysis.patterns.spectra.continuum`); where it
    breaks the cap, refitted by the same Gamma likelihood under ln C(n) <= ln cap(n)."""
    C = spectra.continuum(P, modes, keep, degree, robust)
    if np.all(C <= cap * (1 + 1e-9)):
        return C
    x = np.log(modes.astype(float))
    pos = keep & (P > 0)
    V = np.vander(x[pos], degree + 1)
    ys = P[pos]
    lim = np.isfinite(cap)
    Vc, lc_max = np.vander(x[lim], degree + 1), np.log(cap[lim])

    def nll(c):
        lc = np.clip(V @ c, -700, 700)
        return float(np.sum(lc + ys * np.exp(-lc)))

    def grad(c):
        lc = np.clip(V @ c, -700, 700)
        return V.T @ (1.0 - ys * np.exp(-lc))

    # a feasible start: the unconstrained fit lowered until it meets every cap
    c0 = np.linalg.lstsq(np.vander(x, degree + 1), np.log(C), rcond=None)[0]
    c0[-1] -= max(0.0, float(np.max(Vc @ c0 - lc_max))) + 1e-6
    res = optimize.minimize(nll, c0, jac=grad, method="SLSQP",
                            constraints=[{"type": "ineq", "fun": lambda c: lc_max - Vc @ c,
                                          "jac": lambda c: -Vc}])
    c = res.x if np.all(np.isfinite(res.x)) else c0
    return np.minimum(np.exp(np.clip(np.vander(x, degree + 1) @ c, -700, 700)), cap)


def search_peaks(P, modes, fit, search, nu, thr, degree, rounds, cap):
    """:func:`analysis.patterns.spectra.search_peaks` with the capped continuum:
    (C, nu_eff, p, peaks)."""
    keep = fit.copy()
    nu_eff = nu
    for rnd in range(rounds):
        C = capped_continuum(P, modes, keep, degree, rnd == 0, cap)
        R = P / C
        rest = keep & np.isfinite(R) & (R > 0)
        if rest.sum() > 3:
            nu_eff = min(nu, spectra.nu_from_iqr(np.log(R[rest])))
        p = spectra.p_values(R, nu_eff)
        high = fit & (p < thr)
        grown = high | np.roll(high, 1) | np.roll(high, -1)
        new_keep = fit & ~grown
        if np.array_equal(new_keep, keep) or new_keep.sum() < degree + 4:
            break
        keep = new_keep
    C = capped_continuum(P, modes, keep, degree, False, cap)
    R = P / C
    p = spectra.p_values(R, nu_eff)
    sig = search & spectra.local_maxima(R) & (p < thr)
    cand = modes[sig]
    order = np.argsort(-(P - C)[sig]) if cand.size else []
    return C, nu_eff, p, tuple(int(cand[i]) for i in order)


def analyse_spectrum(component: str, Pw: np.ndarray, nu_per_window: int, hi: int,
                     p: v1.Params, n_tests: int = 1) -> tuple[v1.Spectrum, list]:
    """One component's spectrum, capped continuum and peaks; alpha divided over the searched
    modes x n_tests (n_tests: components x phases).  Returns (spectrum, capped modes)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        modes = np.arange(1, hi + 1)
        P = Pw[:, 1:hi + 1].mean(axis=0)
        nu = float(Pw.shape[0] * nu_per_window)
        fit = modes >= p.fit_mode_min
        search = modes >= p.mode_min
        thr = spectra.family_threshold(p.alpha, int(search.sum()) * max(1, n_tests))
        cap = caps(P, modes)
        C, nu_eff, pv, peaks = search_peaks(P, modes, fit, search, nu, thr, p.degree,
                                            v1.FIT_ROUNDS, cap)
        capped = [int(m) for m in modes[C >= cap * (1 - 1e-6)]]
    return v1.Spectrum(component, modes, P, C, nu, float(nu_eff), pv, float(thr), peaks), capped


def detect(strobe: np.ndarray, width: float, p: v1.Params | None = None, n_tests: int = 1
           ) -> dict:
    """The second version on one stroboscope strobe[k, j]; ``n_tests``: the phases of the cell
    searched (alpha is divided by them and by the 4 components)."""
    p = p or params()
    h = np.atleast_2d(np.asarray(strobe, dtype=float))
    if h.ndim != 2:
        raise DetectorError("strobe", h.shape, "(frames, slices)")
    if not np.all(np.isfinite(h)):
        raise DetectorError("strobe", "non-finite values", "finite heights (fill empty slices)")
    K, n = h.shape
    hi = v1.check_params(p, K, n, width)
    g = v1.relief(h)
    F = v1.fields(g, p.window)
    Pw = {"f1": v1.window_power(F["f1"]), "f2": v1.window_power(F["f2"]),
          "f4": v1.window_power(F["f4"]), "S": v1.window_power(g)}
    nu_w = {"f1": 1, "f2": 1, "f4": 2, "S": 1}
    tests = max(1, n_tests) * len(COMPONENTS)
    sp, capped = {}, {}
    for c in COMPONENTS:
        sp[c], capped[c] = analyse_spectrum(c, Pw[c], nu_w[c], hi, p, tests)
    with np.errstate(divide="ignore", invalid="ignore"):
        comps = {c: v1.component_record(sp[c], width, hi) for c in COMPONENTS}
    for c in COMPONENTS:
        comps[c]["capped"] = capped[c]
    if comps["f4"]["significant"]:
        comps["f4"]["standing"] = v1.standing_ratio(F["f4"], comps["f4"]["mode"])
    for c, norm in (("f2", 1.0), ("f4", 2.0), ("f1", 1.0)):
        if comps[c]["significant"]:
            m = comps[c]["mode"]
            es = sp["S"].P[m - 1] - sp["S"].C[m - 1]
            comps[c]["coherent_fraction"] = (float(comps[c]["excess"] / (norm * es))
                                             if es > 0 else math.inf)
    out = {"version": VERSION, "post_hoc": True, "params": p.as_dict(), "width": float(width),
           "n_frames": K, "n_slices": n, "n_windows": K // p.window, "n_hi": hi,
           "n_tests": tests, "components": comps,
           "spectra": {c: {"P": sp[c].P.tolist(), "C": sp[c].C.tolist()} for c in COMPONENTS}}
    out.update(v1.verdict_of(comps))
    return out


def detect_phases(strobes: dict, width: float, p: v1.Params | None = None) -> dict:
    """The second version over the stroboscopes of one cell (phase -> strobe[k, j]): the
    pre-registered rule for choosing the phase (:func:`analysis.patterns.modes1d.detect_phases`),
    with alpha divided over phases and components."""
    return v1.detect_phases(strobes, width, p or params(), detector=detect)
