r"""What the pattern detectors share: a smooth continuum under a spectrum, Gamma p-values with
an effective number of degrees of freedom, a family-wise threshold, and the Gaussian peak fit.

Used by :mod:`analysis.patterns.modes1d` (the quasi-2D detector of issue 24, its behaviour
unchanged) and :mod:`analysis.patterns.shells2d` (the 3D layer's detector of issue 32).

Under the null (no pattern at this mode or shell), a spectrum value that is the mean of nu
independent exponential powers, divided by its mean C, is distributed as Gamma(nu, 1/nu).

* :func:`continuum`: ln C(n) = polynomial of ln n, fitted by that Gamma likelihood (minimising
  sum w (ln C + P/C); w = 1, or nu_n where the shape varies from mode to mode, as over the
  shells of a 2D spectrum), with a soft-l1 least-squares fit of ln P as a robust first guess.
* :func:`nu_from_iqr`: the nu whose Gamma law gives ln R the interquartile range observed.
* :func:`p_values`: p = Q(nu, nu R), the regularised upper incomplete gamma.
* :func:`family_threshold`: alpha / (number of tests) (Bonferroni: the family-wise rate is at
  most alpha whatever the correlation of the tests).
* :func:`gaussian_peak`: mu(n) = C(n) + A exp(-(n - n0)^2 / (2 s^2)) fitted by the same
  likelihood, with sigma_n0 from its expected (Fisher) information.  The log-amplitude is
  bounded above by ``LOG_A_MAX`` inside the model (unbounded, exp overflowed on flat spectra).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize, special

EULER_GAMMA = 0.5772156649
#: the model's log-amplitude is min(ln A, LOG_A_MAX): exp(700) = 1e304 and its Fisher terms stay
#: finite, so the fit can no longer overflow.  The bound acts inside the model, not as an
#: optimiser box (an L-BFGS-B box, however far, changes the optimiser's path and so every
#: result): wherever the unbounded fit stayed finite, the fit is unchanged to the last bit
LOG_A_MAX = 700.0


def continuum(P: np.ndarray, modes: np.ndarray, keep: np.ndarray, degree: int = 2,
              robust: bool = False, weights: np.ndarray | None = None) -> np.ndarray:
    """C(n) = exp(poly_degree(ln n)) fitted to P over the ``keep`` modes by the Gamma likelihood;
    ``robust``: instead a fit of ln P with a soft-l1 loss (a first guess that peaks cannot pull);
    ``weights``: the Gamma shape of each mode when it varies (None: all equal)."""
    x = np.log(modes.astype(float))
    y = np.asarray(P, dtype=float)
    pos = keep & (y > 0)
    if pos.sum() < degree + 2:
        return np.full_like(y, np.mean(y[keep]) if keep.any() else np.nan)
    xs, ys = x[pos], y[pos]
    V = np.vander(xs, degree + 1)
    c0 = np.linalg.lstsq(V, np.log(ys), rcond=None)[0]
    if robust:
        c0 = optimize.least_squares(lambda c: V @ c - np.log(ys), c0, loss="soft_l1",
                                    f_scale=1.0).x
        c0[-1] += EULER_GAMMA  # E[ln P] = ln mean - Euler's gamma for an exponential variable
        return np.exp(np.clip(np.vander(x, degree + 1) @ c0, -700, 700))
    c0[-1] += EULER_GAMMA
    if weights is None:
        def nll(c):
            lc = np.clip(V @ c, -700, 700)
            return float(np.sum(lc + ys * np.exp(-lc)))

        def grad(c):
            lc = np.clip(V @ c, -700, 700)
            return V.T @ (1.0 - ys * np.exp(-lc))
    else:
        w = np.asarray(weights, dtype=float)[pos]
        w = w / w.mean()

        def nll(c):
            lc = np.clip(V @ c, -700, 700)
            return float(np.sum(w * (lc + ys * np.exp(-lc))))

        def grad(c):
            lc = np.clip(V @ c, -700, 700)
            return V.T @ (w * (1.0 - ys * np.exp(-lc)))

    res = optimize.minimize(nll, c0, jac=grad, method="BFGS")
    c = res.x if np.all(np.isfinite(res.x)) else c0
    return np.exp(np.clip(np.vander(x, degree + 1) @ c, -700, 700))


NU_GRID = np.logspace(-1, 4, 400)


def log_iqr(nu: np.ndarray) -> np.ndarray:
    """Interquartile range of ln X for X ~ Gamma(nu, 1/nu) (exact, from the quantiles)."""
    return np.log(special.gammaincinv(nu, 0.75)) - np.log(special.gammaincinv(nu, 0.25))


IQR_GRID = log_iqr(NU_GRID)  # decreasing in nu


def nu_from_iqr(logR: np.ndarray) -> float:
    """The nu of Gamma(nu, 1/nu) whose ln has the interquartile range of ``logR`` (robust to a
    few peaks: their modes move the quartiles by little)."""
    q75, q25 = np.percentile(logR, [75, 25])
    iqr = float(q75 - q25)
    if not iqr > 0:
        return float(NU_GRID[-1])
    return float(np.interp(-iqr, -IQR_GRID, NU_GRID))


def p_values(R: np.ndarray, nu) -> np.ndarray:
    """P(X >= R) for X ~ Gamma(nu, 1/nu) (nu a number or one per mode)."""
    return special.gammaincc(nu, nu * np.maximum(R, 0.0))


def family_threshold(alpha: float, n_tests: int) -> float:
    """The per-test p threshold that keeps the family-wise false-positive rate <= alpha."""
    return alpha / max(1, int(n_tests))


def local_maxima(R: np.ndarray) -> np.ndarray:
    """True where R[i] >= both neighbours (the ends compare with one)."""
    Rl = np.concatenate([[-np.inf], R, [-np.inf]])
    return (Rl[1:-1] >= Rl[:-2]) & (Rl[1:-1] >= Rl[2:])


def search_peaks(P: np.ndarray, modes: np.ndarray, fit: np.ndarray, search: np.ndarray, nu,
                 thr: float, degree: int, rounds: int, iqr: bool) -> tuple:
    """The continuum under P and its significant peaks: (C, nu_eff, p, peaks).

    The continuum is fitted over the ``fit`` modes, then refitted ``rounds`` - 1 times without the
    modes found significant (and their neighbours); ``iqr``: nu_eff = min(nu, nu_IQR) of the
    modes kept (nu a number), else nu is used as given (a number or one per mode, the weights
    of the fit).  A peak: a ``search`` mode, a local maximum of R = P/C, with p < thr; peaks
    are ordered by excess power P - C, largest first."""
    weights = None if np.ndim(nu) == 0 else np.asarray(nu, dtype=float)
    keep = fit.copy()
    nu_eff = nu
    for rnd in range(rounds):
        C = continuum(P, modes, keep, degree, robust=rnd == 0, weights=weights)
        R = P / C
        if iqr:
            rest = keep & np.isfinite(R) & (R > 0)
            if rest.sum() > 3:
                nu_eff = min(nu, nu_from_iqr(np.log(R[rest])))
        p = p_values(R, nu_eff)
        high = fit & (p < thr)
        grown = high | np.roll(high, 1) | np.roll(high, -1)
        new_keep = fit & ~grown
        if np.array_equal(new_keep, keep) or new_keep.sum() < degree + 4:
            break
        keep = new_keep
    C = continuum(P, modes, keep, degree, weights=weights)
    R = P / C
    p = p_values(R, nu_eff)
    sig = search & local_maxima(R) & (p < thr)
    cand = modes[sig]
    order = np.argsort(-(P - C)[sig]) if cand.size else []
    return C, nu_eff, p, tuple(int(cand[i]) for i in order)


def interp_delta(E: np.ndarray) -> float:
    """delta from the excesses E[n*-1], E[n*], E[n*+1]: log-parabola vertex or centroid (the
    starting point of the peak fit)."""
    a, b, c = E
    if a > 0 and b > 0 and c > 0:
        curv = math.log(a) - 2 * math.log(b) + math.log(c)
        if curv < 0:
            return float(np.clip(0.5 * (math.log(a) - math.log(c)) / curv, -0.5, 0.5))
    w = np.clip(np.asarray(E, dtype=float), 0.0, None)
    return float(np.clip(np.dot(w, [-1.0, 0.0, 1.0]) / w.sum(), -0.5, 0.5)) if w.sum() > 0 else 0.0


def gaussian_peak(n: np.ndarray, y: np.ndarray, c: np.ndarray, mode: float, E: np.ndarray,
                  nu, s_min: float, s_max: float) -> dict:
    """Fit mu(n) = c + A exp(-(n - n0)^2 / (2 s^2)) to y over the points n (|n0 - mode| <= 1,
    s_min <= s <= s_max), started from the vertex of the excesses E at mode - 1, mode, mode + 1.

    ``nu``: the Gamma shape, one number (the likelihood is then unweighted) or one per point.
    Returns n0, s, A and the Fisher error of n0 (inf when the information is singular)."""
    d0 = interp_delta(E)
    A0 = max(float(E[1]), 1e-12 * float(np.max(y)) + 1e-300)
    nu_arr = None if np.ndim(nu) == 0 else np.asarray(nu, dtype=float)

    def mu(t):
        return c + np.exp(min(t[0], LOG_A_MAX)) * np.exp(-0.5 * ((n - t[1]) / np.exp(t[2])) ** 2)

    if nu_arr is None:
        def nll(t):
            m = mu(t)
            return float(np.sum(np.log(m) + y / m))
    else:
        def nll(t):
            m = mu(t)
            return float(np.sum(nu_arr * (np.log(m) + y / m)))

    bounds = [(None, None), (mode - 1.0, mode + 1.0), (math.log(s_min), math.log(s_max))]
    t0 = np.array([math.log(A0), mode + d0, 0.0])
    res = optimize.minimize(nll, t0, method="L-BFGS-B", bounds=bounds)
    t = res.x if np.all(np.isfinite(res.x)) else t0
    A, n0, sw = math.exp(min(t[0], LOG_A_MAX)), float(t[1]), math.exp(t[2])
    G = np.exp(-0.5 * ((n - n0) / sw) ** 2)
    m = mu(t)
    J = np.stack([G, A * G * (n - n0) / sw ** 2, A * G * (n - n0) ** 2 / sw ** 3])
    if nu_arr is None:
        info = nu * (J / m) @ (J / m).T
    else:
        info = (J / m * nu_arr) @ (J / m).T
    try:
        cov = np.linalg.inv(info)
        fisher = math.sqrt(cov[1, 1]) if cov[1, 1] > 0 else math.inf
    except np.linalg.LinAlgError:
        fisher = math.inf
    return {"n0": n0, "s": sw, "A": A, "fisher": fisher}


def joint_peak(modes: np.ndarray, x: np.ndarray, y: np.ndarray, nu: np.ndarray, C: np.ndarray,
               use: np.ndarray, mode_index: int, degree: int, s_min: float, s_max: float,
               half: int = 3) -> dict:
    """The continuum and a Gaussian peak fitted together (the 3D detector's lambda):
    mu = exp(poly_degree(ln n)) + A exp(-(x - x0)^2 / (2 s^2)) over the ``use`` points by the
    Gamma likelihood weighted by nu, started from the separate fits (the continuum C and
    :func:`gaussian_peak` over mode_index +- half); sigma_x0 from the full Fisher information,
    so that the continuum's own uncertainty under a broad peak is in it.

    modes: the integer n of each point (the continuum's variable); x: the peak's coordinate."""
    i0 = int(mode_index)
    lo, hi = max(0, i0 - half), min(len(y) - 1, i0 + half)
    E = np.array([y[j] - C[j] if 0 <= j < len(y) else 0.0 for j in (i0 - 1, i0, i0 + 1)])
    g = gaussian_peak(x[lo:hi + 1], y[lo:hi + 1], C[lo:hi + 1], float(x[i0]), E, nu[lo:hi + 1],
                      s_min, s_max)
    V = np.vander(np.log(modes.astype(float)), degree + 1)
    cc = np.linalg.lstsq(V[use], np.log(C[use]), rcond=None)[0]
    xs, ys, ws, Vs = x[use], y[use], np.asarray(nu, dtype=float)[use], V[use]
    nd = degree + 1

    def parts(t):
        cont = np.exp(np.clip(Vs @ t[:nd], -700, 700))
        G = np.exp(-0.5 * ((xs - t[nd + 1]) / np.exp(t[nd + 2])) ** 2)
        return cont, np.exp(min(t[nd], LOG_A_MAX)), G

    def jac_rows(t, cont, A, G):
        x0, s = t[nd + 1], math.exp(t[nd + 2])
        la = A * G if t[nd] < LOG_A_MAX else 0.0 * G
        return np.vstack([cont * Vs.T, la, A * G * (xs - x0) / s ** 2,
                          A * G * (xs - x0) ** 2 / s ** 2])

    def nll(t):
        cont, A, G = parts(t)
        m = cont + A * G
        val = float(np.sum(ws * (np.log(m) + ys / m)))
        return val, jac_rows(t, cont, A, G) @ (ws * (m - ys) / (m * m))

    t0 = np.concatenate([cc, [math.log(max(g["A"], 1e-300)), g["n0"], math.log(g["s"])]])
    bounds = [(None, None)] * (nd + 1) + [(float(x[i0]) - 1.0, float(x[i0]) + 1.0),
                                          (math.log(s_min), math.log(s_max))]
    res = optimize.minimize(nll, t0, jac=True, method="L-BFGS-B", bounds=bounds)
    t = res.x if np.all(np.isfinite(res.x)) and res.fun <= nll(t0)[0] else t0
    cont, A, G = parts(t)
    x0, s = float(t[nd + 1]), math.exp(t[nd + 2])
    m = cont + A * G
    J = np.vstack([cont * Vs.T, A * G, A * G * (xs - x0) / s ** 2, A * G * (xs - x0) ** 2 / s ** 2])
    info = (J / m * ws) @ (J / m).T
    try:
        cov = np.linalg.inv(info)
        fisher = math.sqrt(cov[nd + 1, nd + 1]) if cov[nd + 1, nd + 1] > 0 else math.inf
    except np.linalg.LinAlgError:
        fisher = math.inf
    return {"n0": x0, "s": s, "A": A, "fisher": fisher, "separate": g}
